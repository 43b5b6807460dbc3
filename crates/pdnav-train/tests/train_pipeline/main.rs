//! The whole pipeline on simulated data with the `tiny` model: VAE pre-training, PD training
//! interrupted and resumed (and identical to an uninterrupted run), inference, evaluation and
//! the report's files and numbers checked against an independent recomputation. Its own test
//! binary: training seeds burn's process-global RNG, and the resumed run must be identical to
//! the uninterrupted one, so no other test may draw from it meanwhile.

use std::path::{Path, PathBuf};

use pdnav_core::metrics::{evaluate, MetricsConfig, Protocol};
use pdnav_data::sources::{sequence_paths, RunSplit};
use pdnav_eval::estimators::{load, GROUND_TRUTH_LABELS, STANDING_STILL};
use pdnav_eval::evaluation::{load_eval_data, run_eval, Entry, EvalOptions};
use pdnav_eval::inference::{infer_file, load_recording, InferOptions, InferPaths};
use pdnav_report::read_report;
use pdnav_train::checkpoint::MODEL_FILE;
use pdnav_train::config::RunConfig;
use pdnav_train::metrics_log::MetricsLog;
use pdnav_train::pipeline::{train_pd, train_vae};

#[path = "../common/mod.rs"]
mod common;
use common::{options, tensors};

const STEPS: usize = 24;

fn config(dir: &Path) -> RunConfig {
    let text = format!(
        r#"
[data]
sources = [{{ kind = "simulator", root = "{}", minutes = 1.5, seed = 3 }}]
max_val_windows = 16

[model]
preset = "tiny"

[train]
steps = {STEPS}
batch = 8
validate_every = 8
checkpoint_every = 5
seed = 7
ema = 0.9

[vae]
steps = 10
batch = 8
validate_every = 5
"#,
        dir.join("sim").display()
    );
    RunConfig::parse(&text, Path::new("test.toml")).unwrap()
}

#[test]
fn train_resume_infer_evaluate_tiny() {
    let tmp = tempfile::tempdir().unwrap();
    let config = config(tmp.path());

    // VAE pre-training, then PD uninterrupted.
    let full = tmp.path().join("full");
    let vae = train_vae(&config, &full, &options(false, None)).unwrap();
    assert_eq!(vae.outcome.steps, 10);
    assert!(vae.outcome.best.is_some());
    let a = train_pd(&config, &full, &options(false, None)).unwrap();
    assert_eq!((a.outcome.steps, a.outcome.total_steps), (STEPS, STEPS));
    assert!(!a.outcome.interrupted);

    // The same run interrupted after 12 steps and resumed: identical weights and log.
    let split = tmp.path().join("split");
    std::fs::create_dir_all(split.join("vae")).unwrap();
    copy_dir(&full.join("vae"), &split.join("vae"));
    let b = train_pd(&config, &split, &options(false, Some(12))).unwrap();
    assert!(b.outcome.interrupted);
    assert_eq!(b.outcome.steps, 12);
    let e = train_pd(&config, &split, &options(false, None))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--resume"), "{e}");
    let b = train_pd(&config, &split, &options(true, None)).unwrap();
    assert_eq!(b.outcome.steps, STEPS);
    for dir in ["checkpoints/last", "checkpoints/best"] {
        assert_eq!(
            tensors(&full.join(dir).join(MODEL_FILE)),
            tensors(&split.join(dir).join(MODEL_FILE)),
            "{dir} differs between the interrupted and the uninterrupted run"
        );
    }
    // Fine-tuning: `[train] init` starts from trained weights, so a rate too small to move
    // them leaves them where they were (a fresh initialisation would not be near them), and
    // the run's model must be the one there.
    let best = full.join("checkpoints/best");
    let mut tune = config.clone();
    tune.train.init = Some(best.clone());
    tune.train.steps = Some(2);
    tune.train.lr = 1e-12;
    tune.train.ema = None;
    let tuned = tmp.path().join("tuned");
    train_pd(&tune, &tuned, &options(false, None)).unwrap();
    let (before, after) = (
        tensors(&best.join(MODEL_FILE)),
        tensors(&tuned.join("checkpoints/last").join(MODEL_FILE)),
    );
    assert_eq!(
        before.iter().map(|t| &t.0).collect::<Vec<_>>(),
        after.iter().map(|t| &t.0).collect::<Vec<_>>()
    );
    let moved = before
        .iter()
        .zip(&after)
        .flat_map(|(a, b)| a.1.chunks(4).zip(b.1.chunks(4)))
        .map(|(x, y)| {
            let f = |c: &[u8]| f32::from_le_bytes(c.try_into().unwrap());
            (f(x) - f(y)).abs()
        })
        .fold(0.0f32, f32::max);
    assert!(moved < 1e-6, "fine-tuning moved a weight by {moved}");
    let mut other = tune.clone();
    other.model.objective = pdnav_train::config::ObjectiveChoice::Regression;
    let e = train_pd(&other, &tmp.path().join("other"), &options(false, None))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("another configuration") && e.contains("best"),
        "{e}"
    );
    let mut both = tune.clone();
    both.model.vae = Some(full.join("vae"));
    let e = train_pd(&both, &tmp.path().join("both"), &options(false, None))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("[train] init") && e.contains("[model] vae"),
        "{e}"
    );

    let log_a = MetricsLog::read(&full).unwrap();
    let log_b = MetricsLog::read(&split).unwrap();
    assert_eq!(log_a.len(), log_b.len());
    for (x, y) in log_a.iter().zip(&log_b) {
        assert_eq!(
            (&x.kind, x.step, x.value, x.lr),
            (&y.kind, y.step, y.value, y.lr)
        );
    }
    // Warm-up then cosine: the rate rises, then falls to the end.
    let lrs: Vec<f64> = log_a
        .iter()
        .filter(|r| r.kind == "train")
        .map(|r| r.lr)
        .collect();
    assert_eq!(lrs.len(), STEPS);
    assert!(lrs[0] < lrs[1] && lrs[STEPS - 1] < lrs[2], "{lrs:?}");
    let vals = log_a.iter().filter(|r| r.kind == "val").count();
    assert_eq!(vals, 3, "validations at 8, 16 and 24");

    // Inference on a test sequence: every sample, from the first ground-truth pose.
    let source = &config.data.sources[0];
    let test = sequence_paths(source, RunSplit::Test).unwrap();
    let out = tmp.path().join("pred/test.tum");
    let paths = InferPaths {
        input: test[0].clone(),
        tum: out.clone(),
        dense: tmp.path().join("pred/test.csv"),
    };
    let estimator = load(&full).unwrap();
    let r = infer_file(
        estimator.as_ref(),
        &paths,
        None,
        None,
        &InferOptions::default(),
    )
    .unwrap();
    let est = pdnav_core::io::read_tum(&out).unwrap();
    let recording = load_recording(&test[0], None, None).unwrap();
    assert_eq!(est.len(), recording.len());
    assert_eq!(r.samples, recording.len());
    let gt = recording.ground_truth_trajectory().unwrap();
    assert!((est.p[0] - gt.p[0]).norm() < 1e-9);
    let csv = std::fs::read_to_string(&r.dense).unwrap();
    assert_eq!(csv.lines().count(), recording.len() + 1);
    assert_eq!(csv.lines().next(), Some("t,vx,vy,vz,wx,wy,wz"));

    // The printed score is the written trajectory's, and the evaluation's first row agrees.
    let score = r
        .score
        .clone()
        .expect("a recording with ground truth is scored");
    let m_file = evaluate(&gt, &est, &MetricsConfig::default()).unwrap();
    assert!(
        (score.position_ate_m - m_file.position.ate).abs() < 1e-6 * (1.0 + m_file.position.ate)
    );

    // Evaluation: report files, and the headline numbers recomputed from the TUM file.
    let data_config = tmp.path().join("data.toml");
    std::fs::write(&data_config, toml::to_string(&config).unwrap()).unwrap();
    let data = load_eval_data(&[data_config], RunSplit::Test, None).unwrap();
    let entries = vec![
        Entry::labelled("PD tiny", load(&full).unwrap()),
        Entry::new(load(&split).unwrap()),
    ];
    let eval = EvalOptions {
        sweep: vec![1, 2],
        ..EvalOptions::default()
    };
    let (report, files) = run_eval(entries, &data, &eval, &tmp.path().join("report")).unwrap();
    for f in [&files.html, &files.markdown, &files.json] {
        assert!(std::fs::metadata(f).unwrap().len() > 500, "{}", f.display());
    }
    let back = read_report(&files.json).unwrap();
    assert_eq!(back, report);
    assert_eq!(report.runs.len(), 4);
    assert_eq!(report.runs[1].label, "tiny");
    // The labels reference: the simulator's orientation source is its ground truth, so the
    // labels are the ground-truth velocity and integrate back to its path (well under 1 % of the
    // distance walked, far below standing still).
    let labels = &report.runs[2];
    assert_eq!(labels.label, GROUND_TRUTH_LABELS);
    let walked = recording.ground_truth.as_ref().unwrap().path_length_m();
    let labels_ate = labels.sequences[0].metrics_3d.position.ate;
    assert!(labels_ate < 0.01 * walked, "{labels_ate} m over {walked} m");
    assert!(report.notes.iter().any(|n| n.contains(&labels.label)));
    // The standing-still reference: ATE is the RMS distance of the ground truth from its start.
    let still = &report.runs[3];
    assert_eq!(still.label, STANDING_STILL);
    let p = &recording.ground_truth.as_ref().unwrap().position;
    let rms = (p.iter().map(|x| (x - p[0]).norm_squared()).sum::<f64>() / p.len() as f64).sqrt();
    let still_ate = still.sequences[0].metrics_3d.position.ate;
    assert!(
        (still_ate - rms).abs() < 1e-9 * (1.0 + rms),
        "{still_ate} vs {rms}"
    );
    assert_eq!(still.sequences[0].metrics_3d.position.tlr, Some(0.0));
    assert!((score.standing_still_ate_m - rms).abs() < 1e-9 * (1.0 + rms));
    let first = &report.runs[0].sequences[0];
    let m = evaluate(
        &gt,
        &est,
        &MetricsConfig {
            protocol: Protocol::euclidean(),
            ..MetricsConfig::default()
        },
    )
    .unwrap();
    assert_eq!(first.sequence, recording.metadata.sequence);
    assert!(
        (first.metrics_3d.position.ate - m.position.ate).abs() < 1e-6 * (1.0 + m.position.ate),
        "report {} vs recomputed {}",
        first.metrics_3d.position.ate,
        m.position.ate
    );
    // Identical weights give identical tables.
    assert_eq!(
        report.runs[0].total.summary_3d.position.ate,
        report.runs[1].total.summary_3d.position.ate
    );
    let sweep = report.steps_sweep.as_ref().unwrap();
    assert_eq!(
        sweep.runs.iter().map(|r| r.steps).collect::<Vec<_>>(),
        vec![Some(1), Some(2)]
    );
    assert!(report.prompt_ablation.is_some());
    assert_eq!(report.computation.len(), 2);
    assert!(report.computation[0]
        .latency
        .iter()
        .all(|l| l.ms_per_window > 0.0));
}

fn copy_dir(from: &Path, to: &Path) {
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target: PathBuf = to.join(entry.file_name());
        if entry.path().is_dir() {
            std::fs::create_dir_all(&target).unwrap();
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}
