//! pdnav-data: every source of IMU recordings, brought into one [`recording::Recording`] type in a
//! gravity-aligned world frame at 100 Hz, plus the pedestrian simulator, windows and prompts.
//!
//! [`loaders::load`] reads a dataset sequence (format detected by [`loaders::detect()`]);
//! [`labels`] says how the velocity and angular-velocity labels are made from ground truth, the
//! same way for every source; [`rest`] finds the samples at rest from the IMU; [`attitude`] is
//! pdnav's own attitude filter (the `device` orientation where a source records none, and the
//! simulator's phone fusion); [`summary`] is what `pdnav inspect` reports.

pub mod attitude;
pub mod error;
pub mod labels;
pub mod loaders;
pub mod prompt;
pub mod recording;
pub mod rest;
pub mod simulator;
pub mod sources;
pub mod summary;
pub mod windows;

pub use error::{Error, Result};
pub use loaders::{detect, load, Format, LoadOptions};
pub use recording::{
    Calibration, CalibrationFit, CalibrationMethod, GroundTruth, Labels, Metadata,
    OrientationSource, Provenance, Recording, Repair, RepairKind, RECORDING_RATE_HZ,
};
pub use summary::{CalibrationSummary, RecordingSummary};
