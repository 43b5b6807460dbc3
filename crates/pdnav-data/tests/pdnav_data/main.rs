//! pdnav-data's integration tests, in one test binary (one link instead of one per file).
//! Fixtures stay in `tests/fixtures/` and are found through `CARGO_MANIFEST_DIR`.

mod advio_loader;
mod advio_real;
mod attitude_real;
mod euroc_fixture;
mod euroc_real;
mod fixture_layout;
mod input_mistakes;
mod oxiod_fixture;
mod oxiod_real;
mod phone_apps;
mod phone_loader;
mod prompt_text;
mod real_data;
mod recording_invariants;
mod ridi_loader;
mod ronin_loader;
mod simulator_consistency;
mod simulator_dataset;
mod simulator_statistics;
mod synthetic_walk;
mod tlio_loader;
mod tumvi_loader;
mod tumvi_real;
mod windows_pipeline;
mod windows_real;
mod windows_standardization;
