//! pdnav-train: the training engine and its tasks.
//!
//! * [`config`]: the run's TOML configuration (its `[data] sources` are `pdnav_data::sources`);
//!   [`batches`]: a run's windows and seeded batches;
//! * [`trainer`]: the training loop shared by the VAE pre-training ([`vae_task`]) and PD
//!   ([`pd_task`]), with its [`schedule`], [`ema`], [`grad_clip`], [`checkpoint`]s,
//!   [`metrics_log`] and derived [`seed`]s; [`pipeline`] runs a configuration through it.
//!
//! The training loop is hand-written: burn-train's `Learner` has no resumable schedule state,
//! per-stream derived seeds or the validation the paper's selection needs.

pub mod baseline_task;
pub mod batches;
pub mod checkpoint;
pub mod config;
pub mod ema;
pub mod error;
pub mod grad_clip;
pub mod loss_value;
pub mod metrics_log;
pub mod model_config;
pub mod pd_task;
pub mod pipeline;
pub mod schedule;
pub mod seed;
pub mod step_bench;
pub mod trainer;
pub mod vae_task;
pub mod weights;

pub use error::{Error, Result};
