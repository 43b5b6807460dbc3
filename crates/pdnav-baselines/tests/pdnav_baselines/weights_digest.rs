//! A baseline folder's weights carry their SHA-256 (issue 15): flipped bytes that still parse
//! are refused by load, naming the file and both digests, instead of giving wrong outputs.

use std::fs;

use burn::prelude::*;
use pdnav_baselines::{load_baseline, save_baseline, Baseline, BaselinePreset, MODEL_FILE};
use pdnav_model::model_folder::DIGEST_FILE;

use crate::support::{error, seeded, shrunk};

#[test]
fn flipped_bytes_in_baseline_weights_are_refused() {
    let _rng = seeded(15);
    let dir = tempfile::tempdir().unwrap();
    let cfg = shrunk(BaselinePreset::RoninTcnPd);
    save_baseline(
        dir.path(),
        &Baseline::new(&cfg, &Device::flex()).unwrap(),
        &cfg,
    )
    .unwrap();
    let digest = fs::read_to_string(dir.path().join(DIGEST_FILE)).unwrap();
    assert!(digest.ends_with(&format!("  {MODEL_FILE}\n")), "{digest}");
    load_baseline(dir.path(), &Device::flex()).unwrap();

    let weights = dir.path().join(MODEL_FILE);
    let mut bytes = fs::read(&weights).unwrap();
    let end = bytes.len();
    for b in &mut bytes[end - 64..] {
        *b ^= 0xff;
    }
    fs::write(&weights, &bytes).unwrap();
    let e = error(load_baseline(dir.path(), &Device::flex()));
    assert!(
        e.contains(&weights.display().to_string())
            && e.contains(&format!("expected SHA-256 {}", &digest[..64]))
            && e.contains("sha256sum"),
        "{e}"
    );
}
