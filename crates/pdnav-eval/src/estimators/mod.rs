//! The implementations of [`crate::estimator::MotionEstimator`], and [`load`], which opens any
//! model folder as the estimator its `config.json` names. [`EkfEstimator`] wraps any of them
//! that measures windows with a covariance in TLIO's EKF.

pub mod arkit;
pub mod baseline;
pub mod ekf;
pub mod ground_truth_labels;
pub mod pedestrian_diffusion;
pub mod standing_still;

use std::path::Path;

use pdnav_model::model_folder::{model_kind, resolve_model_dir, ModelKind, CONFIG_FILE};

pub use arkit::{ArkitTrack, ARKIT};
pub use baseline::BaselineEstimator;
pub use ekf::{EkfEstimator, DEFAULT_SAMPLES, EKF_SUFFIX};
pub use ground_truth_labels::{GroundTruthLabels, GROUND_TRUTH_LABELS};
pub use pedestrian_diffusion::PdEstimator;
pub use standing_still::{StandingStill, STANDING_STILL};

use crate::estimator::MotionEstimator;
use crate::Result;

/// The estimator saved in a model folder (or a training run folder's best checkpoint).
pub fn load(path: &Path) -> Result<Box<dyn MotionEstimator>> {
    let dir = resolve_model_dir(path)?;
    Ok(match model_kind(&dir)? {
        ModelKind::Pd => Box::new(PdEstimator::load(&dir)?),
        ModelKind::Vae => return Err(pdnav_core::Error::file(
            &dir.join(CONFIG_FILE),
            "holds a pre-trained VAE encoder, not an estimator: give a PD or baseline model folder",
        )
        .into()),
        ModelKind::Baseline => Box::new(BaselineEstimator::load(&dir)?),
    })
}
