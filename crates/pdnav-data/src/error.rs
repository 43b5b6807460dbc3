//! One error type for pdnav-data, so that every failure names the file (and line, where there is
//! one) at fault. Numerical failures from pdnav-core are wrapped together with the file whose data
//! caused them.

use std::path::{Path, PathBuf};

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A malformed line in an input file (1-based line number).
    #[error("{}:{line}: {msg}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        msg: String,
    },
    /// An I/O failure on a named file.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A problem with an input file or folder as a whole (missing partner file, too short, a gap
    /// too long to repair, a calibration that cannot be estimated, ...).
    #[error("{}: {msg}", path.display())]
    File { path: PathBuf, msg: String },
    /// A pdnav-core computation that failed on the data of a named file.
    #[error("{}: {error}", path.display())]
    Core {
        path: PathBuf,
        error: pdnav_core::Error,
    },
    /// A pdnav-core failure with no file behind it (values built in memory).
    #[error(transparent)]
    CoreValue(#[from] pdnav_core::Error),
    /// A format that cannot be read (yet), or an option the format does not support.
    #[error("{0}")]
    Unsupported(String),
    /// Inconsistent values built in memory (lengths, rates, non-finite samples).
    #[error("{0}")]
    Invalid(String),
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn file(path: &Path, msg: impl Into<String>) -> Self {
        Error::File {
            path: path.to_path_buf(),
            msg: msg.into(),
        }
    }

    pub fn parse(path: &Path, line: usize, msg: impl Into<String>) -> Self {
        Error::Parse {
            path: path.to_path_buf(),
            line,
            msg: msg.into(),
        }
    }

    pub fn invalid(msg: impl Into<String>) -> Self {
        Error::Invalid(msg.into())
    }

    /// Names `path` in an error that does not name a file yet.
    pub fn with_file(self, path: &Path) -> Self {
        match self {
            Error::CoreValue(error) => Error::Core {
                path: path.to_path_buf(),
                error,
            },
            Error::Invalid(msg) => Error::file(path, msg),
            other => other,
        }
    }
}

/// Attaches the file whose data a computation ran on (errors that already name one keep it).
pub trait InFile<T> {
    fn in_file(self, path: &Path) -> Result<T>;
}

impl<T> InFile<T> for pdnav_core::Result<T> {
    fn in_file(self, path: &Path) -> Result<T> {
        self.map_err(|error| Error::Core {
            path: path.to_path_buf(),
            error,
        })
    }
}

impl<T> InFile<T> for Result<T> {
    fn in_file(self, path: &Path) -> Result<T> {
        self.map_err(|e| e.with_file(path))
    }
}
