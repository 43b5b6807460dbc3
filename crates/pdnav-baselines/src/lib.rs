//! pdnav-baselines: the learned inertial odometers the PedestrianDiffusion paper compares with,
//! each in two presets, `NAME` (its upstream paper and repository) and `NAME-pd` (the PD authors'
//! port behind the paper's Table 1), sharing layers and differing by configuration
//! (`../shared/reference/baselines.md` is the specification).
//!
//! The crate takes and returns tensors only; windowing, frames, training loop and evaluation are
//! the caller's. One training step, given windows `x` (B, 6, window) in the preset's
//! [`ChannelOrder`] and their dense labels (B, 3, window):
//!
//! ```no_run
//! # use burn::prelude::*;
//! # use pdnav_baselines::{Baseline, BaselineConfig, BaselinePreset};
//! # fn step(x: Tensor<3>, velocity: Tensor<3>, angular_velocity: Tensor<3>) -> pdnav_baselines::Result<()> {
//! let config = BaselinePreset::TlioPd.config();
//! let model = Baseline::new(&config, &Device::flex().autodiff())?;
//! let target = config.build_target(velocity, Some(angular_velocity))?;
//! let output = model.forward(x)?;
//! let loss = model.loss(&output, &target, 0)?; // epoch 0 of the stage: TLIO's σ is detached
//! let _grads = loss.total.backward();
//! # Ok(()) }
//! ```

pub mod bench;
mod checkpoint;
mod config;
mod counts;
pub mod fc_head;
mod input;
pub mod ionet;
pub mod llio;
mod loss;
pub mod lstm;
mod model;
mod network;
mod output;
mod preset;
pub mod resnet1d;
pub mod ronin_lstm;
pub mod ronin_resnet;
pub mod ronin_tcn;
mod target;
pub mod tlio;

pub use checkpoint::{load_baseline, save_baseline, CONFIG_FILE, MODEL_FILE};
pub use config::{
    Architecture, Augmentation, BaselineConfig, ChannelOrder, EarlyStopping, GlobalPositionMode,
    InputFrame, InputSpec, LossKind, Optimizer, Recipe, Schedule, Stage, Stamp, TargetKind,
    Trajectory, MAX_WINDOW_FLOPS,
};
pub use counts::{trainable_params, ParameterCounts};
pub use fc_head::FcHeadConfig;
pub use input::InputView;
pub use ionet::{BiLstmReadout, Ionet6DofConfig, IonetConfig};
pub use llio::LlioConfig;
pub use loss::{
    cumsum_mse, gaussian_nll, global_position_loss, kendall_pose_loss, mse, polar_loss,
    quaternion_multiplicative_error, BaselineLoss, LossOutput, MIN_LOG_STD,
};
pub use model::Baseline;
pub use network::{BaselineNetwork, Net};
pub use output::{BaselineOutput, Target};
pub use pdnav_model::{Error, Result};
pub use preset::BaselinePreset;
pub use resnet1d::ResnetConfig;
pub use ronin_lstm::RoninLstmConfig;
pub use ronin_resnet::ResnetNetworkConfig;
pub use ronin_tcn::RoninTcnConfig;
pub use target::{integrate_rotation, polar_chords};

/// Channels of every input window: two xyz triplets, gyroscope and accelerometer.
pub const IMU_CHANNELS: usize = 6;

/// A configuration error naming the field.
fn invalid(msg: impl Into<String>) -> Error {
    Error::InvalidConfig(msg.into())
}

/// `Err` unless `p` is a dropout probability in [0, 1).
fn check_dropout(field: &str, p: f64) -> Result<()> {
    if (0.0..1.0).contains(&p) {
        Ok(())
    } else {
        Err(invalid(format!("{field} must be in [0, 1), got {p}")))
    }
}

/// `Err` unless every `(field, value)` is at least 1.
fn check_positive(fields: &[(&str, usize)]) -> Result<()> {
    match fields.iter().find(|(_, v)| *v == 0) {
        Some((field, _)) => Err(invalid(format!("{field} must be at least 1, got 0"))),
        None => Ok(()),
    }
}
