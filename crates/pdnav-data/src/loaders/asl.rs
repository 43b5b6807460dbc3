//! The ETH Zurich ASL CSV layout (`<SEQ>/mav0/<sensor>/data.csv`), shared by EuRoC and TUM-VI.
//!
//! Every file is a numeric table with a `#` header whose first column is a timestamp in
//! nanoseconds. Rows with missing values are dropped (and reported), the times must increase
//! strictly. `mav0/imu0/data.csv` is the same in both datasets: timestamp, gyro x y z (rad/s),
//! accel x y z (m/s², +g up at rest), ~200 Hz; [`read_imu`] brings it to the recording rate
//! (an exact grid at its nominal rate, then the anti-alias decimation). The ground-truth files
//! differ (EuRoC's `state_groundtruth_estimate0` at 200 Hz, TUM-VI's `mocap0` at 120 Hz) but
//! both start with position x y z (m) and quaternion w x y z (IMU -> world).

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::QuatOrder;

use super::rate::{
    check_gaps, check_increasing, implausible_rate, nominal_rate, to_recording_rate,
};
use super::repair::record;
use super::table::{read_table, Table};
use crate::recording::{Repair, RepairKind};
use crate::{Error, Result};

/// Columns of `imu0/data.csv`: timestamp, gyro x y z, accel x y z.
pub(crate) const IMU_COLUMNS: usize = 7;
/// First column of the position (x y z) in the ground-truth files.
pub(crate) const POSITION: usize = 1;
/// First column of the quaternion (w x y z) in the ground-truth files.
pub(crate) const QUATERNION: usize = 4;

const GYRO: usize = 1;
const ACCEL: usize = 4;
const NS_TO_S: f64 = 1e-9;

/// One timestamped file: rows with missing values dropped (and reported), times checked.
pub(crate) struct Stream {
    pub table: Table,
    /// Times (s) of the rows kept.
    pub t: Vec<f64>,
}

impl Stream {
    /// Reads `path` (`columns` fields a line): a missing timestamp is an error, rows with other
    /// missing values are dropped and reported as [`RepairKind::MissingValues`], fewer than two
    /// complete rows or times that do not increase strictly are errors naming the line.
    pub fn read(path: &Path, columns: usize, repairs: &mut Vec<Repair>) -> Result<Stream> {
        let mut table = read_table(path, columns)?;
        if let Some(i) = (0..table.rows()).find(|&i| table.row(i)[0].is_nan()) {
            return Err(Error::parse(path, table.lines[i], "missing timestamp"));
        }
        let missing: Vec<bool> = table.complete.iter().map(|c| !c).collect();
        repairs.extend(record(RepairKind::MissingValues, path, &missing));
        let complete = table.complete.clone();
        table.retain_rows(&complete);
        if table.rows() < 2 {
            return Err(Error::file(path, "fewer than two complete rows"));
        }
        let t: Vec<f64> = (0..table.rows())
            .map(|i| table.row(i)[0] * NS_TO_S)
            .collect();
        check_increasing(path, &t, &table.lines)?;
        Ok(Stream { table, t })
    }

    pub fn path(&self) -> &Path {
        &self.table.path
    }

    /// The nominal rate (a multiple of 100 Hz) and decimation factor; gaps up to `max_gap_s` are
    /// reported as [`RepairKind::TimestampGap`] (the resampling bridges them), longer ones are
    /// errors naming the line.
    pub fn multiple_of_100_hz(
        &self,
        max_gap_s: f64,
        repairs: &mut Vec<Repair>,
    ) -> Result<(f64, usize)> {
        let (rate_hz, factor) = nominal_rate(self.path(), &self.t)?;
        repairs.extend(check_gaps(
            self.path(),
            &self.t,
            &self.table.lines,
            rate_hz,
            max_gap_s,
        )?);
        Ok((rate_hz, factor))
    }

    /// Columns `at..at + 3` of every row.
    pub fn vec3s(&self, at: usize) -> Vec<Vector3<f64>> {
        (0..self.table.rows())
            .map(|i| self.table.vec3(i, at))
            .collect()
    }

    /// The ground-truth positions (columns 1-3).
    pub fn positions(&self) -> Vec<Vector3<f64>> {
        self.vec3s(POSITION)
    }

    /// The ground-truth orientations (columns 4-7, w x y z), or an error naming the line of a
    /// (near) zero quaternion.
    pub fn orientations(&self) -> Result<Vec<UnitQuaternion<f64>>> {
        (0..self.table.rows())
            .map(|i| {
                self.table
                    .quat(i, QUATERNION, QuatOrder::Wxyz, "quaternion w,x,y,z")
            })
            .collect()
    }
}

/// `mav0/imu0/data.csv` at the recording rate, in the IMU frame.
pub(crate) struct Imu {
    /// The first and last native timestamps (s).
    pub native_span: (f64, f64),
    /// The native (nominal) rate (Hz).
    pub rate_hz: f64,
    /// 100 Hz times (s).
    pub t: Vec<f64>,
    /// Specific force (m/s²).
    pub accel: Vec<Vector3<f64>>,
    /// Angular rate (rad/s).
    pub gyro: Vec<Vector3<f64>>,
}

/// Reads an ASL IMU file (gaps up to `max_gap_s` bridged and reported) and decimates it to the
/// recording rate. Timestamps whose rate is no IMU's (not nanoseconds) are an error naming the
/// unit they look like; the ground-truth files are left to their loaders, since motion capture
/// with dropouts has a low median rate of its own.
pub(crate) fn read_imu(path: &Path, max_gap_s: f64, repairs: &mut Vec<Repair>) -> Result<Imu> {
    let imu = Stream::read(path, IMU_COLUMNS, repairs)?;
    if let Some(bad) = implausible_rate(&imu.t, NS_TO_S) {
        return Err(Error::file(
            path,
            format!(
                "the first column (timestamp, nanoseconds in the ASL format) {}; write the \
                 timestamps in nanoseconds",
                bad.describe()
            ),
        ));
    }
    let (rate_hz, factor) = imu.multiple_of_100_hz(max_gap_s, repairs)?;
    let gyro = imu.vec3s(GYRO);
    let accel = imu.vec3s(ACCEL);
    let (t, mut series) = to_recording_rate(path, &imu.t, &[&accel, &gyro], rate_hz, factor)?;
    let gyro = series.pop().unwrap_or_default();
    let accel = series.pop().unwrap_or_default();
    Ok(Imu {
        native_span: (imu.t[0], imu.t[imu.t.len() - 1]),
        rate_hz,
        t,
        accel,
        gyro,
    })
}

impl Imu {
    /// Keeps the samples within `[t0, t1]` (the ground truth's span in `gt_path`); an overlap
    /// shorter than `min_overlap_s` is an error naming `gt_path`.
    pub fn within(mut self, gt_path: &Path, t0: f64, t1: f64, min_overlap_s: f64) -> Result<Imu> {
        // The times increase, so the samples kept are one run.
        let first = self.t.partition_point(|&s| s < t0);
        let end = self.t.partition_point(|&s| s <= t1);
        let overlap = if end > first {
            self.t[end - 1] - self.t[first]
        } else {
            0.0
        };
        if overlap < min_overlap_s {
            return Err(Error::file(
                gt_path,
                format!(
                    "covers {t0:.3}-{t1:.3} s, the IMU {:.3}-{:.3} s: {overlap:.3} s of overlap, \
                     at least {min_overlap_s} s needed",
                    self.native_span.0, self.native_span.1
                ),
            ));
        }
        self.t = self.t[first..end].to_vec();
        self.accel = self.accel[first..end].to_vec();
        self.gyro = self.gyro[first..end].to_vec();
        Ok(self)
    }
}

/// The `mav0` folder of a sequence given as the sequence folder or as `mav0` itself, holding
/// `imu0/data.csv` and `<ground_truth>/data.csv`.
pub(crate) fn mav0_root(path: &Path, ground_truth: &str) -> Option<PathBuf> {
    [path.join("mav0"), path.to_path_buf()]
        .into_iter()
        .find(|root| {
            root.join("imu0").join("data.csv").is_file()
                && root.join(ground_truth).join("data.csv").is_file()
        })
}

/// The sequence folder's name (the folder above `mav0`).
pub(crate) fn sequence_folder_name(root: &Path) -> String {
    let seq_dir = if root.file_name().is_some_and(|n| n == "mav0") {
        root.parent().unwrap_or(root)
    } else {
        root
    };
    seq_dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}
