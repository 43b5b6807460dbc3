//! pdnav-core's integration tests, in one test binary (one link instead of one per file).
//! Fixtures stay in `tests/fixtures/` and are found through `CARGO_MANIFEST_DIR`.

mod geometry_golden;
mod geometry_real_data;
mod io_input_files;
mod metrics_align;
mod metrics_evo;
mod metrics_protocols;
mod metrics_support;
mod metrics_tum;
mod signal_golden;
