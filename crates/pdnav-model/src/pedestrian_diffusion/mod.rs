//! PedestrianDiffusion, the composite model: IMU window → normalised spectrum → (frozen VAE latent +
//! text context) → conditional 3D UNet predicting the target's x0 spectrum → iSTFT → dense velocity
//! and angular velocity, trained with the dual-domain loss and sampled with DPM-Solver++.
//!
//! [`PdConfig`] names the configurations (`paper`, `small`, `tiny`, and the regression ablation of
//! each), [`PedestrianDiffusion`] trains ([`PedestrianDiffusion::training_loss`]) and predicts
//! ([`PedestrianDiffusion::predict`]), [`save_pd`] / [`load_pd`] keep a model directory, and
//! [`param_ids`] / [`restore_param_ids`] carry optimiser state across a checkpoint.
//! docs/MODEL.md traces the shapes and lists where pdnav differs from the authors' code.

mod bench;
mod checkpoint;
mod config;
mod counts;
mod model;
mod noise;
mod param_ids;

pub use bench::{median, time_denoising_pass, PassTimings};
pub use checkpoint::{load_pd, save_pd, CONFIG_FILE, MODEL_FILE};
pub use config::{Objective, PdConfig, REGRESSION_TIMESTEP};
pub use counts::{ParameterCounts, WindowFlops};
pub use model::{PdLossOutput, PedestrianDiffusion};
pub use param_ids::{param_ids, restore_param_ids};
