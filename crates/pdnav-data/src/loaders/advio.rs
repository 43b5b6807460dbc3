//! ADVIO (Cortés et al., *ADVIO: An authentic dataset for visual-inertial odometry*, ECCV 2018):
//! an iPhone on a hand-held rig walked through a mall, a metro station, offices and outdoors.
//! Licence CC BY-NC 4.0: weights trained on it inherit the non-commercial restriction.
//!
//! Files of a sequence folder `advio-NN/` (headerless CSV, time in seconds):
//! `ground-truth/pose.csv` (t, position x y z in m, quaternion: 4 values), `iphone/accelerometer.csv`
//! and `iphone/gyro.csv` (t, x y z; m/s² with gravity on the up axis (+9.8 at rest), rad/s; device
//! frame; ~102 Hz and ~100 Hz, *not* co-sampled), `iphone/arkit.csv` (t, position 3, quaternion 4:
//! Apple ARKit's own track, 60 Hz).
//!
//! The conventions, each proven on the real data by `tests/pdnav_data/advio_real.rs` (the
//! measurements are in docs/DATA.md):
//! * **Quaternion**: read `w, x, y, z` (ADVIO's documentation) it is world -> camera; its inverse
//!   (camera -> world) is what the gyro follows ([`PoseQuaternion::WxyzInverted`]). Its world is
//!   gravity-aligned with **z up**.
//! * **Positions**: y is up, and the file's axes are **left-handed**: `(x, up, y)` of a
//!   right-handed map frame, as ADVIO's own tools reorder their fix points. The right-handed z-up
//!   world is `(x, z, y)` ([`PositionAxes::SwapYz`]); the proper turn `(x, -z, y)` of a right-handed
//!   y-up frame would mirror the walk (the rig would turn left while walking right).
//! * **Heading**: the positions' map frame and the orientations' world differ by a rotation about
//!   z that changes from sequence to sequence; it is estimated per recording ([`HeadingMethod`]).
//!
//! What this loader does, in order:
//! 1. Reads the accelerometer and the gyroscope, drops rows with missing values (reported), checks
//!    the timestamps, and brings both onto one 100 Hz grid over their common span: each is
//!    interpolated linearly onto an exact grid at a multiple of 100 Hz (the accelerometer's 102 Hz
//!    goes to 200 Hz) and decimated behind pdnav-core's anti-alias filter.
//! 2. Reads the ground truth (the pose of the rig's camera) with the conventions above.
//! 3. Calibrates: the gyro against the body rate of the ground-truth orientations for every lag
//!    of ±[`MAX_LAG_SAMPLES`] (`imu_to_body`, as for OxIOD) gives the IMU's time offset (about
//!    −0.3 s: the IMU's stamps are early) and a first IMU-to-camera rotation. The gyro leaves that
//!    rotation's tilt nearly free (walking turns about one axis): it is refined with the
//!    accelerometer, a weighted Wahba fit of the gyro against the body rate *and* the one-second
//!    mean specific force against the ground truth's "up" in the camera frame. A lag at the search
//!    limit or a gyro residual above [`MAX_FIT_RESIDUAL_RAD_S`] is an error.
//! 4. Pairs each IMU sample with the ground truth at its own time minus the lag (positions
//!    interpolated linearly, orientations by slerp) over the span both cover, turns the positions
//!    into the orientations' world by the estimated heading, and builds the ground truth
//!    `q_camera→world · R_imu→camera` with its labels.
//! 5. Orientation sources: `ground-truth` (the default, as for every source with a ground truth);
//!    `device`: ADVIO records no phone attitude, so it is pdnav's own attitude filter on the IMU
//!    ([`device_attitude`]), turned about z to the ground truth's heading at the first sample.
//! 6. Flags the spans where the ground truth moves faster than a pedestrian walks
//!    ([`non_pedestrian_spans`]: a vehicle carrying the rig, as a metro train would, whose motion
//!    the IMU does not see, or a jump in the ground truth) as a `non-pedestrian-speed` entry of
//!    the repairs. Nothing is changed there: it is a flag. The metro sequences are also named by
//!    their environment, `metro station` ([`is_metro`]).
//!
//! [`arkit_trajectory`] reads `iphone/arkit.csv` as a reference trajectory in a z-up world (its
//! heading and origin are ARKit's own: compare it after a yaw + translation alignment), and
//! [`calibrate_arkit`] measures its clock against a loaded recording's IMU.

use std::ops::Range;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pdnav_core::geometry::{angular_velocity, AngularVelocityFrame, QuatOrder};
use pdnav_core::signal::{decimate_vec3, resample_linear, resample_slerp, uniform_grid};
use pdnav_core::trajectory::Trajectory;

use super::detect::advio_root;
use super::heading::align_heading;
use super::imu_to_body::{self, ImuToBody};
use super::options::LoadOptions;
use super::repair::flagged_runs;
use super::synced::Stream;
use super::table::{read_table, Table};
use crate::error::InFile;
use crate::recording::{
    Calibration, CalibrationFit, CalibrationMethod, GroundTruth, Metadata, OrientationSource,
    Provenance, Recording, Repair, RepairKind, RECORDING_RATE_HZ,
};
use crate::{Error, Result};

/// Columns of `ground-truth/pose.csv`: t, position x, y, z, quaternion (4).
pub const POSE_COLUMNS: usize = 8;
/// Columns of `iphone/accelerometer.csv` and `iphone/gyro.csv`: t, x, y, z.
pub const IMU_COLUMNS: usize = 4;
/// Columns of `iphone/arkit.csv`: t, position x, y, z, quaternion (4).
pub const ARKIT_COLUMNS: usize = 8;
/// Lags searched by the calibration, in 100 Hz samples either way (±0.6 s).
pub const MAX_LAG_SAMPLES: i64 = 60;
/// Above this median gyro-vs-ground-truth residual (rad/s) the calibration failed (the real
/// sequences fit to 0.02-0.13 rad/s).
pub const MAX_FIT_RESIDUAL_RAD_S: f64 = 0.3;
/// Longest gap in the IMU files bridged by interpolation (s).
pub const MAX_IMU_GAP_S: f64 = 0.1;
/// Longest gap in the ground truth bridged by interpolation (s).
pub const MAX_GT_GAP_S: f64 = 0.5;
/// Longest gap in the ARKit track accepted (s): ARKit loses tracking now and then.
pub const MAX_ARKIT_GAP_S: f64 = 2.0;
/// Shortest usable span covered by the accelerometer, the gyroscope and the ground truth (s).
pub const MIN_OVERLAP_S: f64 = 5.0;
/// Window of the mean specific force and ground-truth "up" in the tilt refinement, and of the
/// ground-truth velocity in the heading estimates (s).
pub const MEAN_WINDOW_S: f64 = 1.0;
/// Angular noise assumed for a one-second mean specific-force direction (rad) when it is weighed
/// against the gyro residual in the tilt refinement (the real sequences fit to about 1°).
pub const TILT_NOISE_RAD: f64 = 0.02;
/// Horizontal ground-truth speed (m/s) above which a sample counts as walking for the heading.
pub const WALKING_SPEED_M_S: f64 = 0.5;
/// Below this concentration of the camera-axis-to-walking-direction angle the camera axis does
/// not give the heading ([`HeadingMethod::VelocityChange`] is used instead).
pub const MIN_CAMERA_CONCENTRATION: f64 = 0.5;
/// Span of the velocity changes compared in [`HeadingMethod::VelocityChange`] (s).
pub const VELOCITY_CHANGE_S: f64 = 4.0;
/// Ground-truth speed (m/s, averaged over [`SPEED_WINDOW_S`]) above which the rig is not
/// carried by a walking person: brisk walking is below 2 m/s (ADVIO's walks stay below 2.8 m/s
/// but for two one-second bursts, in advio-08 and advio-09).
pub const PEDESTRIAN_SPEED_M_S: f64 = 3.0;
/// Window over which the ground-truth speed is averaged for that test (s).
pub const SPEED_WINDOW_S: f64 = 1.0;
/// Each flagged span is widened by this much on both sides (s): a train accelerates at about
/// 1 m/s², so it moves slower than [`PEDESTRIAN_SPEED_M_S`] for about 3 s after leaving and
/// before stopping.
pub const FAST_SPAN_MARGIN_S: f64 = 3.0;
/// The phone whose sensors are recorded (the ADVIO paper's rig).
pub const DEVICE: &str = "iPhone 6s";
/// The gravity the tilt refinement aligns to (m/s²); only its direction matters.
const G: f64 = 9.81;
/// A ground-truth step faster than this (rad/s) is no hand-held motion.
const FAST_STEP_RAD_S: f64 = 20.0;

const T: usize = 0;
const XYZ: usize = 1;
const QUAT: usize = 4;

/// How the four quaternion values of `pose.csv` are read into camera -> world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseQuaternion {
    /// `w, x, y, z`, inverted: the proven reading (its world is z up).
    WxyzInverted,
    /// `w, x, y, z` as camera -> world: the gyro does not follow it.
    Wxyz,
    /// `x, y, z, w` as camera -> world: the gyro follows it (it is the proven reading turned by
    /// a fixed rotation), but its world has gravity along x.
    Xyzw,
    /// `x, y, z, w`, inverted: the gyro does not follow it.
    XyzwInverted,
}

impl PoseQuaternion {
    fn read(self, table: &Table, i: usize) -> Result<UnitQuaternion<f64>> {
        let (order, inverted) = match self {
            PoseQuaternion::WxyzInverted => (QuatOrder::Wxyz, true),
            PoseQuaternion::Wxyz => (QuatOrder::Wxyz, false),
            PoseQuaternion::Xyzw => (QuatOrder::Xyzw, false),
            PoseQuaternion::XyzwInverted => (QuatOrder::Xyzw, true),
        };
        let q = table.quat(i, QUAT, order, "quaternion")?;
        Ok(if inverted { q.inverse() } else { q })
    }
}

/// How the positions of `pose.csv` (y up) are brought to a right-handed z-up frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PositionAxes {
    /// `(x, y, z) -> (x, z, y)`: the file's axes are left-handed (the proven convention).
    SwapYz,
    /// `(x, y, z) -> (x, -z, y)`, the proper +90° turn about x of a right-handed y-up frame:
    /// mirrors ADVIO's walks.
    RotateYUp,
}

impl PositionAxes {
    fn apply(self, p: Vector3<f64>) -> Vector3<f64> {
        match self {
            PositionAxes::SwapYz => Vector3::new(p.x, p.z, p.y),
            PositionAxes::RotateYUp => y_up_to_z_up() * p,
        }
    }
}

/// The conventions the ground truth is read with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Conventions {
    pub quaternion: PoseQuaternion,
    pub positions: PositionAxes,
}

impl Conventions {
    /// The conventions [`load`] uses, proven on the data.
    pub const PROVEN: Conventions = Conventions {
        quaternion: PoseQuaternion::WxyzInverted,
        positions: PositionAxes::SwapYz,
    };
}

/// How the heading between the positions' map frame and the orientations' world was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeadingMethod {
    /// The camera's axis (the IMU's −z, where the iPhone's back camera looks), projected on the
    /// floor, points on average along the walking direction: ADVIO's rig films the way ahead.
    /// Used when that angle is concentrated (at least [`MIN_CAMERA_CONCENTRATION`]).
    CameraAxis,
    /// The 2-D rotation that best takes the ground truth's velocity changes over
    /// [`VELOCITY_CHANGE_S`] onto the world-frame accelerometer's integral over the same spans
    /// (no assumption about the rig; noisier, about ±20°).
    VelocityChange,
}

/// What [`load_with`] found beyond the recording's calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Details {
    /// Rotation about z (rad) taking the positions' right-handed map frame into the
    /// orientations' world.
    pub heading_rad: f64,
    pub heading_method: HeadingMethod,
    /// Length of the mean unit vector of the angle between the camera axis and the walking
    /// direction over the walking samples (1: the rig never turns against the walk).
    pub camera_concentration: f64,
    /// The [`HeadingMethod::VelocityChange`] estimate (rad) and the correlation of its fit,
    /// computed in any case as a check of the other.
    pub velocity_change_heading_rad: f64,
    pub velocity_change_correlation: f64,
    /// The gyro-only IMU-to-camera rotation and its median residual (rad/s), before the tilt
    /// refinement.
    pub gyro_only_rotation: UnitQuaternion<f64>,
    pub gyro_only_residual_rad_s: f64,
    /// Median angle (°) between the one-second mean specific force and the ground truth's "up",
    /// both in the camera frame, with the final rotation.
    pub tilt_residual_deg: f64,
    /// The samples flagged by [`non_pedestrian_spans`].
    pub non_pedestrian: Vec<Range<usize>>,
}

/// The proper rotation (+90° about x) that turns a right-handed y-up world into a z-up one:
/// `(x, y, z) -> (x, -z, y)`. ARKit's world is right-handed with y up; ADVIO's ground-truth
/// positions are not (see [`PositionAxes`]).
pub fn y_up_to_z_up() -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2)
}

/// The files of one sequence folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SequenceFiles {
    /// The sequence folder (`advio-NN`).
    pub root: PathBuf,
    pub pose: PathBuf,
    pub accelerometer: PathBuf,
    pub gyro: PathBuf,
    pub arkit: PathBuf,
}

impl SequenceFiles {
    /// The files of the sequence at `path` (the sequence folder, or its `iphone` folder).
    pub fn locate(path: &Path) -> Result<SequenceFiles> {
        let root = advio_root(path).ok_or_else(|| {
            Error::file(
                path,
                "not an ADVIO sequence: needs ground-truth/pose.csv, iphone/accelerometer.csv \
                 and iphone/gyro.csv",
            )
        })?;
        let iphone = root.join("iphone");
        Ok(SequenceFiles {
            pose: root.join("ground-truth").join("pose.csv"),
            accelerometer: iphone.join("accelerometer.csv"),
            gyro: iphone.join("gyro.csv"),
            arkit: iphone.join("arkit.csv"),
            root,
        })
    }
}

/// Loads an ADVIO sequence given as its folder (`advio-NN`) or its `iphone` folder.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Recording> {
    load_with(path, options, Conventions::PROVEN).map(|(recording, _)| recording)
}

/// [`load`] with the ground truth read in other `conventions` (to check the proven ones against
/// the alternatives), returning what was found on the way as well.
pub fn load_with(
    path: &Path,
    options: &LoadOptions,
    conventions: Conventions,
) -> Result<(Recording, Details)> {
    let files = SequenceFiles::locate(path)?;
    let mut repairs = Vec::new();
    let imu = Imu::read(&files, &mut repairs)?;
    let pose = Pose::read(&files.pose, conventions, &mut repairs)?;
    let first = calibrate_gyro(&files.pose, &imu, &pose)?;
    let lag_s = first.lag as f64 / RECORDING_RATE_HZ;

    // Each IMU sample pairs with the ground truth at its own time minus the lag.
    let (gt_t0, gt_t1) = pose.span();
    let keep: Vec<usize> = (0..imu.t.len())
        .filter(|&k| {
            let s = imu.t[k] - lag_s;
            s >= gt_t0 && s <= gt_t1
        })
        .collect();
    let t: Vec<f64> = keep.iter().map(|&k| imu.t[k]).collect();
    check_overlap(&files, &imu, &pose, &t)?;
    let at_gt: Vec<f64> = t.iter().map(|s| s - lag_s).collect();
    let map_position = resample_linear(&pose.t, &pose.p, &at_gt).in_file(&files.pose)?;
    let camera = resample_slerp(&pose.t, &pose.q, &at_gt).in_file(&files.pose)?;
    let accel: Vec<_> = keep.iter().map(|&k| imu.accel[k]).collect();
    let gyro: Vec<_> = keep.iter().map(|&k| imu.gyro[k]).collect();

    let body_rate = imu_to_body::body_rate(&camera, &at_gt).in_file(&files.pose)?;
    let cal = refine_tilt(&first, &body_rate, &gyro, &camera, &accel);
    let heading = estimate_heading(&map_position, &camera, &cal.rotation, &accel);
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading.heading_rad);
    let position: Vec<_> = map_position.iter().map(|p| turn * p).collect();
    let gt_orientation: Vec<UnitQuaternion<f64>> =
        camera.iter().map(|q| q * cal.rotation).collect();
    let ground_truth =
        GroundTruth::from_poses(&t, position, gt_orientation).in_file(&files.pose)?;

    let source = options
        .orientation
        .unwrap_or(OrientationSource::GroundTruth);
    let orientation = match source {
        OrientationSource::GroundTruth => ground_truth.orientation.clone(),
        OrientationSource::Device => {
            let attitude = device_attitude(&accel, &gyro);
            align_heading(
                &attitude,
                &(ground_truth.orientation[0] * attitude[0].inverse()),
            )
        }
    };
    let fast = non_pedestrian_spans(&ground_truth.velocity);
    repairs.extend(speed_flag(&files.pose, &fast));
    let details = Details {
        heading_rad: heading.heading_rad,
        heading_method: heading.method,
        camera_concentration: heading.camera_concentration,
        velocity_change_heading_rad: heading.velocity_change_rad,
        velocity_change_correlation: heading.velocity_change_correlation,
        gyro_only_rotation: first.rotation,
        gyro_only_residual_rad_s: first.median_residual,
        tilt_residual_deg: cal.tilt_residual_deg,
        non_pedestrian: fast,
    };
    let recording = Recording::from_device_frame(
        t,
        accel,
        gyro,
        orientation,
        source,
        Some(ground_truth),
        metadata(&files.root),
        Provenance {
            files: vec![
                files.accelerometer.clone(),
                files.gyro.clone(),
                files.pose.clone(),
            ],
            native_rate_hz: imu.native_rate_hz,
            calibration: Calibration {
                imu_to_body: cal.rotation,
                imu_lag_s: lag_s,
                method: CalibrationMethod::Estimated(CalibrationFit {
                    lag_samples: first.lag,
                    lags_searched: (-MAX_LAG_SAMPLES, MAX_LAG_SAMPLES),
                    gyro_bias_body: cal.bias_body,
                    median_residual_rad_s: cal.median_residual,
                    samples_used: cal.samples_used,
                    samples_excluded: first.samples_excluded,
                }),
            },
            repairs,
            notes: Vec::new(),
        },
    )
    .in_file(&files.root)?;
    Ok((recording, details))
}

/// The `device` orientation source: pdnav's own attitude filter on the IMU (gravity-aligned,
/// heading free). ADVIO records no phone attitude. The one place the filter is called.
pub fn device_attitude(accel: &[Vector3<f64>], gyro: &[Vector3<f64>]) -> Vec<UnitQuaternion<f64>> {
    crate::attitude::estimate_attitude(
        &crate::attitude::AttitudeConfig::default(),
        accel,
        gyro,
        None,
        1.0 / RECORDING_RATE_HZ,
    )
    .orientation
}

/// The accelerometer and the gyroscope on one 100 Hz grid over their common span.
#[derive(Debug, Clone)]
struct Imu {
    t: Vec<f64>,
    accel: Vec<Vector3<f64>>,
    gyro: Vec<Vector3<f64>>,
    /// The gyroscope's measured rate (Hz).
    native_rate_hz: f64,
}

impl Imu {
    fn read(files: &SequenceFiles, repairs: &mut Vec<Repair>) -> Result<Imu> {
        let (accel_stream, accel) = vector_stream(&files.accelerometer, repairs)?;
        let (gyro_stream, gyro) = vector_stream(&files.gyro, repairs)?;
        let (a0, a1) = (accel_stream.t[0], accel_stream.t[accel_stream.t.len() - 1]);
        let (g0, g1) = (gyro_stream.t[0], gyro_stream.t[gyro_stream.t.len() - 1]);
        let (t0, t1) = (a0.max(g0), a1.min(g1));
        if t1 - t0 < MIN_OVERLAP_S {
            return Err(Error::file(
                &files.gyro,
                format!(
                    "covers {g0:.3}-{g1:.3} s and {} {a0:.3}-{a1:.3} s: {:.3} s in common, at \
                     least {MIN_OVERLAP_S} s needed",
                    files.accelerometer.display(),
                    (t1 - t0).max(0.0)
                ),
            ));
        }
        let accel = on_grid(&accel_stream, &accel, t0, t1)?;
        let gyro = on_grid(&gyro_stream, &gyro, t0, t1)?;
        let n = accel.len().min(gyro.len());
        let t = (0..n).map(|k| t0 + k as f64 / RECORDING_RATE_HZ).collect();
        Ok(Imu {
            t,
            accel: accel[..n].to_vec(),
            gyro: gyro[..n].to_vec(),
            native_rate_hz: gyro_stream.measured_hz,
        })
    }
}

/// The complete rows of a `t, x, y, z` file as a checked stream and its vectors.
fn vector_stream(path: &Path, repairs: &mut Vec<Repair>) -> Result<(Stream, Vec<Vector3<f64>>)> {
    let table = read_table(path, IMU_COLUMNS)?;
    let stream = Stream::from_table(&table, &table.column(T), MAX_IMU_GAP_S)?;
    let values = stream.kept.iter().map(|&i| table.vec3(i, XYZ)).collect();
    repairs.extend(stream.repairs.iter().cloned());
    Ok((stream, values))
}

/// `x` (one value per kept row of `stream`) at `t0 + k / 100 Hz` up to `t1`: linear
/// interpolation onto an exact grid at the stream's multiple of 100 Hz, then the anti-alias
/// decimation.
fn on_grid(stream: &Stream, x: &[Vector3<f64>], t0: f64, t1: f64) -> Result<Vec<Vector3<f64>>> {
    let grid = uniform_grid(t0, t1, stream.grid_hz);
    let native = resample_linear(&stream.t, x, &grid).in_file(&stream.file)?;
    decimate_vec3(&native, stream.factor).in_file(&stream.file)
}

/// The ground-truth poses: positions in the right-handed z-up map frame, camera -> world
/// orientations.
#[derive(Debug, Clone)]
struct Pose {
    t: Vec<f64>,
    p: Vec<Vector3<f64>>,
    q: Vec<UnitQuaternion<f64>>,
}

impl Pose {
    fn read(path: &Path, conventions: Conventions, repairs: &mut Vec<Repair>) -> Result<Pose> {
        let table = read_table(path, POSE_COLUMNS)?;
        let stream = Stream::from_table(&table, &table.column(T), MAX_GT_GAP_S)?;
        repairs.extend(stream.repairs.iter().cloned());
        let p = stream
            .kept
            .iter()
            .map(|&i| conventions.positions.apply(table.vec3(i, XYZ)))
            .collect();
        let q = stream
            .kept
            .iter()
            .map(|&i| conventions.quaternion.read(&table, i))
            .collect::<Result<Vec<_>>>()?;
        Ok(Pose { t: stream.t, p, q })
    }

    fn span(&self) -> (f64, f64) {
        (self.t[0], self.t[self.t.len() - 1])
    }
}

/// The lag and a first IMU-to-camera rotation from the gyro against the body rate of the
/// ground-truth orientations on the IMU's grid.
fn calibrate_gyro(pose_path: &Path, imu: &Imu, pose: &Pose) -> Result<ImuToBody> {
    let (gt_t0, gt_t1) = pose.span();
    let inside: Vec<usize> = (0..imu.t.len())
        .filter(|&k| imu.t[k] >= gt_t0 && imu.t[k] <= gt_t1)
        .collect();
    let n = imu.t.len();
    let mut body_rate = vec![Vector3::zeros(); n];
    let mut exclude = vec![true; n];
    if let (Some(&first), Some(&last)) = (inside.first(), inside.last()) {
        if last > first {
            let ts = &imu.t[first..=last];
            let q = resample_slerp(&pose.t, &pose.q, ts).in_file(pose_path)?;
            let rate = imu_to_body::body_rate(&q, ts).in_file(pose_path)?;
            // Steps faster than any hand turns a phone (none on the real files) stay out.
            let fast = imu_to_body::flag_fast_steps(&rate, FAST_STEP_RAD_S, 3);
            for (j, (w, f)) in rate.into_iter().zip(fast).enumerate() {
                body_rate[first + j] = w;
                exclude[first + j] = f;
            }
        }
    }
    let cal = imu_to_body::estimate(
        &body_rate,
        &imu.gyro,
        &exclude,
        &vec![false; n],
        MAX_LAG_SAMPLES,
    )
    .map_err(|e| {
        Error::file(
            pose_path,
            format!(
                "covers {gt_t0:.3}-{gt_t1:.3} s, the IMU {:.3}-{:.3} s: {e}",
                imu.t[0],
                imu.t[n - 1]
            ),
        )
    })?;
    if cal.lag.abs() == MAX_LAG_SAMPLES {
        return Err(Error::file(
            pose_path,
            format!(
                "the IMU/ground-truth lag estimate hit the search limit ({} samples, median \
                 residual {:.3} rad/s): the clocks do not agree",
                cal.lag, cal.median_residual
            ),
        ));
    }
    if cal.median_residual > MAX_FIT_RESIDUAL_RAD_S {
        return Err(Error::file(
            pose_path,
            format!(
                "the gyro does not follow the ground-truth orientations (median residual {:.3} \
                 rad/s after the best rotation and lag {}; at most {MAX_FIT_RESIDUAL_RAD_S}): the \
                 calibration failed",
                cal.median_residual, cal.lag
            ),
        ));
    }
    Ok(cal)
}

fn check_overlap(files: &SequenceFiles, imu: &Imu, pose: &Pose, t: &[f64]) -> Result<()> {
    let overlap = match (t.first(), t.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    };
    if overlap < MIN_OVERLAP_S {
        let (g0, g1) = pose.span();
        return Err(Error::file(
            &files.pose,
            format!(
                "covers {g0:.3}-{g1:.3} s, the IMU {:.3}-{:.3} s: {overlap:.3} s in common after \
                 the lag, at least {MIN_OVERLAP_S} s needed",
                imu.t[0],
                imu.t[imu.t.len() - 1]
            ),
        ));
    }
    Ok(())
}

/// The final IMU-to-camera rotation, with the gyro bias and residual it leaves.
struct Refined {
    rotation: UnitQuaternion<f64>,
    bias_body: Vector3<f64>,
    median_residual: f64,
    samples_used: usize,
    tilt_residual_deg: f64,
}

/// The rotation `R` minimising, over the paired samples, `Σ |ω_body − R ω_gyro − b|² / σ_g²`
/// (centred: `b` is free) plus `Σ |û_camera − R f̂|² / σ_a²`, with `f̂` the direction of the
/// one-second mean specific force and `û_camera` that of the ground truth's mean "up" in the
/// camera frame; `σ_g` is the gyro-only fit's median residual, `σ_a` [`TILT_NOISE_RAD`].
fn refine_tilt(
    first: &ImuToBody,
    body_rate: &[Vector3<f64>],
    gyro: &[Vector3<f64>],
    camera: &[UnitQuaternion<f64>],
    accel: &[Vector3<f64>],
) -> Refined {
    let n = gyro.len();
    let half = (MEAN_WINDOW_S * RECORDING_RATE_HZ / 2.0).round() as usize;
    let up: Vec<_> = camera
        .iter()
        .map(|q| q.inverse_transform_vector(&Vector3::z()))
        .collect();
    let (f_mean, u_mean) = (moving_mean(accel, half), moving_mean(&up, half));
    let fast = imu_to_body::flag_fast_steps(body_rate, FAST_STEP_RAD_S, 3);
    let used: Vec<usize> = (0..n).filter(|&k| !fast[k]).collect();
    let count = used.len().max(1) as f64;
    let mean_gyro = used.iter().map(|&k| gyro[k]).sum::<Vector3<f64>>() / count;
    let mean_body = used.iter().map(|&k| body_rate[k]).sum::<Vector3<f64>>() / count;
    let (w_gyro, w_tilt) = (
        1.0 / first.median_residual.max(0.01).powi(2),
        1.0 / TILT_NOISE_RAD.powi(2),
    );
    let mut b = Matrix3::zeros();
    for &k in &used {
        b += w_gyro * (body_rate[k] - mean_body) * (gyro[k] - mean_gyro).transpose();
        if let (Some(f), Some(u)) = (f_mean[k].try_normalize(1e-9), u_mean[k].try_normalize(1e-9)) {
            b += w_tilt * u * f.transpose();
        }
    }
    let rotation = wahba(&b).unwrap_or(first.rotation);
    let bias_body = mean_body - rotation * mean_gyro;
    let residual: Vec<f64> = used
        .iter()
        .map(|&k| (body_rate[k] - rotation * gyro[k] - bias_body).norm())
        .collect();
    let tilt: Vec<f64> = (0..n)
        .filter_map(|k| {
            Some((rotation * f_mean[k]).angle(&u_mean[k]).to_degrees()).filter(|a| a.is_finite())
        })
        .collect();
    Refined {
        rotation,
        bias_body,
        median_residual: median(residual),
        samples_used: used.len(),
        tilt_residual_deg: median(tilt),
    }
}

/// The proper rotation `R` maximising `tr(Rᵀ B)` (Wahba's problem, by SVD), or `None` when `B`
/// does not determine it.
fn wahba(b: &Matrix3<f64>) -> Option<UnitQuaternion<f64>> {
    let svd = b.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let mut s = svd.singular_values;
    s.as_mut_slice().sort_by(|a, b| b.total_cmp(a));
    // NaN singular values fail this too.
    let determined = s[1] > 1e-12 * s[0].max(f64::MIN_POSITIVE);
    if !determined {
        return None;
    }
    let d = (u * v_t).determinant().signum();
    let r = u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * v_t;
    let q = UnitQuaternion::from_matrix(&r);
    q.coords.iter().all(|c| c.is_finite()).then_some(q)
}

/// The heading between the positions' map frame and the orientations' world.
struct Heading {
    heading_rad: f64,
    method: HeadingMethod,
    camera_concentration: f64,
    velocity_change_rad: f64,
    velocity_change_correlation: f64,
}

/// Both heading estimates (the samples are the recording's, at 100 Hz): [`HeadingMethod`].
fn estimate_heading(
    map_position: &[Vector3<f64>],
    camera: &[UnitQuaternion<f64>],
    imu_to_camera: &UnitQuaternion<f64>,
    accel: &[Vector3<f64>],
) -> Heading {
    let n = map_position.len();
    let half = (MEAN_WINDOW_S * RECORDING_RATE_HZ / 2.0).round() as usize;
    let velocity = |k: usize| {
        let (lo, hi) = (k.saturating_sub(half), (k + half).min(n - 1));
        (map_position[hi] - map_position[lo]) * (RECORDING_RATE_HZ / (hi - lo).max(1) as f64)
    };
    // Camera axis against the walking direction.
    let (mut c, mut s, mut count) = (0.0, 0.0, 0usize);
    for (k, q) in camera
        .iter()
        .enumerate()
        .take(n.saturating_sub(half))
        .skip(half)
    {
        let v = velocity(k);
        let axis = q * (imu_to_camera * -Vector3::z());
        if v.xy().norm() < WALKING_SPEED_M_S || axis.xy().norm() < 0.3 {
            continue;
        }
        let angle = axis.y.atan2(axis.x) - v.y.atan2(v.x);
        c += angle.cos();
        s += angle.sin();
        count += 1;
    }
    let camera_concentration = if count > 0 {
        c.hypot(s) / count as f64
    } else {
        0.0
    };
    let camera_heading = s.atan2(c);
    // Velocity changes against the integrated world-frame accelerometer.
    let mut integral = vec![Vector3::zeros(); n + 1];
    for k in 0..n {
        let a = camera[k] * (imu_to_camera * accel[k]) - Vector3::z() * G;
        integral[k + 1] = integral[k] + a / RECORDING_RATE_HZ;
    }
    let span = (VELOCITY_CHANGE_S * RECORDING_RATE_HZ).round() as usize;
    let (mut sin, mut cos, mut ee, mut gg) = (0.0, 0.0, 0.0, 0.0);
    let mut k = half;
    while k + span + half < n {
        let imu = integral[k + span] - integral[k];
        let gt = velocity(k + span) - velocity(k);
        sin += gt.x * imu.y - gt.y * imu.x;
        cos += gt.x * imu.x + gt.y * imu.y;
        ee += imu.xy().norm_squared();
        gg += gt.xy().norm_squared();
        k += 10;
    }
    let velocity_change_rad = sin.atan2(cos);
    let velocity_change_correlation = if ee > 0.0 && gg > 0.0 {
        sin.hypot(cos) / (ee * gg).sqrt()
    } else {
        0.0
    };
    let (heading_rad, method) = if camera_concentration >= MIN_CAMERA_CONCENTRATION {
        (camera_heading, HeadingMethod::CameraAxis)
    } else {
        (velocity_change_rad, HeadingMethod::VelocityChange)
    };
    Heading {
        heading_rad,
        method,
        camera_concentration,
        velocity_change_rad,
        velocity_change_correlation,
    }
}

/// The centred moving mean of `x` over `2 half + 1` samples (fewer at the ends).
fn moving_mean(x: &[Vector3<f64>], half: usize) -> Vec<Vector3<f64>> {
    let mut sum = vec![Vector3::zeros(); x.len() + 1];
    for (k, v) in x.iter().enumerate() {
        sum[k + 1] = sum[k] + v;
    }
    (0..x.len())
        .map(|k| {
            let (lo, hi) = (k.saturating_sub(half), (k + half + 1).min(x.len()));
            (sum[hi] - sum[lo]) / (hi - lo) as f64
        })
        .collect()
}

fn median(mut x: Vec<f64>) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mid = x.len() / 2;
    *x.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Sample ranges where the ground truth moves faster than [`PEDESTRIAN_SPEED_M_S`] (averaged
/// over [`SPEED_WINDOW_S`]), each widened by [`FAST_SPAN_MARGIN_S`]: a vehicle carries the rig
/// there (a train: the world is then not inertial, and the IMU does not see the motion the
/// ground truth reports) or the ground truth jumps. `velocity` is at 100 Hz.
pub fn non_pedestrian_spans(velocity: &[Vector3<f64>]) -> Vec<Range<usize>> {
    let n = velocity.len();
    let half = ((SPEED_WINDOW_S * RECORDING_RATE_HZ) / 2.0).round() as usize;
    let margin = (FAST_SPAN_MARGIN_S * RECORDING_RATE_HZ).round() as usize;
    let speed: Vec<Vector3<f64>> = velocity
        .iter()
        .map(|v| Vector3::new(v.norm(), 0.0, 0.0))
        .collect();
    let mean = moving_mean(&speed, half);
    let fast: Vec<bool> = mean.iter().map(|s| s.x > PEDESTRIAN_SPEED_M_S).collect();
    let mut widened = vec![false; n];
    for run in flagged_runs(&fast) {
        let (lo, hi) = (run.start.saturating_sub(margin), (run.end + margin).min(n));
        widened[lo..hi].fill(true);
    }
    flagged_runs(&widened)
}

/// The `non-pedestrian-speed` flag for `spans` of the recording (in samples).
fn speed_flag(pose: &Path, spans: &[Range<usize>]) -> Option<Repair> {
    (!spans.is_empty()).then(|| Repair {
        kind: RepairKind::NonPedestrianSpeed,
        file: pose.to_path_buf(),
        samples: spans.iter().map(|r| r.len()).sum(),
        longest_run: spans.iter().map(|r| r.len()).max().unwrap_or(0),
    })
}

/// The sequence number of a folder named `advio-NN`.
pub fn sequence_number(name: &str) -> Option<u32> {
    let digits = name.strip_prefix("advio-")?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// ADVIO's venue of sequence `n` (the dataset's table): 1-10 mall, 11-12 metro station, 13-19
/// office, 20-23 outdoor.
pub fn environment(n: u32) -> Option<&'static str> {
    match n {
        1..=10 => Some("mall"),
        11..=12 => Some("metro station"),
        13..=19 => Some("office"),
        20..=23 => Some("outdoor"),
        _ => None,
    }
}

/// Whether sequence `n` is one of the metro sequences (recorded in a metro station, among
/// moving trains).
pub fn is_metro(n: u32) -> bool {
    matches!(n, 11 | 12)
}

/// Prompt metadata: the sequence is the folder name, the venue comes from its number.
fn metadata(root: &Path) -> Metadata {
    let sequence = root
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let environment = sequence_number(&sequence)
        .and_then(environment)
        .map(str::to_owned);
    Metadata {
        dataset: "ADVIO".into(),
        sequence,
        person: None,
        action: Some("walking".into()),
        device: Some(DEVICE.into()),
        placement: Some("handheld".into()),
        environment,
        annotation: Some("inertial navigation with fix points".into()),
    }
}

/// ARKit's track (`iphone/arkit.csv`) of the sequence at `path` (the sequence folder, its `iphone`
/// folder, or the file itself): positions turned from ARKit's right-handed y-up world to z up by
/// [`y_up_to_z_up`], on the file's own timestamps, which are the ground truth's clock (add a
/// recording's `imu_lag_s` to put them on its clock; [`calibrate_arkit`] measures it).
///
/// ARKit's origin and heading are where its tracking began, so the track differs from the ground
/// truth's by a rotation about z and a translation: compare the two after a yaw + translation
/// (4-DoF, `posyaw`) alignment. The rows before tracking starts (about the first 4 s) hold a
/// zero position; they are dropped. The orientations are left out: the file's quaternion, read
/// `w, x, y, z`, follows the gyro (its body rate; [`calibrate_arkit`]), but its world is not
/// gravity-aligned in any reading tried, so it is not a reference attitude.
pub fn arkit_trajectory(path: &Path) -> Result<Trajectory> {
    let (file, table, rows) = arkit_rows(path)?;
    let turn = y_up_to_z_up();
    Trajectory::new(
        rows.iter().map(|&i| table.get(i, T)).collect(),
        rows.iter().map(|&i| turn * table.vec3(i, XYZ)).collect(),
        None,
    )
    .in_file(&file)
}

/// The ARKit file and the rows of its tracked part.
fn arkit_rows(path: &Path) -> Result<(PathBuf, Table, Vec<usize>)> {
    let file = if path.is_file() {
        path.to_path_buf()
    } else {
        SequenceFiles::locate(path)?.arkit
    };
    let table = read_table(&file, ARKIT_COLUMNS)?;
    let stream = Stream::from_table(&table, &table.column(T), MAX_ARKIT_GAP_S)?;
    let tracking = stream
        .kept
        .iter()
        .position(|&i| table.vec3(i, XYZ) != Vector3::zeros())
        .ok_or_else(|| Error::file(&file, "every position is zero: ARKit never tracked"))?;
    let rows = stream.kept[tracking..].to_vec();
    if rows.len() < 2 {
        return Err(Error::file(&file, "fewer than two tracked rows"));
    }
    Ok((file, table, rows))
}

/// ARKit's clock and camera frame against a loaded recording's IMU: the gyro fitted to the body
/// rate of the file's quaternions (read `w, x, y, z`, camera -> ARKit world) slerped onto the
/// recording's grid, for every lag of ±[`MAX_LAG_SAMPLES`]. `imu_lag_s` is then where ARKit's
/// stamps sit on the recording's clock (the same lag as the ground truth's: one clock) and
/// `imu_to_body` the IMU-to-ARKit-camera rotation.
pub fn calibrate_arkit(recording: &Recording, path: &Path) -> Result<Calibration> {
    let (file, table, rows) = arkit_rows(path)?;
    let ta: Vec<f64> = rows.iter().map(|&i| table.get(i, T)).collect();
    let q = rows
        .iter()
        .map(|&i| table.quat(i, QUAT, QuatOrder::Wxyz, "quaternion"))
        .collect::<Result<Vec<_>>>()?;
    let n = recording.len();
    let inside: Vec<usize> = (0..n)
        .filter(|&k| recording.t[k] >= ta[0] && recording.t[k] <= ta[ta.len() - 1])
        .collect();
    let mut body_rate = vec![Vector3::zeros(); n];
    let mut exclude = vec![true; n];
    if let (Some(&first), Some(&last)) = (inside.first(), inside.last()) {
        if last > first {
            let ts = &recording.t[first..=last];
            let qs = resample_slerp(&ta, &q, ts).in_file(&file)?;
            let rate = angular_velocity(&qs, ts, AngularVelocityFrame::Body).in_file(&file)?;
            let fast = imu_to_body::flag_fast_steps(&rate, FAST_STEP_RAD_S, 3);
            for (j, (w, f)) in rate.into_iter().zip(fast).enumerate() {
                body_rate[first + j] = w;
                exclude[first + j] = f;
            }
        }
    }
    let fit = imu_to_body::estimate(
        &body_rate,
        &recording.angular_rate_device,
        &exclude,
        &vec![false; n],
        MAX_LAG_SAMPLES,
    )
    .in_file(&file)?;
    Ok(Calibration {
        imu_to_body: fit.rotation,
        imu_lag_s: fit.lag as f64 / RECORDING_RATE_HZ,
        method: CalibrationMethod::Estimated(CalibrationFit {
            lag_samples: fit.lag,
            lags_searched: (-MAX_LAG_SAMPLES, MAX_LAG_SAMPLES),
            gyro_bias_body: fit.bias_body,
            median_residual_rad_s: fit.median_residual,
            samples_used: fit.samples_used,
            samples_excluded: fit.samples_excluded,
        }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn y_up_becomes_z_up_by_a_proper_rotation() {
        let r = y_up_to_z_up().to_rotation_matrix();
        assert!((r * Vector3::y() - Vector3::z()).norm() < 1e-12);
        assert!((r * Vector3::x() - Vector3::x()).norm() < 1e-12);
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sequence_names_give_the_venue() {
        assert_eq!(sequence_number("advio-02"), Some(2));
        assert_eq!(sequence_number("advio-"), None);
        assert_eq!(sequence_number("advio-x1"), None);
        assert_eq!(sequence_number("euroc"), None);
        let venues: Vec<_> = [1, 10, 11, 12, 13, 19, 20, 23, 24]
            .into_iter()
            .map(environment)
            .collect();
        assert_eq!(
            venues,
            [
                Some("mall"),
                Some("mall"),
                Some("metro station"),
                Some("metro station"),
                Some("office"),
                Some("office"),
                Some("outdoor"),
                Some("outdoor"),
                None
            ]
        );
        assert!(is_metro(11) && is_metro(12) && !is_metro(13));
    }

    #[test]
    fn fast_spans_are_flagged_and_widened() {
        // 60 s at 1.2 m/s with 10 s at 12 m/s in the middle.
        let v: Vec<_> = (0..6000)
            .map(|k| {
                let s = if (2500..3500).contains(&k) { 12.0 } else { 1.2 };
                Vector3::new(s, 0.0, 0.0)
            })
            .collect();
        let spans = non_pedestrian_spans(&v);
        assert_eq!(spans.len(), 1);
        // The 1 s mean passes 3 m/s once a sixth of its window, 0.17 s, is fast: 0.33 s before
        // and after the fast part; then 3 s of margin.
        let (a, b) = (spans[0].start as i64, spans[0].end as i64);
        assert!((a - 2167).abs() <= 3 && (b - 3833).abs() <= 3, "{a}..{b}");
        assert!(non_pedestrian_spans(&v[..2000]).is_empty());
    }
}
