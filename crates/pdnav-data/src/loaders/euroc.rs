//! EuRoC MAV (ETH Zurich ASL format): `mav0/imu0/data.csv` (timestamp ns, gyro xyz rad/s,
//! accel xyz m/s², 200 Hz, IMU frame) and `mav0/state_groundtruth_estimate0/data.csv`
//! (timestamp ns, position xyz m, quaternion **w, x, y, z** IMU -> world, velocity, biases).
//!
//! The ground-truth estimate is expressed for the IMU itself (frame S of `q_RS`), so no
//! IMU-to-body rotation or lag is applied (the world-frame specific force then averages close
//! to (0, 0, g)). The IMU goes from 200 Hz to 100 Hz through an exact 200 Hz grid and the
//! anti-alias decimation; the ground truth is interpolated onto the 100 Hz times (positions
//! linearly, orientations by slerp) over the span both streams cover. Velocity labels are the
//! central differences of those positions, as for every source (the file's own velocity column
//! agrees with them). There is no phone fusion, so only the `ground-truth` orientation source
//! exists.

use std::path::Path;

use nalgebra::UnitQuaternion;
use pdnav_core::geometry::QuatOrder;
use pdnav_core::signal::{resample_linear, resample_slerp};

use super::options::LoadOptions;
use super::rate::{check_gaps, check_increasing, nominal_rate, to_recording_rate};
use super::repair::record;
use super::table::{read_table, Table};
use crate::error::InFile;
use crate::loaders::detect::euroc_root;
use crate::recording::{
    Calibration, GroundTruth, Metadata, OrientationSource, Provenance, Recording, Repair,
    RepairKind,
};
use crate::{Error, Result};

/// Columns of `imu0/data.csv`.
pub const IMU_COLUMNS: usize = 7;
/// Columns of `state_groundtruth_estimate0/data.csv`.
pub const GT_COLUMNS: usize = 17;
/// Longest IMU gap bridged by interpolation (s).
pub const MAX_IMU_GAP_S: f64 = 0.1;
/// Longest ground-truth gap bridged by interpolation (s).
pub const MAX_GT_GAP_S: f64 = 2.0;
/// Shortest usable overlap of IMU and ground truth (s).
pub const MIN_OVERLAP_S: f64 = 1.0;
/// The IMU of the EuRoC MAV.
pub const DEVICE: &str = "ADIS16448";

const NS_TO_S: f64 = 1e-9;

/// Loads a EuRoC sequence given as its folder (holding `mav0/`) or as `mav0` itself.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Recording> {
    let root = euroc_root(path).ok_or_else(|| {
        Error::file(
            path,
            "not a EuRoC sequence: needs mav0/imu0/data.csv and \
             mav0/state_groundtruth_estimate0/data.csv",
        )
    })?;
    let source = options
        .orientation
        .unwrap_or(OrientationSource::GroundTruth);
    if source == OrientationSource::Device {
        return Err(Error::Unsupported(format!(
            "{}: EuRoC has no device orientation (no phone fusion); use the ground-truth source",
            path.display()
        )));
    }
    let imu_path = root.join("imu0").join("data.csv");
    let gt_path = root.join("state_groundtruth_estimate0").join("data.csv");
    let mut repairs = Vec::new();

    let imu = Stream::read(&imu_path, IMU_COLUMNS, MAX_IMU_GAP_S, &mut repairs)?;
    let gyro: Vec<_> = (0..imu.table.rows())
        .map(|i| imu.table.vec3(i, 1))
        .collect();
    let accel: Vec<_> = (0..imu.table.rows())
        .map(|i| imu.table.vec3(i, 4))
        .collect();
    let (t100, series) =
        to_recording_rate(&imu_path, &imu.t, &[&accel, &gyro], imu.rate_hz, imu.factor)?;

    let gt = Stream::read(&gt_path, GT_COLUMNS, MAX_GT_GAP_S, &mut repairs)?;
    let (gt_t0, gt_t1) = (gt.t[0], gt.t[gt.t.len() - 1]);
    let keep: Vec<usize> = (0..t100.len())
        .filter(|&k| t100[k] >= gt_t0 && t100[k] <= gt_t1)
        .collect();
    let overlap = match (keep.first(), keep.last()) {
        (Some(&a), Some(&b)) => t100[b] - t100[a],
        _ => 0.0,
    };
    if overlap < MIN_OVERLAP_S {
        return Err(Error::file(
            &gt_path,
            format!(
                "covers {gt_t0:.3}-{gt_t1:.3} s, the IMU {:.3}-{:.3} s: {overlap:.3} s of overlap, \
                 at least {MIN_OVERLAP_S} s needed",
                imu.t[0],
                imu.t[imu.t.len() - 1]
            ),
        ));
    }
    let t: Vec<f64> = keep.iter().map(|&k| t100[k]).collect();
    let gyro100: Vec<_> = keep.iter().map(|&k| series[1][k]).collect();
    let accel100: Vec<_> = keep.iter().map(|&k| series[0][k]).collect();
    let ground_truth = ground_truth(&gt, &t)?;

    Recording::from_device_frame(
        t,
        accel100,
        gyro100,
        ground_truth.orientation.clone(),
        source,
        Some(ground_truth),
        metadata(&root),
        Provenance {
            files: vec![imu_path.clone(), gt_path],
            native_rate_hz: imu.rate_hz,
            calibration: Calibration::from_dataset(),
            repairs,
        },
    )
    .in_file(&imu_path)
}

/// One timestamped file: rows with missing values dropped (and reported), times checked.
struct Stream {
    table: Table,
    t: Vec<f64>,
    rate_hz: f64,
    factor: usize,
}

impl Stream {
    fn read(
        path: &Path,
        columns: usize,
        max_gap_s: f64,
        repairs: &mut Vec<Repair>,
    ) -> Result<Stream> {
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
        let (rate_hz, factor) = nominal_rate(path, &t)?;
        repairs.extend(check_gaps(path, &t, &table.lines, rate_hz, max_gap_s)?);
        Ok(Stream {
            table,
            t,
            rate_hz,
            factor,
        })
    }
}

/// Ground-truth poses on the times `t` (within the file's span), with labels.
fn ground_truth(gt: &Stream, t: &[f64]) -> Result<GroundTruth> {
    let path = &gt.table.path;
    let position: Vec<_> = (0..gt.table.rows()).map(|i| gt.table.vec3(i, 1)).collect();
    let orientation = (0..gt.table.rows())
        .map(|i| gt.table.quat(i, 4, QuatOrder::Wxyz, "quaternion w,x,y,z"))
        .collect::<Result<Vec<UnitQuaternion<f64>>>>()?;
    let position = resample_linear(&gt.t, &position, t).in_file(path)?;
    let orientation = resample_slerp(&gt.t, &orientation, t).in_file(path)?;
    GroundTruth::from_poses(t, position, orientation).in_file(path)
}

/// EuRoC metadata: the sequence name is the folder above `mav0`.
fn metadata(root: &Path) -> Metadata {
    let seq_dir = if root.file_name().is_some_and(|n| n == "mav0") {
        root.parent().unwrap_or(root)
    } else {
        root
    };
    let sequence = seq_dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let environment = if sequence.starts_with("MH") {
        Some("machine hall".to_owned())
    } else if sequence.starts_with('V') {
        Some("Vicon room".to_owned())
    } else {
        None
    };
    Metadata {
        dataset: "EuRoC".into(),
        sequence,
        person: None,
        action: Some("flying".into()),
        device: Some(DEVICE.into()),
        placement: Some("micro aerial vehicle".into()),
        environment,
        annotation: Some("EuRoC ground-truth estimate".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loaders::imu_to_body;
    use pdnav_core::io::shared_data::shared_data_or_skip;

    /// The loader assumes the ground truth is the IMU's own pose; the data agree: fitting the gyro
    /// to the ground truth's body rate finds no rotation and no lag.
    #[test]
    fn real_euroc_ground_truth_is_in_the_imu_frame() {
        let Some(root) = shared_data_or_skip("real_euroc_ground_truth_is_in_the_imu_frame") else {
            return;
        };
        let rec = load(
            &root.join("euroc").join("V1_02_medium"),
            &LoadOptions::default(),
        )
        .unwrap();
        let gt = rec.ground_truth.as_ref().unwrap();
        let w_body = imu_to_body::body_rate(&gt.orientation, &rec.t).unwrap();
        let n = rec.len();
        let fit = imu_to_body::estimate(
            &w_body,
            &rec.angular_rate_device,
            &vec![false; n],
            &vec![false; n],
            5,
        )
        .unwrap();
        assert_eq!(fit.lag, 0);
        assert!(
            fit.rotation.angle().to_degrees() < 1.0,
            "{}",
            fit.rotation.angle().to_degrees()
        );
    }
}
