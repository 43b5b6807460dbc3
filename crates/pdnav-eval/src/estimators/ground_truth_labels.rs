//! The ground-truth labels through the orientation source: the ground truth's own velocity and
//! angular velocity in the input frame, the targets a perfect network would output. Its score
//! is the share of any model's error that comes from the orientation source (e.g. a phone's
//! heading drift), not from the network.

use pdnav_data::Recording;

use crate::estimator::{
    DenseMotion, EstimatorInfo, Motion, MotionEstimator, PredictRequest, Prediction,
};
use crate::{Error, Result};

/// Its label in tables.
pub const GROUND_TRUTH_LABELS: &str = "Ground-truth velocity through the orientation source";

#[derive(Debug, Clone)]
pub struct GroundTruthLabels {
    info: EstimatorInfo,
}

impl Default for GroundTruthLabels {
    fn default() -> Self {
        GroundTruthLabels {
            info: EstimatorInfo::reference(GROUND_TRUTH_LABELS),
        }
    }
}

impl MotionEstimator for GroundTruthLabels {
    fn info(&self) -> &EstimatorInfo {
        &self.info
    }

    /// Fails on a recording without ground truth.
    fn predict(&self, recording: &Recording, _: &PredictRequest) -> Result<Prediction> {
        let labels = recording.labels_in_input_frame().ok_or_else(|| {
            Error::invalid(format!(
                "{}: no ground truth, so no labels to integrate",
                recording.metadata.sequence
            ))
        })?;
        Ok(Prediction::plain(Motion::Dense(DenseMotion {
            t: recording.t.clone(),
            velocity: labels.velocity,
            angular_velocity: Some(labels.angular_velocity),
        })))
    }
}
