//! Standing still: zero velocity and angular velocity at every sample, so the trajectory stays
//! at the first pose. Any useful model must beat its ATE.

use pdnav_data::Recording;

use crate::estimator::{
    DenseMotion, EstimatorInfo, Motion, MotionEstimator, PredictRequest, Prediction,
};
use crate::Result;

/// Its label in tables.
pub const STANDING_STILL: &str = "Standing still";

#[derive(Debug, Clone)]
pub struct StandingStill {
    info: EstimatorInfo,
}

impl Default for StandingStill {
    fn default() -> Self {
        StandingStill {
            info: EstimatorInfo::reference(STANDING_STILL),
        }
    }
}

impl MotionEstimator for StandingStill {
    fn info(&self) -> &EstimatorInfo {
        &self.info
    }

    fn predict(&self, recording: &Recording, _: &PredictRequest) -> Result<Prediction> {
        Ok(Prediction::plain(Motion::Dense(DenseMotion::zeros(
            recording,
        ))))
    }
}
