//! Sensor Logger (Kelvin Choi's app for iOS and Android) exports: the recording's folder, or the
//! zip the app exports, holding one CSV per sensor (`Accelerometer.csv`, `Gyroscope.csv`, ...),
//! each with its own clock, and `Metadata.csv`. Conventions are those of the app's documentation
//! (github.com/tszheichoi/awesome-sensor-logger: README, UNITS.md, COORDINATES.md,
//! CROSSPLATFORM.md, as of version 1.63):
//!
//! * Columns are named (`time,seconds_elapsed,z,y,x`) and read by name; `seconds_elapsed`
//!   (seconds since Start Recording, one clock for every sensor, negative for samples buffered
//!   before it) is the time.
//! * Axes: the phone's (x right, y up the screen, z out of it) on both platforms. Acceleration
//!   and gravity are m/s²; iOS reports them with the opposite sign to Android's unless
//!   "Standardise Units & Frames" was on (`Metadata.csv`'s `platform` and `standardisation` tell
//!   which): pdnav's specific force has the Android sign (+9.81 on the up axis at rest).
//! * `TotalAcceleration.csv` (Android only) holds the acceleration with gravity;
//!   `Accelerometer.csv` holds it *without* gravity, which `Gravity.csv` restores (the sum is what
//!   the docs advise on iOS); `AccelerometerUncalibrated.csv` is raw, in g on iOS unless
//!   standardised (the unit is told from its magnitude, about 1 or about 9.8). Used in that order.
//! * The gyroscope (`Gyroscope.csv`, else `GyroscopeUncalibrated.csv`) is rad/s, the same sign on
//!   both platforms.
//! * `Orientation.csv` is not used: its quaternion's direction is not documented and changed on
//!   iOS with the Standardise setting in version 1.51, and Android's default orientation follows
//!   the magnetometer, which indoor steel turns. The `device` orientation is pdnav's attitude
//!   filter (gravity-aligned, heading free), as for ADVIO and TUM-VI, its heading held by
//!   `Magnetometer.csv` (µT; else `MagnetometerUncalibrated.csv`) where the export has one and
//!   its field passes the filter's gates ([`super::device_attitude`]).
//!
//! A row repeating its predecessor exactly (the docs warn of such duplicates) is dropped and
//! reported; everything else wrong is an error naming the file and line. [`Details`] says what
//! the export lacked and what was done instead.

use std::path::Path;

use nalgebra::Vector3;

use super::app_export::{
    check_accel_norm, check_options, common_grid, header_fields, sequence_name, Csv, DeviceImu,
    Export, Series, ACCEL_NORM_RANGE,
};
use super::options::LoadOptions;
use crate::recording::{Metadata, Recording};
use crate::{Error, Result};

pub const TOTAL_ACCELERATION: &str = "TotalAcceleration.csv";
pub const ACCELEROMETER: &str = "Accelerometer.csv";
pub const GRAVITY: &str = "Gravity.csv";
pub const ACCELEROMETER_UNCALIBRATED: &str = "AccelerometerUncalibrated.csv";
pub const GYROSCOPE: &str = "Gyroscope.csv";
pub const GYROSCOPE_UNCALIBRATED: &str = "GyroscopeUncalibrated.csv";
pub const ORIENTATION: &str = "Orientation.csv";
/// The magnetometer (µT, calibrated), else the raw one (µT, the device's own field left in: the
/// attitude filter fits it out where the phone turned enough).
pub const MAGNETOMETER: &str = "Magnetometer.csv";
pub const MAGNETOMETER_UNCALIBRATED: &str = "MagnetometerUncalibrated.csv";
pub const METADATA: &str = "Metadata.csv";
/// The files an export is recognised by (any one, with Sensor Logger's header).
pub const IMU_FILES: [&str; 6] = [
    GYROSCOPE,
    GYROSCOPE_UNCALIBRATED,
    TOTAL_ACCELERATION,
    ACCELEROMETER,
    ACCELEROMETER_UNCALIBRATED,
    GRAVITY,
];
/// The g Sensor Logger converts with (m/s²; UNITS.md).
pub const APP_G_M_S2: f64 = 9.80665;
/// Mean |raw acceleration| read as g (not m/s²) in `AccelerometerUncalibrated.csv`.
pub const G_UNIT_RANGE: (f64, f64) = (0.5, 1.5);

const TIME: &str = "seconds_elapsed";
const AXES: [&str; 3] = ["x", "y", "z"];
const SLOW: &str = "set the sensor's sampling rate in Sensor Logger to 100 Hz or more";

/// The phone that recorded the export (`Metadata.csv`'s `platform`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Platform {
    Android,
    Ios,
}

/// Where the specific force came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Accelerometer {
    /// `TotalAcceleration.csv`.
    Total,
    /// `Accelerometer.csv` + `Gravity.csv`.
    UserPlusGravity,
    /// `AccelerometerUncalibrated.csv`, times this factor (1, or [`APP_G_M_S2`] for g units).
    Uncalibrated { scale: f64 },
}

/// What [`load_with`] found in the export.
#[derive(Debug, Clone, PartialEq)]
pub struct Details {
    pub platform: Option<Platform>,
    pub app_version: Option<String>,
    /// "Standardise Units & Frames" (`None`: not recorded, so off: it came in version 1.29).
    pub standardised: Option<bool>,
    /// Acceleration and gravity were negated to the Android sign (iOS, not standardised).
    pub ios_sign: bool,
    pub accelerometer: Accelerometer,
    /// The gyroscope file read.
    pub gyroscope: &'static str,
    /// Each sensor file read with its measured rate (Hz).
    pub rates: Vec<(String, f64)>,
    /// What the export lacked or held that pdnav does not use, and what was done instead.
    pub notes: Vec<String>,
}

/// Whether a CSV's first line is Sensor Logger's (`time,seconds_elapsed,...`).
pub fn is_header(first_line: &str) -> bool {
    let fields = header_fields(first_line);
    fields.len() > 2 && fields[0] == "time" && fields[1] == TIME
}

/// Whether `export` holds one of [`IMU_FILES`] with Sensor Logger's header.
pub(crate) fn is_export(export: &mut Export) -> Result<bool> {
    for name in IMU_FILES {
        if export.contains(name) && is_header(&export.first_line(name)?) {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Loads a Sensor Logger export (its folder or zip).
pub fn load(path: &Path, options: &LoadOptions) -> Result<Recording> {
    load_with(path, options).map(|(recording, _)| recording)
}

/// [`load`], returning what was found in the export as well.
pub fn load_with(path: &Path, options: &LoadOptions) -> Result<(Recording, Details)> {
    check_options(path, options, "Sensor Logger")?;
    let mut export = Export::open(path)?;
    if !is_export(&mut export)? {
        return Err(Error::file(
            path,
            format!(
                "holds no Sensor Logger sensor file (one of {} whose header starts \
                 time,seconds_elapsed)",
                IMU_FILES.join(", ")
            ),
        ));
    }
    let mut notes = Vec::new();
    let meta = AppMetadata::read(&mut export)?;
    let ios_sign = ios_sign(&export, &meta, &mut notes)?;
    let gyroscope = if export.contains(GYROSCOPE) {
        GYROSCOPE
    } else if export.contains(GYROSCOPE_UNCALIBRATED) {
        notes.push(format!(
            "no {GYROSCOPE}: {GYROSCOPE_UNCALIBRATED} read (its bias is left in; the attitude \
             filter learns it at rest)"
        ));
        GYROSCOPE_UNCALIBRATED
    } else {
        return Err(Error::file(
            path,
            format!(
                "no {GYROSCOPE} (nor {GYROSCOPE_UNCALIBRATED}): enable the Gyroscope in Sensor \
                 Logger and record again"
            ),
        ));
    };
    let (source, parts) = accelerometer_files(&export)?;
    let mut repairs = Vec::new();
    let mut series = Vec::new();
    for name in parts.iter().copied().chain([gyroscope]) {
        series.push(read_sensor(&mut export, name, &mut repairs)?);
    }
    let refs: Vec<&Series> = series.iter().collect();
    let (t, mut aligned) = common_grid(path, &refs)?;
    let gyro = aligned.pop().unwrap_or_default();
    let raw: Vec<Vector3<f64>> = match aligned.as_slice() {
        [user, gravity] => user.iter().zip(gravity).map(|(a, g)| a + g).collect(),
        [one] => one.clone(),
        _ => Vec::new(),
    };
    let accelerometer = match source {
        Source::Total => Accelerometer::Total,
        Source::UserPlusGravity => {
            notes.push(format!(
                "no {TOTAL_ACCELERATION}: the specific force is {ACCELEROMETER} (without \
                 gravity) + {GRAVITY}"
            ));
            Accelerometer::UserPlusGravity
        }
        Source::Uncalibrated => {
            let scale = uncalibrated_scale(&export.path_of(ACCELEROMETER_UNCALIBRATED), &raw)?;
            notes.push(format!(
                "no {TOTAL_ACCELERATION} and no {ACCELEROMETER} with {GRAVITY}: \
                 {ACCELEROMETER_UNCALIBRATED} read in {} (its bias is left in)",
                if scale == 1.0 { "m/s²" } else { "g" }
            ));
            Accelerometer::Uncalibrated { scale }
        }
    };
    let scale = match accelerometer {
        Accelerometer::Uncalibrated { scale } => scale,
        _ => 1.0,
    } * if ios_sign { -1.0 } else { 1.0 };
    let specific_force: Vec<Vector3<f64>> = raw.iter().map(|a| a * scale).collect();
    let first = parts.first().copied().unwrap_or(ACCELEROMETER);
    check_accel_norm(
        &export.path_of(first),
        &specific_force,
        "the export's accelerometer files do not sum to the acceleration with gravity",
    )?;
    if export.contains(ORIENTATION) {
        notes.push(format!("{ORIENTATION} not used (see docs/DATA.md)"));
    }
    let magnetometer = match [MAGNETOMETER, MAGNETOMETER_UNCALIBRATED]
        .into_iter()
        .find(|name| export.contains(name))
    {
        // Any rate: the magnetometer only steers the heading.
        Some(name) => Some(Series::at_any_rate(
            sensor_table(&mut export, name)?,
            &mut repairs,
        )?),
        None => {
            notes.push(format!(
                "no {MAGNETOMETER}: enable the Magnetometer in Sensor Logger to hold the heading"
            ));
            None
        }
    };
    let rates = parts
        .iter()
        .chain([&gyroscope])
        .zip(&series)
        .map(|(name, s)| (name.to_string(), s.stream.measured_hz))
        .collect();
    notes.extend(series.iter().filter_map(Series::slow_note));
    let native_rate_hz = series.last().map_or(f64::NAN, |s| s.stream.measured_hz);
    let files = series.iter().map(|s| s.stream.file.clone()).collect();
    let metadata = Metadata {
        dataset: "Sensor Logger".into(),
        sequence: sequence_name(path),
        device: meta.device.clone(),
        ..Metadata::default()
    };
    let recording = DeviceImu {
        t,
        specific_force,
        gyro,
        files,
        native_rate_hz,
        repairs,
        magnetometer: magnetometer.map(Series::into_magnetometer),
    }
    .recording(metadata, path, notes)?;
    let notes = recording.provenance.notes.clone();
    let details = Details {
        platform: meta.platform,
        app_version: meta.app_version,
        standardised: meta.standardised,
        ios_sign,
        accelerometer,
        gyroscope,
        rates,
        notes,
    };
    Ok((recording, details))
}

/// Which files give the acceleration with gravity.
#[derive(Debug, Clone, Copy)]
enum Source {
    Total,
    UserPlusGravity,
    Uncalibrated,
}

/// The source of the acceleration with gravity and its files, in the order they are summed.
fn accelerometer_files(export: &Export) -> Result<(Source, Vec<&'static str>)> {
    if export.contains(TOTAL_ACCELERATION) {
        return Ok((Source::Total, vec![TOTAL_ACCELERATION]));
    }
    if export.contains(ACCELEROMETER) && export.contains(GRAVITY) {
        return Ok((Source::UserPlusGravity, vec![ACCELEROMETER, GRAVITY]));
    }
    if export.contains(ACCELEROMETER_UNCALIBRATED) {
        return Ok((Source::Uncalibrated, vec![ACCELEROMETER_UNCALIBRATED]));
    }
    if export.contains(ACCELEROMETER) {
        return Err(Error::file(
            &export.path_of(ACCELEROMETER),
            format!(
                "holds the acceleration without gravity, and the export has no {GRAVITY} (nor \
                 {TOTAL_ACCELERATION} or {ACCELEROMETER_UNCALIBRATED}) to restore it: enable \
                 Gravity in Sensor Logger and record again"
            ),
        ));
    }
    Err(Error::file(
        &export.path,
        format!(
            "no accelerometer: needs {TOTAL_ACCELERATION}, or {ACCELEROMETER} with {GRAVITY}, or \
             {ACCELEROMETER_UNCALIBRATED}: enable the Accelerometer and Gravity in Sensor Logger \
             and record again"
        ),
    ))
}

/// One sensor file as a checked series of its `x, y, z` at its `seconds_elapsed`.
fn read_sensor(
    export: &mut Export,
    name: &str,
    repairs: &mut Vec<crate::recording::Repair>,
) -> Result<Series> {
    Series::new(sensor_table(export, name)?, SLOW, repairs)
}

/// The `seconds_elapsed, x, y, z` columns of one sensor file.
fn sensor_table(export: &mut Export, name: &str) -> Result<super::table::Table> {
    let csv = Csv::new(export.path_of(name), export.read(name)?)?;
    let hint = "; Sensor Logger's sensor files start time,seconds_elapsed,z,y,x";
    let mut picked = vec![csv.require(TIME, hint)?];
    for axis in AXES {
        picked.push(csv.require(axis, hint)?);
    }
    csv.table(&picked)
}

/// Whether acceleration and gravity carry iOS's sign (and are negated), from `Metadata.csv`.
fn ios_sign(export: &Export, meta: &AppMetadata, notes: &mut Vec<String>) -> Result<bool> {
    match (meta.platform, meta.standardised) {
        (Some(Platform::Ios), Some(true)) => Ok(false),
        (Some(Platform::Ios), _) => {
            notes.push(
                "iOS without \"Standardise Units & Frames\": acceleration and gravity negated to \
                 Android's sign"
                    .into(),
            );
            Ok(true)
        }
        (Some(Platform::Android), _) => Ok(false),
        (None, _) if export.contains(TOTAL_ACCELERATION) => {
            notes.push(format!(
                "no platform in the export: {TOTAL_ACCELERATION} is logged on Android only, so \
                 Android's sign is taken"
            ));
            Ok(false)
        }
        (None, _) => Err(Error::file(
            &export.path,
            format!(
                "no {METADATA} naming the platform: iOS logs acceleration and gravity with the \
                 opposite sign to Android's (unless \"Standardise Units & Frames\" was on), which \
                 the data cannot tell; keep {METADATA} in the export"
            ),
        )),
    }
}

/// The scale of `AccelerometerUncalibrated.csv`: 1 (m/s²) or [`APP_G_M_S2`] (g), from the mean
/// magnitude of the raw acceleration (which includes gravity).
fn uncalibrated_scale(file: &Path, raw: &[Vector3<f64>]) -> Result<f64> {
    let mean = raw.iter().map(|a| a.norm()).sum::<f64>() / raw.len().max(1) as f64;
    let in_range = |(lo, hi): (f64, f64)| (lo..=hi).contains(&mean);
    if in_range(G_UNIT_RANGE) {
        Ok(APP_G_M_S2)
    } else if in_range(ACCEL_NORM_RANGE) {
        Ok(1.0)
    } else {
        Err(Error::file(
            file,
            format!(
                "the raw acceleration averages {mean:.3} in magnitude: neither about 1 (g) nor \
                 about 9.81 (m/s²)"
            ),
        ))
    }
}

/// The fields of `Metadata.csv` that matter (read by name, as the app's README asks: older
/// exports lack some).
#[derive(Debug, Default)]
struct AppMetadata {
    platform: Option<Platform>,
    app_version: Option<String>,
    standardised: Option<bool>,
    device: Option<String>,
}

impl AppMetadata {
    fn read(export: &mut Export) -> Result<AppMetadata> {
        if !export.contains(METADATA) {
            return Ok(AppMetadata::default());
        }
        let path = export.path_of(METADATA);
        let text = export.read(METADATA)?;
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_bytes());
        let names = reader
            .headers()
            .map_err(|e| Error::parse(&path, 1, e.to_string()))?
            .clone();
        let row = reader
            .records()
            .next()
            .ok_or_else(|| Error::file(&path, "no row under the header"))?
            .map_err(|e| Error::parse(&path, 2, e.to_string()))?;
        let field = |name: &str| {
            names
                .iter()
                .position(|n| n == name)
                .and_then(|i| row.get(i))
                .filter(|v| !v.is_empty())
                .map(str::to_owned)
        };
        let platform = match field("platform") {
            None => None,
            Some(p) if p.eq_ignore_ascii_case("ios") => Some(Platform::Ios),
            Some(p) if p.eq_ignore_ascii_case("android") => Some(Platform::Android),
            Some(p) => {
                return Err(Error::parse(
                    &path,
                    2,
                    format!("platform {p:?} is neither \"ios\" nor \"android\""),
                ))
            }
        };
        let standardised = match field("standardisation") {
            None => None,
            Some(s) if s.eq_ignore_ascii_case("true") => Some(true),
            Some(s) if s.eq_ignore_ascii_case("false") => Some(false),
            Some(s) => {
                return Err(Error::parse(
                    &path,
                    2,
                    format!("standardisation {s:?} is neither \"true\" nor \"false\""),
                ))
            }
        };
        Ok(AppMetadata {
            platform,
            app_version: field("appVersion"),
            standardised,
            device: field("device name"),
        })
    }
}
