//! pdnav-train: training, inference, evaluation and reports.
//!
//! * [`config`]: the run's TOML configuration; [`sources`] and [`samples`]: the data sets of a
//!   run, their windows and seeded batches;
//! * [`trainer`]: the training loop shared by the VAE pre-training ([`vae_task`]) and PD, with
//!   its [`schedule`], [`ema`], [`checkpoint`]s and [`metrics_log`];
//! * [`inference`]: a recording through a trained model to dense velocity and a trajectory;
//! * [`evaluation`]: the paper's tables for any data, as a [`report`];
//! * [`demo`]: the whole pipeline on simulated (and real) data, its two model trainings run
//!   [`side_by_side`].

pub mod atomic;
pub mod checkpoint;
pub mod config;
pub mod demo;
pub mod ema;
pub mod error;
pub mod evaluation;
pub mod grad_clip;
pub mod inference;
pub mod interrupt;
pub mod metrics_log;
pub mod model_config;
pub mod pd_task;
pub mod pipeline;
pub mod report;
pub mod samples;
pub mod schedule;
pub mod seed;
pub mod side_by_side;
pub mod sources;
pub mod trainer;
pub mod vae_task;
pub mod weights;

pub use error::{Error, Result};
