//! Baselines trained by pdnav's engine: a small preset on simulated data, interrupted and
//! resumed (identical to an uninterrupted run), its checkpoint a baseline model folder; the
//! training windows cut for the preset's rate; presets the windows cannot serve refused. Its own
//! test binary: training seeds burn's process-global RNG.

use std::path::Path;

use pdnav_baselines::load_baseline;
use pdnav_model::model_folder::{model_kind, ModelKind};
use pdnav_train::config::RunConfig;
use pdnav_train::metrics_log::MetricsLog;
use pdnav_train::pipeline::train_baseline;

#[path = "../common/mod.rs"]
mod common;
use common::{options, tensors};

/// `minutes` of simulated walking; `extra` is appended to `[model]`.
fn config(dir: &Path, preset: &str, steps: usize, minutes: f64, extra: &str) -> RunConfig {
    let text = format!(
        r#"
[data]
sources = [{{ kind = "simulator", root = "{}", minutes = {minutes}, seed = 3 }}]
max_val_windows = 16

[model]
preset = "{preset}"
{extra}

[train]
steps = {steps}
batch = 8
lr = 3e-3
validate_every = 10
checkpoint_every = 5
seed = 11
"#,
        dir.join(format!("sim-{minutes}")).display()
    );
    RunConfig::parse(&text, Path::new("test.toml")).unwrap()
}

/// Training seeds and draws from burn's global RNG: one training at a time in this binary.
static GLOBAL_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn a_baseline_trains_resumes_identically_and_saves_a_baseline_folder() {
    let _one = GLOBAL_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    // A few hundred windows without the random yaw: 60 steps are more than two epochs.
    let steps = 60;
    let c = config(
        dir.path(),
        "ronin-tcn-pd",
        steps,
        1.5,
        "overrides = { recipe = { augmentation = { random_yaw = false } } }",
    );
    let whole = dir.path().join("whole");
    let report = train_baseline(&c, &whole, &options(false, None)).unwrap();
    assert_eq!(report.outcome.steps, steps);
    assert_eq!(report.model_name, "ronin-tcn-pd");
    let best = report.outcome.best.as_ref().unwrap();
    assert!(best.metric.is_finite() && best.metric > 0.0, "{best:?}");

    // The loss falls: the last ten steps' mean clearly below the first ten's.
    let records = MetricsLog::read(&whole).unwrap();
    let train: Vec<f64> = records
        .iter()
        .filter(|r| r.kind == "train")
        .map(|r| r.value)
        .collect();
    assert_eq!(train.len(), steps);
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(
        mean(&train[steps - 10..]) < 0.8 * mean(&train[..10]),
        "{train:?}"
    );

    // The checkpoint is a baseline model folder that loads as the preset.
    let folder = whole.join("checkpoints").join("best");
    assert_eq!(model_kind(&folder).unwrap(), ModelKind::Baseline);
    let (cfg, _) = load_baseline(&folder, &burn::prelude::Device::flex()).unwrap();
    assert_eq!(cfg.name, "ronin-tcn-pd");

    // Interrupted after 23 steps and resumed: the same weights as the uninterrupted run.
    let split = dir.path().join("split");
    let first = train_baseline(&c, &split, &options(false, Some(23))).unwrap();
    assert!(first.outcome.interrupted);
    let second = train_baseline(&c, &split, &options(true, None)).unwrap();
    assert_eq!(second.outcome.steps, steps);
    let weights = |run: &Path| {
        tensors(
            &run.join("checkpoints")
                .join("last")
                .join("model.safetensors"),
        )
    };
    let (a, b) = (weights(&whole), weights(&split));
    assert!(!a.is_empty());
    assert!(
        a == b,
        "the resumed run's weights differ from the uninterrupted run's"
    );
}

#[test]
fn windows_are_cut_for_the_preset_and_unservable_presets_are_refused() {
    let _one = GLOBAL_RNG.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    // RoNIN's upstream ResNet reads 200 samples at 200 Hz: 101 samples at pdnav's 100 Hz.
    let report = train_baseline(
        &config(dir.path(), "ronin-resnet", 2, 1.5, ""),
        &dir.path().join("resnet"),
        &options(false, None),
    )
    .unwrap();
    assert_eq!(report.outcome.steps, 2);
    let run: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("resnet").join("run.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(run["model"]["preset"], "ronin-resnet");

    // IONet reads the device frame: 200 samples (2 s) at 100 Hz, no random yaw.
    let report = train_baseline(
        &config(dir.path(), "ionet", 2, 1.5, ""),
        &dir.path().join("ionet"),
        &options(false, None),
    )
    .unwrap();
    assert_eq!(report.outcome.steps, 2);
    let mut stretched = config(dir.path(), "ionet", 2, 1.5, "");
    stretched.data.time_stretch = 0.1;
    let e = train_baseline(
        &stretched,
        &dir.path().join("ionet2"),
        &options(false, None),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("time_stretch") && e.contains("ionet"), "{e}");
    let mut body_pd = config(dir.path(), "tiny", 2, 1.5, "");
    body_pd.data.frame = pdnav_data::windows::WindowFrame::Body;
    body_pd.data.yaw_augmentation = false;
    let e =
        pdnav_train::pipeline::train_pd(&body_pd, &dir.path().join("pd"), &options(false, None))
            .unwrap_err()
            .to_string();
    assert!(e.contains("body"), "{e}");

    let mut heading = config(dir.path(), "tlio-pd", 2, 1.5, "");
    heading.data.frame = pdnav_data::windows::WindowFrame::Heading;
    heading.data.yaw_augmentation = false;
    let e = train_baseline(&heading, &dir.path().join("tlio"), &options(false, None))
        .unwrap_err()
        .to_string();
    assert!(e.contains("world frame"), "{e}");
}
