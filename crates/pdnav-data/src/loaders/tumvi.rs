//! TUM-VI (Schubert et al., *The TUM VI benchmark for evaluating visual-inertial odometry*, IROS
//! 2018; CC BY 4.0) in the ASL layout EuRoC uses: `mav0/imu0/data.csv` (timestamp ns, gyro x y z
//! rad/s, accel x y z m/s², ~200 Hz, gyro first) and `mav0/mocap0/data.csv` (timestamp ns,
//! position x y z m, quaternion **w, x, y, z**, 120 Hz) on one clock. A person carries the sensor
//! rig (its Bosch BMI160 IMU) by hand through a motion-capture room.
//!
//! * The motion capture is the pose of the IMU itself, calibrated by the dataset: no IMU-to-body
//!   rotation or lag is applied. Checked on rooms 1-4 (`tumvi_real.rs` and the test below): the
//!   world-frame specific force averages (0.00-0.02, 0.01, 9.77-9.78) m/s², the rotated gyro
//!   matches the ground truth's angular velocity to a median 0.08-0.09 rad/s (of 1.2-1.6 rms),
//!   and a fit finds a rotation of 0.07-0.21° and no lag.
//! * The IMU goes to 100 Hz as EuRoC's (an exact 200 Hz grid, then the anti-alias decimation);
//!   the motion capture is interpolated onto the 100 Hz times (positions linearly, orientations
//!   by slerp) over the span both cover.
//! * **Dropouts.** The motion capture loses the rig now and then, for up to 2.5 s in rooms 1-4
//!   (3.2 s in room6). A gap of at most [`MAX_INTERPOLATED_GAP_S`] is bridged by the
//!   interpolation and reported (`timestamp-gap`); a longer one, up to [`MAX_DROPOUT_S`], is
//!   bridged with the IMU (`dropout`: orientations along the gyro, positions along the
//!   world-frame accelerometer, meeting the motion capture in position and velocity at both
//!   ends) and reported as `ground-truth-dropout`. Longer gaps, or more than
//!   [`MAX_DROPOUT_FRACTION`] of the recording in dropouts, are errors. A dropout at either end
//!   of the motion capture shortens the span instead.
//! * **Orientation sources**: `ground-truth` (default) is the motion capture; `device` is pdnav's
//!   own IMU-only attitude filter (TUM-VI records no fused attitude), turned about z so that its
//!   heading equals the ground truth's at the first good sample, as OxIOD's device source.

use std::path::Path;

use nalgebra::UnitQuaternion;
use pdnav_core::signal::{resample_linear, resample_slerp};

use super::asl::{read_imu, sequence_folder_name, Imu, Stream};
use super::detect::tumvi_root;
use super::dropout;
use super::heading::align_heading;
use super::options::LoadOptions;
use super::rate::{median_interval, GAP_PERIODS};
use crate::attitude::{estimate_attitude, AttitudeConfig};
use crate::error::InFile;
use crate::recording::{
    Calibration, GroundTruth, Metadata, OrientationSource, Provenance, Recording, Repair,
    RepairKind, RECORDING_RATE_HZ,
};
use crate::{Error, Result};

/// The folder under `mav0` holding the motion capture.
pub const MOCAP_FOLDER: &str = "mocap0";
/// Columns of `mocap0/data.csv`: timestamp, position x y z, quaternion w x y z.
pub const MOCAP_COLUMNS: usize = 8;
/// Longest IMU gap bridged by interpolation (s).
pub const MAX_IMU_GAP_S: f64 = 0.1;
/// Longest motion-capture gap bridged by plain interpolation (s); longer gaps are dropouts,
/// bridged with the IMU. The rig is shaken by hand (ω about 1.2-1.6 rad/s rms), so interpolation
/// fails fast. Measured on rooms 1-4 by cutting clean stretches out (`tumvi_real.rs`, worst of
/// 12 cuts): across 0.03 s slerp is off by at most 0.3° and the chord by 1 mm, across 0.1 s by
/// 1.5° and 6 mm, across 0.25 s by 8° and 3 cm; the IMU bridge stays within 0.6° and 1 mm up
/// to 0.5 s, and 1.2° and 3 cm at 3 s.
pub const MAX_INTERPOLATED_GAP_S: f64 = 0.05;
/// Longest motion-capture dropout bridged with the IMU (s): above the longest of the dataset
/// (3.2 s, room6); the bridge's error grows with the length (docs/DATA.md).
pub const MAX_DROPOUT_S: f64 = 4.0;
/// Largest fraction of the recording's span that may lie in IMU-bridged dropouts: beyond it the
/// ground truth would be more IMU than motion capture.
pub const MAX_DROPOUT_FRACTION: f64 = 0.25;
/// Shortest usable overlap of IMU and motion capture (s).
pub const MIN_OVERLAP_S: f64 = 1.0;
/// The dataset's name.
pub const DATASET: &str = "TUM-VI";
/// The device of the prompt.
pub const DEVICE: &str = "TUM-VI sensor rig";

/// Loads a TUM-VI sequence given as its folder (holding `mav0/`) or as `mav0` itself.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Recording> {
    let root = tumvi_root(path).ok_or_else(|| {
        Error::file(
            path,
            "not a TUM-VI sequence: needs mav0/imu0/data.csv and mav0/mocap0/data.csv",
        )
    })?;
    let source = options
        .orientation
        .unwrap_or(OrientationSource::GroundTruth);
    let imu_path = root.join("imu0").join("data.csv");
    let mocap_path = root.join(MOCAP_FOLDER).join("data.csv");
    let mut repairs = Vec::new();

    let imu = read_imu(&imu_path, MAX_IMU_GAP_S, &mut repairs)?;
    let mocap = Stream::read(&mocap_path, MOCAP_COLUMNS, &mut repairs)?;
    let (t0, t1) = covered_span(&mocap)?;
    let mut imu = imu.within(&mocap_path, t0, t1, MIN_OVERLAP_S)?;
    let span = |t: &[f64]| (t[0], t[t.len() - 1]);
    let mut gaps = Gaps::find(&mocap, span(&imu.t))?;
    let mut flagged = gaps.flag(&imu.t);
    // The recording starts and ends on a good sample: the first 100 Hz sample can fall into a
    // dropout that starts one row into the covered span.
    if let (Some(a), Some(b)) = (
        flagged.iter().position(|f| !f),
        flagged.iter().rposition(|f| !f),
    ) {
        if a > 0 || b + 1 < flagged.len() {
            let (ta, tb) = (imu.t[a], imu.t[b]);
            imu = imu.within(&mocap_path, ta, tb, MIN_OVERLAP_S)?;
            gaps = Gaps::find(&mocap, span(&imu.t))?;
            flagged = gaps.flag(&imu.t);
        }
    }
    repairs.extend(gaps.repairs(&mocap_path));

    let mut position =
        resample_linear(&mocap.t, &mocap.positions(), &imu.t).in_file(&mocap_path)?;
    let mut orientation =
        resample_slerp(&mocap.t, &mocap.orientations()?, &imu.t).in_file(&mocap_path)?;
    if flagged.contains(&true) {
        dropout::bridge(
            &imu.t,
            &mut position,
            &mut orientation,
            &imu.accel,
            &imu.gyro,
            &flagged,
        )
        .in_file(&mocap_path)?;
    }
    let ground_truth =
        GroundTruth::from_poses(&imu.t, position, orientation).in_file(&mocap_path)?;
    let first_good = flagged.iter().position(|f| !f).unwrap_or(0);
    let orientation = match source {
        OrientationSource::GroundTruth => ground_truth.orientation.clone(),
        OrientationSource::Device => {
            device_orientation(&imu, &ground_truth.orientation, first_good)
        }
    };

    Recording::from_device_frame(
        imu.t,
        imu.accel,
        imu.gyro,
        orientation,
        source,
        Some(ground_truth),
        metadata(&root),
        Provenance {
            files: vec![imu_path.clone(), mocap_path],
            native_rate_hz: imu.rate_hz,
            calibration: Calibration::from_dataset(),
            repairs,
            notes: Vec::new(),
        },
    )
    .in_file(&imu_path)
}

/// pdnav's own attitude from the IMU alone (the one place it is called), turned about z so that
/// its heading equals the ground truth's at sample `k0` ([`super::heading`]).
fn device_orientation(
    imu: &Imu,
    ground_truth: &[UnitQuaternion<f64>],
    k0: usize,
) -> Vec<UnitQuaternion<f64>> {
    let attitude = estimate_attitude(
        &AttitudeConfig::default(),
        &imu.accel,
        &imu.gyro,
        None,
        1.0 / RECORDING_RATE_HZ,
    )
    .orientation;
    match (attitude.get(k0), ground_truth.get(k0)) {
        (Some(a), Some(g)) => {
            let offset = g * a.inverse();
            align_heading(&attitude, &offset)
        }
        _ => attitude,
    }
}

/// The span the motion capture covers (s): from the first row followed by no dropout to the last
/// row preceded by none (a dropout at either end shortens the span instead of being bridged).
fn covered_span(mocap: &Stream) -> Result<(f64, f64)> {
    let t = &mocap.t;
    let dropout = |i: usize| t[i + 1] - t[i] > MAX_INTERPOLATED_GAP_S;
    match (
        (0..t.len() - 1).find(|&i| !dropout(i)),
        (0..t.len() - 1).rev().find(|&i| !dropout(i)),
    ) {
        (Some(first), Some(last)) => Ok((t[first], t[last + 1])),
        _ => Err(Error::file(
            mocap.path(),
            format!(
                "every interval is a dropout longer than {MAX_INTERPOLATED_GAP_S} s: no motion \
                 capture to interpolate"
            ),
        )),
    }
}

/// The motion capture's gaps (intervals longer than [`GAP_PERIODS`] periods) that overlap the
/// recording's span.
struct Gaps {
    rate_hz: f64,
    /// `(start, end)` times (s) of the gaps bridged by interpolation.
    short: Vec<(f64, f64)>,
    /// `(start, end)` times (s) of the dropouts bridged with the IMU.
    long: Vec<(f64, f64)>,
}

impl Gaps {
    /// Classifies the gaps of `mocap` overlapping `span`. A gap longer than [`MAX_DROPOUT_S`], or
    /// more than [`MAX_DROPOUT_FRACTION`] of the span in dropouts, is an error (naming the line
    /// of the gap).
    fn find(mocap: &Stream, span: (f64, f64)) -> Result<Gaps> {
        let path = mocap.path();
        let t = &mocap.t;
        let lines = &mocap.table.lines;
        let period = median_interval(t).ok_or_else(|| Error::file(path, "no sample interval"))?;
        let mut gaps = Gaps {
            rate_hz: 1.0 / period,
            short: Vec::new(),
            long: Vec::new(),
        };
        for i in 0..t.len() - 1 {
            let (a, b) = (t[i], t[i + 1]);
            let gap = b - a;
            if b <= span.0 || a >= span.1 || gap <= GAP_PERIODS * period {
                continue;
            }
            if gap > MAX_DROPOUT_S {
                return Err(Error::parse(
                    path,
                    lines[i + 1],
                    format!(
                        "motion-capture dropout of {gap:.3} s after line {}; at most \
                         {MAX_DROPOUT_S} s can be bridged",
                        lines[i]
                    ),
                ));
            }
            if gap > MAX_INTERPOLATED_GAP_S {
                gaps.long.push((a, b));
            } else {
                gaps.short.push((a, b));
            }
        }
        let dropped: f64 = gaps
            .long
            .iter()
            .map(|&(a, b)| b.min(span.1) - a.max(span.0))
            .sum();
        let length = span.1 - span.0;
        if dropped > MAX_DROPOUT_FRACTION * length {
            return Err(Error::file(
                path,
                format!(
                    "{dropped:.2} s of the {length:.2} s recorded are in {} dropouts longer than \
                     {MAX_INTERPOLATED_GAP_S} s ({:.0} %); at most {:.0} % can be bridged",
                    gaps.long.len(),
                    100.0 * dropped / length,
                    100.0 * MAX_DROPOUT_FRACTION
                ),
            ));
        }
        Ok(gaps)
    }

    /// The repairs: `timestamp-gap` for the interpolated gaps, `ground-truth-dropout` for the
    /// IMU-bridged ones, each counting the rows missing at the motion capture's rate.
    fn repairs(&self, path: &Path) -> Vec<Repair> {
        let record = |kind: RepairKind, gaps: &[(f64, f64)]| {
            let missing: Vec<usize> = gaps
                .iter()
                .map(|(a, b)| (((b - a) * self.rate_hz).round() as usize).saturating_sub(1))
                .collect();
            (!gaps.is_empty()).then(|| Repair {
                kind,
                file: path.to_path_buf(),
                samples: missing.iter().sum(),
                longest_run: missing.iter().copied().max().unwrap_or(0),
            })
        };
        [
            record(RepairKind::TimestampGap, &self.short),
            record(RepairKind::GroundTruthDropout, &self.long),
        ]
        .into_iter()
        .flatten()
        .collect()
    }

    /// For each time of `t` (increasing), whether it lies strictly inside a dropout.
    fn flag(&self, t: &[f64]) -> Vec<bool> {
        t.iter()
            .map(|&s| self.long.iter().any(|&(a, b)| s > a && s < b))
            .collect()
    }
}

/// TUM-VI metadata: the sequence is the folder name without `dataset-` and the resolution
/// suffix (`dataset-room1_512` -> `room1`).
fn metadata(root: &Path) -> Metadata {
    let folder = sequence_folder_name(root);
    let name = folder.strip_prefix("dataset-").unwrap_or(&folder);
    let sequence = name.split('_').next().unwrap_or(name).to_owned();
    let environment = sequence
        .starts_with("room")
        .then(|| "motion-capture room".to_owned());
    Metadata {
        dataset: DATASET.into(),
        sequence,
        person: None,
        action: Some("walking".into()),
        device: Some(DEVICE.into()),
        placement: Some("handheld".into()),
        environment,
        annotation: Some("motion capture".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loaders::imu_to_body;
    use pdnav_core::io::shared_data::shared_data_or_skip;

    #[test]
    fn sequence_names_drop_the_prefix_and_resolution() {
        let m = metadata(Path::new("/d/tumvi/dataset-room3_512/mav0"));
        assert_eq!(m.sequence, "room3");
        assert_eq!(m.environment.as_deref(), Some("motion-capture room"));
        assert_eq!(
            metadata(Path::new("x/dataset-corridor1_512_16")).sequence,
            "corridor1"
        );
        assert_eq!(
            metadata(Path::new("x/dataset-corridor1_512_16")).environment,
            None
        );
        assert_eq!(metadata(Path::new("x/myroom")).sequence, "myroom");
    }

    /// The loader takes the motion capture as the IMU's own pose; the data agree: fitting the
    /// gyro to the ground truth's body rate finds no rotation and no lag, on every room.
    #[test]
    fn real_tumvi_motion_capture_is_the_imu_pose() {
        let Some(root) = shared_data_or_skip("real_tumvi_motion_capture_is_the_imu_pose") else {
            return;
        };
        for room in 1..=4 {
            let dir = root.join("tumvi").join(format!("dataset-room{room}_512"));
            if !dir.is_dir() {
                eprintln!("SKIPPED room{room}: {} not found", dir.display());
                continue;
            }
            let rec = load(&dir, &LoadOptions::default()).unwrap();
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
            let angle = fit.rotation.angle().to_degrees();
            eprintln!(
                "room{room}: IMU -> mocap {angle:.2}°, lag {}, bias {:?}, median residual {:.3}",
                fit.lag,
                fit.bias_body.as_slice(),
                fit.median_residual
            );
            assert_eq!(fit.lag, 0, "room{room}");
            assert!(angle < 1.0, "room{room}: {angle}°");
        }
    }
}
