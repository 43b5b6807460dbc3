//! The run folder and its checkpoints.
//!
//! ```text
//! RUN/
//!   config.toml, config.json      the run configuration
//!   metrics.jsonl                 training and validation records
//!   checkpoints/last/             model.safetensors, config.json (the model's), optimizer.bpk,
//!                                 state.json [, ema/ model.safetensors + config.json]
//!   checkpoints/best/             model.safetensors, config.json, best.json
//! ```
//!
//! Each checkpoint folder is written beside its place and renamed into it ([`crate::atomic`]).
//! `state.json` holds what a resume needs besides the weights: the step, the schedule's state,
//! the best metric, the task's own state (e.g. the KL controller) and the parameter ids that key
//! the optimiser state.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::schedule::LrSchedule;
use crate::{Error, Result};

/// Version of `state.json`; other versions are refused.
pub const STATE_FORMAT: u32 = 1;
pub const CHECKPOINTS_DIR: &str = "checkpoints";
pub const LAST: &str = "last";
pub const BEST: &str = "best";
pub const STATE_FILE: &str = "state.json";
pub const BEST_FILE: &str = "best.json";
pub const OPTIMIZER_FILE: &str = "optimizer.bpk";
pub const EMA_DIR: &str = "ema";
/// The weights file of a saved model.
pub const MODEL_FILE: &str = "model.safetensors";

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
    /// Parameter ids by path (see [`crate::param_ids`]).
    pub param_ids: BTreeMap<String, u64>,
    /// The task's own state.
    #[serde(default)]
    pub task_state: serde_json::Value,
}

impl TrainState {
    pub fn read(path: &Path) -> Result<TrainState> {
        let text = std::fs::read_to_string(path).map_err(Error::io(path))?;
        let state: TrainState = serde_json::from_str(&text).map_err(|e| {
            Error::checkpoint(
                path,
                format!("state.json does not parse (line {}): {e}", e.line()),
            )
        })?;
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
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::invalid(format!("cannot serialise the training state: {e}")))?;
        crate::atomic::write_file(path, text.as_bytes())
    }
}

/// Paths of a run folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    pub root: PathBuf,
}

impl RunDir {
    pub fn new(root: impl Into<PathBuf>) -> RunDir {
        RunDir { root: root.into() }
    }

    pub fn checkpoints(&self) -> PathBuf {
        self.root.join(CHECKPOINTS_DIR)
    }

    pub fn last(&self) -> PathBuf {
        self.checkpoints().join(LAST)
    }

    pub fn best(&self) -> PathBuf {
        self.checkpoints().join(BEST)
    }

    /// The checkpoint `last` after recovering an interrupted swap, if there is one.
    pub fn existing_last(&self) -> Result<Option<PathBuf>> {
        let last = self.last();
        crate::atomic::recover_dir(&last)?;
        crate::atomic::recover_dir(&self.best())?;
        Ok(last.join(STATE_FILE).is_file().then_some(last))
    }
}

/// The model folder a user names: a saved model itself (holding `model.safetensors`), or a run
/// folder (its best checkpoint, else its last one).
pub fn resolve_model_dir(path: &Path) -> Result<PathBuf> {
    if path.join(MODEL_FILE).is_file() {
        return Ok(path.to_path_buf());
    }
    let run = RunDir::new(path);
    for candidate in [run.best(), run.last()] {
        crate::atomic::recover_dir(&candidate)?;
        if candidate.join(MODEL_FILE).is_file() {
            return Ok(candidate);
        }
    }
    Err(Error::checkpoint(
        path,
        format!(
            "no {MODEL_FILE} here nor in {CHECKPOINTS_DIR}/{BEST} or {CHECKPOINTS_DIR}/{LAST} \
             (give a model folder or a training run folder)"
        ),
    ))
}

/// `best.json` beside the best weights.
pub fn write_best(dir: &Path, best: &BestRecord) -> Result<()> {
    let text = serde_json::to_string_pretty(best)
        .map_err(|e| Error::invalid(format!("cannot serialise the best record: {e}")))?;
    crate::atomic::write_file(&dir.join(BEST_FILE), text.as_bytes())
}

pub fn read_best(dir: &Path) -> Result<BestRecord> {
    let path = dir.join(BEST_FILE);
    let text = std::fs::read_to_string(&path).map_err(Error::io(&path))?;
    serde_json::from_str(&text)
        .map_err(|e| Error::checkpoint(&path, format!("best.json does not parse: {e}")))
}
