//! The command line's integration tests: each module runs the `pdnav` binary as a user would,
//! but `fuzz`, which calls the readers behind it directly.

mod demo;
mod ekf;
mod fuzz;
mod input_checks;
mod inspect;
mod metrics;
mod model;
mod nothing_lost;
mod track;

/// Synthetic OxIOD and EuRoC fixtures laid out under the data sets' names (pdnav-data's).
#[path = "../../../pdnav-data/tests/pdnav_data/fixture_layout/mod.rs"]
mod fixture_layout;

/// The real EuRoC ground truth, perturbed (pdnav-core's metrics support).
#[path = "../../../pdnav-core/tests/pdnav_core/metrics_support/euroc_perturbed.rs"]
mod euroc_perturbed;
