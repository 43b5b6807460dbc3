//! The weights' SHA-256 beside them (issue 15): every saved folder has one, damaged weights are
//! refused with both digests and what to do, and the committed model folders carry theirs.

use std::fs;
use std::path::{Path, PathBuf};

use burn::prelude::*;
use pdnav_model::model_folder::{verify_weights, DIGEST_FILE};
use pdnav_model::pedestrian_diffusion::{
    load_pd, save_pd, PdConfig, PedestrianDiffusion, MODEL_FILE,
};

fn saved_tiny(dir: &Path) {
    let config = PdConfig::tiny();
    let model = PedestrianDiffusion::new(&config, &Device::flex()).unwrap();
    save_pd(dir, &model, &config).unwrap();
}

/// The digest file's first field.
fn saved_digest(dir: &Path) -> String {
    let text = fs::read_to_string(dir.join(DIGEST_FILE)).unwrap();
    let (digest, name) = text.trim_end().split_once("  ").unwrap();
    assert_eq!(name, MODEL_FILE, "sha256sum's format: {text}");
    assert!(digest.len() == 64 && digest.bytes().all(|b| b.is_ascii_hexdigit()));
    digest.to_owned()
}

#[test]
fn flipped_bytes_in_the_weights_are_refused_with_both_digests() {
    let dir = tempfile::tempdir().unwrap();
    saved_tiny(dir.path());
    let expected = saved_digest(dir.path());
    // 64 bytes in the middle of the tensor data: the file still parses, the numbers are wrong.
    let weights = dir.path().join(MODEL_FILE);
    let mut bytes = fs::read(&weights).unwrap();
    let middle = bytes.len() / 2;
    for b in &mut bytes[middle..middle + 64] {
        *b ^= 0x5a;
    }
    fs::write(&weights, &bytes).unwrap();
    let e = load_pd(dir.path(), &Device::flex())
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&weights.display().to_string())
            && e.contains(&format!("expected SHA-256 {expected}, found "))
            && e.contains(DIGEST_FILE)
            && e.contains("restore it"),
        "{e}"
    );
}

#[test]
fn saving_again_writes_the_new_digest_and_a_folder_without_one_still_loads() {
    let dir = tempfile::tempdir().unwrap();
    saved_tiny(dir.path());
    let first = saved_digest(dir.path());
    // Another initialisation, other weights: the digest follows them.
    saved_tiny(dir.path());
    assert_ne!(saved_digest(dir.path()), first);
    load_pd(dir.path(), &Device::flex()).unwrap();
    // A folder saved before digests existed loads (with a warning on stderr).
    fs::remove_file(dir.path().join(DIGEST_FILE)).unwrap();
    load_pd(dir.path(), &Device::flex()).unwrap();
    // A digest file that holds no digest names itself.
    fs::write(dir.path().join(DIGEST_FILE), "not a digest\n").unwrap();
    let e = load_pd(dir.path(), &Device::flex())
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(DIGEST_FILE) && e.contains("64 hexadecimal"),
        "{e}"
    );
}

#[test]
fn the_committed_model_folders_match_their_digests() {
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models");
    for name in ["oxiod-small", "pedestrian-small"] {
        let dir = models.join(name);
        assert!(dir.join(DIGEST_FILE).is_file(), "{name} has no digest");
        verify_weights(&dir).unwrap();
    }
}

/// Sets element 0 of the first tensor (in name order) of a safetensors file to NaN, keeping the
/// file well-formed; returns the tensor's name.
fn poison_first_tensor(weights: &Path) -> String {
    let mut bytes = fs::read(weights).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Map<String, serde_json::Value> =
        serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let (name, info) = header
        .iter()
        .filter(|(k, v)| *k != "__metadata__" && v["dtype"] == "F32")
        .min_by_key(|(k, _)| k.as_str())
        .unwrap();
    let at = 8 + n + info["data_offsets"][0].as_u64().unwrap() as usize;
    bytes[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    fs::write(weights, &bytes).unwrap();
    name.clone()
}

#[test]
fn nan_weights_with_a_matching_digest_are_refused_naming_the_tensor() {
    let dir = tempfile::tempdir().unwrap();
    saved_tiny(dir.path());
    let weights = dir.path().join(MODEL_FILE);
    let tensor = poison_first_tensor(&weights);
    // The digest written again for the changed weights: the digest check passes.
    pdnav_model::model_folder::write_config(
        dir.path(),
        pdnav_model::model_folder::ModelKind::Pd,
        &PdConfig::tiny(),
    )
    .unwrap();
    verify_weights(dir.path()).unwrap();
    let e = load_pd(dir.path(), &Device::flex())
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&weights.display().to_string())
            && e.contains(&format!("tensor `{tensor}` holds NaN at element 0"))
            && e.contains("1 non-finite weight")
            && e.contains("earlier checkpoint"),
        "{e}"
    );
}
