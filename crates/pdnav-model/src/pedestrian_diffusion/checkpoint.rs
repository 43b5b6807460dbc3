//! A model directory: `model.safetensors` (the weights, under their module paths), its SHA-256
//! `model.safetensors.sha256` and `config.json` (the [`PdConfig`] that rebuilds the network),
//! each written atomically ([`crate::model_folder`]).
//!
//! A frozen CLIP text tower is not copied into the checkpoint: the configuration names the
//! weights file it came from, and loading reads it from there again.

use std::fs;
use std::path::Path;

use super::config::PdConfig;
use super::model::PedestrianDiffusion;
use crate::model_folder::{read_config, write_config, ModelKind};
use crate::{Error, Result};
use burn::prelude::*;
use burn::store::{ApplyError, ModuleSnapshot, PathFilter, SafetensorsStore};

pub use crate::model_folder::{CONFIG_FILE, MODEL_FILE};

/// Writes `dir/model.safetensors`, its digest and `dir/config.json` (creating `dir`); each file
/// is written to a temporary sibling and renamed into place, so an interrupted save leaves the
/// previous checkpoint intact (or, between the weights and their digest, a mismatch that
/// loading reports).
pub fn save_pd(dir: &Path, model: &PedestrianDiffusion, cfg: &PdConfig) -> Result<()> {
    cfg.validate()?;
    let vae = model.vae_encoder.config();
    if vae != cfg.vae {
        return Err(Error::invalid_input(format!(
            "save_pd: the model's VAE encoder ({vae:?}) is not the configuration's ({:?})",
            cfg.vae
        )));
    }
    fs::create_dir_all(dir).map_err(Error::io(dir))?;
    let weights = dir.join(MODEL_FILE);
    let mut store = SafetensorsStore::from_file(&weights)
        .filter(checkpointed())
        .overwrite(true);
    model
        .save_into(&mut store)
        .map_err(|e| Error::bad_file(&weights, format!("writing the weights: {e}")))?;
    write_config(dir, ModelKind::Pd, cfg)
}

/// Reads a model directory written by [`save_pd`] onto `device`.
///
/// Errors name the file and what is wrong: a missing directory or file, weights that do not
/// match their digest, a config that does not parse (serde names the field, line and column;
/// unknown fields are rejected, so a typo is caught), a tensor missing from the weights or one
/// whose shape differs (both shapes given), and tensors in the file that the configured model
/// does not have.
pub fn load_pd(dir: &Path, device: &Device) -> Result<(PdConfig, PedestrianDiffusion)> {
    if !dir.is_dir() {
        return Err(Error::bad_file(dir, "no such model directory"));
    }
    let config_path = dir.join(CONFIG_FILE);
    let cfg: PdConfig = read_config(dir, ModelKind::Pd)?;
    cfg.validate()
        .map_err(|e| Error::bad_file(&config_path, e.to_string()))?;
    let weights = dir.join(MODEL_FILE);
    if !weights.is_file() {
        return Err(Error::bad_file(&weights, "missing weights file"));
    }
    let mut model = PedestrianDiffusion::new(&cfg, device)?;
    let mut store = SafetensorsStore::from_file(&weights)
        .filter(checkpointed())
        .allow_partial(true)
        .validate(false);
    let result = model
        .load_from(&mut store)
        .map_err(|e| Error::bad_file(&weights, format!("unreadable weights: {e}")))?;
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
            other => Error::bad_file(
                &weights,
                format!("{other} ({} errors in all)", result.errors.len()),
            ),
        });
    }
    let missing: Vec<String> = result
        .missing
        .iter()
        .map(|(p, _)| p.clone())
        .filter(|p| !from_clip_file(p))
        .collect();
    if !missing.is_empty() {
        return Err(Error::MissingTensor {
            path: weights,
            tensors: missing,
            context: "the configured model needs them".into(),
        });
    }
    if !result.unused.is_empty() {
        return Err(Error::bad_file(
            &weights,
            format!(
                "{} tensor(s) in the file are not in the configured model: {}",
                result.unused.len(),
                result.unused.join(", ")
            ),
        ));
    }
    // Loading maps every parameter; keep the VAE encoder frozen whatever the file's flags were.
    model.vae_encoder = model.vae_encoder.freeze();
    Ok((cfg, model))
}

/// Tensors that go into `model.safetensors`: all but a frozen CLIP tower's.
fn checkpointed() -> PathFilter {
    PathFilter::new().with_predicate(|path, _| !from_clip_file(path))
}

/// Whether a tensor belongs to a CLIP text tower, whose weights come from the file the
/// configuration names.
fn from_clip_file(path: &str) -> bool {
    path.starts_with("text.Clip.")
}
