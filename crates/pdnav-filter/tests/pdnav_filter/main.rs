//! pdnav-filter's integration tests, in one test binary (one link instead of one per file).

mod closed_form;
mod errors;
mod gating;
mod initialisation;
mod oxiod_real;
mod support;
