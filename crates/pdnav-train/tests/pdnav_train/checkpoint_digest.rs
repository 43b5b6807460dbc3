//! Every model folder a training run writes carries its weights' SHA-256 (issue 15), and a
//! damaged checkpoint is refused when the next stage loads it: here the pre-trained VAE, whose
//! weights go through the VAE task's own writer, not the PD or baseline savers.

use std::path::{Path, PathBuf};

use pdnav_model::model_folder::{DIGEST_FILE, MODEL_FILE};
use pdnav_train::config::RunConfig;
use pdnav_train::pipeline::{train_pd, train_vae};
use pdnav_train::trainer::TrainOptions;

const RUN: &str = r#"
[data]
sources = [{ kind = "simulator", root = "SIM", minutes = 1.0, seed = 5 }]
max_val_windows = 8
[model]
preset = "tiny"
[train]
steps = 2
batch = 4
ema = 0.9
[vae]
steps = 2
batch = 4
"#;

fn options() -> TrainOptions {
    TrainOptions {
        resume: false,
        progress: false,
        stop_after: None,
        cancel: None,
    }
}

/// Every `model.safetensors` under `dir`.
fn weights_under(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            found.extend(weights_under(&path));
        } else if path.file_name().is_some_and(|n| n == MODEL_FILE) {
            found.push(path);
        }
    }
    found
}

#[test]
fn training_checkpoints_carry_digests_and_damaged_ones_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let text = RUN.replace("SIM", &d.path().join("sim").display().to_string());
    let config = RunConfig::parse(&text, Path::new("t.toml")).unwrap();
    let run = d.path().join("run");
    train_vae(&config, &run, &options()).unwrap();
    train_pd(&config, &run, &options()).unwrap();
    let weights = weights_under(&run);
    // VAE best and last, PD best, last and last's EMA.
    assert!(weights.len() >= 5, "{weights:?}");
    for w in &weights {
        assert!(
            w.with_file_name(DIGEST_FILE).is_file(),
            "{} has no digest",
            w.display()
        );
    }

    let vae = run.join("vae/checkpoints/best").join(MODEL_FILE);
    let mut bytes = std::fs::read(&vae).unwrap();
    let end = bytes.len();
    for b in &mut bytes[end - 64..] {
        *b ^= 0x10;
    }
    std::fs::write(&vae, &bytes).unwrap();
    let again = d.path().join("again");
    std::fs::create_dir(&again).unwrap();
    std::fs::rename(run.join("vae"), again.join("vae")).unwrap();
    let e = train_pd(&config, &again, &options())
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("vae/checkpoints/best/model.safetensors")
            && e.contains("do not match their digest"),
        "{e}"
    );
}
