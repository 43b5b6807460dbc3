//! phyphox (RWTH Aachen) CSV exports: the zip phyphox exports (one `SET.csv` per export set of the
//! experiment, plus `meta/device.csv` and `meta/time.csv`), that zip unpacked into a folder, or
//! the single CSV of one set. The layout is that of phyphox 1.2.0's own code (phyphox-android
//! `DataExport.java` and phyphox-ios `ExperimentExport.swift`, `ExperimentExportSet.swift`; the
//! experiment definitions of phyphox-experiments):
//!
//! * Every header name is quoted (`"Time (s)","Acceleration x (m/s^2)",...`), numbers are written
//!   `0.000000000E0`, and the export settings choose the separator and decimal mark: "CSV (Comma,
//!   decimal point)", "(Tabulator, ...)", "(Semicolon, decimal point / decimal comma)". Every one
//!   of them is read. Missing cells are `NaN` (Android) or `""` (iOS).
//! * The accelerometer *with* g is the set with `Acceleration x/y/z (m/s^2)` ("Acceleration with
//!   g", and Android's simple experiment, which names its `Gravity` set's columns alike: that set
//!   is left out) or the set `Accelerometer` with `X/Y/Z (m/s^2)` (iOS's simple experiment, whose
//!   `Linear Accelerometer` set has the same names); the gyroscope is the set with `Gyroscope
//!   x/y/z (rad/s)` or `X/Y/Z (rad/s)`. A set's first column is its own `Time (s)`: seconds since
//!   the experiment started, one clock for every sensor.
//! * Units and frame: m/s² with gravity and rad/s in the phone's axes (x right, y up the screen, z
//!   out of it), the Android sign on both platforms (phyphox-ios multiplies CoreMotion's g by
//!   −9.81): +9.81 on the up axis at rest, as pdnav wants.
//!
//! phyphox ships no experiment holding both sensors: a walk is recorded with a *simple
//! experiment* (the "+" button, "Add simple experiment", ticking Accelerometer and Gyroscope),
//! whose zip holds `Accelerometer.csv` and `Gyroscope.csv`. The two sets are put on one 100 Hz
//! timeline; no orientation is recorded, so the `device` orientation is pdnav's attitude filter
//! (gravity-aligned, heading free).

use std::path::{Path, PathBuf};

use super::app_export::{
    check_accel_norm, check_options, common_grid, header_fields, is_csv, sequence_name, Csv,
    DeviceImu, Export, Series,
};
use super::options::LoadOptions;
use crate::recording::{Metadata, Recording, Repair};
use crate::{Error, Result};

/// The time column of every set.
pub const TIME: &str = "Time (s)";
/// The accelerometer's (with g) columns: the names of "Acceleration with g" and of Android's
/// simple experiment, in any set but [`GRAVITY_SET`] (whose columns Android names alike).
pub const ACCELERATION_COLUMNS: [&str; 3] = [
    "Acceleration x (m/s^2)",
    "Acceleration y (m/s^2)",
    "Acceleration z (m/s^2)",
];
/// iOS's simple experiment names its accelerometer's columns so, but also those of its linear
/// acceleration: read only in the set [`ACCELEROMETER_SET`].
pub const IOS_ACCELERATION_COLUMNS: [&str; 3] = ["X (m/s^2)", "Y (m/s^2)", "Z (m/s^2)"];
pub const ACCELEROMETER_SET: &str = "Accelerometer";
/// The gyroscope's columns: the "Gyroscope" experiment's and Android's, and iOS's.
pub const GYROSCOPE_COLUMNS: [[&str; 3]; 2] = [
    [
        "Gyroscope x (rad/s)",
        "Gyroscope y (rad/s)",
        "Gyroscope z (rad/s)",
    ],
    ["X (rad/s)", "Y (rad/s)", "Z (rad/s)"],
];
/// The set of the gravity sensor.
pub const GRAVITY_SET: &str = "Gravity";
/// The export's device description.
pub const DEVICE_METADATA: &str = "meta/device.csv";

const SLOW: &str = "set the experiment's sensor rate to 0 (as fast as possible) or 100 Hz or more";

/// What [`load_with`] found in the export.
#[derive(Debug, Clone, PartialEq)]
pub struct Details {
    /// The files (as named in messages) the accelerometer and the gyroscope came from.
    pub accelerometer: PathBuf,
    pub gyroscope: PathBuf,
    /// The export's field separator (`,`, `;` or a tab).
    pub separator: char,
    /// phyphox's version (`meta/device.csv`).
    pub app_version: Option<String>,
    /// Each sensor's measured rate (Hz): accelerometer, gyroscope.
    pub rates: [f64; 2],
    /// What the export lacked or held that pdnav does not use, and what was done instead.
    pub notes: Vec<String>,
}

/// Whether a CSV's first line is phyphox's (its first column `Time (s)`).
pub fn is_header(first_line: &str) -> bool {
    header_fields(first_line).first().is_some_and(|f| f == TIME)
}

/// Whether `export` holds a CSV with phyphox's header at its top.
pub(crate) fn is_export(export: &mut Export) -> Result<bool> {
    for name in export.top_csv_files() {
        if is_header(&export.first_line(&name)?) {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Loads a phyphox export: its zip, that zip unpacked, or one set's CSV.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Recording> {
    load_with(path, options).map(|(recording, _)| recording)
}

/// [`load`], returning what was found in the export as well.
pub fn load_with(path: &Path, options: &LoadOptions) -> Result<(Recording, Details)> {
    check_options(path, options, "phyphox")?;
    let (csvs, device_meta) = read_files(path)?;
    let mut accelerometers = Vec::new();
    let mut gyroscopes = Vec::new();
    let mut linear = false;
    for csv in &csvs {
        let set = csv.path.file_stem().unwrap_or_default().to_string_lossy();
        linear |= set.starts_with("Linear")
            || csv
                .names
                .iter()
                .any(|n| n.starts_with("Linear Acceleration"));
        let acceleration: &[[&str; 3]] = match set.as_ref() {
            GRAVITY_SET => &[],
            ACCELEROMETER_SET => &[ACCELERATION_COLUMNS, IOS_ACCELERATION_COLUMNS],
            _ => &[ACCELERATION_COLUMNS],
        };
        if let Some(c) = sensor_columns(csv, acceleration)? {
            accelerometers.push((csv, c));
        }
        if let Some(c) = sensor_columns(csv, &GYROSCOPE_COLUMNS)? {
            gyroscopes.push((csv, c));
        }
    }
    let accelerometer = one(path, "accelerometer", accelerometers, || {
        let without = if linear {
            " (linear acceleration, without g, cannot be used)"
        } else {
            ""
        };
        format!(
            "no accelerometer with g{without}: a set with the columns {ACCELERATION_COLUMNS:?} is \
             needed (phyphox's simple experiment with the Accelerometer, or \"Acceleration with \
             g\")"
        )
    })?;
    let gyroscope = one(path, "gyroscope", gyroscopes, || {
        format!(
            "no gyroscope: a set with the columns {:?} is needed; record the walk with a simple \
             experiment holding both the Accelerometer and the Gyroscope, and export it as a zip \
             (docs/RECORDING.md)",
            GYROSCOPE_COLUMNS[0]
        )
    })?;
    let mut repairs: Vec<Repair> = Vec::new();
    let acc = Series::new(accelerometer.0.table(&accelerometer.1)?, SLOW, &mut repairs)?;
    let gyr = Series::new(gyroscope.0.table(&gyroscope.1)?, SLOW, &mut repairs)?;
    let (t, mut aligned) = common_grid(path, &[&acc, &gyr])?;
    let gyro = aligned.pop().unwrap_or_default();
    let specific_force = aligned.pop().unwrap_or_default();
    check_accel_norm(
        &accelerometer.0.path,
        &specific_force,
        "phyphox writes m/s² with gravity; was the file edited?",
    )?;
    let orientation = csvs
        .iter()
        .any(|c| c.path.file_stem().is_some_and(|s| s == "Orientation"));
    let mut notes = Vec::new();
    if orientation {
        notes.push("Orientation.csv (phyphox's attitude) not used".to_string());
    }
    notes.extend([&acc, &gyr].into_iter().filter_map(Series::slow_note));
    let device = device_meta.as_ref().and_then(|m| {
        let brand = m.get("deviceBrand");
        let model = m.get("deviceModel")?;
        Some(match brand {
            Some(b) if !model.starts_with(b.as_str()) => format!("{b} {model}"),
            _ => model.clone(),
        })
    });
    let metadata = Metadata {
        dataset: "phyphox".into(),
        sequence: sequence_name(path),
        device,
        ..Metadata::default()
    };
    let mut files = vec![acc.stream.file.clone()];
    if gyr.stream.file != acc.stream.file {
        files.push(gyr.stream.file.clone());
    }
    let recording = DeviceImu {
        t,
        specific_force,
        gyro,
        files,
        native_rate_hz: gyr.stream.measured_hz,
        repairs,
        magnetometer: None,
    }
    .recording(metadata, path, notes)?;
    let details = Details {
        accelerometer: accelerometer.0.path.clone(),
        gyroscope: gyroscope.0.path.clone(),
        separator: accelerometer.0.separator,
        app_version: device_meta.as_ref().and_then(|m| m.get("version").cloned()),
        rates: [acc.stream.measured_hz, gyr.stream.measured_hz],
        notes: recording.provenance.notes.clone(),
    };
    Ok((recording, details))
}

/// The property/value pairs of `meta/device.csv`.
struct DeviceMeta(Vec<(String, String)>);

impl DeviceMeta {
    fn get(&self, property: &str) -> Option<&String> {
        self.0
            .iter()
            .find(|(p, v)| p == property && !v.is_empty())
            .map(|(_, v)| v)
    }
}

/// The export's CSVs with phyphox's header, and its device description if it has one.
fn read_files(path: &Path) -> Result<(Vec<Csv>, Option<DeviceMeta>)> {
    if path.is_file() && is_csv(path) {
        let text = std::fs::read_to_string(path).map_err(Error::io(path))?;
        let csv = Csv::new(path.to_path_buf(), text)?;
        check_header(&csv)?;
        return Ok((vec![csv], None));
    }
    let mut export = Export::open(path)?;
    let mut csvs = Vec::new();
    for name in export.top_csv_files() {
        if is_header(&export.first_line(&name)?) {
            let csv = Csv::new(export.path_of(&name), export.read(&name)?)?;
            check_header(&csv)?;
            csvs.push(csv);
        }
    }
    if csvs.is_empty() {
        return Err(Error::file(
            path,
            format!("holds no phyphox CSV (a file whose first column is {TIME:?})"),
        ));
    }
    let device = if export.contains(DEVICE_METADATA) {
        let csv = Csv::new(
            export.path_of(DEVICE_METADATA),
            export.read(DEVICE_METADATA)?,
        )?;
        let pairs = csv
            .rows()
            .filter_map(|(_, f)| match f.as_slice() {
                [p, v] => Some((p.clone(), v.clone())),
                _ => None,
            })
            .collect();
        Some(DeviceMeta(pairs))
    } else {
        None
    };
    Ok((csvs, device))
}

/// An error unless the CSV's first column is the only `Time (s)`: one set per sensor.
fn check_header(csv: &Csv) -> Result<()> {
    let times = csv.names.iter().filter(|n| *n == TIME).count();
    if csv.names.first().map(String::as_str) != Some(TIME) || times != 1 {
        return Err(Error::parse(
            &csv.path,
            1,
            format!(
                "expected one {TIME:?} column, first, found {times} (columns: {}): export one set \
                 per sensor (a simple experiment does)",
                csv.names.join(",")
            ),
        ));
    }
    Ok(())
}

/// The time and x, y, z columns of whichever of `names` the CSV has all of.
fn sensor_columns(csv: &Csv, names: &[[&str; 3]]) -> Result<Option<Vec<usize>>> {
    for set in names {
        let found: Vec<Option<usize>> = set.iter().map(|n| csv.index(n)).collect();
        if found.iter().all(Option::is_some) {
            let mut picked = vec![0];
            picked.extend(found.into_iter().flatten());
            return Ok(Some(picked));
        }
        if let Some(missing) = set
            .iter()
            .zip(&found)
            .find_map(|(n, f)| f.is_none().then_some(n))
            .filter(|_| found.iter().any(Option::is_some))
        {
            return Err(Error::parse(
                &csv.path,
                1,
                format!("has some of the columns {set:?} but not {missing:?}"),
            ));
        }
    }
    Ok(None)
}

/// The one CSV holding a sensor, or an error: `absent` says what to do when there is none.
fn one<'a>(
    path: &Path,
    sensor: &str,
    found: Vec<(&'a Csv, Vec<usize>)>,
    absent: impl FnOnce() -> String,
) -> Result<(&'a Csv, Vec<usize>)> {
    let mut found = found.into_iter();
    match (found.next(), found.next()) {
        (Some(one), None) => Ok(one),
        (None, _) => Err(Error::file(path, absent())),
        (Some(a), Some(b)) => Err(Error::file(
            path,
            format!(
                "holds two {sensor} sets, {} and {}: keep one",
                a.0.path.display(),
                b.0.path.display()
            ),
        )),
    }
}
