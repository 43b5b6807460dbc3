//! A baseline model folder: `model.safetensors` (network and loss parameters and BatchNorm
//! running statistics, under their module paths), its SHA-256 `model.safetensors.sha256`, and
//! `config.json` (the [`BaselineConfig`], tagged `"kind": "baseline"`), each written to a
//! temporary sibling and renamed into place ([`pdnav_model::model_folder`]).

use std::fs;
use std::path::Path;

use burn::prelude::*;
use burn::store::{ApplyError, ModuleSnapshot, SafetensorsStore};
use pdnav_model::model_folder::{read_config, write_config, ModelKind};

use crate::config::BaselineConfig;
use crate::model::Baseline;
use crate::{Error, Result};

pub use pdnav_model::model_folder::{CONFIG_FILE, MODEL_FILE};

/// Writes `dir/model.safetensors`, its digest and `dir/config.json`, creating `dir`.
pub fn save_baseline(dir: &Path, model: &Baseline, cfg: &BaselineConfig) -> Result<()> {
    cfg.validate()?;
    fs::create_dir_all(dir).map_err(|cause| Error::Io {
        path: dir.to_path_buf(),
        cause,
    })?;
    let weights = dir.join(MODEL_FILE);
    let mut store = SafetensorsStore::from_file(&weights).overwrite(true);
    model.save_into(&mut store).map_err(|e| Error::BadFile {
        path: weights.clone(),
        problem: format!("writing the weights: {e}"),
    })?;
    write_config(dir, ModelKind::Baseline, cfg)
}

/// Reads a folder written by [`save_baseline`] onto `device`.
///
/// Errors name the file and the problem: a missing folder or file, weights that do not match
/// their digest, a config that does not parse or validate (serde names the field and line; unknown fields are refused), a folder of
/// another kind, a tensor missing from the weights or of another shape (both shapes given), and
/// tensors the configured model does not have.
pub fn load_baseline(dir: &Path, device: &Device) -> Result<(BaselineConfig, Baseline)> {
    let bad = |path: &Path, problem: String| Error::BadFile {
        path: path.to_path_buf(),
        problem,
    };
    if !dir.is_dir() {
        return Err(bad(dir, "no such model directory".into()));
    }
    let cfg: BaselineConfig = read_config(dir, ModelKind::Baseline)?;
    cfg.validate()
        .map_err(|e| bad(&dir.join(CONFIG_FILE), e.to_string()))?;
    let weights = dir.join(MODEL_FILE);
    if !weights.is_file() {
        return Err(bad(&weights, "missing weights file".into()));
    }
    let mut model = Baseline::new(&cfg, device)?;
    let mut store = SafetensorsStore::from_file(&weights)
        .allow_partial(true)
        .validate(false);
    let result = model
        .load_from(&mut store)
        .map_err(|e| bad(&weights, format!("unreadable weights: {e}")))?;
    if let Some(e) = result.errors.first() {
        let others = result.errors.len() - 1;
        return Err(match e {
            ApplyError::ShapeMismatch {
                path,
                expected,
                found,
            } => Error::WeightShapeMismatch {
                path: weights,
                tensor: path.clone(),
                expected: expected.as_slice().to_vec(),
                actual: found.as_slice().to_vec(),
                others,
            },
            other => bad(
                &weights,
                format!("{other} ({} errors in all)", result.errors.len()),
            ),
        });
    }
    if !result.missing.is_empty() {
        return Err(Error::MissingTensor {
            path: weights,
            tensors: result.missing.iter().map(|(p, _)| p.clone()).collect(),
            context: format!("the configured {} network needs them", cfg.name),
        });
    }
    if !result.unused.is_empty() {
        return Err(bad(
            &weights,
            format!(
                "{} tensor(s) in the file are not in the configured model: {}",
                result.unused.len(),
                result.unused.join(", ")
            ),
        ));
    }
    Ok((cfg, model))
}
