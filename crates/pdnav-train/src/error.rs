//! One error type for training, inference and evaluation: every failure names the file, the
//! configuration key or the checkpoint at fault. Errors of the lower crates are wrapped as they are.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A numerical failure (pdnav-core).
    #[error(transparent)]
    Core(#[from] pdnav_core::Error),
    /// A model failure (pdnav-model).
    #[error(transparent)]
    Model(#[from] pdnav_model::Error),
    /// A data loading failure (pdnav-data).
    #[error(transparent)]
    Data(#[from] pdnav_data::Error),
    /// A configuration file that does not parse or names an unknown key.
    #[error("{}: {msg}", path.display())]
    Config { path: PathBuf, msg: String },
    /// A checkpoint that is missing, corrupt or does not fit the model.
    #[error("checkpoint {}: {msg}", path.display())]
    Checkpoint { path: PathBuf, msg: String },
    /// An I/O failure on a named file (the OS error printed, not chained).
    #[error("{}: {cause}", path.display())]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    /// The caller's cancellation flag stopped the run after saving a checkpoint.
    #[error("interrupted at step {step}; the checkpoint in {} holds it: continue with --resume", run.display())]
    Interrupted { step: usize, run: PathBuf },
    /// Invalid settings or inputs built in memory.
    #[error("{0}")]
    Invalid(String),
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn invalid(msg: impl Into<String>) -> Self {
        Error::Invalid(msg.into())
    }

    pub fn config(path: &Path, msg: impl Into<String>) -> Self {
        Error::Config {
            path: path.to_path_buf(),
            msg: msg.into(),
        }
    }

    pub fn checkpoint(path: &Path, msg: impl Into<String>) -> Self {
        Error::Checkpoint {
            path: path.to_path_buf(),
            msg: msg.into(),
        }
    }

    /// An I/O error mapper naming `path`.
    pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
        move |cause| Error::Io {
            path: path.to_path_buf(),
            cause,
        }
    }
}
