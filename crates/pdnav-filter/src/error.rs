//! One error type for the filter, so that bad input names the sample, window or setting at fault
//! instead of panicking deep inside a matrix operation.

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An inconsistent setting of [`EkfConfig`](crate::EkfConfig), or a measurement source whose
    /// window and rate do not fit the clone cadence.
    #[error("filter config: {0}")]
    Config(String),
    /// A bad IMU sample (non-finite, out of order) or a stream too short or too sparse.
    #[error("IMU sample {index}: {msg}")]
    Imu { index: usize, msg: String },
    /// A bad initial state or reference trajectory.
    #[error("initialisation: {0}")]
    Init(String),
    /// A measurement the filter cannot use: a non-finite displacement, or a covariance that is not
    /// symmetric positive definite.
    #[error("measurement of window [{t_i}, {t_j}] s: {msg}")]
    Measurement { t_i: f64, t_j: f64, msg: String },
    /// A failure inside a [`MeasurementSource`](crate::MeasurementSource) (a network that could
    /// not run). The cause is printed, not chained, so that a printed chain names it once.
    #[error("measurement source: {0}")]
    Source(String),
    /// A numerical breakdown of the filter itself (an innovation covariance that lost positive
    /// definiteness).
    #[error("filter at t = {t} s: {msg}")]
    Numerical { t: f64, msg: String },
}

pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    pub(crate) fn config(msg: impl Into<String>) -> Self {
        Error::Config(msg.into())
    }

    /// For [`MeasurementSource`](crate::MeasurementSource) implementations: wraps any error of
    /// theirs (a network, a file) with its message.
    pub fn measurement_source(cause: impl std::fmt::Display) -> Self {
        Error::Source(cause.to_string())
    }

    pub(crate) fn imu(index: usize, msg: impl Into<String>) -> Self {
        Error::Imu {
            index,
            msg: msg.into(),
        }
    }

    pub(crate) fn init(msg: impl Into<String>) -> Self {
        Error::Init(msg.into())
    }
}
