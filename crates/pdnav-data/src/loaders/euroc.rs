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

use pdnav_core::signal::{resample_linear, resample_slerp};

use super::asl::{read_imu, sequence_folder_name, Stream};
use super::options::LoadOptions;
use crate::error::InFile;
use crate::loaders::detect::euroc_root;
use crate::recording::{
    Calibration, GroundTruth, Metadata, OrientationSource, Provenance, Recording,
};
use crate::{Error, Result};

/// Columns of `imu0/data.csv`.
pub const IMU_COLUMNS: usize = super::asl::IMU_COLUMNS;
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

    let imu = read_imu(&imu_path, MAX_IMU_GAP_S, &mut repairs)?;
    let gt = Stream::read(&gt_path, GT_COLUMNS, &mut repairs)?;
    gt.multiple_of_100_hz(MAX_GT_GAP_S, &mut repairs)?;
    let (gt_t0, gt_t1) = (gt.t[0], gt.t[gt.t.len() - 1]);
    let imu = imu.within(&gt_path, gt_t0, gt_t1, MIN_OVERLAP_S)?;
    let ground_truth = ground_truth(&gt, &imu.t)?;

    Recording::from_device_frame(
        imu.t,
        imu.accel,
        imu.gyro,
        ground_truth.orientation.clone(),
        source,
        Some(ground_truth),
        metadata(&root),
        Provenance {
            files: vec![imu_path.clone(), gt_path],
            native_rate_hz: imu.rate_hz,
            calibration: Calibration::from_dataset(),
            repairs,
            notes: Vec::new(),
        },
    )
    .in_file(&imu_path)
}

/// Ground-truth poses on the times `t` (within the file's span), with labels.
fn ground_truth(gt: &Stream, t: &[f64]) -> Result<GroundTruth> {
    let path = gt.path();
    let position = resample_linear(&gt.t, &gt.positions(), t).in_file(path)?;
    let orientation = resample_slerp(&gt.t, &gt.orientations()?, t).in_file(path)?;
    GroundTruth::from_poses(t, position, orientation).in_file(path)
}

/// EuRoC metadata: the sequence name is the folder above `mav0`.
fn metadata(root: &Path) -> Metadata {
    let sequence = sequence_folder_name(root);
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
