//! The model crate's error type: every failure names the tensor, file or setting at fault.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A tensor whose shape is not the one an operation needs. `expected` is written as the
    /// operation states it, `_` standing for any size (`(_, 6, 16, 8, 2)`), or as the shape of
    /// the tensor it must match.
    #[error("{tensor}: expected shape {expected}, got {actual:?}")]
    ShapeMismatch {
        tensor: String,
        expected: String,
        actual: Vec<usize>,
    },
    /// A tensor of a weights file whose shape differs from the model's; `others` counts the
    /// further tensors of the file that differ too.
    #[error(
        "{}: tensor `{tensor}` has shape {actual:?} in the file, the model expects {expected:?}{}",
        path.display(),
        and_others(*others)
    )]
    WeightShapeMismatch {
        path: PathBuf,
        tensor: String,
        expected: Vec<usize>,
        actual: Vec<usize>,
        others: usize,
    },
    /// Tensors the model needs that its weights file does not have; `context` says what the
    /// model expected of them (a shape, a kind of checkpoint).
    #[error("{}: {} ({context})", path.display(), missing(tensors))]
    MissingTensor {
        path: PathBuf,
        tensors: Vec<String>,
        context: String,
    },
    /// A weights, checkpoint or configuration file that cannot be used: not safetensors, an
    /// unsupported dtype, tensors the model does not have, settings that do not fit, a missing
    /// file of a model directory.
    #[error("{}: {problem}", path.display())]
    BadFile { path: PathBuf, problem: String },
    /// Weights whose SHA-256 is not the one saved beside them: changed or damaged since.
    #[error(
        "{}: the weights do not match their digest in {}: expected SHA-256 {expected}, found \
         {found}. The file was changed or damaged after it was saved: restore it (from its copy, \
         git or the training run); if these weights are meant, write the new digest with \
         `sha256sum model.safetensors > model.safetensors.sha256` in its folder",
        path.display(),
        digest_file.display()
    )]
    WeightsDigest {
        path: PathBuf,
        digest_file: PathBuf,
        expected: String,
        found: String,
    },
    /// Weights that are not all finite (a training that diverged, or damage written over with
    /// a new digest): they would give no trajectory, only non-finite windows.
    #[error(
        "{}: tensor `{tensor}` holds {value} at element {index} ({count} non-finite weight(s) in \
         the file): these weights give no trajectory (saved from a training that diverged, or \
         damaged); use an earlier checkpoint of the run, or train again with a lower learning \
         rate",
        path.display()
    )]
    NonFiniteWeights {
        path: PathBuf,
        tensor: String,
        index: usize,
        value: f64,
        count: usize,
    },
    /// A model configuration file that does not parse (serde's message names the field, line
    /// and column).
    #[error("{}:{line}: invalid model config: {cause}", path.display())]
    ConfigSyntax {
        path: PathBuf,
        line: usize,
        cause: serde_json::Error,
    },
    /// An I/O failure on a named file. The OS error is printed, not chained as a source, so
    /// that a printed chain names it once.
    #[error("{}: {cause}", path.display())]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    /// Settings that are out of range or do not fit together, naming the setting.
    #[error("{0}")]
    InvalidConfig(String),
    /// Arguments an operation cannot take: a step count out of range, prompts that do not
    /// match the batch, a finished sampler run, ...
    #[error("{0}")]
    InvalidInput(String),
    /// Tensor values that cannot be read back to the host as f32.
    #[error("{what}: cannot read the values back: {cause}")]
    ReadBack { what: String, cause: String },
    /// A failure of the core crate (its files and arguments).
    #[error(transparent)]
    Core(#[from] pdnav_core::Error),
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub(crate) fn invalid_config(msg: impl Into<String>) -> Self {
        Error::InvalidConfig(msg.into())
    }

    pub(crate) fn invalid_input(msg: impl Into<String>) -> Self {
        Error::InvalidInput(msg.into())
    }

    /// An I/O error mapper naming `path`.
    pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
        move |cause| Error::Io {
            path: path.to_path_buf(),
            cause,
        }
    }

    /// A whole-file problem of `path`.
    pub(crate) fn bad_file(path: &Path, problem: impl Into<String>) -> Self {
        Error::BadFile {
            path: path.to_path_buf(),
            problem: problem.into(),
        }
    }
}

/// `" (and 3 other tensors)"`, or nothing for 0.
fn and_others(others: usize) -> String {
    match others {
        0 => String::new(),
        1 => " (and 1 other tensor)".into(),
        n => format!(" (and {n} other tensors)"),
    }
}

/// "tensor `a` is missing", or "2 tensors are missing: `a`, `b`".
fn missing(tensors: &[String]) -> String {
    match tensors {
        [one] => format!("tensor `{one}` is missing"),
        many => {
            let mut text = format!("{} tensors are missing:", many.len());
            for (i, name) in many.iter().enumerate() {
                let sep = if i == 0 { " " } else { ", " };
                let _ = write!(text, "{sep}`{name}`");
            }
            text
        }
    }
}

/// `names` as an English list of alternatives: "a, b or c".
pub(crate) fn alternatives<S: AsRef<str>>(names: &[S]) -> String {
    match names {
        [] => String::new(),
        [one] => one.as_ref().to_string(),
        [init @ .., last] => {
            let init: Vec<&str> = init.iter().map(AsRef::as_ref).collect();
            format!("{} or {}", init.join(", "), last.as_ref())
        }
    }
}
