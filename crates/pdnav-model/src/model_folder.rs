//! The model folder: what a trained model is saved as, and how a training run folder
//! resolves to one. Training writes it, inference reads it; both use this module only.
//!
//! ```text
//! MODEL/
//!   config.json               the model's configuration, tagged with its kind ({"kind": "pd", …})
//!   model.safetensors         the weights, under their module paths
//!   model.safetensors.sha256  the weights' SHA-256, in `sha256sum`'s format
//!   training.json             what inference needs to know of the training data (TrainingInfo)
//!
//! RUN/checkpoints/best/   a model folder (+ best.json)
//! RUN/checkpoints/last/   a model folder (+ the training state; ema/ holds the EMA weights)
//! ```
//!
//! Damaged weights load without complaint and give wrong trajectories, so every folder carries
//! their digest: [`write_config`], which each saver calls after writing the weights, writes it,
//! and [`read_config`], which each loader calls first, checks it (a folder without one, saved
//! before digests existed, loads with a warning on stderr). [`read_config`] also refuses weights
//! that are not all finite ([`check_finite_weights`]), naming the tensor, since they would
//! surface only as a non-finite trajectory.

use std::path::{Path, PathBuf};

use pdnav_core::io::atomic::{recover_dir, write_files};
use pdnav_core::io::json::{read_json, to_json_text, write_json};
use pdnav_data::prompt::PromptTemplate;
use pdnav_data::windows::WindowFrame;
use pdnav_data::OrientationSource;
use serde::de::{
    DeserializeOwned, DeserializeSeed, IgnoredAny, IntoDeserializer, MapAccess, Visitor,
};
use serde::{Deserialize, Deserializer, Serialize};
use sha2::{Digest, Sha256};

use crate::{Error, Result};

/// The model's configuration, tagged with its kind.
pub const CONFIG_FILE: &str = "config.json";
/// The weights.
pub const MODEL_FILE: &str = "model.safetensors";
/// The SHA-256 of the weights, as `sha256sum model.safetensors` writes it (so that
/// `sha256sum -c` checks it too).
pub const DIGEST_FILE: &str = "model.safetensors.sha256";
/// What inference needs to know of the training data.
pub const TRAINING_INFO_FILE: &str = "training.json";
/// The folder of a run's checkpoints, and its two model folders.
pub const CHECKPOINTS_DIR: &str = "checkpoints";
pub const BEST: &str = "best";
pub const LAST: &str = "last";
/// The key of `config.json` that names the estimator kind.
pub const KIND_KEY: &str = "kind";

/// Which model a model folder holds: `config.json`'s `kind` (PD folders written before the key
/// existed have none).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    strum::EnumString,
    strum::IntoStaticStr,
    strum::VariantNames,
)]
#[serde(rename_all = "kebab-case")]
#[strum(serialize_all = "kebab-case")]
pub enum ModelKind {
    /// PedestrianDiffusion, or its deterministic-regression ablation (the same network).
    Pd,
    /// A pre-trained spectral VAE (PD's encoder starts from it; not an estimator).
    Vae,
    /// A baseline network of pdnav-baselines (IoNet, RoNIN, TLIO, LLIO).
    Baseline,
}

impl ModelKind {
    pub fn name(self) -> &'static str {
        self.into()
    }
}

/// What inference needs to know of the training data: its prompts (for the "unknown" condition,
/// the average over the training profiles), the prompt template, the orientation source the
/// IMU was rotated with and the frame of the windows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingInfo {
    pub datasets: Vec<String>,
    /// The orientation source of every training source, when they all share one.
    pub orientation: Option<OrientationSource>,
    pub prompt_template: PromptTemplate,
    /// The distinct profile sentences of the training recordings.
    pub training_prompts: Vec<String>,
    /// The frame of the windows.
    pub frame: WindowFrame,
}

impl TrainingInfo {
    /// Reads `training.json` from a model folder; `None` if the folder has none, with a warning
    /// on stderr saying what inference then assumes (a folder saved before pdnav wrote the file
    /// runs, but a model trained in the heading frame would give wrong trajectories).
    pub fn read(dir: &Path) -> Result<Option<TrainingInfo>> {
        let path = dir.join(TRAINING_INFO_FILE);
        if !path.exists() {
            eprintln!(
                "warning: {}: missing (a folder saved before pdnav wrote it?), so the model runs \
                 as one trained on world-frame windows, its training prompts and orientation \
                 source unknown; a model trained in the heading frame (as the committed ones \
                 are) then gives wrong trajectories: copy {TRAINING_INFO_FILE} from the \
                 checkpoint of the run that trained it",
                path.display()
            );
            return Ok(None);
        }
        Ok(Some(read_json(&path)?))
    }

    pub fn write(&self, dir: &Path) -> Result<()> {
        Ok(write_json(&dir.join(TRAINING_INFO_FILE), self)?)
    }
}

/// The kind named by `dir/config.json`.
pub fn model_kind(dir: &Path) -> Result<ModelKind> {
    let path = config_path(dir)?;
    kind_of(&path, &read_json(&path)?)
}

/// The kind named by `config`, the JSON of `path`.
fn kind_of(path: &Path, config: &serde_json::Value) -> Result<ModelKind> {
    let Some(kind) = config.get(KIND_KEY) else {
        return Ok(ModelKind::Pd);
    };
    let name = kind.as_str().unwrap_or_default();
    name.parse().map_err(|_| {
        Error::bad_file(
            path,
            format!(
                "unknown model kind {kind} (known: {})",
                <ModelKind as strum::VariantNames>::VARIANTS.join(", ")
            ),
        )
    })
}

/// `dir/config.json`, which must exist.
fn config_path(dir: &Path) -> Result<PathBuf> {
    let path = dir.join(CONFIG_FILE);
    if !path.is_file() {
        return Err(Error::bad_file(
            &path,
            "missing model configuration (not a model folder?)",
        ));
    }
    Ok(path)
}

/// `config` as the JSON object of `config.json`, with its kind first.
pub fn tagged_config<T: Serialize>(kind: ModelKind, config: &T) -> Result<serde_json::Value> {
    let mut object = serde_json::Map::new();
    object.insert(KIND_KEY.into(), kind.name().into());
    match serde_json::to_value(config) {
        Ok(serde_json::Value::Object(fields)) => object.extend(fields),
        Ok(other) => {
            return Err(Error::invalid_config(format!(
                "a model configuration must serialise to a JSON object, not {other}"
            )))
        }
        Err(e) => {
            return Err(Error::invalid_config(format!(
                "serialising the model config: {e}"
            )))
        }
    }
    Ok(serde_json::Value::Object(object))
}

/// Writes `config` to `dir/config.json`, tagged with `kind`, and the digest of the weights
/// already written to `dir` to `dir/model.safetensors.sha256`; neither file is renamed into
/// place before both are written.
pub fn write_config<T: Serialize>(dir: &Path, kind: ModelKind, config: &T) -> Result<()> {
    let config_path = dir.join(CONFIG_FILE);
    let config_text = to_json_text(&tagged_config(kind, config)?)?;
    let digest_path = dir.join(DIGEST_FILE);
    let weights = dir.join(MODEL_FILE);
    let digest_line = if weights.is_file() {
        let bytes = std::fs::read(&weights).map_err(Error::io(&weights))?;
        format!("{}  {MODEL_FILE}\n", sha256_hex(&bytes))
    } else {
        String::new()
    };
    let mut files = vec![(config_path.as_path(), config_text.as_bytes())];
    if !digest_line.is_empty() {
        files.push((digest_path.as_path(), digest_line.as_bytes()));
    }
    Ok(write_files(&files)?)
}

/// Reads `dir/config.json` as the configuration of a `kind` model, its `kind` key skipped,
/// after checking the weights against their digest ([`verify_weights`]); unknown keys are the
/// configuration type's to refuse, and errors name the file's line.
pub fn read_config<T: DeserializeOwned>(dir: &Path, kind: ModelKind) -> Result<T> {
    let path = config_path(dir)?;
    // One read of the weights serves both checks.
    let weights = dir.join(MODEL_FILE);
    if weights.is_file() {
        let bytes = std::fs::read(&weights).map_err(Error::io(&weights))?;
        verify_digest(dir, &bytes)?;
        finite_weights(&weights, &bytes)?;
    }
    let text = std::fs::read_to_string(&path).map_err(Error::io(&path))?;
    let syntax = |cause: serde_json::Error| Error::ConfigSyntax {
        path: path.clone(),
        line: cause.line(),
        cause,
    };
    let found = kind_of(&path, &serde_json::from_str(&text).map_err(syntax)?)?;
    if found != kind {
        return Err(Error::bad_file(
            &path,
            format!("holds a '{}' model, not '{}'", found.name(), kind.name()),
        ));
    }
    let mut json = serde_json::Deserializer::from_str(&text);
    let config = T::deserialize(WithoutKey {
        inner: &mut json,
        key: KIND_KEY,
    })
    .map_err(syntax)?;
    json.end().map_err(syntax)?;
    Ok(config)
}

/// Checks `dir/model.safetensors` against `dir/model.safetensors.sha256`: a mismatch or an
/// unreadable digest file is an error saying what to do; a folder without a digest (saved before
/// pdnav wrote them) gets a warning on stderr, since its damage would go unnoticed. A folder
/// without weights is left to the loader to report.
pub fn verify_weights(dir: &Path) -> Result<()> {
    let weights = dir.join(MODEL_FILE);
    if !weights.is_file() {
        return Ok(());
    }
    let bytes = std::fs::read(&weights).map_err(Error::io(&weights))?;
    verify_digest(dir, &bytes)
}

/// [`verify_weights`] on the weights' `bytes`, already read.
fn verify_digest(dir: &Path, bytes: &[u8]) -> Result<()> {
    let weights = dir.join(MODEL_FILE);
    let digest_path = dir.join(DIGEST_FILE);
    if !digest_path.exists() {
        eprintln!(
            "warning: {}: no {DIGEST_FILE} beside it, so damaged weights would go unnoticed (a \
             folder saved before pdnav wrote digests?); if these weights are the right ones, add \
             it with `sha256sum {MODEL_FILE} > {DIGEST_FILE}` in {}",
            weights.display(),
            dir.display()
        );
        return Ok(());
    }
    let text = pdnav_core::io::text::read_text(&digest_path)?;
    let expected = text
        .split_whitespace()
        .next()
        .filter(|d| d.len() == 64 && d.bytes().all(|b| b.is_ascii_hexdigit()))
        .ok_or_else(|| {
            Error::bad_file(
                &digest_path,
                format!(
                    "does not start with a SHA-256 (64 hexadecimal digits); write it again with \
                     `sha256sum {MODEL_FILE} > {DIGEST_FILE}` if the weights are the right ones"
                ),
            )
        })?
        .to_ascii_lowercase();
    let found = sha256_hex(bytes);
    if found != expected {
        return Err(Error::WeightsDigest {
            path: weights,
            digest_file: digest_path,
            expected,
            found,
        });
    }
    Ok(())
}

/// Checks that every floating-point weight of `dir/model.safetensors` is finite; the error names
/// the first tensor (in name order) holding a NaN or an infinity, its element and how many there
/// are in all. A folder without weights, or weights that do not parse, are left to the loader to
/// report.
pub fn check_finite_weights(dir: &Path) -> Result<()> {
    let weights = dir.join(MODEL_FILE);
    if !weights.is_file() {
        return Ok(());
    }
    let bytes = std::fs::read(&weights).map_err(Error::io(&weights))?;
    finite_weights(&weights, &bytes)
}

/// [`check_finite_weights`] on the `bytes` of the file `weights`, already read.
fn finite_weights(weights: &Path, bytes: &[u8]) -> Result<()> {
    use burn::tensor::{bf16, f16};
    use safetensors::Dtype;

    let Ok(tensors) = safetensors::SafeTensors::deserialize(bytes) else {
        return Ok(());
    };
    let mut names = tensors.names();
    names.sort_unstable();
    let mut first: Option<(String, usize, f64)> = None;
    let mut count = 0;
    for name in names {
        let Ok(view) = tensors.tensor(name) else {
            continue;
        };
        let data = view.data();
        let values: Box<dyn Iterator<Item = f64>> = match view.dtype() {
            Dtype::F32 => Box::new(
                data.chunks_exact(4)
                    .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]).into()),
            ),
            Dtype::F64 => Box::new(
                data.chunks_exact(8)
                    .map(|b| f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])),
            ),
            Dtype::F16 => Box::new(
                data.chunks_exact(2)
                    .map(|b| f16::from_le_bytes([b[0], b[1]]).to_f64()),
            ),
            Dtype::BF16 => Box::new(
                data.chunks_exact(2)
                    .map(|b| bf16::from_le_bytes([b[0], b[1]]).to_f64()),
            ),
            _ => continue,
        };
        for (index, value) in values.enumerate() {
            if !value.is_finite() {
                count += 1;
                first.get_or_insert_with(|| (name.to_string(), index, value));
            }
        }
    }
    match first {
        None => Ok(()),
        Some((tensor, index, value)) => Err(Error::NonFiniteWeights {
            path: weights.to_path_buf(),
            tensor,
            index,
            value,
            count,
        }),
    }
}

/// The SHA-256 of `bytes`, in lower-case hexadecimal.
fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A JSON object read without one of its keys, so that the configuration type sees its own keys
/// only while serde_json still reports every error at its line.
struct WithoutKey<D> {
    inner: D,
    key: &'static str,
}

impl<'de, D: Deserializer<'de>> Deserializer<'de> for WithoutKey<D> {
    type Error = D::Error;

    fn deserialize_any<V: Visitor<'de>>(
        self,
        visitor: V,
    ) -> std::result::Result<V::Value, D::Error> {
        self.inner.deserialize_map(SkipKeyVisitor {
            visitor,
            key: self.key,
        })
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct enum identifier
        ignored_any
    }
}

struct SkipKeyVisitor<V> {
    visitor: V,
    key: &'static str,
}

impl<'de, V: Visitor<'de>> Visitor<'de> for SkipKeyVisitor<V> {
    type Value = V::Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        self.visitor.expecting(f)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> std::result::Result<V::Value, A::Error> {
        self.visitor.visit_map(SkipKeyMap { map, key: self.key })
    }
}

struct SkipKeyMap<A> {
    map: A,
    key: &'static str,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for SkipKeyMap<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> std::result::Result<Option<K::Value>, A::Error> {
        while let Some(key) = self.map.next_key::<String>()? {
            if key == self.key {
                self.map.next_value::<IgnoredAny>()?;
                continue;
            }
            return seed.deserialize(key.into_deserializer()).map(Some);
        }
        Ok(None)
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> std::result::Result<S::Value, A::Error> {
        self.map.next_value_seed(seed)
    }
}

/// The paths of a training run folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunFolder {
    pub root: PathBuf,
}

impl RunFolder {
    pub fn new(root: impl Into<PathBuf>) -> RunFolder {
        RunFolder { root: root.into() }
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
}

/// The model folder a user names: a saved model itself (holding `model.safetensors`), or a run
/// folder (its best checkpoint, else its last one).
pub fn resolve_model_dir(path: &Path) -> Result<PathBuf> {
    if path.join(MODEL_FILE).is_file() {
        return Ok(path.to_path_buf());
    }
    let run = RunFolder::new(path);
    for candidate in [run.best(), run.last()] {
        recover_dir(&candidate)?;
        if candidate.join(MODEL_FILE).is_file() {
            return Ok(candidate);
        }
    }
    let what = if path.is_dir() {
        "is a folder with"
    } else if path.exists() {
        "is not a folder: it has"
    } else {
        "does not exist: it has"
    };
    Err(Error::bad_file(
        path,
        format!(
            "{what} no {MODEL_FILE}, nor {CHECKPOINTS_DIR}/{BEST} or {CHECKPOINTS_DIR}/{LAST} \
             (give a model folder or a training run folder)"
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Toy {
        width: usize,
    }

    #[test]
    fn config_is_tagged_and_read_back_and_old_folders_are_pd() {
        let d = tempfile::tempdir().unwrap();
        write_config(d.path(), ModelKind::Pd, &Toy { width: 3 }).unwrap();
        let text = std::fs::read_to_string(d.path().join(CONFIG_FILE)).unwrap();
        assert!(text.contains("\"kind\": \"pd\""), "{text}");
        assert_eq!(model_kind(d.path()).unwrap(), ModelKind::Pd);
        let back: Toy = read_config(d.path(), ModelKind::Pd).unwrap();
        assert_eq!(back, Toy { width: 3 });

        std::fs::write(d.path().join(CONFIG_FILE), r#"{"width": 4}"#).unwrap();
        assert_eq!(model_kind(d.path()).unwrap(), ModelKind::Pd);

        std::fs::write(
            d.path().join(CONFIG_FILE),
            r#"{"kind": "ronin", "width": 4}"#,
        )
        .unwrap();
        let e = model_kind(d.path()).unwrap_err().to_string();
        assert!(
            e.contains("config.json") && e.contains("\"ronin\"") && e.contains("pd"),
            "{e}"
        );
    }

    #[test]
    fn training_info_refuses_unknown_and_missing_keys() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join(TRAINING_INFO_FILE);
        let good = r#"{"datasets": ["OxIOD"], "orientation": "device", "prompt_template": "paper",
            "training_prompts": [], "frame": "heading"}"#;
        std::fs::write(&path, good).unwrap();
        let info = TrainingInfo::read(d.path()).unwrap().unwrap();
        assert_eq!(info.frame, WindowFrame::Heading);
        let unknown = good.replace("\"frame\"", "\"frme\"");
        std::fs::write(&path, unknown).unwrap();
        let e = TrainingInfo::read(d.path()).unwrap_err().to_string();
        assert!(e.contains("training.json") && e.contains("frme"), "{e}");
        let missing = good.replace(", \"frame\": \"heading\"", "");
        std::fs::write(&path, missing).unwrap();
        let e = TrainingInfo::read(d.path()).unwrap_err().to_string();
        assert!(e.contains("frame"), "{e}");
    }

    #[test]
    fn run_folders_resolve_to_best_then_last() {
        let d = tempfile::tempdir().unwrap();
        let run = RunFolder::new(d.path());
        let e = resolve_model_dir(d.path()).unwrap_err().to_string();
        assert!(e.contains("no model.safetensors"), "{e}");
        std::fs::create_dir_all(run.last()).unwrap();
        std::fs::write(run.last().join(MODEL_FILE), b"w").unwrap();
        assert_eq!(resolve_model_dir(d.path()).unwrap(), run.last());
        std::fs::create_dir_all(run.best()).unwrap();
        std::fs::write(run.best().join(MODEL_FILE), b"w").unwrap();
        assert_eq!(resolve_model_dir(d.path()).unwrap(), run.best());
        assert_eq!(resolve_model_dir(&run.best()).unwrap(), run.best());
    }
}
