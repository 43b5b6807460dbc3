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
    /// An I/O failure on a named file. The OS error is printed, not chained as a source, so
    /// that a printed chain names it once.
    #[error("{}: {cause}", path.display())]
    Io {
        path: PathBuf,
        cause: std::io::Error,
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
    CoreValue(pdnav_core::Error),
    /// A format that cannot be read (yet), or an option the format does not support.
    #[error("{0}")]
    Unsupported(String),
    /// Inconsistent values built in memory (lengths, rates, non-finite samples).
    #[error("{0}")]
    Invalid(String),
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An I/O error mapper naming `path`.
    pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
        move |cause| Error::Io {
            path: path.to_path_buf(),
            cause,
        }
    }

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

/// pdnav-core's file errors (from its JSON, TUM and atomic-write helpers) become this crate's
/// variants of the same name and text; its other errors are kept as [`Error::CoreValue`].
impl From<pdnav_core::Error> for Error {
    fn from(error: pdnav_core::Error) -> Self {
        match error {
            pdnav_core::Error::Io { path, cause } => Error::Io { path, cause },
            pdnav_core::Error::Parse { path, line, msg } => Error::Parse { path, line, msg },
            pdnav_core::Error::File { path, msg } => Error::File { path, msg },
            other => Error::CoreValue(other),
        }
    }
}

/// Attaches the file whose data a computation ran on (errors that already name one keep it).
pub trait InFile<T> {
    fn in_file(self, path: &Path) -> Result<T>;
}

impl<T> InFile<T> for pdnav_core::Result<T> {
    fn in_file(self, path: &Path) -> Result<T> {
        self.map_err(|error| Error::from(error).with_file(path))
    }
}

impl<T> InFile<T> for Result<T> {
    fn in_file(self, path: &Path) -> Result<T> {
        self.map_err(|e| e.with_file(path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    #[test]
    fn io_errors_print_the_cause_once_and_chain_nothing() {
        let cause = || std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let e = Error::io(Path::new("x.csv"))(cause());
        assert_eq!(e.to_string(), "x.csv: gone");
        assert!(e.source().is_none());
        // pdnav-core's file errors become this crate's variants, with the same text.
        let e = Error::from(pdnav_core::Error::io(Path::new("y.json"))(cause()));
        assert!(matches!(&e, Error::Io { path, .. } if path == Path::new("y.json")));
        assert_eq!(e.to_string(), "y.json: gone");
        assert!(e.source().is_none());
        let e = Error::from(pdnav_core::Error::invalid("bad")).with_file(Path::new("z"));
        assert_eq!(e.to_string(), "z: bad");
    }
}
