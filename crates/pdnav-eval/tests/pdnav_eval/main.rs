//! pdnav-eval's integration tests: one binary, one module per concern.

mod arkit;
mod baseline;
mod ekf;
mod errors;
mod protocols;
mod stitching;
mod streaming;
mod toy_estimator;
