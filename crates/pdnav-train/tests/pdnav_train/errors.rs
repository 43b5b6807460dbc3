//! Bad configurations and checkpoints give clear errors naming what is wrong.

use std::path::Path;

use pdnav_eval::estimators::load;
use pdnav_train::config::RunConfig;
use pdnav_train::pipeline::{train_pd, train_vae};
use pdnav_train::trainer::TrainOptions;

fn config_text(dir: &Path, preset: &str) -> String {
    format!(
        r#"
[data]
sources = [{{ kind = "simulator", root = "{}", minutes = 1.0, seed = 5 }}]
max_val_windows = 8
[model]
preset = "{preset}"
[train]
steps = 2
batch = 4
[vae]
steps = 2
batch = 4
"#,
        dir.join("sim").display()
    )
}

fn quiet(resume: bool) -> TrainOptions {
    TrainOptions {
        resume,
        progress: false,
        stop_after: None,
        cancel: None,
    }
}

#[test]
fn configuration_typos_name_the_file_and_key() {
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("run.toml");
    let text = config_text(d.path(), "tiny").replace("batch = 4\n[vae]", "bacth = 4\n[vae]");
    std::fs::write(&path, text).unwrap();
    let e = RunConfig::load(&path).unwrap_err().to_string();
    assert!(e.contains("run.toml") && e.contains("bacth"), "{e}");
    let e = RunConfig::load(&d.path().join("missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.toml"), "{e}");
    // A model override that the model does not have.
    let text = config_text(d.path(), "tiny") + "[model.overrides]\ndefault_stepz = 2\n";
    let text = text.replacen("[model]\npreset = \"tiny\"\n", "", 1);
    let text = text.replace(
        "[model.overrides]",
        "[model]\npreset = \"tiny\"\n[model.overrides]",
    );
    let config = RunConfig::parse(&text, &path).unwrap();
    let e = train_pd(&config, &d.path().join("r"), &quiet(false))
        .unwrap_err()
        .to_string();
    assert!(e.contains("model.overrides.default_stepz"), "{e}");
}

#[test]
fn corrupt_and_incompatible_checkpoints_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let config = RunConfig::parse(&config_text(d.path(), "tiny"), Path::new("t.toml")).unwrap();
    let run = d.path().join("run");
    let e = train_pd(&config, &run, &quiet(true))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no checkpoint to resume"), "{e}");
    std::fs::remove_dir_all(&run).unwrap();

    train_vae(&config, &run, &quiet(false)).unwrap();
    train_pd(&config, &run, &quiet(false)).unwrap();

    // Another model's configuration for the same run folder.
    let small = RunConfig::parse(&config_text(d.path(), "small"), Path::new("t.toml")).unwrap();
    let e = train_pd(&small, &run, &quiet(true))
        .unwrap_err()
        .to_string();
    assert!(e.contains("another configuration"), "{e}");

    // A VAE folder is no PD model.
    let e = load(&run.join("vae")).unwrap_err().to_string();
    assert!(e.contains("config.json"), "{e}");

    // Truncated weights.
    let weights = run.join("checkpoints/best/model.safetensors");
    let bytes = std::fs::read(&weights).unwrap();
    std::fs::write(&weights, &bytes[..bytes.len() / 2]).unwrap();
    let e = load(&run).unwrap_err().to_string();
    assert!(e.contains("model.safetensors"), "{e}");

    // A state file that does not parse.
    let state = run.join("checkpoints/last/state.json");
    std::fs::write(&state, "{ not json").unwrap();
    let e = train_pd(&config, &run, &quiet(true))
        .unwrap_err()
        .to_string();
    assert!(e.contains("state.json"), "{e}");
}
