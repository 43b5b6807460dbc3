//! pdnav-eval: inference and evaluation over one estimator interface.
//!
//! Data flows one way through these modules: an [`estimator::MotionEstimator`] (PD, its
//! regression ablation, the baselines, standing still, the ground-truth labels: [`estimators`])
//! predicts a recording, using the harness's [`windowing`] if it is a windowed network;
//! [`stitching`] makes one velocity per sample of it; [`inference`] adds the zero-velocity
//! update and writes files; [`integration`] makes the trajectory; [`scoring`] turns it into
//! metrics; [`evaluation`] collects every estimator's runs into the report (`pdnav-report`).
//! An estimator that measures windows with a covariance also runs under TLIO's EKF
//! (`pdnav-filter`, [`estimators::EkfEstimator`]). [`streaming`] runs the same windows,
//! stitching and integration on a phone log as it arrives (`pdnav track`).

pub mod error;
pub mod estimator;
pub mod estimators;
pub mod evaluation;
pub mod inference;
pub mod integration;
pub mod scoring;
pub mod stitching;
pub mod streaming;
pub mod windowing;

pub use error::{Error, Result};
pub use estimator::{
    DenseMotion, EstimatorInfo, MeasureRequest, Motion, MotionEstimator, PredictRequest,
    Prediction, PromptChoice, WindowDisplacement, WindowMeasurer, WindowSource,
};
