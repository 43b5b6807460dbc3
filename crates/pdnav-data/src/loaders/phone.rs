//! A user's own phone log: one CSV whose header names its columns (any order, ASCII case
//! ignored, other columns ignored), so that pdnav runs on recordings without any dataset layout.
//!
//! | quantity | columns (aliases) | unit, convention |
//! |---|---|---|
//! | time (required, one) | `time_s`, `time_ms`, `time_us`, `time_ns`, `seconds_elapsed` | the name states the unit |
//! | accelerometer (required) | `acc_x,y,z` (`accel_*`, `acce_*`) | m/s², gravity included, +9.81 up at rest (Android) |
//! | gyroscope (required) | `gyro_x,y,z` (`gyr_*`) | rad/s, device frame |
//! | orientation (optional) | `qw,qx,qy,qz` (`quat_*`, `ori_*`) | unit quaternion, device -> gravity-aligned world (z up); each component is named, so no order is assumed |
//! | ground-truth position (optional) | `pos_x,y,z` (`gt_pos_*`) | m, in that same z-up world |
//! | magnetometer (optional) | `mag_x,y,z` (`magn_*`) | µT, device frame (used only without an orientation) |
//!
//! Without an orientation the world frame comes from pdnav's attitude filter
//! ([`crate::attitude`]): the gyro integrated (its bias learned at rest) with the accelerometer's
//! tilt correction, gravity-aligned with a free heading (0 at the start, drifting with the
//! remaining gyro error unless a magnetometer holds it: [`super::device_attitude`]); positions given without an orientation are then in a frame
//! whose heading is unrelated to it, so evaluation needs an alignment that solves the heading.
//! Without positions the recording has no ground truth and no labels. Any rate is accepted (a
//! rate that is not a multiple of 100 Hz is interpolated onto the next one above before the
//! anti-alias decimation); rows with empty fields are dropped and gaps up to [`MAX_GAP_S`]
//! bridged. Three checks catch the usual export mistakes: the rate the time column implies in
//! its named unit must be an IMU's (5-2000 Hz: seconds under `time_ms` are refused, naming the
//! unit they look like), the accelerometer must average about g in magnitude (not g
//! units), and with an orientation the world-frame specific force must average about (0, 0, +g)
//! (not an inverted quaternion, nor iOS's opposite sign). An orientation whose norm is not 1 up
//! to rounding is refused at its line.

use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::{rotate_series, QuatOrder};

use super::device_attitude::{filter_attitude, Magnetometer};
use super::named_table::{read_named_table, Header};
use super::options::LoadOptions;
use super::rate::{implausible_rate, unit_name, PLAUSIBLE_RATE_HZ};
use super::synced::Stream;
use crate::attitude::STANDARD_GRAVITY_M_S2;
use crate::error::InFile;
use crate::recording::{GroundTruth, Metadata, OrientationSource, Recording};
use crate::{Error, Result};

/// Time columns and their unit in seconds.
pub const TIME_COLUMNS: [(&str, f64); 5] = [
    ("time_s", 1.0),
    ("time_ms", 1e-3),
    ("time_us", 1e-6),
    ("time_ns", 1e-9),
    ("seconds_elapsed", 1.0),
];
/// Accepted names of the accelerometer columns, one set per row.
pub const ACC_COLUMNS: [[&str; 3]; 3] = [
    ["acc_x", "acc_y", "acc_z"],
    ["accel_x", "accel_y", "accel_z"],
    ["acce_x", "acce_y", "acce_z"],
];
pub const GYRO_COLUMNS: [[&str; 3]; 2] =
    [["gyro_x", "gyro_y", "gyro_z"], ["gyr_x", "gyr_y", "gyr_z"]];
/// Orientation components, named w, x, y, z in each set.
pub const QUAT_COLUMNS: [[&str; 4]; 3] = [
    ["qw", "qx", "qy", "qz"],
    ["quat_w", "quat_x", "quat_y", "quat_z"],
    ["ori_w", "ori_x", "ori_y", "ori_z"],
];
pub const POS_COLUMNS: [[&str; 3]; 2] = [
    ["pos_x", "pos_y", "pos_z"],
    ["gt_pos_x", "gt_pos_y", "gt_pos_z"],
];
/// Magnetometer components (µT).
pub const MAG_COLUMNS: [[&str; 3]; 2] =
    [["mag_x", "mag_y", "mag_z"], ["magn_x", "magn_y", "magn_z"]];
/// Longest run of missing rows (or gap in the timestamps) bridged by interpolation (s).
pub const MAX_GAP_S: f64 = 0.2;
/// Plausible mean |accelerometer| (m/s²): outside it the unit is not m/s².
pub const ACCEL_NORM_RANGE: (f64, f64) = (5.0, 15.0);
/// Largest distance (m/s²) of the mean world-frame specific force from (0, 0, g) accepted for a
/// given orientation.
pub const WORLD_GRAVITY_TOLERANCE: f64 = 1.5;

/// Which selected column holds what.
struct Layout {
    /// The time column's name as the header writes it, and its unit (s).
    time_column: String,
    time_scale: f64,
    quat: bool,
    /// Where the selected position and magnetometer columns start.
    pos_at: Option<usize>,
    mag_at: Option<usize>,
}

const T: usize = 0;
const ACC: usize = 1;
const GYRO: usize = 4;
const QUAT: usize = 7;

/// Loads a phone log CSV.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Recording> {
    if options.orientation == Some(OrientationSource::GroundTruth) {
        return Err(Error::Unsupported(format!(
            "{}: a phone log has no ground-truth orientation; use the device source",
            path.display()
        )));
    }
    let mut layout = Layout {
        time_column: String::new(),
        time_scale: 1.0,
        quat: false,
        pos_at: None,
        mag_at: None,
    };
    let table = read_named_table(path, |h| select(h, &mut layout))?;
    let t: Vec<f64> = table
        .column(T)
        .iter()
        .map(|v| v * layout.time_scale)
        .collect();
    check_time_unit(path, &layout, &t)?;
    let stream = Stream::from_table(&table, &t, MAX_GAP_S)?;
    let vectors = |at: usize| -> Vec<Vector3<f64>> {
        stream.kept.iter().map(|&i| table.vec3(i, at)).collect()
    };
    let accel = vectors(ACC);
    check_accel_unit(path, &accel)?;
    let imu = stream.device_imu(&accel, &vectors(GYRO))?;

    let mut notes = Vec::new();
    if layout.quat && layout.mag_at.is_some() {
        notes.push(
            "the magnetometer columns are not used: the log's own orientation is the device's"
                .to_string(),
        );
    }
    let orientation = if layout.quat {
        let q = stream
            .kept
            .iter()
            .map(|&i| table.quat(i, QUAT, QuatOrder::Wxyz, "orientation"))
            .collect::<Result<Vec<_>>>()?;
        let q100 = stream.orientations_at(&q, &imu.t)?;
        check_world_gravity(path, &q100, &imu.specific_force)?;
        q100
    } else {
        let magnetometer = layout.mag_at.map(|at| Magnetometer {
            file: path.to_path_buf(),
            t: stream.t.clone(),
            field: vectors(at),
        });
        filter_attitude(
            &imu.t,
            &imu.specific_force,
            &imu.gyro,
            magnetometer.as_ref(),
            &mut notes,
        )?
    };
    let ground_truth = if let Some(pos_at) = layout.pos_at {
        let position = stream.positions_at(&vectors(pos_at), &imu.t)?;
        Some(GroundTruth::from_poses(&imu.t, position, orientation.clone()).in_file(path)?)
    } else {
        None
    };
    let metadata = Metadata {
        dataset: "phone".into(),
        sequence: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        ..Metadata::default()
    };
    let mut recording = stream.recording(
        imu,
        orientation,
        OrientationSource::Device,
        ground_truth,
        metadata,
        vec![path.to_path_buf()],
    )?;
    recording.provenance.notes = notes;
    Ok(recording)
}

/// Picks the columns in the order time, accelerometer, gyro, [quaternion w, x, y, z],
/// [position], [magnetometer], recording in `layout` what was found.
fn select(h: &Header, layout: &mut Layout) -> Result<Vec<usize>> {
    let time_names: Vec<&str> = TIME_COLUMNS.iter().map(|(n, _)| *n).collect();
    let time = h.find_one(&time_names)?.ok_or_else(|| {
        Error::parse(
            &h.path,
            1,
            format!(
                "no time column: name it with its unit, one of {time_names:?} (columns: {})",
                h.names.join(",")
            ),
        )
    })?;
    layout.time_column = h.names[time].clone();
    layout.time_scale = TIME_COLUMNS
        .iter()
        .find(|(n, _)| h.index(n) == Some(time))
        .map_or(1.0, |(_, s)| *s);
    let mut picked = vec![time];
    picked.extend(
        vector_columns(h, &ACC_COLUMNS)?.ok_or_else(|| h.missing(&first_names(&ACC_COLUMNS)))?,
    );
    picked.extend(
        vector_columns(h, &GYRO_COLUMNS)?.ok_or_else(|| h.missing(&first_names(&GYRO_COLUMNS)))?,
    );
    if let Some(q) = vector_columns(h, &QUAT_COLUMNS)? {
        layout.quat = true;
        picked.extend(q);
    }
    if let Some(p) = vector_columns(h, &POS_COLUMNS)? {
        layout.pos_at = Some(picked.len());
        picked.extend(p);
    }
    if let Some(m) = vector_columns(h, &MAG_COLUMNS)? {
        layout.mag_at = Some(picked.len());
        picked.extend(m);
    }
    Ok(picked)
}

fn first_names<const N: usize>(sets: &[[&'static str; N]]) -> Vec<&'static str> {
    sets.iter().map(|s| s[0]).collect()
}

/// The columns of whichever name set of one quantity the header has: `None` when it has no
/// column of any set, an error when a set is incomplete or two sets are present.
fn vector_columns<const N: usize>(
    h: &Header,
    sets: &[[&'static str; N]],
) -> Result<Option<[usize; N]>> {
    column_set(&h.names, sets).map_err(|msg| Error::parse(&h.path, 1, msg))
}

/// The columns among header `names` (ASCII case ignored) of whichever name set of one quantity
/// is present: `None` when no column of any set is, a message when a set is incomplete or two
/// sets are present. `pdnav track`'s streaming reader resolves its header with it too.
pub fn column_set<const N: usize>(
    names: &[String],
    sets: &[[&'static str; N]],
) -> std::result::Result<Option<[usize; N]>, String> {
    let index = |name: &str| names.iter().position(|n| n.eq_ignore_ascii_case(name));
    let present: Vec<&[&str; N]> = sets
        .iter()
        .filter(|set| set.iter().any(|n| index(n).is_some()))
        .collect();
    match present.as_slice() {
        [] => Ok(None),
        [set] => {
            let mut out = [0; N];
            for (o, name) in out.iter_mut().zip(set.iter()) {
                *o = index(name)
                    .ok_or_else(|| format!("has some of the columns {set:?} but not {name:?}"))?;
            }
            Ok(Some(out))
        }
        many => Err(format!(
            "columns {} name the same quantity; keep one set",
            many.iter().map(|s| s[0]).collect::<Vec<_>>().join(", ")
        )),
    }
}

/// Errors when the times `t` (s, read in the unit the time column names) imply a rate no IMU
/// has, naming the column, its unit, the rate, and the column name whose unit fits.
fn check_time_unit(path: &Path, layout: &Layout, t: &[f64]) -> Result<()> {
    let Some(bad) = implausible_rate(t, layout.time_scale) else {
        return Ok(());
    };
    let rename = bad
        .likely_unit
        .and_then(|(_, s)| TIME_COLUMNS.iter().find(|(_, c)| *c == s))
        .map_or_else(
            || {
                let (lo, hi) = PLAUSIBLE_RATE_HZ;
                format!(
                    "; no time unit gives {lo}-{hi} Hz: check that the column holds the sample \
                     times"
                )
            },
            |(name, _)| format!("; if so, name the column {name}"),
        );
    Err(Error::file(
        path,
        format!(
            "time column {:?} ({}, as its name says) {}{rename}",
            layout.time_column,
            unit_name(layout.time_scale),
            bad.describe()
        ),
    ))
}

fn check_accel_unit(path: &Path, accel: &[Vector3<f64>]) -> Result<()> {
    let mean = accel.iter().map(|a| a.norm()).sum::<f64>() / accel.len().max(1) as f64;
    let (lo, hi) = ACCEL_NORM_RANGE;
    if !(lo..=hi).contains(&mean) {
        return Err(Error::file(
            path,
            format!(
                "the accelerometer averages {mean:.3} in magnitude; expected m/s² with gravity \
                 included (about 9.81); multiply g units by 9.81"
            ),
        ));
    }
    Ok(())
}

fn check_world_gravity(
    path: &Path,
    q: &[UnitQuaternion<f64>],
    specific_force: &[Vector3<f64>],
) -> Result<()> {
    let world = rotate_series(q, specific_force).in_file(path)?;
    let mean = world.iter().sum::<Vector3<f64>>() / world.len().max(1) as f64;
    let up = Vector3::new(0.0, 0.0, STANDARD_GRAVITY_M_S2);
    if (mean - up).norm() > WORLD_GRAVITY_TOLERANCE {
        return Err(Error::file(
            path,
            format!(
                "rotated by the orientation columns, the specific force averages ({:.2}, {:.2}, \
                 {:.2}) m/s², not about (0, 0, 9.81): the quaternion must rotate device-frame \
                 vectors into a z-up world (is it inverted, or the accelerometer's sign iOS's?)",
                mean.x, mean.y, mean.z
            ),
        ));
    }
    Ok(())
}
