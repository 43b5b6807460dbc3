//! Baseline model folders as estimators: each kind of trajectory (impulse, filter, velocity,
//! polar, dense) is saved by `pdnav_baselines`, opened by `pdnav_eval::estimators::load` like any
//! model folder and run on a simulated recording of 1234 samples (a partial last window). Its
//! motion covers every sample and equals the network run by hand on windows cut, resampled and
//! ordered here, independently of the estimator's input path.

use std::path::Path;
use std::sync::OnceLock;

use burn::prelude::*;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use pdnav_baselines::{
    save_baseline, Architecture, Baseline, BaselineConfig, BaselineOutput, BaselinePreset,
    ChannelOrder, InputFrame, Stamp, Trajectory, MODEL_FILE,
};
use pdnav_data::sources::{RunSplit, SourceConfig, SourceKind};
use pdnav_data::Recording;
use pdnav_eval::estimators::{load, BaselineEstimator, STANDING_STILL};
use pdnav_eval::evaluation::{load_eval_data, run_eval, Entry, EvalOptions};
use pdnav_eval::inference::{infer, infer_file, InferOptions, InferPaths};
use pdnav_eval::stitching::Stitching;
use pdnav_eval::{Motion, MotionEstimator, PredictRequest, Prediction, WindowDisplacement};

/// Samples of the shared recording.
const N: usize = 1234;

pub fn recording() -> &'static Recording {
    static RECORDING: OnceLock<Recording> = OnceLock::new();
    RECORDING.get_or_init(|| {
        let d = tempfile::tempdir().unwrap();
        let r = crate::stitching::recording(d.path());
        assert_eq!(r.len(), N);
        r
    })
}

/// The shared recording without its first `from` samples (a later start on the same grid).
fn from_sample(from: usize) -> Recording {
    fn cut<T>(v: &mut Vec<T>, from: usize) {
        v.drain(..from);
    }
    let mut r = recording().clone();
    cut(&mut r.t, from);
    cut(&mut r.specific_force_world, from);
    cut(&mut r.angular_rate_world, from);
    cut(&mut r.specific_force_device, from);
    cut(&mut r.angular_rate_device, from);
    cut(&mut r.orientation, from);
    let gt = r.ground_truth.as_mut().unwrap();
    cut(&mut gt.position, from);
    cut(&mut gt.orientation, from);
    cut(&mut gt.velocity, from);
    cut(&mut gt.angular_velocity, from);
    r.validate().unwrap();
    r
}

/// `preset` with narrow layers (its rate, window, strides, frame and trajectory kept), or as it
/// is when `full`.
pub fn config(preset: BaselinePreset, full: bool) -> BaselineConfig {
    let mut cfg = preset.config();
    if full {
        return cfg;
    }
    match &mut cfg.network {
        Architecture::RoninResnet(c) | Architecture::Tlio(c) => {
            c.backbone.blocks = vec![1, 1];
            c.backbone.base_planes = 8;
            c.head.trans_planes = 8;
            c.head.fc_dim = 16;
        }
        Architecture::RoninLstm(c) => {
            c.hidden = 8;
            c.layers = 1;
        }
        Architecture::RoninTcn(c) => c.channels = vec![8, 8],
        Architecture::Ionet(c) => c.hidden = 8,
        Architecture::Ionet6Dof(c) => {
            c.conv_channels = 8;
            c.hidden = 8;
        }
        Architecture::Llio(c) => {
            c.features = 16;
            c.layers = 1;
            c.regression_layers = 1;
        }
    }
    cfg.validate().unwrap();
    cfg
}

/// A freshly initialised model of `cfg` saved in `dir`, and the same model in inference mode.
pub fn saved(dir: &Path, cfg: &BaselineConfig) -> Baseline {
    let model = Baseline::new(cfg, &Device::flex()).unwrap();
    save_baseline(dir, &model, cfg).unwrap();
    model.valid()
}

/// Loads `dir` through the generic model-folder entry point and predicts `r`.
fn predicted(dir: &Path, r: &Recording) -> (Box<dyn MotionEstimator>, Prediction) {
    let estimator = load(dir).unwrap();
    let request = PredictRequest {
        batch: 8,
        ..PredictRequest::default()
    };
    let prediction = estimator.predict(r, &request).unwrap();
    (estimator, prediction)
}

/// The network alone on the window of `samples` network samples from sample `start` of `r`:
/// the frame's series interpolated by hand at the preset's rate and ordered as it wants, as one
/// row of values per output tensor.
fn by_hand(
    model: &Baseline,
    cfg: &BaselineConfig,
    r: &Recording,
    start: usize,
    samples: usize,
) -> Vec<Vec<f64>> {
    let (acc, gyro) = match cfg.input.frame {
        InputFrame::Body => (&r.specific_force_device, &r.angular_rate_device),
        _ => (&r.specific_force_world, &r.angular_rate_world),
    };
    let triplets = match cfg.input.channels {
        ChannelOrder::AccGyro => [acc, gyro],
        ChannelOrder::GyroAcc => [gyro, acc],
    };
    let step = 100.0 / cfg.input.rate_hz;
    let mut x = Vec::new();
    for series in triplets {
        let at: Vec<Vector3<f64>> = (0..samples)
            .map(|k| {
                let p = start as f64 + k as f64 * step;
                let (i, f) = (p.floor() as usize, p.fract());
                if f > 0.0 {
                    series[i] + (series[i + 1] - series[i]) * f
                } else {
                    series[i]
                }
            })
            .collect();
        for axis in 0..3 {
            x.extend(at.iter().map(|v| v[axis] as f32));
        }
    }
    let x = Tensor::<3>::from_data(TensorData::new(x, [1, 6, samples]), &Device::flex());
    let values = |t: Tensor<2>| as_f64(t.into_data().try_to_vec::<f32>().unwrap());
    match model.forward(x).unwrap() {
        BaselineOutput::Window { value, log_std } => {
            let mut rows = vec![values(value)];
            rows.extend(log_std.map(values));
            rows
        }
        BaselineOutput::Pose {
            displacement,
            rotation,
        } => vec![values(displacement), values(rotation)],
        BaselineOutput::Dense(y) => vec![as_f64(y.into_data().try_to_vec::<f32>().unwrap())],
    }
}

fn as_f64(v: Vec<f32>) -> Vec<f64> {
    v.into_iter().map(f64::from).collect()
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-4 * (1.0 + b.abs()),
        "{what}: {a} against {b} by hand"
    );
}

fn displacements(p: &Prediction) -> &[WindowDisplacement] {
    match &p.motion {
        Motion::Displacements { windows, .. } => windows,
        other => panic!("expected displacements, got {other:?}"),
    }
}

fn dense_velocity(p: &Prediction, n: usize) -> &[Vector3<f64>] {
    match &p.motion {
        Motion::Dense(d) => {
            assert_eq!(d.velocity.len(), n);
            assert!(d.angular_velocity.is_none());
            assert!(d.velocity.iter().all(|v| v.iter().all(|c| c.is_finite())));
            &d.velocity
        }
        other => panic!("expected dense motion, got {other:?}"),
    }
}

/// The PD ports' 1-s windows at stride 100: 12 and an end-aligned 13th from 1134, which adds
/// the last 34 samples; each displacement is the network's by hand (the tail's scaled to 34/100),
/// and both stitchings give every sample a finite velocity.
#[test]
fn impulse_baselines_give_one_displacement_per_window_covering_every_sample() {
    for (preset, full) in [
        (BaselinePreset::RoninResnetPd, false),
        (BaselinePreset::TlioPd, true),
        (BaselinePreset::IonetPd, false),
    ] {
        let d = tempfile::tempdir().unwrap();
        let cfg = config(preset, full);
        let model = saved(d.path(), &cfg);
        let (estimator, prediction) = predicted(d.path(), recording());
        let windows = displacements(&prediction);
        assert_eq!((prediction.windows, windows.len()), (13, 13), "{preset}");
        let spans: Vec<(usize, usize)> = windows.iter().map(|w| (w.start, w.end)).collect();
        let mut expected: Vec<(usize, usize)> = (0..12).map(|k| (100 * k, 100 * k + 100)).collect();
        expected.push((1200, N));
        assert_eq!(spans, expected, "{preset}");
        for (k, start) in [(0, 0), (5, 500), (12, 1134)] {
            let rows = by_hand(&model, &cfg, recording(), start, 100);
            let scale = if k == 12 { 0.34 } else { 1.0 };
            for (axis, &d) in rows[0].iter().enumerate() {
                let what = format!("{preset} window {k} axis {axis}");
                close(windows[k].displacement[axis], d * scale, &what);
            }
            if preset == BaselinePreset::TlioPd {
                // TLIO's σ head: diag(e^{2·max(u, −4)}), positive.
                let c = windows[k].covariance.unwrap();
                for (axis, &u) in rows[1].iter().enumerate() {
                    let variance = (2.0 * u.max(-4.0)).exp() * scale * scale;
                    close(c[(axis, axis)], variance, "σ²");
                    assert!(c[(axis, axis)] > 0.0);
                }
            } else {
                assert!(windows[k].covariance.is_none());
            }
        }
        if let Motion::Displacements {
            angular_velocity, ..
        } = &prediction.motion
        {
            // The 6-DoF IoNet's quaternion: its rotation vector per second over the window.
            assert_eq!(
                angular_velocity.is_some(),
                preset == BaselinePreset::IonetPd
            );
            if let Some(w) = angular_velocity {
                let q = &by_hand(&model, &cfg, recording(), 500, 100)[1];
                let q = Quaternion::new(q[0], q[1], q[2], q[3]);
                let rate = UnitQuaternion::from_quaternion(q).scaled_axis();
                assert!(
                    (w[550] - rate).norm() < 1e-4 * (1.0 + rate.norm()),
                    "{}",
                    w[550]
                );
                assert_eq!(w.len(), N);
            }
        }
        for stitching in [Stitching::Dense, Stitching::Impulse] {
            let options = InferOptions {
                stitching,
                ..InferOptions::default()
            };
            let motion = infer(estimator.as_ref(), recording(), &options)
                .unwrap()
                .motion;
            assert!(motion
                .velocity
                .iter()
                .all(|v| v.iter().all(|c| c.is_finite())));
            let total: Vector3<f64> = motion.velocity.iter().sum::<Vector3<f64>>() / 100.0;
            let sum: Vector3<f64> = windows.iter().map(|w| w.displacement).sum();
            assert!((total - sum).norm() < 1e-9, "{preset} {}", stitching.name());
        }
    }
}

/// TLIO and LLIO upstream: overlapping 1-s windows every 50 ms (TLIO's at 200 Hz, 101 samples
/// cut), hence 227 on the stride and the end-aligned one, each with a positive covariance.
#[test]
fn filter_baselines_give_overlapping_displacements_with_covariances() {
    for (preset, cut) in [(BaselinePreset::Tlio, 101), (BaselinePreset::Llio, 100)] {
        let d = tempfile::tempdir().unwrap();
        let cfg = config(preset, false);
        let model = saved(d.path(), &cfg);
        let (estimator, prediction) = predicted(d.path(), recording());
        let windows = displacements(&prediction);
        let on_stride = (N - cut) / 5 + 1;
        assert_eq!((on_stride, windows.len()), (227, 228), "{preset}");
        assert_eq!(prediction.windows, 228);
        assert_eq!((windows[1].start, windows[1].end), (5, 105));
        assert_eq!((windows[227].start, windows[227].end), (N - cut, N));
        assert!(windows.iter().all(|w| {
            let c = w.covariance.unwrap();
            (0..3).all(|i| c[(i, i)] > 0.0) && c == Matrix3::from_diagonal(&c.diagonal())
        }));
        let rows = by_hand(&model, &cfg, recording(), 5, cfg.input.window);
        for (axis, &d) in rows[0].iter().enumerate() {
            close(windows[1].displacement[axis], d, &format!("{preset}"));
        }
        let info = estimator.info();
        assert!(!info.reference && info.parameters[0].1 > 0);
        assert_eq!(
            estimator.flops_per_window(None),
            Some(cfg.window_flops().unwrap() as f64)
        );
        // Every window covers 5 more samples: its latency per sample is a fifth of PD's share.
        assert_eq!(estimator.samples_per_window(), 5, "{preset}");
    }
}

/// RoNIN ResNet: each window's mean horizontal velocity at its centre, every 5 samples at
/// 200 Hz; the same weights stamped at the window start lead by half a window, 50 samples
/// (exactly: the same values shifted).
#[test]
fn velocity_baselines_place_each_mean_velocity_at_its_window_centre() {
    let d = tempfile::tempdir().unwrap();
    let mut cfg = config(BaselinePreset::RoninResnet, false);
    let model = saved(d.path(), &cfg);
    let (_, prediction) = predicted(d.path(), recording());
    let centre = dense_velocity(&prediction, N);
    assert_eq!(prediction.windows, (N - 101) / 5 + 2);
    assert!(centre.iter().all(|v| v.z == 0.0));
    for start in [0, 15, 500] {
        let rows = by_hand(&model, &cfg, recording(), start, 200);
        close(centre[start + 50].x, rows[0][0], "vx");
        close(centre[start + 50].y, rows[0][1], "vy");
    }
    // Held before the first centre.
    assert!(centre[..50].iter().all(|v| *v == centre[50]));

    cfg.trajectory = Trajectory::Velocity {
        stamp: Stamp::Start,
    };
    save_baseline(d.path(), &model, &cfg).unwrap();
    let (_, prediction) = predicted(d.path(), recording());
    let start = dense_velocity(&prediction, N);
    for i in 0..N - 50 {
        assert!((centre[i + 50] - start[i]).norm() < 1e-12, "sample {i}");
    }
    assert!(start.iter().zip(centre).any(|(a, b)| a != b));
}

/// IONet (body frame, 2-s windows every 0.1 s): chord k covers samples 95 + 10k .. + 10 and
/// its heading starts from the ground truth's over the 10 samples before the first chord (from
/// a start where the walker moves, so that it has one).
#[test]
fn polar_baselines_integrate_chords_from_the_ground_truth_heading() {
    // The first half second on the stride where the walker heads away from x.
    let labels = recording().labels_in_input_frame().unwrap();
    let from = (0..N - 400)
        .step_by(50)
        .find(|&s| {
            let d: Vector3<f64> =
                labels.velocity[s + 85..s + 95].iter().sum::<Vector3<f64>>() / 100.0;
            d.xy().norm() > 0.05 && d.y.atan2(d.x).abs() > 0.1
        })
        .unwrap();
    let r = from_sample(from);
    let n = r.len();
    let d = tempfile::tempdir().unwrap();
    let cfg = config(BaselinePreset::Ionet, false);
    let model = saved(d.path(), &cfg);
    let (_, prediction) = predicted(d.path(), &r);
    let v = dense_velocity(&prediction, n);
    // Only windows on the stride: their chords follow one another.
    assert_eq!(prediction.windows, (n - 200) / 10 + 1);
    let labels = r.labels_in_input_frame().unwrap();
    let before: Vector3<f64> = labels.velocity[85..95].iter().sum::<Vector3<f64>>() / 100.0;
    let mut psi = before.y.atan2(before.x);
    for k in 0..2 {
        let rows = by_hand(&model, &cfg, &r, 10 * k, 200);
        let (length, turn) = (rows[0][0], rows[0][1]);
        psi += turn;
        let expected = Vector3::new(psi.cos(), psi.sin(), 0.0) * length * 10.0;
        for (i, v) in v.iter().enumerate().skip(95 + 10 * k).take(10) {
            assert!(
                (v - expected).norm() < 1e-4,
                "sample {i}: {v} against {expected}"
            );
        }
    }
}

/// RoNIN's LSTM, PD's port (1-s windows, each from a zero state) and upstream (one pass over
/// the whole recording at 200 Hz, its first prediction dropped).
#[test]
fn dense_baselines_give_the_network_velocity_at_every_sample() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config(BaselinePreset::RoninLstmPd, true);
    let model = saved(d.path(), &cfg);
    let (_, prediction) = predicted(d.path(), recording());
    let v = dense_velocity(&prediction, N);
    assert_eq!(prediction.windows, 13);
    // Sample 250 is the 51st of window 2; the tail's are the last 34 of the end-aligned window.
    for (i, start) in [(250, 200), (1210, 1134)] {
        let y = &by_hand(&model, &cfg, recording(), start, 100)[0];
        for axis in 0..3 {
            close(
                v[i][axis],
                y[axis * 100 + i - start],
                &format!("sample {i}"),
            );
        }
    }

    let d = tempfile::tempdir().unwrap();
    let cfg = config(BaselinePreset::RoninLstm, false);
    let model = saved(d.path(), &cfg);
    let (_, prediction) = predicted(d.path(), recording());
    let v = dense_velocity(&prediction, N);
    assert_eq!(prediction.windows, 1);
    // 1234 samples at 100 Hz are 2467 at 200 Hz; recording sample i is network sample 2i.
    let samples = 2 * N - 1;
    let y = &by_hand(&model, &cfg, recording(), 0, samples)[0];
    for i in [1, 600, N - 1] {
        close(v[i].x, y[2 * i], "vx");
        close(v[i].y, y[samples + 2 * i], "vy");
        assert_eq!(v[i].z, 0.0);
    }
    assert_eq!(v[0], v[1]);
}

/// A baseline gets a report row, and a computation row, beside standing still.
#[test]
fn a_baseline_gets_a_report_beside_standing_still() {
    let d = tempfile::tempdir().unwrap();
    let config_path = d.path().join("data.toml");
    let source = SourceConfig::new(SourceKind::Simulator, d.path().join("sim"));
    let text = format!(
        "[data]\n[[data.sources]]\nkind = \"{}\"\nroot = {:?}\nminutes = 1.0\n",
        source.kind.name(),
        source.root
    );
    std::fs::write(&config_path, text).unwrap();
    let data = load_eval_data(&[config_path], RunSplit::Test, None).unwrap();
    let folder = d.path().join("model");
    let cfg = config(BaselinePreset::RoninResnetPd, false);
    saved(&folder, &cfg);
    let options = EvalOptions {
        title: "baseline".into(),
        labels_reference: false,
        ..EvalOptions::default()
    };
    let entries = vec![Entry::new(load(&folder).unwrap())];
    let (report, _) = run_eval(entries, &data, &options, &d.path().join("report")).unwrap();
    let labels: Vec<&str> = report.runs.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(labels, ["ronin-resnet-pd", STANDING_STILL]);
    let run = &report.runs[0];
    assert_eq!(run.sequences.len(), data.len());
    assert!(run.total.summary_3d.position.ate.mean.is_finite());
    // No rotation is predicted: no orientation metrics.
    assert!(run.sequences[0].metrics_3d.orientation.is_none());
    let [row] = &report.computation[..] else {
        panic!("{:?}", report.computation);
    };
    let counts = cfg.parameter_counts().unwrap();
    assert_eq!(
        (row.model.as_str(), row.params),
        ("ronin-resnet-pd", counts.total as u64)
    );
    assert_eq!(
        row.flops_per_window,
        Some(cfg.window_flops().unwrap() as f64)
    );
    assert!(row.latency.iter().all(|l| l.ms_per_window > 0.0));
    // The port's windows do not overlap: each covers 100 more samples.
    assert_eq!(row.samples_per_window, 100);
    assert!(report.steps_sweep.is_none() && report.prompt_ablation.is_none());

    // `pdnav infer --model`: the trajectory and dense motion written, scored against the truth.
    let paths = InferPaths {
        input: data[0].path.clone(),
        tum: d.path().join("out.tum"),
        dense: d.path().join("out.csv"),
    };
    let estimator = load(&folder).unwrap();
    let options = InferOptions::default();
    let written = infer_file(estimator.as_ref(), &paths, None, None, &options).unwrap();
    let n = data[0].recording.len();
    assert_eq!((written.samples, written.windows), (n, n.div_ceil(100)));
    assert!(written.score.unwrap().position_ate_m.is_finite());
    let rows = std::fs::read_to_string(&paths.dense)
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, n + 1);
}

/// A folder without weights, and a configuration whose trajectory needs a frame its input does
/// not have, are refused naming the file.
#[test]
fn broken_baseline_folders_are_refused_naming_the_file() {
    let d = tempfile::tempdir().unwrap();
    let cfg = config(BaselinePreset::RoninResnetPd, false);
    saved(d.path(), &cfg);
    std::fs::remove_file(d.path().join(MODEL_FILE)).unwrap();
    for e in [
        load(d.path()).unwrap_err().to_string(),
        BaselineEstimator::load(d.path()).unwrap_err().to_string(),
    ] {
        assert!(e.contains(MODEL_FILE), "{e}");
    }

    let mut body = cfg;
    body.input.frame = InputFrame::Body;
    saved(d.path(), &body);
    let e = load(d.path()).unwrap_err().to_string();
    assert!(e.contains("config.json") && e.contains("body-frame"), "{e}");
}
