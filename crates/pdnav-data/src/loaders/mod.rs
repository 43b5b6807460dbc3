//! Dataset loaders: each turns one sequence on disk into a [`Recording`].
//!
//! [`load`] detects the format (or takes it from the caller) and dispatches. Shared steps live in
//! helper modules: reading numeric tables with line numbers (`table`), repairing flagged samples
//! (`repair`), bringing a stream to 100 Hz (`rate`), the IMU-to-ground-truth calibration
//! (`imu_to_body`), motion-capture glitch detection (`glitch`), bridging motion-capture dropouts
//! with the IMU (`dropout`), the ASL `mav0/` layout of EuRoC and TUM-VI (`asl`), the folders and
//! zips of phone apps with their separately clocked sensors (`app_export`) and reading
//! split-list files (`lists`). Each module uses only the ones below it: the dataset loaders use
//! the shared steps, [`split`] uses the loaders that have split lists, and this module
//! dispatches.

pub mod advio;
pub mod detect;
pub mod device_attitude;
pub mod euroc;
pub mod oxiod;
pub mod phone;
pub mod phyphox;
pub mod ridi;
pub mod ronin;
pub mod sensor_logger;
pub mod split;
pub mod tlio;
pub mod tumvi;

pub(crate) mod app_export;
pub(crate) mod asl;
pub(crate) mod coremotion;
pub(crate) mod dropout;
pub(crate) mod glitch;
pub(crate) mod heading;
pub(crate) mod imu_to_body;
pub(crate) mod levelling;
pub(crate) mod lists;
pub(crate) mod named_table;
pub(crate) mod rate;
pub(crate) mod repair;
pub(crate) mod synced;
pub(crate) mod table;

mod options;

use std::path::Path;

pub use detect::{detect, Format};
pub use options::LoadOptions;
pub use rate::{PLAUSIBLE_RATE_HZ, RATE_TOLERANCE};
pub use table::{parse_field, MAX_ABS_VALUE};

use crate::recording::Recording;
use crate::Result;

/// Loads the recording at `path`, in `format` or the detected one.
pub fn load(path: &Path, format: Option<Format>, options: &LoadOptions) -> Result<Recording> {
    let format = match format {
        Some(f) => f,
        None => detect(path)?,
    };
    match format {
        Format::Oxiod => oxiod::load(path, options),
        Format::Euroc => euroc::load(path, options),
        Format::Ridi => ridi::load(path, options),
        Format::Ronin => ronin::load(path, options),
        Format::Tlio => tlio::load(path, options),
        Format::Tumvi => tumvi::load(path, options),
        Format::Advio => advio::load(path, options),
        Format::Phone => phone::load(path, options),
        Format::SensorLogger => sensor_logger::load(path, options),
        Format::Phyphox => phyphox::load(path, options),
    }
}
