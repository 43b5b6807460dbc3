//! A model directory: `model.safetensors` (the weights, under their module paths) and
//! `config.json` (the [`PdConfig`] that rebuilds the network), each written atomically.
//!
//! A frozen CLIP text tower is not copied into the checkpoint: the configuration names the
//! weights file it came from, and loading reads it from there again.

use std::fs;
use std::path::{Path, PathBuf};

use burn::prelude::*;
use burn::store::{ApplyError, ModuleSnapshot, PathFilter, SafetensorsStore};
use pdnav_core::{Error, Result};

use super::config::PdConfig;
use super::model::PedestrianDiffusion;

/// File of the weights inside a model directory.
pub const WEIGHTS_FILE: &str = "model.safetensors";
/// File of the configuration inside a model directory.
pub const CONFIG_FILE: &str = "config.json";

/// Writes `dir/model.safetensors` and `dir/config.json` (creating `dir`); each file is written
/// to a temporary sibling and renamed into place, so an interrupted save leaves the previous
/// checkpoint intact.
pub fn save_pd(dir: &Path, model: &PedestrianDiffusion, cfg: &PdConfig) -> Result<()> {
    cfg.validate()?;
    let vae = model.vae_encoder.config();
    if vae != cfg.vae {
        return Err(Error::invalid(format!(
            "save_pd: the model's VAE encoder ({vae:?}) is not the configuration's ({:?})",
            cfg.vae
        )));
    }
    fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let weights = dir.join(WEIGHTS_FILE);
    let mut store = SafetensorsStore::from_file(&weights)
        .filter(checkpointed())
        .overwrite(true);
    model.save_into(&mut store).map_err(|e| Error::File {
        path: weights.clone(),
        msg: format!("writing the weights: {e}"),
    })?;
    let json = serde_json::to_string_pretty(cfg)
        .map_err(|e| Error::invalid(format!("serialising the model config: {e}")))?;
    write_atomically(&dir.join(CONFIG_FILE), json.as_bytes())
}

/// Reads a model directory written by [`save_pd`] onto `device`.
///
/// Errors name the file and what is wrong: a missing directory or file, a config that does not
/// parse (serde names the field, line and column; unknown fields are rejected, so a typo is
/// caught), a tensor missing from the weights or one whose shape differs (both shapes given),
/// and tensors in the file that the configured model does not have.
pub fn load_pd(dir: &Path, device: &Device) -> Result<(PdConfig, PedestrianDiffusion)> {
    if !dir.is_dir() {
        return Err(Error::File {
            path: dir.to_path_buf(),
            msg: "no such model directory".into(),
        });
    }
    let config_path = dir.join(CONFIG_FILE);
    let text = read_existing(&config_path)?;
    let cfg: PdConfig = serde_json::from_str(&text).map_err(|e| Error::Parse {
        path: config_path.clone(),
        line: e.line(),
        msg: format!("invalid model config: {e}"),
    })?;
    cfg.validate().map_err(|e| Error::File {
        path: config_path.clone(),
        msg: e.to_string(),
    })?;
    let weights = dir.join(WEIGHTS_FILE);
    if !weights.is_file() {
        return Err(Error::File {
            path: weights,
            msg: "missing weights file".into(),
        });
    }
    let mut model = PedestrianDiffusion::new(&cfg, device)?;
    let mut store = SafetensorsStore::from_file(&weights)
        .filter(checkpointed())
        .allow_partial(true)
        .validate(false);
    let result = model.load_from(&mut store).map_err(|e| Error::File {
        path: weights.clone(),
        msg: format!("unreadable weights: {e}"),
    })?;
    let fail = |msg: String| {
        Err(Error::File {
            path: weights.clone(),
            msg,
        })
    };
    if let Some(e) = result.errors.first() {
        return fail(match e {
            ApplyError::ShapeMismatch {
                path,
                expected,
                found,
            } => format!(
                "tensor '{path}' has shape {:?} in the file, the configured model expects {:?} \
                 ({} errors in all)",
                found.as_slice(),
                expected.as_slice(),
                result.errors.len()
            ),
            other => format!("{other} ({} errors in all)", result.errors.len()),
        });
    }
    let names: Vec<&str> = result
        .missing
        .iter()
        .map(|(p, _)| p.as_str())
        .filter(|p| !from_clip_file(p))
        .collect();
    if !names.is_empty() {
        return fail(format!(
            "{} tensor(s) of the configured model are missing: {}",
            names.len(),
            names.join(", ")
        ));
    }
    if !result.unused.is_empty() {
        return fail(format!(
            "{} tensor(s) in the file are not in the configured model: {}",
            result.unused.len(),
            result.unused.join(", ")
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

fn read_existing(path: &Path) -> Result<String> {
    if !path.is_file() {
        return Err(Error::File {
            path: path.to_path_buf(),
            msg: "missing file".into(),
        });
    }
    fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `bytes` to a sibling temporary file, then renames it over `path`.
fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut tmp = PathBuf::from(path);
    tmp.set_file_name(format!(
        ".{}.{}.tmp",
        path.file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default(),
        std::process::id()
    ));
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |source| Error::Io { path: p, source }
    };
    fs::write(&tmp, bytes).map_err(io(&tmp))?;
    fs::rename(&tmp, path).map_err(io(path))
}
