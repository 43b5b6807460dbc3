//! The command line's integration tests: each module runs the `pdnav` binary as a user would.

mod demo;
mod ekf;
mod input_checks;
mod inspect;
mod metrics;
mod model;
mod track;

/// Synthetic OxIOD and EuRoC fixtures laid out under the data sets' names (pdnav-data's).
#[path = "../../../pdnav-data/tests/pdnav_data/fixture_layout/mod.rs"]
mod fixture_layout;

/// The real EuRoC ground truth, perturbed (pdnav-core's metrics support).
#[path = "../../../pdnav-core/tests/pdnav_core/metrics_support/euroc_perturbed.rs"]
mod euroc_perturbed;
