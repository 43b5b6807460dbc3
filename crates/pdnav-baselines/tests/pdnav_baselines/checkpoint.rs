//! Model folders: save → load reproduces the outputs exactly (BatchNorm statistics and the
//! Kendall log-variances included), and damaged folders fail with errors naming file and fault.

use std::fs;
use std::path::Path;

use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use pdnav_baselines::{
    load_baseline, save_baseline, Architecture, Baseline, BaselineConfig, BaselineOutput,
    BaselinePreset, Error, CONFIG_FILE, MODEL_FILE,
};

use pdnav_model::model_folder::{write_config, ModelKind};

use crate::support::{error, seeded, shrunk, simulated, values};

/// Every output tensor of a forward pass, flattened.
fn outputs(model: &Baseline, cfg: &BaselineConfig) -> Vec<f32> {
    let x = simulated().inputs(cfg.input.channels, &Device::flex());
    match model.forward(x).unwrap() {
        BaselineOutput::Window { value, log_std } => {
            let mut v = values(value);
            v.extend(log_std.map(values).unwrap_or_default());
            v
        }
        BaselineOutput::Pose {
            displacement,
            rotation,
        } => [values(displacement), values(rotation)].concat(),
        BaselineOutput::Dense(y) => values(y),
    }
}

/// A shrunk model after one Adam step in training mode, which moves the BatchNorm running
/// statistics and the loss's log-variances off their initial values; on the plain device.
fn stepped(cfg: &BaselineConfig) -> Baseline {
    let device = Device::flex().autodiff();
    let data = simulated();
    let model = Baseline::new(cfg, &device).unwrap();
    let target = cfg
        .build_target(data.velocity(&device), Some(data.angular_velocity(&device)))
        .unwrap();
    let out = model
        .forward(data.inputs(cfg.input.channels, &device))
        .unwrap();
    let loss = model.loss(&out, &target, 0).unwrap();
    let grads = GradientsParams::from_grads(loss.total.backward(), &model);
    AdamConfig::new().init().step(1e-2, model, grads).valid()
}

fn saved(dir: &Path, preset: BaselinePreset) -> (BaselineConfig, Baseline) {
    let cfg = shrunk(preset);
    let model = stepped(&cfg);
    save_baseline(dir, &model, &cfg).unwrap();
    (cfg, model)
}

#[test]
fn a_loaded_model_reproduces_the_saved_one_exactly() {
    let _rng = seeded(3);
    for preset in [
        BaselinePreset::TlioPd,
        BaselinePreset::IonetPd,
        BaselinePreset::RoninTcnPd,
    ] {
        let dir = tempfile::tempdir().unwrap();
        let (cfg, model) = saved(dir.path(), preset);
        let text = fs::read_to_string(dir.path().join(CONFIG_FILE)).unwrap();
        assert!(text.contains("\"kind\": \"baseline\""), "{text}");
        let (loaded_cfg, loaded) = load_baseline(dir.path(), &Device::flex()).unwrap();
        assert_eq!(loaded_cfg, cfg);
        assert_eq!(loaded.parameter_counts(), model.parameter_counts());
        let before = outputs(&model, &cfg);
        assert_eq!(outputs(&loaded, &cfg), before, "{preset}");
        // The outputs are not those of fresh weights.
        assert_ne!(
            outputs(&Baseline::new(&cfg, &Device::flex()).unwrap(), &cfg),
            before
        );
        if let Some(log_vars) = &model.loss.log_vars {
            let saved = values(log_vars.val());
            assert!(saved.iter().all(|&s| s != 0.0), "{saved:?}");
            assert_eq!(values(loaded.loss.log_vars.unwrap().val()), saved);
        }
    }
}

#[test]
fn missing_and_damaged_files_are_named() {
    let _rng = seeded(4);
    let dir = tempfile::tempdir().unwrap();
    let load = |dir: &Path| error(load_baseline(dir, &Device::flex()));
    let e = load(&dir.path().join("absent"));
    assert!(
        e.contains("absent") && e.contains("no such model directory"),
        "{e}"
    );
    saved(dir.path(), BaselinePreset::TlioPd);

    let config = dir.path().join(CONFIG_FILE);
    let good = fs::read_to_string(&config).unwrap();
    // A field of another name, reported with its line.
    let line = good.lines().position(|l| l.contains("\"fc_dim\"")).unwrap() + 1;
    fs::write(&config, good.replace("\"fc_dim\"", "\"fc_dims\"")).unwrap();
    let e = load(dir.path());
    assert!(
        e.contains("unknown field `fc_dims`") && e.contains(&format!("{CONFIG_FILE}:{line}")),
        "{e}"
    );
    // Not JSON at all.
    fs::write(&config, "{\"kind\": \"baseline\", \"name\": ").unwrap();
    assert!(
        load(dir.path()).contains(CONFIG_FILE),
        "{}",
        load(dir.path())
    );
    // Another model kind.
    fs::write(
        &config,
        good.replace("\"kind\": \"baseline\"", "\"kind\": \"pd\""),
    )
    .unwrap();
    let e = load(dir.path());
    assert!(e.contains("holds a 'pd' model, not 'baseline'"), "{e}");
    // A configuration that no longer validates.
    fs::write(&config, good.replace("\"window\": 100", "\"window\": 0")).unwrap();
    let e = load(dir.path());
    assert!(
        e.contains(CONFIG_FILE) && e.contains("input.window must be at least 1"),
        "{e}"
    );

    // A head wider than the saved one: the tensor and both shapes are named.
    fs::write(&config, good.replace("\"fc_dim\": 32", "\"fc_dim\": 40")).unwrap();
    let err = load_baseline(dir.path(), &Device::flex())
        .map(|_| ())
        .unwrap_err();
    assert!(matches!(err, Error::WeightShapeMismatch { .. }), "{err}");
    let e = err.to_string();
    assert!(
        e.contains(MODEL_FILE)
            && e.contains("has shape [104, 32] in the file")
            && e.contains("the model expects [104, 40]"),
        "{e}"
    );
    // One more block in the first group than the file holds: the missing tensors are listed.
    let mut deeper = shrunk(BaselinePreset::TlioPd);
    if let Architecture::Tlio(c) = &mut deeper.network {
        c.backbone.blocks = vec![2, 1];
    }
    write_config(dir.path(), ModelKind::Baseline, &deeper).unwrap();
    let e = load(dir.path());
    assert!(
        e.contains(MODEL_FILE) && e.contains("missing") && e.contains("groups.0.1"),
        "{e}"
    );

    fs::write(&config, &good).unwrap();
    fs::remove_file(dir.path().join(MODEL_FILE)).unwrap();
    let e = load(dir.path());
    assert!(
        e.contains(MODEL_FILE) && e.contains("missing weights file"),
        "{e}"
    );
    fs::remove_file(&config).unwrap();
    let e = load(dir.path());
    assert!(e.contains(CONFIG_FILE) && e.contains("missing"), "{e}");
}
