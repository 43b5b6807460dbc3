//! The run folder and its checkpoints.
//!
//! ```text
//! RUN/
//!   run.toml, run.json            the run configuration
//!   metrics.jsonl                 training and validation records
//!   checkpoints/last/             model.safetensors (+ .sha256), config.json (the model's),
//!                                 optimizer.bpk, state.json [, ema/: a model folder]
//!   checkpoints/best/             model.safetensors (+ .sha256), config.json, best.json
//! ```
//!
//! Each model folder's weights carry their SHA-256, written with its `config.json` and checked
//! before a resume or an evaluation loads them ([`pdnav_model::model_folder`]).
//!
//! Each checkpoint folder is written beside its place and renamed into it ([`pdnav_core::io::atomic`]).
//! `state.json` holds what a resume needs besides the weights: the step, the schedule's state,
//! the best metric, the task's own state (e.g. the KL controller) and the parameter ids that key
//! the optimiser state.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use pdnav_core::io::atomic::recover_dir;
use pdnav_core::io::json::{read_json, write_json};

use crate::schedule::LrSchedule;
use crate::{Error, Result};

/// Version of `state.json`; other versions are refused.
pub const STATE_FORMAT: u32 = 1;
pub use pdnav_model::model_folder::{RunFolder, BEST, CHECKPOINTS_DIR, LAST, MODEL_FILE};
pub const STATE_FILE: &str = "state.json";
pub const BEST_FILE: &str = "best.json";
pub const OPTIMIZER_FILE: &str = "optimizer.bpk";
pub const EMA_DIR: &str = "ema";

/// The best validation so far.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BestRecord {
    /// Optimiser steps completed when it was measured.
    pub step: usize,
    /// The validation metric (lower is better).
    pub metric: f64,
    /// Its named parts.
    #[serde(default)]
    pub parts: Vec<(String, f64)>,
}

/// `state.json`: everything a resume needs besides weights and optimiser moments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainState {
    pub format: u32,
    /// `vae` or `pd`: a checkpoint of one task is not resumed by the other.
    pub task: String,
    /// Optimiser steps completed.
    pub step: usize,
    pub seed: u64,
    pub batch: usize,
    pub schedule: LrSchedule,
    pub best: Option<BestRecord>,
    /// Validations since the best one (early stopping).
    pub since_best: usize,
    /// Whether the run has ended (all steps done or stopped early).
    pub finished: bool,
    pub stopped_early: bool,
    /// Parameter ids by path (see [`pdnav_model::pedestrian_diffusion::param_ids`]).
    pub param_ids: BTreeMap<String, u64>,
    /// The task's own state.
    #[serde(default)]
    pub task_state: serde_json::Value,
}

impl TrainState {
    pub fn read(path: &Path) -> Result<TrainState> {
        let state: TrainState = read_json(path)?;
        if state.format != STATE_FORMAT {
            return Err(Error::checkpoint(
                path,
                format!(
                    "state format {} is not the supported {STATE_FORMAT}",
                    state.format
                ),
            ));
        }
        Ok(state)
    }

    pub fn write(&self, path: &Path) -> Result<()> {
        Ok(write_json(path, self)?)
    }
}

/// The checkpoint `last` of a run folder after recovering an interrupted swap, if there is one.
pub fn existing_last(run: &RunFolder) -> Result<Option<PathBuf>> {
    let last = run.last();
    recover_dir(&last)?;
    recover_dir(&run.best())?;
    Ok(last.join(STATE_FILE).is_file().then_some(last))
}

/// `best.json` beside the best weights.
pub fn write_best(dir: &Path, best: &BestRecord) -> Result<()> {
    Ok(write_json(&dir.join(BEST_FILE), best)?)
}

pub fn read_best(dir: &Path) -> Result<BestRecord> {
    Ok(read_json(&dir.join(BEST_FILE))?)
}
