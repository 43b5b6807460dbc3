//! Model directories: save → load reproduces the outputs, parameter ids can be restored for the
//! optimiser, and damaged or mismatched checkpoints fail with errors that name what is wrong.

use std::fs;
use std::path::Path;

use burn::prelude::*;
use pdnav_model::model_folder::DIGEST_FILE;
use pdnav_model::pedestrian_diffusion::{
    load_pd, param_ids, restore_param_ids, save_pd, PdConfig, PedestrianDiffusion, CONFIG_FILE,
    MODEL_FILE,
};

use crate::pd_support::{max_abs_diff, prompts, windows};

fn saved_tiny(dir: &Path) -> (PdConfig, PedestrianDiffusion) {
    let config = PdConfig::tiny();
    let model = PedestrianDiffusion::new(&config, &Device::flex()).unwrap();
    save_pd(dir, &model, &config).unwrap();
    (config, model)
}

fn load_error(dir: &Path) -> String {
    load_pd(dir, &Device::flex())
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

/// Rewrites config.json through `edit` on its JSON value.
fn edit_config(dir: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let path = dir.join(CONFIG_FILE);
    let mut value: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut value);
    fs::write(path, serde_json::to_string_pretty(&value).unwrap()).unwrap();
}

#[test]
fn a_loaded_model_predicts_exactly_what_the_saved_one_did() {
    let dir = tempfile::tempdir().unwrap();
    let (config, model) = saved_tiny(dir.path());
    assert!(dir.path().join(MODEL_FILE).is_file());
    let (loaded_config, loaded) = load_pd(dir.path(), &Device::flex()).unwrap();
    assert_eq!(
        serde_json::to_value(&loaded_config).unwrap(),
        serde_json::to_value(&config).unwrap()
    );
    assert_eq!(loaded.parameter_counts(), model.parameter_counts());
    let (imu, _) = windows(2, 1, &Device::flex());
    let p = prompts(2);
    let before = model.predict(imu.clone(), &p, 2, 3).unwrap();
    let after = loaded.predict(imu, &p, 2, 3).unwrap();
    assert_eq!(max_abs_diff(before, after), 0.0);
    // Saving again over the directory replaces it and leaves no temporary files behind.
    save_pd(dir.path(), &loaded, &loaded_config).unwrap();
    let mut names: Vec<String> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, [CONFIG_FILE, MODEL_FILE, DIGEST_FILE]);
}

#[test]
fn restoring_ids_names_paths_that_do_not_match() {
    let model = PedestrianDiffusion::new(&PdConfig::tiny(), &Device::flex()).unwrap();
    let mut ids = param_ids(&model);
    ids.remove("unet.conv_out.bias");
    let err = restore_param_ids(model.clone(), &ids)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(err.contains("no id saved for unet.conv_out.bias"), "{err}");
    ids.insert("unet.conv_out.bias".into(), 1);
    ids.insert("unet.extra.weight".into(), 2);
    let err = restore_param_ids(model, &ids)
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(err.contains("no parameter unet.extra.weight"), "{err}");
}

#[test]
fn missing_directory_and_files_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let absent = dir.path().join("nope");
    assert!(load_error(&absent).contains("no such model directory"));
    saved_tiny(dir.path());
    fs::remove_file(dir.path().join(MODEL_FILE)).unwrap();
    let err = load_error(dir.path());
    assert!(err.contains(MODEL_FILE) && err.contains("missing"), "{err}");
    fs::remove_file(dir.path().join(CONFIG_FILE)).unwrap();
    let err = load_error(dir.path());
    assert!(
        err.contains(CONFIG_FILE) && err.contains("missing"),
        "{err}"
    );
}

#[test]
fn a_config_typo_names_the_field_and_line() {
    let dir = tempfile::tempdir().unwrap();
    saved_tiny(dir.path());
    let path = dir.path().join(CONFIG_FILE);
    let text = fs::read_to_string(&path).unwrap();
    let line = text
        .lines()
        .position(|l| l.contains("\"default_steps\""))
        .unwrap()
        + 1;
    fs::write(&path, text.replace("\"default_steps\"", "\"default_step\"")).unwrap();
    let err = load_error(dir.path());
    assert!(err.contains("default_step`"), "{err}");
    assert!(err.contains(&format!("{CONFIG_FILE}:{line}:")), "{err}");

    edit_config(dir.path(), |v| {
        v.as_object_mut().unwrap().remove("default_step");
        v["default_steps"] = 1.into();
        v["vae"]["latent"] = 16.into();
    });
    let err = load_error(dir.path());
    assert!(err.contains("vae.latent 16"), "{err}");
}

#[test]
fn mismatched_and_damaged_weights_name_the_tensor() {
    let dir = tempfile::tempdir().unwrap();
    saved_tiny(dir.path());
    edit_config(dir.path(), |v| v["vae"]["hidden"] = 64.into());
    let err = load_error(dir.path());
    assert!(err.contains("`vae_encoder.conv.weight`"), "{err}");
    assert!(
        err.contains("[32, 6, 16, 8, 2]") && err.contains("[64, 6, 16, 8, 2]"),
        "{err}"
    );

    saved_tiny(dir.path());
    edit_config(dir.path(), |v| {
        v["text"]["transformer"]["num_hidden_layers"] = 2.into()
    });
    let err = load_error(dir.path());
    assert!(
        err.contains("missing") && err.contains("text.Embedded.transformer.layers.1."),
        "{err}"
    );

    saved_tiny(dir.path());
    edit_config(dir.path(), |v| {
        v["text"] = serde_json::json!({"kind": "none", "context_dim": 32})
    });
    let err = load_error(dir.path());
    assert!(
        err.contains("not in the configured model") && err.contains("text.Embedded"),
        "{err}"
    );

    saved_tiny(dir.path());
    fs::write(dir.path().join(MODEL_FILE), b"not a safetensors file").unwrap();
    let err = load_error(dir.path());
    assert!(
        err.contains(MODEL_FILE) && err.contains("do not match their digest"),
        "{err}"
    );
    // Without the digest (an older folder), the file itself is found unreadable.
    fs::remove_file(dir.path().join(DIGEST_FILE)).unwrap();
    let err = load_error(dir.path());
    assert!(
        err.contains(MODEL_FILE) && err.contains("unreadable"),
        "{err}"
    );
}

#[test]
fn a_frozen_clip_tower_is_read_from_its_own_file_not_copied() {
    // The random-weight CLIP-layout parity checkpoint (width 8) of tests/fixtures/clip.
    let clip = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/clip/tiny_clip_text.safetensors");
    let mut config = PdConfig::tiny();
    config.text = pdnav_model::text::TextEncoderConfig::Clip {
        weights: clip,
        config: pdnav_model::text::ClipTextConfig::tiny(),
    };
    config.unet.cross_attention_dim = 8;
    config.vae.latent = 8;
    let model = PedestrianDiffusion::new(&config, &Device::flex()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    save_pd(dir.path(), &model, &config).unwrap();
    let bytes = fs::read(dir.path().join(MODEL_FILE)).unwrap();
    let names = safetensors::SafeTensors::deserialize(&bytes)
        .unwrap()
        .names()
        .len();
    assert_eq!(
        names,
        param_ids(&model).len() - param_ids(&model.text).len()
    );
    assert!(param_ids(&model.text).len() > 10);

    let (_, loaded) = load_pd(dir.path(), &Device::flex()).unwrap();
    let (imu, _) = windows(1, 4, &Device::flex());
    let p = prompts(1);
    let a = model.predict(imu.clone(), &p, 1, 0).unwrap();
    let b = loaded.predict(imu, &p, 1, 0).unwrap();
    assert_eq!(max_abs_diff(a, b), 0.0);
}
