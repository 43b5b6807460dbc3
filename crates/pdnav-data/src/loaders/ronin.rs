//! RoNIN (Robust Neural Inertial Navigation): `<seq>/data.hdf5` + `<seq>/info.json`, read with a
//! pure-Rust HDF5 reader (no system library).
//!
//! Two phones: the **IMU phone** moves freely (hand, pocket, bag), the **Tango phone** rides on a
//! body harness and gives the ground truth. Read: `synced/time` (s, ~200 Hz),
//! `synced/gyro_uncalib`, `synced/acce` (gravity included), `synced/game_rv` (the IMU phone's
//! game rotation vector, **w, x, y, z**), `pose/tango_pos` and `pose/tango_ori` (the Tango
//! phone, **w, x, y, z**); from `info.json` the calibration `imu_init_gyro_bias`,
//! `imu_acce_bias`, `imu_acce_scale`, `start_calibration` (IMU phone -> Tango phone at the start,
//! w, x, y, z), and optionally `device` and `start_frame`.
//!
//! As RoNIN's own loader: `gyro = gyro_uncalib − imu_init_gyro_bias`,
//! `acce = imu_acce_scale ⊙ (acce − imu_acce_bias)`, and the game rotation vector is aligned to
//! the Tango world by `init_rotor = tango_ori[0] · start_calibration · game_rv[0]⁻¹` (Hamilton
//! products) — of which only the rotation about z is applied (`heading`); rows before
//! `start_frame` are dropped after the alignment. The IMU goes to 100 Hz through the anti-alias
//! decimation, the pose by interpolation.
//!
//! Ground truth: positions are the Tango phone's (the velocity label, as RoNIN's); the IMU
//! phone's orientation was never measured by Tango after the start, so the ground-truth
//! orientation (and its angular-velocity label) is the aligned game rotation vector, and only
//! the `device` orientation source exists (`tango_ori · start_calibration` would be the IMU
//! phone only while it stays rigid to the harness). Unlike the authors' label code, the
//! quaternions are read in their stored order (w, x, y, z) everywhere.

use std::path::{Path, PathBuf};

use hdf5_reader::Hdf5File;
use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::QuatOrder;
use pdnav_core::io::quaternion::unit_quat_from_file;
use pdnav_core::io::read_json;
use serde_json::Value;

use super::heading::align_heading;
use super::lists::{list_file, read_list, Split, SplitList};
use super::options::LoadOptions;
use super::synced::{row_error, RowNames, Stream};
use crate::error::InFile;
use crate::recording::{GroundTruth, Metadata, OrientationSource, Recording};
use crate::{Error, Result};

pub const DATA_FILE: &str = "data.hdf5";
pub const INFO_FILE: &str = "info.json";
/// The HDF5 datasets read.
pub const TIME: &str = "synced/time";
pub const GYRO_UNCALIB: &str = "synced/gyro_uncalib";
pub const ACCE: &str = "synced/acce";
pub const GAME_RV: &str = "synced/game_rv";
pub const TANGO_POS: &str = "pose/tango_pos";
pub const TANGO_ORI: &str = "pose/tango_ori";
/// Longest run of missing rows bridged by interpolation (s).
pub const MAX_GAP_S: f64 = 0.1;
/// The split lists, in `<root>/lists/`.
const LISTS: [(Split, &str); 4] = [
    (Split::Train, "list_train.txt"),
    (Split::Val, "list_val.txt"),
    (Split::TestSeen, "list_test_seen.txt"),
    (Split::TestUnseen, "list_test_unseen.txt"),
];

/// The calibration and metadata of `info.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct Info {
    pub device: Option<String>,
    pub imu_init_gyro_bias: Vector3<f64>,
    pub imu_acce_bias: Vector3<f64>,
    pub imu_acce_scale: Vector3<f64>,
    /// IMU phone -> Tango phone at the start of the sequence.
    pub start_calibration: UnitQuaternion<f64>,
    /// Rows before this one are not part of the sequence.
    pub start_frame: usize,
}

/// Reads `info.json`, naming the file and key of any problem.
pub fn read_info(path: &Path) -> Result<Info> {
    let json: Value = read_json(path)?;
    let numbers = |key: &str, n: usize| -> Result<Vec<f64>> {
        let value = json
            .get(key)
            .ok_or_else(|| Error::file(path, format!("missing key {key:?}")))?;
        let v: Option<Vec<f64>> = value
            .as_array()
            .filter(|a| a.len() == n)
            .and_then(|a| a.iter().map(Value::as_f64).collect());
        v.filter(|v| v.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                Error::file(
                    path,
                    format!("key {key:?} must be a list of {n} numbers, found {value}"),
                )
            })
    };
    let vec3 = |key: &str| numbers(key, 3).map(|v| Vector3::new(v[0], v[1], v[2]));
    let c = numbers("start_calibration", 4)?;
    let start_calibration = unit_quat_from_file([c[0], c[1], c[2], c[3]], QuatOrder::Wxyz)
        .map_err(|e| Error::file(path, format!("key \"start_calibration\" (w, x, y, z): {e}")))?;
    let start_frame = match json.get("start_frame") {
        None => 0,
        Some(v) => v.as_u64().map(|f| f as usize).ok_or_else(|| {
            Error::file(
                path,
                format!("key \"start_frame\" must be a row index, found {v}"),
            )
        })?,
    };
    Ok(Info {
        device: json
            .get("device")
            .and_then(Value::as_str)
            .map(str::to_owned),
        imu_init_gyro_bias: vec3("imu_init_gyro_bias")?,
        imu_acce_bias: vec3("imu_acce_bias")?,
        imu_acce_scale: vec3("imu_acce_scale")?,
        start_calibration,
        start_frame,
    })
}

/// Loads a RoNIN sequence folder (holding `data.hdf5` and `info.json`).
pub fn load(path: &Path, options: &LoadOptions) -> Result<Recording> {
    if options.orientation == Some(OrientationSource::GroundTruth) {
        return Err(Error::Unsupported(format!(
            "{}: RoNIN has no ground-truth orientation of the IMU phone (Tango tracked the \
             body-mounted phone); use the device source",
            path.display()
        )));
    }
    let dir = sequence_dir(path);
    let info_path = dir.join(INFO_FILE);
    let h5 = dir.join(DATA_FILE);
    let info = read_info(&info_path)?;
    let file = Hdf5File::open(&h5)
        .map_err(|e| Error::file(&h5, format!("not a readable HDF5 file: {e}")))?;
    let time = read_dataset(&file, &h5, TIME, 1, None)?;
    let n = time.len();
    let gyro_uncalib = read_dataset(&file, &h5, GYRO_UNCALIB, 3, Some(n))?;
    let acce = read_dataset(&file, &h5, ACCE, 3, Some(n))?;
    let game_rv = read_dataset(&file, &h5, GAME_RV, 4, Some(n))?;
    let tango_pos = read_dataset(&file, &h5, TANGO_POS, 3, Some(n))?;
    let tango_ori = read_dataset(&file, &h5, TANGO_ORI, 4, Some(n))?;
    let all = [
        &time,
        &gyro_uncalib,
        &acce,
        &game_rv,
        &tango_pos,
        &tango_ori,
    ];
    let complete: Vec<bool> = (0..n)
        .map(|i| all.iter().all(|d| d.row(i).iter().all(|v| v.is_finite())))
        .collect();
    if info.start_frame.saturating_add(2) > n {
        return Err(Error::file(
            &info_path,
            format!(
                "start_frame {} leaves fewer than 2 of the {n} rows of {}",
                info.start_frame,
                h5.display()
            ),
        ));
    }

    // The alignment uses the first complete row of the whole file, as RoNIN's loader uses row 0.
    let r0 = complete
        .iter()
        .position(|c| *c)
        .ok_or_else(|| Error::file(&h5, "no complete row"))?;
    let init_rotor =
        tango_ori.quat(&h5, r0)? * info.start_calibration * game_rv.quat(&h5, r0)?.inverse();

    let rows: Vec<usize> = (info.start_frame..n).collect();
    let t: Vec<f64> = rows.iter().map(|&i| time.row(i)[0]).collect();
    let flags: Vec<bool> = rows.iter().map(|&i| complete[i]).collect();
    let stream = Stream::new(&h5, &t, &rows, RowNames::Rows, &flags, MAX_GAP_S)?;
    let kept: Vec<usize> = stream.kept.iter().map(|&k| rows[k]).collect();

    let gyro: Vec<_> = kept
        .iter()
        .map(|&i| gyro_uncalib.vec3(i) - info.imu_init_gyro_bias)
        .collect();
    let force: Vec<_> = kept
        .iter()
        .map(|&i| {
            info.imu_acce_scale
                .component_mul(&(acce.vec3(i) - info.imu_acce_bias))
        })
        .collect();
    let rv: Vec<_> = kept
        .iter()
        .map(|&i| game_rv.quat(&h5, i))
        .collect::<Result<_>>()?;
    let pos: Vec<_> = kept.iter().map(|&i| tango_pos.vec3(i)).collect();
    // Checked for every kept row, although the ground truth does not use them: a zero
    // quaternion in the file is a broken file.
    for &i in &kept {
        tango_ori.quat(&h5, i)?;
    }

    let imu = stream.device_imu(&force, &gyro)?;
    let game_rv100 = stream.orientations_at(&rv, &imu.t)?;
    let orientation = align_heading(&game_rv100, &init_rotor);
    let position = stream.positions_at(&pos, &imu.t)?;
    let ground_truth =
        GroundTruth::from_poses(&imu.t, position, orientation.clone()).in_file(&h5)?;
    stream.recording(
        imu,
        orientation,
        OrientationSource::Device,
        Some(ground_truth),
        metadata(&dir, info.device),
        vec![h5, info_path],
    )
}

/// One HDF5 dataset of `width` values per row, row-major.
struct Columns {
    name: &'static str,
    width: usize,
    values: Vec<f64>,
}

impl Columns {
    fn len(&self) -> usize {
        self.values.len() / self.width
    }

    fn row(&self, i: usize) -> &[f64] {
        &self.values[i * self.width..(i + 1) * self.width]
    }

    fn vec3(&self, i: usize) -> Vector3<f64> {
        let r = self.row(i);
        Vector3::new(r[0], r[1], r[2])
    }

    /// Row `i` as a w, x, y, z quaternion.
    fn quat(&self, h5: &Path, i: usize) -> Result<UnitQuaternion<f64>> {
        let r = self.row(i);
        unit_quat_from_file([r[0], r[1], r[2], r[3]], QuatOrder::Wxyz).map_err(|e| {
            row_error(
                h5,
                RowNames::Rows,
                i,
                format!("{} (w, x, y, z): {e}", self.name),
            )
        })
    }
}

/// Reads dataset `name` as float64 with shape (N,) for `width` 1, else (N, width); `rows` is
/// the N it must have.
fn read_dataset(
    file: &Hdf5File,
    h5: &Path,
    name: &'static str,
    width: usize,
    rows: Option<usize>,
) -> Result<Columns> {
    let err = |msg: String| Error::file(h5, format!("dataset {name}: {msg}"));
    let array = file
        .dataset(name)
        .and_then(|d| d.read_array::<f64>())
        .map_err(|e| err(format!("cannot be read ({e})")))?;
    let shape = array.shape().to_vec();
    let ok = match shape.as_slice() {
        [_] => width == 1,
        [_, w] => *w == width,
        _ => false,
    };
    if !ok {
        let want = if width == 1 {
            "(N,)".to_owned()
        } else {
            format!("(N, {width})")
        };
        return Err(err(format!("has shape {shape:?}, expected {want}")));
    }
    if let Some(n) = rows {
        if shape[0] != n {
            return Err(err(format!("has {} rows but {TIME} has {n}", shape[0])));
        }
    }
    let columns = Columns {
        name,
        width,
        values: array.iter().copied().collect(),
    };
    if columns.len() < 2 {
        return Err(err(format!(
            "has {} rows; at least 2 are needed",
            columns.len()
        )));
    }
    Ok(columns)
}

/// RoNIN metadata: the sequence is the folder name, the phone model from `info.json`, the
/// placement unknown (the IMU phone was anywhere on the body; the authors' "handheld" is a
/// guess), Tango ground truth.
fn metadata(dir: &Path, device: Option<String>) -> Metadata {
    Metadata {
        dataset: "RoNIN".into(),
        sequence: dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        person: None,
        action: Some("walking".into()),
        device,
        placement: None,
        environment: None,
        annotation: Some("Tango".into()),
    }
}

/// RoNIN's split list `<root>/lists/list_{train,val,test_seen,test_unseen}.txt`; a name is the
/// folder `<root>/Data/<name>`.
pub fn split_list(root: &Path, split: Split) -> Result<SplitList> {
    let file = list_file("RoNIN", split, &LISTS)?;
    read_list(
        &root.join("lists").join(file),
        |name| vec![root.join("Data").join(name)],
        is_sequence,
    )
}

fn is_sequence(dir: &Path) -> bool {
    dir.join(DATA_FILE).is_file() && dir.join(INFO_FILE).is_file()
}

/// The sequence folder for a path given as the folder or one of its two files.
fn sequence_dir(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.to_path_buf()
    } else {
        path.parent().map(Path::to_path_buf).unwrap_or_default()
    }
}
