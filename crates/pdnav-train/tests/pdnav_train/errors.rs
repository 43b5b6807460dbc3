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

/// A loss that stops being finite ends the run saying what it leaves and a way on that works:
/// the advice used to be "the last checkpoint is intact: lower the learning rate and --resume",
/// which `--resume` refuses (the configuration changed) and which, unchanged, takes the same
/// diverging step again; and a checkpoint saved at the diverging step holds the very weights
/// whose loss is not finite.
#[test]
fn a_diverging_run_names_its_checkpoint_and_a_way_on() {
    let d = tempfile::tempdir().unwrap();
    let diverging = |checkpoint_every: usize| {
        let text = config_text(d.path(), "tiny").replacen(
            "[train]\nsteps = 2\n",
            &format!(
                "[train]\nsteps = 2\nlr = 1e30\nwarmup = 0.0\ncheckpoint_every = {checkpoint_every}\n"
            ),
            1,
        );
        RunConfig::parse(&text, Path::new("t.toml")).unwrap()
    };
    // No checkpoint yet: nothing is said to be intact.
    let run = d.path().join("unsaved");
    let e = train_pd(&diverging(100), &run, &quiet(false))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no checkpoint was saved yet; lower [train] lr and start again")
            && !e.contains("intact"),
        "{e}"
    );
    // A checkpoint after every step: the last one holds the weights of the diverging step.
    let run = d.path().join("saved");
    let e = train_pd(&diverging(1), &run, &quiet(false))
        .unwrap_err()
        .to_string();
    let last = run.join("checkpoints/last");
    assert!(
        e.contains("training loss is NaN at step 1")
            && e.contains(&format!(
                "the last checkpoint {} (step 1) holds the weights whose loss this is",
                last.display()
            ))
            && e.contains("--resume would take the same steps again")
            && e.contains("lower [train] lr and start again in a new run folder")
            && !e.contains("init ="),
        "{e}"
    );
    // A checkpoint of an earlier step (a sane one; the rate raised in its saved schedule, so
    // that the resumed run diverges at step 2): its weights are offered to start from.
    let text =
        config_text(d.path(), "tiny").replacen("[train]\nsteps = 2\n", "[train]\nsteps = 4\n", 1);
    let config = RunConfig::parse(&text, Path::new("t.toml")).unwrap();
    let run = d.path().join("earlier");
    let mut first = quiet(false);
    first.stop_after = Some(1);
    train_pd(&config, &run, &first).unwrap();
    let last = run.join("checkpoints/last");
    let state_path = last.join("state.json");
    let mut state: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&state_path).unwrap()).unwrap();
    state["schedule"]["base_lr"] = 1e30.into();
    state["schedule"]["warmup_steps"] = 0.into();
    std::fs::write(&state_path, state.to_string()).unwrap();
    let e = train_pd(&config, &run, &quiet(true))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("at step 2")
            && e.contains(&format!(
                "the last checkpoint {} (step 1) is intact, but --resume would take the same \
                 steps again",
                last.display()
            ))
            && e.contains(&format!(
                "from the weights of step 1 with `init = \"{}\"` in [train]",
                std::path::absolute(&last).unwrap().display()
            )),
        "{e}"
    );
}
