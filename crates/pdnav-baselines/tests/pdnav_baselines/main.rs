//! The integration tests of pdnav-baselines, one module per concern, in one binary so that
//! burn is linked once. Tests that draw weights hold [`support::seeded`], which seeds burn's
//! process-global RNG and keeps the other such tests out meanwhile, so every run is the same.

mod checkpoint;
mod config;
mod flops;
mod losses;
mod params;
mod shapes;
mod support;
mod targets;
mod training;
mod weights_digest;
