//! TLIO (headset VIO data set): `<seq_id>/imu0_resampled.npy`, float64 N × 17, described by
//! `imu0_resampled_description.json`: `ts_us`, gyro and accelerometer already bias-compensated
//! **and rotated into the world frame**, `qxyzw_World_Device` (quaternion **x, y, z, w**,
//! device -> world), `pos_World_Device` (m) and `vel_World` (m/s), ~200 Hz.
//!
//! The description's column list is checked against the layout read. The world-frame IMU goes to
//! 100 Hz through the anti-alias decimation and the pose by interpolation; the device-frame IMU
//! is recovered as `q⁻¹ · v` with the 100 Hz orientation, so the world-frame series are exactly
//! the file's (decimated). Velocity labels are the central differences of the positions, as for
//! every source; the file's `vel_World` column agrees with them (tests check it to within 1 %
//! of the speed). TLIO has no phone fusion of its own, so only the `ground-truth` orientation
//! source exists (it is what the file rotated by).
//!
//! Unlike the authors' prompt ("chestmounted"), the placement is the head: TLIO was recorded
//! with a headset.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use ndarray::Array2;
use pdnav_core::geometry::{rotate_series_inverse, QuatOrder};
use pdnav_core::io::quaternion::unit_quat_from_file;
use pdnav_core::io::read_json;

use super::lists::{list_file, read_list, Split, SplitList, TRAIN_VAL_TEST_LISTS};
use super::options::LoadOptions;
use super::synced::{row_error, Imu, RowNames, Stream};
use crate::error::InFile;
use crate::recording::{GroundTruth, Metadata, OrientationSource, Recording};
use crate::{Error, Result};

/// The data file of a sequence.
pub const DATA_FILE: &str = "imu0_resampled.npy";
/// Its description.
pub const DESCRIPTION_FILE: &str = "imu0_resampled_description.json";
/// The description's `columns_name(width)` that this loader reads.
pub const COLUMNS: [&str; 6] = [
    "ts_us(1)",
    "gyr_compensated_rotated_in_World(3)",
    "acc_compensated_rotated_in_World(3)",
    "qxyzw_World_Device(4)",
    "pos_World_Device(3)",
    "vel_World(3)",
];
/// Values per row.
pub const WIDTH: usize = 17;
/// Longest run of missing rows bridged by interpolation (s).
pub const MAX_GAP_S: f64 = 0.1;

const US_TO_S: f64 = 1e-6;
const TS: usize = 0;
const GYR: usize = 1;
const ACC: usize = 4;
const QUAT: usize = 7;
const POS: usize = 11;

/// Loads a TLIO sequence given as its folder or its `imu0_resampled.npy`.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Recording> {
    let dir = sequence_dir(path);
    let npy = dir.join(DATA_FILE);
    let description = dir.join(DESCRIPTION_FILE);
    if options.orientation == Some(OrientationSource::Device) {
        return Err(Error::Unsupported(format!(
            "{}: TLIO has no device orientation (the file holds the VIO orientation only); use \
             the ground-truth source",
            path.display()
        )));
    }
    check_description(&description)?;
    let data = read_data(&npy)?;
    let rows = data.nrows();
    let row = |i: usize| data.row(i);
    let t: Vec<f64> = (0..rows).map(|i| row(i)[TS] * US_TO_S).collect();
    let complete: Vec<bool> = (0..rows)
        .map(|i| row(i).iter().all(|v| v.is_finite()))
        .collect();
    let names: Vec<usize> = (0..rows).collect();
    let stream = Stream::new(&npy, &t, &names, RowNames::Rows, &complete, MAX_GAP_S)?;

    let vectors = |at: usize| -> Vec<Vector3<f64>> {
        stream
            .kept
            .iter()
            .map(|&i| Vector3::new(row(i)[at], row(i)[at + 1], row(i)[at + 2]))
            .collect()
    };
    let q = stream
        .kept
        .iter()
        .map(|&i| {
            let r = row(i);
            unit_quat_from_file(
                [r[QUAT], r[QUAT + 1], r[QUAT + 2], r[QUAT + 3]],
                QuatOrder::Xyzw,
            )
            .map_err(|e| row_error(&npy, RowNames::Rows, i, format!("qxyzw_World_Device: {e}")))
        })
        .collect::<Result<Vec<UnitQuaternion<f64>>>>()?;
    let (t100, [acc_world, gyr_world]) =
        stream.imu_at_recording_rate([&vectors(ACC), &vectors(GYR)])?;
    let orientation = stream.orientations_at(&q, &t100)?;
    let position = stream.positions_at(&vectors(POS), &t100)?;
    let imu = Imu {
        specific_force: rotate_series_inverse(&orientation, &acc_world).in_file(&npy)?,
        gyro: rotate_series_inverse(&orientation, &gyr_world).in_file(&npy)?,
        t: t100,
    };
    let ground_truth =
        GroundTruth::from_poses(&imu.t, position, orientation.clone()).in_file(&npy)?;
    stream.recording(
        imu,
        orientation,
        OrientationSource::GroundTruth,
        Some(ground_truth),
        metadata(&dir),
        vec![npy, description],
    )
}

/// The N × 17 float64 array, or an error naming the file.
fn read_data(npy: &Path) -> Result<Array2<f64>> {
    let data: Array2<f64> = ndarray_npy::read_npy(npy)
        .map_err(|e| Error::file(npy, format!("not a readable 2-D float64 .npy array ({e})")))?;
    if data.ncols() != WIDTH {
        return Err(Error::file(
            npy,
            format!("has {} columns; the TLIO layout has {WIDTH}", data.ncols()),
        ));
    }
    Ok(data)
}

/// Errors unless the description lists exactly [`COLUMNS`].
fn check_description(path: &Path) -> Result<()> {
    let json: serde_json::Value = read_json(path)?;
    let key = "columns_name(width)";
    let columns: Vec<&str> = json
        .get(key)
        .and_then(|v| v.as_array())
        .ok_or_else(|| Error::file(path, format!("no {key:?} list")))?
        .iter()
        .map(|v| v.as_str().unwrap_or("<not a string>"))
        .collect();
    if columns != COLUMNS {
        return Err(Error::file(
            path,
            format!("{key} is {columns:?}; this loader reads {COLUMNS:?}"),
        ));
    }
    Ok(())
}

/// TLIO metadata: the sequence is the folder's numeric id; a headset on the head, VIO (MSCKF)
/// ground truth.
fn metadata(dir: &Path) -> Metadata {
    Metadata {
        dataset: "TLIO".into(),
        sequence: dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        person: None,
        action: None,
        device: Some("headset".into()),
        placement: Some("head".into()),
        environment: None,
        annotation: Some("MSCKF".into()),
    }
}

/// TLIO's split list `<root>/{train,val,test}_list.txt` (root = `tlio_golden/`); a name is the
/// folder `<root>/<name>`.
pub fn split_list(root: &Path, split: Split) -> Result<SplitList> {
    let file = list_file("TLIO", split, &TRAIN_VAL_TEST_LISTS)?;
    read_list(
        &root.join(file),
        |name| vec![root.join(name)],
        |dir: &Path| dir.join(DATA_FILE).is_file(),
    )
}

/// The folder of a sequence given as the folder or its data file.
fn sequence_dir(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.to_path_buf()
    } else {
        path.parent().map(Path::to_path_buf).unwrap_or_default()
    }
}
