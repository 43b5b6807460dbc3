//! pdnav-core: the numerical ground every other pdnav crate stands on.
//!
//! Data flows one way through these modules: [`io`] reads trajectories, [`signal`] turns 100 Hz
//! series into the paper's spectra and back, [`geometry`] handles frames, quaternions, integration
//! and alignment, and [`metrics`] scores an estimated [`trajectory::Trajectory`] against ground truth.

pub mod error;
pub mod geometry;
pub mod io;
pub mod metrics;
pub mod names;
pub mod random;
pub mod signal;
pub mod trajectory;

pub use error::{Error, Result};
