//! TLIO's stochastic-cloning EKF (`pdnav_filter`) on top of any [`WindowMeasurer`]: the
//! recording's device-frame IMU propagates the filter and the measurer's window displacements
//! with their covariance update it, so TLIO, LLIO and PD (with the covariance of K diffusion
//! samples) all run the same filter. Its positions and orientations, as the velocity and angular
//! velocity that integrate back to them, are the prediction, so the report scores the filter's
//! track, its orientation included, like any estimator's.
//!
//! The start is TLIO's `imu_tracker_runner.py`: with ground truth, its state at the first sample
//! and again at the first update (`--initialize_with_vio`); without, the gravity direction, at rest
//! at the origin. TLIO's gyro-bias prior (σ 1e-4 rad/s) cannot learn a phone's bias (0.012 rad/s
//! on OxIOD drifts the yaw by 0.6°/s), so the filter starts from the mean gyro at rest that
//! pdnav's attitude filter starts from; from the loader's calibration fit where the recording
//! never rests (TLIO's `--initialize_with_offline_calib`, itself fitted against the ground
//! truth); from zero where it has neither.

use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_data::attitude::{estimate_attitude, AttitudeConfig};
use pdnav_data::windows::device_heading;
use pdnav_data::{CalibrationMethod, Recording, RECORDING_RATE_HZ};
/// The filter's tuning (TLIO's `main_filter.py` by default), for callers without `pdnav-filter`.
pub use pdnav_filter::EkfConfig;
use pdnav_filter::{run, Counters, ImuSample, Initialization, ReferenceTrajectory, Track};

use crate::estimator::{
    DenseMotion, EstimatorInfo, MeasureRequest, Motion, MotionEstimator, PredictRequest,
    Prediction, WindowMeasurer,
};
use crate::{Error, Result};

/// What an estimator's name (and its label in tables) gets under the filter.
pub const EKF_SUFFIX: &str = " + EKF";
/// PD's diffusion samples per window when the caller gives none.
pub const DEFAULT_SAMPLES: usize = 8;

/// An estimator that measures windows, filtered by TLIO's EKF. It has no computation row: its
/// cost is its measurer's network once per update (K samples for PD), not one pass per window.
#[derive(Debug)]
pub struct EkfEstimator {
    inner: Arc<dyn MotionEstimator>,
    config: EkfConfig,
    samples: usize,
    info: EstimatorInfo,
}

impl EkfEstimator {
    /// `inner` under the filter with `config`, drawing `samples` per window where it samples.
    /// Fails for an estimator that gives no covariance, or a bad filter setting.
    pub fn new(
        inner: Arc<dyn MotionEstimator>,
        config: EkfConfig,
        samples: usize,
    ) -> Result<EkfEstimator> {
        config.validate()?;
        let measurer = measurer_of(inner.as_ref())?;
        let request = MeasureRequest {
            predict: PredictRequest::default(),
            samples,
        };
        let mut info = inner.info().clone();
        info.name.push_str(EKF_SUFFIX);
        info.settings.extend(
            [
                (
                    "filter",
                    format!(
                        "TLIO's stochastic-cloning EKF: {} Hz updates, measurement covariance \
                         × {}, χ² gate {}",
                        config.update_freq_hz,
                        config.meascov_scale,
                        config
                            .chi2_threshold
                            .map_or("off".to_string(), |t| t.to_string())
                    ),
                ),
                ("filter measurement", measurer.measurement(&request)),
                (
                    "filter start",
                    "the ground truth's first pose and velocity, reset at the first update \
                     (TLIO's initialize_with_vio); from gravity without ground truth"
                        .into(),
                ),
                (
                    "filter gyro bias",
                    "the mean gyro at rest (pdnav's attitude filter), else the calibration's \
                     fit, else 0"
                        .into(),
                ),
            ]
            .map(|(k, v)| (k.to_string(), v)),
        );
        Ok(EkfEstimator {
            inner,
            config,
            samples,
            info,
        })
    }
}

impl MotionEstimator for EkfEstimator {
    fn info(&self) -> &EstimatorInfo {
        &self.info
    }

    /// The filter over the whole recording; one velocity and orientation per sample.
    fn predict(&self, recording: &Recording, request: &PredictRequest) -> Result<Prediction> {
        let measurer = measurer_of(self.inner.as_ref())?;
        let request = MeasureRequest {
            predict: request.clone(),
            samples: self.samples,
        };
        let mut windows = measurer.source(recording, &request)?;
        let samples: Vec<ImuSample> = (0..recording.len())
            .map(|k| ImuSample {
                t: recording.t[k],
                gyro: recording.angular_rate_device[k],
                acc: recording.specific_force_device[k],
            })
            .collect();
        let (gyro_bias, bias_source) = gyro_bias(recording);
        let init = initialization(recording, gyro_bias, windows.source.window_seconds())?;
        let track = run(&samples, &init, &self.config, windows.source.as_mut())?;
        Ok(Prediction {
            motion: Motion::Dense(dense_motion(recording, &track)),
            prompt: windows.prompt,
            steps: windows.steps,
            windows: track.updates.len(),
            diagnostics: vec![
                ("EKF updates".into(), counts(&track.counters())),
                (
                    "EKF initial gyro bias".into(),
                    format!(
                        "({:.5}, {:.5}, {:.5}) rad/s, {bias_source}",
                        gyro_bias.x, gyro_bias.y, gyro_bias.z
                    ),
                ),
            ],
        })
    }
}

/// `estimator` as a measurer, or why the filter cannot take it.
fn measurer_of(estimator: &dyn MotionEstimator) -> Result<&dyn WindowMeasurer> {
    estimator.measurer().ok_or_else(|| {
        Error::invalid(format!(
            "'{}' gives no window displacement with a covariance, so TLIO's EKF has no \
             measurement to update with: the filter needs a network with a log σ head (tlio, \
             tlio-pd, llio) or a diffusion PD model (its covariance from --samples draws)",
            estimator.info().name
        ))
    })
}

/// The gyro bias the filter starts from, and where it comes from.
fn gyro_bias(recording: &Recording) -> (Vector3<f64>, &'static str) {
    let attitude = estimate_attitude(
        &AttitudeConfig::default(),
        &recording.specific_force_device,
        &recording.angular_rate_device,
        None,
        1.0 / RECORDING_RATE_HZ,
    );
    if attitude.rest_samples > 0 {
        return (attitude.initial_gyro_bias, "the mean gyro at rest");
    }
    let calibration = &recording.provenance.calibration;
    match &calibration.method {
        // The fit is ω_body ≈ R ω_gyro + b: the gyro reads R⁻¹ b below the IMU-frame rate.
        CalibrationMethod::Estimated(fit) => (
            -(calibration.imu_to_body.inverse() * fit.gyro_bias_body),
            "the calibration's fit (no rest in the recording)",
        ),
        CalibrationMethod::Dataset => (Vector3::zeros(), "none (no rest, no calibration fit)"),
    }
}

/// TLIO's start: the ground truth over the first window and a second more (the reset at the
/// first update reads it one window in), else gravity.
fn initialization(
    recording: &Recording,
    gyro_bias: Vector3<f64>,
    window_s: f64,
) -> Result<Initialization> {
    let accel_bias = Vector3::zeros();
    let Some(gt) = &recording.ground_truth else {
        return Ok(Initialization::Gravity {
            gyro_bias,
            accel_bias,
        });
    };
    let n = (((window_s + 1.0) * RECORDING_RATE_HZ).ceil() as usize + 1).min(recording.len());
    let reference = ReferenceTrajectory::new(
        recording.t[..n].to_vec(),
        gt.orientation[..n].to_vec(),
        gt.position[..n].to_vec(),
        gt.velocity[..n].to_vec(),
    )?;
    Ok(Initialization::Reference {
        reference,
        gyro_bias,
        accel_bias,
    })
}

/// The track as dense motion in the frame the harness integrates in, from the pose it starts
/// at ([`crate::integration::integrate`]). The velocity is the central difference of the
/// filter's positions, which the harness's trapezoid rule integrates back to them to within
/// their 1-2-1 smoothing over three samples: the filter's velocity state would miss every
/// update's position correction (on the tests' walk, 6 cm of mean error for the filter's 4 mm).
/// The angular velocity is the world-frame rate whose integration from the first orientation
/// gives the filter's from the second sample on. A filter started from gravity has a heading
/// of its own, turned onto the recording's at the first sample (from ground truth the two
/// already agree).
fn dense_motion(recording: &Recording, track: &Track) -> DenseMotion {
    let q0 = recording
        .ground_truth
        .as_ref()
        .map_or(recording.orientation[0], |gt| gt.orientation[0]);
    let turn = UnitQuaternion::from_axis_angle(
        &Vector3::z_axis(),
        device_heading(&q0) - device_heading(&track.points[0].orientation),
    );
    let p: Vec<Vector3<f64>> = track.points.iter().map(|x| turn * x.position).collect();
    let n = p.len();
    let velocity = (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            (p[b] - p[a]) * RECORDING_RATE_HZ / (b - a) as f64
        })
        .collect();
    let q: Vec<UnitQuaternion<f64>> = std::iter::once(q0)
        .chain(track.points[1..].iter().map(|x| turn * x.orientation))
        .collect();
    let mut angular_velocity: Vec<Vector3<f64>> = q
        .windows(2)
        .map(|w| (w[1] * w[0].inverse()).scaled_axis() * RECORDING_RATE_HZ)
        .collect();
    // The integration never uses the last sample's rate.
    angular_velocity.push(angular_velocity.last().copied().unwrap_or_default());
    DenseMotion {
        t: recording.t.clone(),
        velocity,
        angular_velocity: Some(angular_velocity),
    }
}

fn counts(c: &Counters) -> String {
    format!(
        "{} applied, {} inflated, {} rejected by the gate, {} singular, {} without a measurement",
        c.applied, c.inflated, c.rejected_by_gate, c.singular, c.no_measurement
    )
}
