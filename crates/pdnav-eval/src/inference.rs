//! Inference (`pdnav infer`): a recording through any estimator, stitched to one velocity per
//! sample, optionally zeroed where the IMU shows rest, integrated to a trajectory and written.

use std::path::{Path, PathBuf};

use pdnav_core::metrics::{evaluate, MetricsConfig};
use pdnav_data::rest::RestDetector;
use pdnav_data::{Format, LoadOptions, OrientationSource, Recording};

use crate::estimator::{DenseMotion, MotionEstimator, PredictRequest, Prediction};
use crate::estimators::StandingStill;
use crate::integration::integrate;
use crate::stitching::{stitch, Stitching};
use crate::{Error, Result};

/// How the harness runs an estimator.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InferOptions {
    pub request: PredictRequest,
    pub stitching: Stitching,
    /// Zero velocity and angular velocity where this detector finds the phone at rest (a
    /// zero-velocity update before integration); `None`: the estimator's output as it is.
    pub zero_velocity: Option<RestDetector>,
}

/// An estimator's prediction and the dense motion the harness made of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Inferred {
    pub prediction: Prediction,
    pub motion: DenseMotion,
}

/// `estimator` on `recording`: predicted, stitched, and zeroed at rest if asked.
pub fn infer(
    estimator: &dyn MotionEstimator,
    recording: &Recording,
    options: &InferOptions,
) -> Result<Inferred> {
    let prediction = estimator.predict(recording, &options.request)?;
    let mut motion = stitch(&prediction.motion, options.stitching)?;
    if motion.velocity.len() != recording.len() {
        return Err(Error::invalid(format!(
            "{} predicted {} samples for a recording of {}",
            estimator.info().name,
            motion.velocity.len(),
            recording.len()
        )));
    }
    if let Some(detector) = &options.zero_velocity {
        motion.zero_at_rest(&detector.mask(recording));
    }
    Ok(Inferred { prediction, motion })
}

/// Writes the dense motion as CSV, `t,vx,vy,vz,wx,wy,wz` (the angular velocity columns empty
/// for an estimator that predicts none).
pub fn dense_csv(motion: &DenseMotion) -> String {
    let mut text = String::from("t,vx,vy,vz,wx,wy,wz\n");
    for (i, (t, v)) in motion.t.iter().zip(&motion.velocity).enumerate() {
        let w = match &motion.angular_velocity {
            Some(w) => format!("{},{},{}", w[i].x, w[i].y, w[i].z),
            None => ",,".to_string(),
        };
        text.push_str(&format!("{t},{},{},{},{w}\n", v.x, v.y, v.z));
    }
    text
}

/// Loads a recording for inference: the detected format, a plain CSV as a phone log, and the
/// orientation source `orientation` (or the dataset's default).
pub fn load_recording(
    path: &Path,
    format: Option<Format>,
    orientation: Option<OrientationSource>,
) -> Result<Recording> {
    let format = match format {
        Some(f) => Some(f),
        None => match pdnav_data::detect(path) {
            Ok(f) => Some(f),
            Err(_) if path.is_file() && path.extension().is_some_and(|e| e == "csv") => {
                Some(Format::Phone)
            }
            Err(e) => return Err(e.into()),
        },
    };
    let options = LoadOptions { orientation };
    Ok(pdnav_data::load(path, format, &options)?)
}

/// How an inferred trajectory compares with the recording's ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruthScore {
    pub position_ate_m: f64,
    pub position_tlr: Option<f64>,
    /// Position ATE of staying at the first ground-truth pose.
    pub standing_still_ate_m: f64,
}

impl GroundTruthScore {
    /// evo's defaults (euclidean, no alignment, 3D); `None` without ground truth.
    pub fn of(motion: &DenseMotion, recording: &Recording) -> Result<Option<Self>> {
        let Some(gt) = recording.ground_truth_trajectory() else {
            return Ok(None);
        };
        let config = MetricsConfig::default();
        let est = evaluate(&gt, &integrate(motion, recording)?, &config)?;
        let still = infer(
            &StandingStill::default(),
            recording,
            &InferOptions::default(),
        )?;
        let still = evaluate(&gt, &integrate(&still.motion, recording)?, &config)?;
        Ok(Some(GroundTruthScore {
            position_ate_m: est.position.ate,
            position_tlr: est.position.tlr,
            standing_still_ate_m: still.position.ate,
        }))
    }
}

/// What [`infer_file`] wrote.
#[derive(Debug, Clone)]
pub struct InferReport {
    pub estimator: String,
    pub tum: PathBuf,
    pub dense: PathBuf,
    pub samples: usize,
    pub windows: usize,
    pub steps: Option<usize>,
    pub prompt: Option<String>,
    pub orientation: OrientationSource,
    /// What the estimator reported of the run (name, value), e.g. the filter's update counts.
    pub diagnostics: Vec<(String, String)>,
    pub started_from_ground_truth: bool,
    /// Against the recording's ground truth, where it has one, with standing still beside it.
    pub score: Option<GroundTruthScore>,
    pub seconds: f64,
}

/// Where [`infer_file`] reads and writes.
#[derive(Debug, Clone, PartialEq)]
pub struct InferPaths {
    pub input: PathBuf,
    /// The trajectory (TUM).
    pub tum: PathBuf,
    /// The dense velocity and angular velocity (CSV).
    pub dense: PathBuf,
}

impl InferPaths {
    /// Refuses outputs that would replace the input or each other.
    pub fn check(&self) -> Result<()> {
        let same = |a: &Path, b: &Path| {
            a == b
                || matches!(
                    (std::fs::canonicalize(a), std::fs::canonicalize(b)),
                    (Ok(a), Ok(b)) if a == b
                )
                || matches!(
                    (std::path::absolute(a), std::path::absolute(b)),
                    (Ok(a), Ok(b)) if a == b
                )
        };
        for (name, out) in [("trajectory", &self.tum), ("dense output", &self.dense)] {
            if same(out, &self.input) {
                return Err(Error::invalid(format!(
                    "the {name} file {} is the input recording: choose another output path",
                    out.display()
                )));
            }
        }
        if same(&self.tum, &self.dense) {
            return Err(Error::invalid(format!(
                "the trajectory and the dense output would both be written to {}: name them apart",
                self.tum.display()
            )));
        }
        Ok(())
    }
}

/// The orientation source `infer` runs with: the one asked for, else the one the model was
/// trained with, else (a model trained on both sources) `device`, what a deployed phone has.
pub fn default_orientation(
    asked: Option<OrientationSource>,
    estimator: &dyn MotionEstimator,
) -> OrientationSource {
    asked
        .or(estimator.info().orientation)
        .unwrap_or(OrientationSource::Device)
}

/// `pdnav infer`: `estimator` on the recording at `paths.input`; writes the trajectory (TUM) and
/// the dense motion (CSV), both staged before either replaces a file.
pub fn infer_file(
    estimator: &dyn MotionEstimator,
    paths: &InferPaths,
    format: Option<Format>,
    orientation: Option<OrientationSource>,
    options: &InferOptions,
) -> Result<InferReport> {
    let started = std::time::Instant::now();
    paths.check()?;
    let orientation = Some(default_orientation(orientation, estimator));
    let recording = load_recording(&paths.input, format, orientation)?;
    let inferred = infer(estimator, &recording, options)?;
    let trajectory = integrate(&inferred.motion, &recording)?;
    let tum = pdnav_core::io::tum::tum_text(&trajectory)?;
    let csv = dense_csv(&inferred.motion);
    pdnav_core::io::atomic::write_files(&[
        (&paths.tum, tum.as_bytes()),
        (&paths.dense, csv.as_bytes()),
    ])?;
    let score = GroundTruthScore::of(&inferred.motion, &recording)?;
    Ok(InferReport {
        estimator: estimator.info().name.clone(),
        tum: paths.tum.clone(),
        dense: paths.dense.clone(),
        samples: recording.len(),
        windows: inferred.prediction.windows,
        steps: inferred.prediction.steps,
        prompt: inferred.prediction.prompt,
        orientation: recording.orientation_source,
        diagnostics: inferred.prediction.diagnostics,
        started_from_ground_truth: recording.ground_truth.is_some(),
        score,
        seconds: started.elapsed().as_secs_f64(),
    })
}
