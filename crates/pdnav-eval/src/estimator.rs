//! The estimator interface: anything that turns a recording into motion. PD, its regression
//! ablation, every baseline network, standing still and the ground-truth labels implement
//! [`MotionEstimator`]; inference, evaluation and the report know nothing else about them.
//!
//! An estimator predicts either dense motion (a world-frame velocity and angular velocity per
//! sample) or one displacement per window with an optional covariance; the harness turns either
//! into a trajectory with a named [`crate::stitching::Stitching`].
//!
//! One that can also measure a single window's displacement with a covariance is a
//! [`WindowMeasurer`]: TLIO's EKF runs on top of it ([`crate::estimators::EkfEstimator`]).

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};
use pdnav_data::windows::WindowFrame;
use pdnav_data::{OrientationSource, Recording};
use pdnav_filter::MeasurementSource;

use crate::Result;

/// The sampling noise seed when the caller gives none.
pub const DEFAULT_SEED: u64 = 42;
/// Windows per forward pass.
pub const DEFAULT_BATCH: usize = 32;

/// Which text condition a conditioned estimator uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PromptChoice {
    /// The recording's own profile sentence.
    Recording,
    /// A sentence given by the user.
    Text(String),
    /// The model's "unknown" condition.
    Unknown,
}

impl PromptChoice {
    /// `--prompt` as typed: `unknown` is the unknown condition, anything else a sentence.
    pub fn from_arg(arg: Option<&str>) -> PromptChoice {
        match arg {
            None => PromptChoice::Recording,
            Some(s) if s.trim().eq_ignore_ascii_case("unknown") => PromptChoice::Unknown,
            Some(s) => PromptChoice::Text(s.to_string()),
        }
    }
}

/// How the caller wants a prediction made; an estimator ignores the knobs it does not have.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictRequest {
    /// Sampler steps; the estimator's default when `None`.
    pub steps: Option<usize>,
    pub prompt: PromptChoice,
    pub seed: u64,
    /// Windows per forward pass.
    pub batch: usize,
}

impl Default for PredictRequest {
    fn default() -> Self {
        PredictRequest {
            steps: None,
            prompt: PromptChoice::Recording,
            seed: DEFAULT_SEED,
            batch: DEFAULT_BATCH,
        }
    }
}

/// World-frame velocity (m/s) and angular velocity (rad/s), one of each per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseMotion {
    pub t: Vec<f64>,
    pub velocity: Vec<Vector3<f64>>,
    /// `None` for an estimator that predicts no rotation (its trajectory has no orientation).
    pub angular_velocity: Option<Vec<Vector3<f64>>>,
}

impl DenseMotion {
    /// Zero motion at every sample of `recording`.
    pub fn zeros(recording: &Recording) -> DenseMotion {
        let n = recording.len();
        DenseMotion {
            t: recording.t.clone(),
            velocity: vec![Vector3::zeros(); n],
            angular_velocity: Some(vec![Vector3::zeros(); n]),
        }
    }

    /// Sets velocity and angular velocity to zero at the samples flagged in `rest` (a
    /// zero-velocity update before integration).
    pub fn zero_at_rest(&mut self, rest: &[bool]) {
        for (v, _) in self.velocity.iter_mut().zip(rest).filter(|(_, &r)| r) {
            *v = Vector3::zeros();
        }
        if let Some(w) = &mut self.angular_velocity {
            for (w, _) in w.iter_mut().zip(rest).filter(|(_, &r)| r) {
                *w = Vector3::zeros();
            }
        }
    }
}

/// One window's world-frame displacement over samples `start..end`.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowDisplacement {
    pub start: usize,
    pub end: usize,
    pub displacement: Vector3<f64>,
    /// Its covariance (m²), where the estimator gives one.
    pub covariance: Option<Matrix3<f64>>,
}

/// What an estimator predicts.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    Dense(DenseMotion),
    /// Displacements per window, and a dense angular velocity where the estimator has one.
    Displacements {
        t: Vec<f64>,
        windows: Vec<WindowDisplacement>,
        angular_velocity: Option<Vec<Vector3<f64>>>,
    },
}

/// An estimator's prediction of one recording, with how it was made.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    pub motion: Motion,
    /// The sentence the windows were conditioned on (conditioned estimators).
    pub prompt: Option<String>,
    /// Sampler steps taken (estimators with a sampler).
    pub steps: Option<usize>,
    /// Windows the network ran on.
    pub windows: usize,
    /// What the run did that is worth printing (name, value), e.g. the filter's update counts.
    pub diagnostics: Vec<(String, String)>,
}

impl Prediction {
    /// A prediction that involved no network.
    pub fn plain(motion: Motion) -> Prediction {
        Prediction {
            motion,
            prompt: None,
            steps: None,
            windows: 0,
            diagnostics: Vec::new(),
        }
    }
}

/// What an estimator is, for tables, notes and the choice of ablations.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorInfo {
    /// Its label in tables (a preset name, "Standing still", ...).
    pub name: String,
    /// A reference run of the harness (standing still, the labels), not a model: no overlays
    /// and no computation row.
    pub reference: bool,
    /// Parameters per named part (empty: none).
    pub parameters: Vec<(String, u64)>,
    /// The frame its windows are in.
    pub frame: WindowFrame,
    /// The orientation source its training data used, where it was recorded.
    pub orientation: Option<OrientationSource>,
    /// Its sampler's default steps, for estimators with an adjustable sampler (the steps sweep).
    pub default_steps: Option<usize>,
    /// Whether a text prompt conditions it (the prompt ablation).
    pub conditioned: bool,
    /// The data sets it was trained on.
    pub trained_on: Vec<String>,
    /// Settings the report lists (name, value), e.g. its folder and preset.
    pub settings: Vec<(String, String)>,
}

impl EstimatorInfo {
    /// A reference run named `name`, in the world frame, with nothing learned.
    pub fn reference(name: &str) -> EstimatorInfo {
        EstimatorInfo {
            name: name.to_string(),
            reference: true,
            parameters: Vec::new(),
            frame: WindowFrame::World,
            orientation: None,
            default_steps: None,
            conditioned: false,
            trained_on: Vec::new(),
            settings: Vec::new(),
        }
    }

    pub fn total_parameters(&self) -> u64 {
        self.parameters.iter().map(|(_, n)| n).sum()
    }
}

/// Anything that turns a recording into motion.
pub trait MotionEstimator: std::fmt::Debug {
    fn info(&self) -> &EstimatorInfo;

    /// The motion of every sample (or window) of `recording`.
    fn predict(&self, recording: &Recording, request: &PredictRequest) -> Result<Prediction>;

    /// Whether it has an answer for `recording` at all: a reference that exists for some data
    /// sets only (ADVIO's ARKit track) is scored on those, and its run lists only them.
    fn covers(&self, _recording: &Recording) -> bool {
        true
    }

    /// FLOPs of one window at `steps` sampler steps (the default when `None`); `None` where
    /// not counted.
    fn flops_per_window(&self, _steps: Option<usize>) -> Option<f64> {
        None
    }

    /// Wall milliseconds per window at `batch` windows per pass; `None` for estimators that run
    /// no network.
    fn milliseconds_per_window(
        &self,
        _batch: usize,
        _request: &PredictRequest,
    ) -> Result<Option<f64>> {
        Ok(None)
    }

    /// Recording samples one more window covers at test time (its stride at 100 Hz), so that
    /// the milliseconds per window become a cost per sample: PD's non-overlapping 100.
    fn samples_per_window(&self) -> usize {
        pdnav_data::windows::TEST_STRIDE
    }

    /// A latent feature vector per test window of `recording` (for the embedding plot); `None`
    /// for estimators without a latent space.
    fn window_latents(&self, _recording: &Recording) -> Result<Option<Vec<Vec<f64>>>> {
        Ok(None)
    }

    /// Itself as a [`WindowMeasurer`] where it gives one window's displacement with a
    /// covariance (TLIO's and LLIO's σ head, PD's samples); `None` where it cannot.
    fn measurer(&self) -> Option<&dyn WindowMeasurer> {
        None
    }
}

/// One model shared by two entries (the plain network and the network under the EKF) without
/// loading it twice.
impl<T: MotionEstimator + ?Sized> MotionEstimator for Arc<T> {
    fn info(&self) -> &EstimatorInfo {
        (**self).info()
    }

    fn predict(&self, recording: &Recording, request: &PredictRequest) -> Result<Prediction> {
        (**self).predict(recording, request)
    }

    fn covers(&self, recording: &Recording) -> bool {
        (**self).covers(recording)
    }

    fn flops_per_window(&self, steps: Option<usize>) -> Option<f64> {
        (**self).flops_per_window(steps)
    }

    fn milliseconds_per_window(
        &self,
        batch: usize,
        request: &PredictRequest,
    ) -> Result<Option<f64>> {
        (**self).milliseconds_per_window(batch, request)
    }

    fn samples_per_window(&self) -> usize {
        (**self).samples_per_window()
    }

    fn window_latents(&self, recording: &Recording) -> Result<Option<Vec<Vec<f64>>>> {
        (**self).window_latents(recording)
    }

    fn measurer(&self) -> Option<&dyn WindowMeasurer> {
        (**self).measurer()
    }
}

/// How a measurer is asked for its measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct MeasureRequest {
    /// Steps, prompt and seed, as for a prediction (the batch is the measurer's).
    pub predict: PredictRequest,
    /// Samples per window that a sampling measurer draws for its covariance (PD's K, at
    /// least 2); ignored by a network with a σ head.
    pub samples: usize,
}

/// A recording's measurement source and how it measures.
pub struct WindowSource<'a> {
    /// What the filter asks for each window.
    pub source: Box<dyn MeasurementSource + 'a>,
    /// The sentence its windows are conditioned on (conditioned estimators).
    pub prompt: Option<String>,
    /// Sampler steps per sample (estimators with a sampler).
    pub steps: Option<usize>,
}

/// An estimator that measures the displacement over one filter window with its covariance
/// ([`pdnav_filter::Measurement`]) from the IMU of a [`pdnav_filter::LocalWindow`] (clone i's
/// gravity-aligned frame without its yaw), sampled at the recording's rate: the filter's raw
/// stream is the recording, which must not be sparser than the windows.
pub trait WindowMeasurer {
    /// How a measurement and its covariance are made under `request`, for the report's settings.
    fn measurement(&self, request: &MeasureRequest) -> String;

    /// The source that measures `recording`'s windows: what is worked out once per recording
    /// (PD's text context) is worked out here.
    fn source<'a>(
        &'a self,
        recording: &'a Recording,
        request: &MeasureRequest,
    ) -> Result<WindowSource<'a>>;
}
