//! TLIO's EKF on top of any estimator that measures windows: a perfect toy measurer (the ground
//! truth's own displacements) keeps the filter on the simulated walk and its orientation is
//! scored; TLIO's networks and PD (a covariance from K diffusion samples) measure windows as
//! their networks do by hand and run through the filter with random weights; estimators
//! without a covariance are refused.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use burn::prelude::*;
use nalgebra::{Matrix3, Rotation3, Vector3};
use pdnav_baselines::{BaselineOutput, BaselinePreset, ChannelOrder};
use pdnav_core::geometry::align::Alignment;
use pdnav_core::metrics::ProtocolName;
use pdnav_data::attitude::{estimate_attitude, AttitudeConfig};
use pdnav_data::prompt::PromptTemplate;
use pdnav_data::sources::SourcedRecording;
use pdnav_data::windows::{device_heading, WindowFrame, CHANNELS, WINDOW_LENGTH};
use pdnav_data::{Recording, RECORDING_RATE_HZ};
use pdnav_eval::estimators::pedestrian_diffusion::sample_covariance_floor;
use pdnav_eval::estimators::{load, EkfEstimator, PdEstimator, StandingStill, DEFAULT_SAMPLES};
use pdnav_eval::inference::{infer, InferOptions};
use pdnav_eval::integration::integrate;
use pdnav_eval::scoring::Scorer;
use pdnav_eval::{
    EstimatorInfo, MeasureRequest, Motion, MotionEstimator, PredictRequest, Prediction,
    PromptChoice, Result, WindowMeasurer, WindowSource,
};
use pdnav_filter::{
    run, EkfConfig, ImuSample, Initialization, LocalWindow, Measurement, MeasurementSource,
    ReferenceTrajectory,
};
use pdnav_model::model_folder::TrainingInfo;
use pdnav_model::pedestrian_diffusion::{save_pd, PdConfig, PedestrianDiffusion};

use crate::baseline::{config, recording, saved};

/// σ of the toy's displacements (m).
const TRUTH_SIGMA: f64 = 0.02;
/// Updates of a 1-s window every 50 ms over the shared recording's 12.33 s: clones 20 to 246.
const UPDATES: usize = 227;

/// A perfect network: the ground truth's displacement over each window in the ground truth's
/// own local frame at t_i (what a network shown the window would answer, whatever the filter's
/// yaw), σ = 2 cm.
#[derive(Debug)]
struct Truth {
    info: EstimatorInfo,
    truth: &'static Recording,
}

impl MotionEstimator for Truth {
    fn info(&self) -> &EstimatorInfo {
        &self.info
    }

    fn predict(&self, _: &Recording, _: &PredictRequest) -> Result<Prediction> {
        unreachable!("the toy only measures windows")
    }

    fn measurer(&self) -> Option<&dyn WindowMeasurer> {
        Some(self)
    }
}

impl WindowMeasurer for Truth {
    fn measurement(&self, _: &MeasureRequest) -> String {
        "the ground truth".into()
    }

    fn source<'a>(&'a self, _: &'a Recording, _: &MeasureRequest) -> Result<WindowSource<'a>> {
        Ok(WindowSource {
            source: Box::new(TruthWindows(self.truth)),
            prompt: None,
            steps: None,
        })
    }
}

struct TruthWindows<'a>(&'a Recording);

impl MeasurementSource for TruthWindows<'_> {
    fn window_seconds(&self) -> f64 {
        1.0
    }

    fn sample_rate_hz(&self) -> f64 {
        RECORDING_RATE_HZ
    }

    fn measure(&mut self, w: &LocalWindow) -> pdnav_filter::Result<Option<Measurement>> {
        let r = self.0;
        let gt = r.ground_truth.as_ref().unwrap();
        let index = |t: f64| ((t - r.t[0]) * RECORDING_RATE_HZ).round() as usize;
        let (i, j) = (index(w.t_i), index(w.t_j).min(r.len() - 1));
        let heading = device_heading(&gt.orientation[i]);
        let local = Rotation3::from_axis_angle(&Vector3::z_axis(), -heading);
        Ok(Some(Measurement {
            displacement: local * (gt.position[j] - gt.position[i]),
            covariance: Matrix3::identity() * TRUTH_SIGMA.powi(2),
        }))
    }
}

fn toy() -> Arc<dyn MotionEstimator> {
    Arc::new(Truth {
        info: EstimatorInfo {
            reference: false,
            ..EstimatorInfo::reference("truth")
        },
        truth: recording(),
    })
}

fn sourced(r: &Recording) -> SourcedRecording {
    SourcedRecording {
        source: 0,
        dataset: r.metadata.dataset.clone(),
        path: PathBuf::from("simulated"),
        recording: r.clone(),
    }
}

/// A dense prediction of every sample, finite, with an angular velocity.
fn assert_finite(prediction: &Prediction, what: &str) {
    let Motion::Dense(d) = &prediction.motion else {
        panic!("{what}: {:?}", prediction.motion);
    };
    let w = d.angular_velocity.as_ref().unwrap();
    assert_eq!(
        (d.velocity.len(), w.len()),
        (recording().len(), recording().len())
    );
    assert!(
        d.velocity
            .iter()
            .chain(w)
            .all(|v| v.iter().all(|c| c.is_finite())),
        "{what}"
    );
}

/// The updates' outcomes add up to one per window measured.
fn assert_counted(prediction: &Prediction, updates: usize) {
    let (_, counts) = &prediction.diagnostics[0];
    let total: usize = counts
        .split(", ")
        .map(|part| part.split(' ').next().unwrap().parse::<usize>().unwrap())
        .sum();
    assert_eq!((prediction.windows, total), (updates, updates), "{counts}");
}

/// The filter on the toy's perfect displacements (σ = 2 cm) stays within centimetres of the
/// simulated walk, far below standing still; the prediction integrates back to the filter's own
/// track (run here on the same IMU, start and measurements), orientation included, which the
/// report scores. Measured: position ATE 6.3 mm against 2.54 m standing still, orientation ATE
/// 0.34°, the integrated positions within 4.7 mm of the filter's.
#[test]
fn ground_truth_displacements_keep_the_filter_on_the_walk_and_its_orientation_is_scored() {
    let r = recording();
    let ekf = EkfEstimator::new(toy(), EkfConfig::default(), DEFAULT_SAMPLES).unwrap();
    assert_eq!(ekf.info().name, "truth + EKF");
    assert!(ekf.info().settings.iter().any(|(k, _)| k == "filter"));
    let inferred = infer(&ekf, r, &InferOptions::default()).unwrap();
    assert_finite(&inferred.prediction, "truth + EKF");
    assert_counted(&inferred.prediction, UPDATES);
    let scorer = Scorer::new(ProtocolName::Euclidean, Alignment::None);
    let score = |motion| scorer.score(&sourced(r), motion, false).unwrap();
    let filtered = score(&inferred.motion);
    let still = infer(&StandingStill::default(), r, &InferOptions::default()).unwrap();
    let still = score(&still.motion);
    let (ate, still_ate) = (
        filtered.metrics_3d.position.ate,
        still.metrics_3d.position.ate,
    );
    let orientation = filtered.metrics_3d.orientation.as_ref().unwrap().ate;
    eprintln!(
        "truth + EKF: position ATE {ate:.4} m (standing still {still_ate:.3} m), orientation \
         ATE {:.2}°; {:?}",
        orientation.to_degrees(),
        inferred.prediction.diagnostics
    );
    assert!(
        ate < 0.02 && ate < still_ate / 100.0,
        "{ate} m, still {still_ate} m"
    );
    assert!(orientation < 1f64.to_radians(), "{orientation} rad");

    let gt = r.ground_truth.as_ref().unwrap();
    let bias = estimate_attitude(
        &AttitudeConfig::default(),
        &r.specific_force_device,
        &r.angular_rate_device,
        None,
        0.01,
    );
    assert!(bias.rest_samples > 0);
    let m = 201;
    let init = Initialization::Reference {
        reference: ReferenceTrajectory::new(
            r.t[..m].to_vec(),
            gt.orientation[..m].to_vec(),
            gt.position[..m].to_vec(),
            gt.velocity[..m].to_vec(),
        )
        .unwrap(),
        gyro_bias: bias.initial_gyro_bias,
        accel_bias: Vector3::zeros(),
    };
    let track = run(&imu(r), &init, &EkfConfig::default(), &mut TruthWindows(r)).unwrap();
    let integrated = integrate(&inferred.motion, r).unwrap();
    let q = integrated.q.as_ref().unwrap();
    let worst_angle = (1..r.len())
        .map(|k| q[k].angle_to(&track.points[k].orientation))
        .fold(0.0, f64::max);
    let worst_position = (0..r.len())
        .map(|k| (integrated.p[k] - track.points[k].position).norm())
        .fold(0.0, f64::max);
    assert!(worst_angle < 1e-9, "{worst_angle} rad");
    assert!(worst_position < 0.01, "{worst_position} m");
}

/// Without ground truth the filter starts from gravity at the origin, its heading turned onto
/// the recording's: its path from the first update on (where TLIO zeroes position and velocity)
/// follows the ground truth's from there, in the same frame.
#[test]
fn without_ground_truth_the_filter_starts_from_gravity_in_the_recordings_heading() {
    let truth = recording();
    let mut r = truth.clone();
    r.ground_truth = None;
    let ekf = EkfEstimator::new(toy(), EkfConfig::default(), DEFAULT_SAMPLES).unwrap();
    let inferred = infer(&ekf, &r, &InferOptions::default()).unwrap();
    assert_finite(&inferred.prediction, "from gravity");
    let p = integrate(&inferred.motion, &r).unwrap().p;
    let gt = &truth.ground_truth.as_ref().unwrap().position;
    let first = 100;
    let (n, mut worst) = (r.len(), 0.0f64);
    for k in first..n {
        worst = worst.max(((p[k] - p[first]) - (gt[k] - gt[first])).norm());
    }
    let walked = (gt[n - 1] - gt[first]).norm();
    // Measured: 3.4 cm over 6.0 m.
    eprintln!("from gravity: worst error {worst:.3} m over {walked:.2} m walked");
    assert!(worst < 0.1 && walked > 3.0, "{worst} m over {walked} m");
}

/// The raw IMU stream the filter runs on.
fn imu(r: &Recording) -> Vec<ImuSample> {
    (0..r.len())
        .map(|k| ImuSample {
            t: r.t[k],
            gyro: r.angular_rate_device[k],
            acc: r.specific_force_device[k],
        })
        .collect()
}

/// A filter window of the shared recording from sample `start`: its world-frame specific force
/// and a steady turn about z at `rate`.
fn window(start: usize, rate: f64) -> LocalWindow {
    let r = recording();
    let range = start..start + WINDOW_LENGTH;
    LocalWindow {
        t_i: r.t[start],
        t_j: r.t[start] + 1.0,
        yaw_i: 0.0,
        t: r.t[range.clone()].to_vec(),
        gyro: vec![Vector3::new(0.0, 0.0, rate); WINDOW_LENGTH],
        acc: r.specific_force_world[range].to_vec(),
    }
}

fn measure(estimator: &dyn MotionEstimator, w: &LocalWindow, samples: usize) -> Measurement {
    let request = MeasureRequest {
        predict: PredictRequest::default(),
        samples,
    };
    let mut source = estimator
        .measurer()
        .unwrap()
        .source(recording(), &request)
        .unwrap();
    assert_eq!(source.source.window_seconds(), 1.0);
    source.source.measure(w).unwrap().unwrap()
}

fn close(a: f64, b: f64, tolerance: f64, what: &str) {
    assert!(
        (a - b).abs() <= tolerance * (1.0 + b.abs()),
        "{what}: {a} against {b}"
    );
}

/// TLIO's PD port and LLIO (100 Hz) and upstream TLIO (200 Hz, the window resampled and its last
/// sample held) measure a window as their network does on it by hand, covariance
/// diag(e^{2·max(u, −4)}); each runs under the filter on the simulated recording with random weights, one update per
/// window, finite. A network without a σ head is refused, naming why.
#[test]
fn tlio_measures_windows_by_its_sigma_head_and_runs_under_the_filter() {
    let w = window(300, 0.3);
    for preset in [
        BaselinePreset::TlioPd,
        BaselinePreset::Tlio,
        BaselinePreset::Llio,
    ] {
        let d = tempfile::tempdir().unwrap();
        let cfg = config(preset, false);
        let model = saved(d.path(), &cfg);
        let estimator: Arc<dyn MotionEstimator> = Arc::from(load(d.path()).unwrap());
        let m = measure(estimator.as_ref(), &w, DEFAULT_SAMPLES);

        // By hand: each channel interpolated at the preset's rate from the 100 Hz window.
        let rate = cfg.input.rate_hz;
        let samples = cfg.input.window;
        let at = |series: &[Vector3<f64>], k: usize, axis: usize| {
            let p = k as f64 * RECORDING_RATE_HZ / rate;
            let (i, f) = (p.floor() as usize, p.fract());
            let next = series[(i + 1).min(series.len() - 1)][axis];
            series[i][axis] + (next - series[i][axis]) * f
        };
        let triplets = match cfg.input.channels {
            ChannelOrder::AccGyro => [&w.acc, &w.gyro],
            ChannelOrder::GyroAcc => [&w.gyro, &w.acc],
        };
        let mut x = Vec::new();
        for series in triplets {
            for axis in 0..3 {
                x.extend((0..samples).map(|k| at(series, k, axis) as f32));
            }
        }
        let x = Tensor::<3>::from_data(TensorData::new(x, [1, 6, samples]), &Device::flex());
        let BaselineOutput::Window {
            value,
            log_std: Some(log_std),
        } = model.forward(x).unwrap()
        else {
            panic!("{preset}: no log σ");
        };
        let values = |t: Tensor<2>| t.into_data().try_to_vec::<f32>().unwrap();
        let (d_hand, u) = (values(value), values(log_std));
        for axis in 0..3 {
            let what = format!("{preset} axis {axis}");
            close(m.displacement[axis], f64::from(d_hand[axis]), 1e-4, &what);
            let variance = (2.0 * f64::from(u[axis]).max(-4.0)).exp();
            close(m.covariance[(axis, axis)], variance, 1e-4, &what);
        }
        assert_eq!(
            m.covariance,
            Matrix3::from_diagonal(&m.covariance.diagonal())
        );

        let ekf = EkfEstimator::new(estimator, EkfConfig::default(), DEFAULT_SAMPLES).unwrap();
        assert_eq!(ekf.info().name, format!("{preset} + EKF"));
        let prediction = ekf
            .predict(recording(), &PredictRequest::default())
            .unwrap();
        assert_finite(&prediction, preset.name());
        assert_counted(&prediction, UPDATES);
        eprintln!("{preset} + EKF: {:?}", prediction.diagnostics);
    }

    let d = tempfile::tempdir().unwrap();
    saved(d.path(), &config(BaselinePreset::RoninResnetPd, false));
    let plain = load(d.path()).unwrap();
    assert!(plain.measurer().is_none());
    let e = EkfEstimator::new(Arc::from(plain), EkfConfig::default(), DEFAULT_SAMPLES)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("ronin-resnet-pd") && e.contains("no window displacement with a covariance"),
        "{e}"
    );
}

/// A tiny PD model with random weights saved in `dir`, recorded as trained in `frame`.
fn pd(dir: &Path, model: &PedestrianDiffusion, cfg: &PdConfig, frame: WindowFrame) -> PdEstimator {
    save_pd(dir, model, cfg).unwrap();
    let info = TrainingInfo {
        datasets: vec!["Simulated".into()],
        orientation: None,
        prompt_template: PromptTemplate::default(),
        training_prompts: Vec::new(),
        frame,
    };
    info.write(dir).unwrap();
    PdEstimator::load(dir).unwrap()
}

/// PD with K = 3: the mean and sample covariance of three diffusion samples of the window (the
/// model run here on three copies of it, one seed), the floor on the diagonal, positive
/// definite; a heading-frame model turns the window by the device's heading at its middle
/// sample (0.5 s of a 0.4 rad/s turn: 0.2 rad) and its answer back. Under the filter it gives a
/// finite track, one update per window (5 Hz here, to keep the test short). The regression
/// ablation, one answer whatever the seed, and fewer than two samples are refused.
#[test]
fn pd_measures_windows_by_the_covariance_of_its_samples_and_runs_under_the_filter() {
    let d = tempfile::tempdir().unwrap();
    let cfg = PdConfig::tiny();
    let model = PedestrianDiffusion::new(&cfg, &Device::flex()).unwrap();
    let world = pd(&d.path().join("world"), &model, &cfg, WindowFrame::World);
    let heading = pd(
        &d.path().join("heading"),
        &model,
        &cfg,
        WindowFrame::Heading,
    );
    let k = 3;
    let w = window(300, 0.0);
    let m = measure(&world, &w, k);

    // By hand.
    let r = recording();
    let prompt = world.prompt_text(r, &PromptChoice::Recording);
    let context = world
        .model
        .text_context(&[prompt], &Device::flex())
        .unwrap();
    let mut x = Vec::new();
    for series in [&w.acc, &w.gyro] {
        for axis in 0..3 {
            x.extend(series.iter().map(|v| v[axis] as f32));
        }
    }
    let imu = Tensor::<3>::from_data(
        TensorData::new(x.repeat(k), [k, CHANNELS, WINDOW_LENGTH]),
        &Device::flex(),
    );
    let out = world
        .model
        .predict_with_context(
            imu,
            context,
            cfg.default_steps,
            PredictRequest::default().seed,
        )
        .unwrap()
        .into_data()
        .try_to_vec::<f32>()
        .unwrap();
    let samples: Vec<Vector3<f64>> = out
        .chunks_exact(CHANNELS * WINDOW_LENGTH)
        .map(|o| {
            Vector3::from_fn(|c, _| {
                o[c * WINDOW_LENGTH..(c + 1) * WINDOW_LENGTH]
                    .iter()
                    .map(|&v| f64::from(v) * 0.01)
                    .sum()
            })
        })
        .collect();
    let mean = samples.iter().sum::<Vector3<f64>>() / 3.0;
    let spread = samples
        .iter()
        .map(|s| (s - mean) * (s - mean).transpose())
        .sum::<Matrix3<f64>>()
        / 2.0;
    let floor = sample_covariance_floor();
    assert!((floor - (-8.0f64).exp()).abs() < 1e-18);
    assert!((m.displacement - mean).norm() < 1e-9 * (1.0 + mean.norm()));
    let expected = spread + Matrix3::identity() * floor;
    assert!((m.covariance - expected).norm() < 1e-9 * expected.norm());
    // Positive definite, at least the floor in every direction, and the samples differ.
    assert!(m.covariance.cholesky().is_some());
    let eigen = m.covariance.symmetric_eigen().eigenvalues;
    assert!(eigen.min() >= floor * (1.0 - 1e-9), "{eigen}");
    assert!(spread.trace() > 0.01 * floor, "{spread}");

    let theta = 0.2;
    let turning = window(300, 0.4);
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), theta);
    let mut turned = turning.clone();
    turned.acc = turning.acc.iter().map(|a| turn.inverse() * a).collect();
    let (h, by_world) = (measure(&heading, &turning, k), measure(&world, &turned, k));
    let d_expected = turn * by_world.displacement;
    let c_expected = turn.matrix() * by_world.covariance * turn.matrix().transpose();
    assert!(
        (h.displacement - d_expected).norm() < 1e-4 * (1.0 + d_expected.norm()),
        "{} against {d_expected}",
        h.displacement
    );
    assert!((h.covariance - c_expected).norm() < 1e-4 * c_expected.norm());

    let heading: Arc<dyn MotionEstimator> = Arc::new(heading);
    let slow = EkfConfig {
        update_freq_hz: 5.0,
        ..EkfConfig::default()
    };
    let ekf = EkfEstimator::new(heading, slow, k).unwrap();
    let prediction = ekf.predict(r, &PredictRequest::default()).unwrap();
    assert_finite(&prediction, "tiny + EKF");
    // Clones every 0.2 s: 62 up to 12.2 s, the first update at the sixth.
    assert_counted(&prediction, 57);
    assert!(prediction.prompt.is_some() && prediction.steps == Some(cfg.default_steps));

    let request = MeasureRequest {
        predict: PredictRequest::default(),
        samples: 1,
    };
    let Err(e) = world.measurer().unwrap().source(r, &request) else {
        panic!("one sample gave a covariance");
    };
    assert!(e.to_string().contains("at least 2 samples"), "{e}");
    let regression = pd(
        &d.path().join("regression"),
        &PedestrianDiffusion::new(&cfg.clone().regression(), &Device::flex()).unwrap(),
        &cfg.regression(),
        WindowFrame::World,
    );
    let e = EkfEstimator::new(Arc::new(regression), EkfConfig::default(), k)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no window displacement with a covariance"),
        "{e}"
    );
}
