//! One error type for inference and evaluation: errors of the lower crates are wrapped as they
//! are, so each still names its file, line or tensor.

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Core(#[from] pdnav_core::Error),
    #[error(transparent)]
    Data(#[from] pdnav_data::Error),
    #[error(transparent)]
    Model(#[from] pdnav_model::Error),
    #[error(transparent)]
    Filter(#[from] pdnav_filter::Error),
    /// Invalid settings or inputs built in memory.
    #[error("{0}")]
    Invalid(String),
    /// The caller's cancellation flag was raised.
    #[error("interrupted")]
    Interrupted,
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub fn invalid(msg: impl Into<String>) -> Self {
        Error::Invalid(msg.into())
    }
}
