//! The ADVIO loader on synthetic sequences written into temporary folders: a walk whose IMU,
//! ground truth and ARKit files are made from closed forms with ADVIO's conventions (quaternion
//! `w, x, y, z` of world -> camera, positions as `(x, up, y)` of a map frame turned from the
//! orientations' world, the IMU's stamps 0.3 s early, accelerometer and gyro on their own clocks),
//! then broken in every way a file can be.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use pdnav_data::loaders::advio::{self, Conventions, HeadingMethod};
use pdnav_data::loaders::{detect, load, Format, LoadOptions};
use pdnav_data::{CalibrationMethod, OrientationSource, Recording, RepairKind};

const G: f64 = 9.81;
/// The IMU's stamps are this much early against the ground truth's (s).
const IMU_EARLY_S: f64 = 0.3;
/// Heading of the positions' map frame in the orientations' world (rad).
const MAP_HEADING: f64 = 0.7;
/// Seconds of walk.
const DURATION_S: f64 = 40.0;
const RADIUS: f64 = 10.0;
const SPEED: f64 = 1.2;

/// The IMU-to-camera rotation the files are written with.
fn imu_to_camera() -> UnitQuaternion<f64> {
    UnitQuaternion::from_scaled_axis(Vector3::new(0.4, -1.1, 2.0))
}

/// The walk at time `tau` (s, ground-truth clock): position in the orientations' world (z up)
/// and device -> world orientation. The rig is held upright (device y up, tilted 20° so that the
/// back camera, device −z, looks ahead and down) and sways; the walker circles at 1.2 m/s with a
/// 2 Hz, 3 cm bob. An optional ride at `ride_speed` m/s adds straight-line motion from 15 to 20 s.
struct Walk {
    ride_speed: f64,
}

impl Walk {
    fn position(&self, tau: f64) -> Vector3<f64> {
        let w = SPEED / RADIUS;
        let ride = self.ride_speed * (tau.clamp(15.0, 20.0) - 15.0);
        Vector3::new(
            RADIUS * (w * tau).sin() + ride,
            RADIUS * (1.0 - (w * tau).cos()),
            0.03 * (2.0 * PI * 2.0 * tau).sin(),
        )
    }

    fn orientation(&self, tau: f64) -> UnitQuaternion<f64> {
        let heading = SPEED / RADIUS * tau;
        // Columns: device x -> world −y, y -> z, z -> −x (camera along +x, the walk).
        let base = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            Matrix3::new(0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0),
        ));
        let pitch_down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.35);
        let sway = UnitQuaternion::from_axis_angle(
            &Vector3::x_axis(),
            0.12 * (2.0 * PI * 1.0 * tau).sin(),
        ) * UnitQuaternion::from_axis_angle(
            &Vector3::z_axis(),
            0.15 * (2.0 * PI * 0.5 * tau).cos(),
        );
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading) * base * pitch_down * sway
    }

    fn specific_force_device(&self, tau: f64) -> Vector3<f64> {
        let h = 1e-3;
        let a =
            (self.position(tau + h) - 2.0 * self.position(tau) + self.position(tau - h)) / (h * h);
        self.orientation(tau)
            .inverse_transform_vector(&(a + Vector3::z() * G))
    }

    fn gyro(&self, tau: f64) -> Vector3<f64> {
        let h = 1e-4;
        (self.orientation(tau - h).inverse() * self.orientation(tau + h)).scaled_axis() / (2.0 * h)
    }
}

/// A synthetic sequence folder `<dir>/<name>` with all four files.
fn write_sequence(dir: &Path, name: &str, walk: &Walk) -> PathBuf {
    let seq = dir.join(name);
    std::fs::create_dir_all(seq.join("ground-truth")).unwrap();
    std::fs::create_dir_all(seq.join("iphone")).unwrap();
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -MAP_HEADING);
    let mut pose = String::new();
    let n_gt = ((DURATION_S + IMU_EARLY_S) * 100.0) as usize;
    for i in 0..n_gt {
        // ADVIO's own jitter: 10.01 ms steps.
        let t = i as f64 * 0.01001;
        let map = turn * walk.position(t);
        let world_to_camera = (walk.orientation(t) * imu_to_camera().inverse()).inverse();
        let q = world_to_camera.into_inner();
        writeln!(
            pose,
            "{t:.6},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9}",
            map.x, map.z, map.y, q.w, q.i, q.j, q.k
        )
        .unwrap();
    }
    std::fs::write(seq.join("ground-truth").join("pose.csv"), pose).unwrap();
    // The IMU, each sensor on its own clock, stamps early by IMU_EARLY_S.
    let mut gyro = String::new();
    for i in 0..(DURATION_S * 100.0) as usize {
        let s = 0.002 + i as f64 * 0.01001;
        let w = walk.gyro(s + IMU_EARLY_S);
        writeln!(gyro, "{s:.6},{:.6},{:.6},{:.6}", w.x, w.y, w.z).unwrap();
    }
    std::fs::write(seq.join("iphone").join("gyro.csv"), gyro).unwrap();
    let mut accel = String::new();
    for i in 0..(DURATION_S * 102.4) as usize {
        let s = 0.008 + i as f64 / 102.4;
        let f = walk.specific_force_device(s + IMU_EARLY_S);
        writeln!(accel, "{s:.6},{:.6},{:.6},{:.6}", f.x, f.y, f.z).unwrap();
    }
    std::fs::write(seq.join("iphone").join("accelerometer.csv"), accel).unwrap();
    // ARKit: right-handed y up, zeros until tracking starts at 4 s, on the ground truth's clock.
    let mut arkit = String::new();
    for i in 0..(DURATION_S * 60.0) as usize {
        let t = 0.3 + i as f64 / 60.0;
        let p = walk.position(t) - walk.position(4.0);
        let (x, y, z) = if t < 4.0 {
            (0.0, 0.0, 0.0)
        } else {
            (p.x, p.z, -p.y)
        };
        let q = (walk.orientation(t) * imu_to_camera().inverse()).into_inner();
        writeln!(
            arkit,
            "{t:.6},{x:.6},{y:.6},{z:.6},{:.7},{:.7},{:.7},{:.7}",
            q.w, q.i, q.j, q.k
        )
        .unwrap();
    }
    std::fs::write(seq.join("iphone").join("arkit.csv"), arkit).unwrap();
    seq
}

fn walking() -> Walk {
    Walk { ride_speed: 0.0 }
}

/// A fresh sequence `advio-13` in a temporary folder.
fn sequence() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let seq = write_sequence(dir.path(), "advio-13", &walking());
    (dir, seq)
}

fn load_advio(seq: &Path) -> pdnav_data::Result<Recording> {
    load(seq, Some(Format::Advio), &LoadOptions::default())
}

/// Samples this far from both ends are compared with the closed forms.
const EDGE: usize = 100;

fn worst(rec: &Recording, f: impl Fn(usize) -> f64) -> f64 {
    (EDGE..rec.len() - EDGE).map(f).fold(0.0, f64::max)
}

/// Rewrites line `line` (1-based) of `file` with `edit`.
fn edit_line(file: &Path, line: usize, edit: impl FnOnce(&str) -> String) {
    let text = std::fs::read_to_string(file).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    lines[line - 1] = edit(&lines[line - 1]);
    std::fs::write(file, lines.join("\n") + "\n").unwrap();
}

fn pose(seq: &Path) -> PathBuf {
    seq.join("ground-truth").join("pose.csv")
}

fn iphone(seq: &Path, file: &str) -> PathBuf {
    seq.join("iphone").join(file)
}

#[test]
fn calibration_frames_and_labels_follow_the_closed_forms() {
    let (_dir, seq) = sequence();
    assert_eq!(detect(&seq).unwrap(), Format::Advio);
    assert_eq!(detect(&seq.join("iphone")).unwrap(), Format::Advio);
    let (rec, details) =
        advio::load_with(&seq, &LoadOptions::default(), Conventions::PROVEN).unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::GroundTruth);

    // The clock and the rotation come back.
    let cal = &rec.provenance.calibration;
    let CalibrationMethod::Estimated(fit) = &cal.method else {
        panic!("estimated calibration expected")
    };
    assert_eq!(fit.lag_samples, -30);
    assert!((cal.imu_lag_s + IMU_EARLY_S).abs() < 1e-9);
    // The tilt refinement takes the one-second mean specific force for gravity: the walk's
    // steady turn (0.14 m/s² centripetal, 0.8°) pulls it a little.
    let angle = cal.imu_to_body.angle_to(&imu_to_camera()).to_degrees();
    assert!(angle < 0.8, "IMU-to-camera off by {angle}°");
    assert!(fit.median_residual_rad_s < 0.01, "{fit:?}");
    assert!(details.tilt_residual_deg < 0.5, "{details:?}");

    // The heading of the map frame: the camera looks along the walk.
    assert_eq!(details.heading_method, HeadingMethod::CameraAxis);
    assert!(details.camera_concentration > 0.99, "{details:?}");
    let off = |a: f64| (a - MAP_HEADING).sin().abs().to_degrees();
    assert!(off(details.heading_rad) < 1.0, "{details:?}");
    assert!(
        off(details.velocity_change_heading_rad) < 3.0,
        "{details:?}"
    );

    // Frames: ground truth and IMU against the walk, on the ground truth's clock.
    let walk = walking();
    let tau = |k: usize| rec.t[k] + IMU_EARLY_S;
    let gt = rec.ground_truth.as_ref().unwrap();
    let p0 = gt.position[EDGE] - walk.position(tau(EDGE));
    let p_err = worst(&rec, |k| {
        (gt.position[k] - walk.position(tau(k)) - p0).norm()
    });
    assert!(p_err < 0.05, "positions off by {p_err} m");
    let q_err = worst(&rec, |k| {
        rec.orientation[k].angle_to(&walk.orientation(tau(k)))
    });
    assert!(q_err < 0.012, "orientation off by {q_err} rad");
    let f_err = worst(&rec, |k| {
        (rec.specific_force_device[k] - walk.specific_force_device(tau(k))).norm()
    });
    assert!(f_err < 0.05, "specific force off by {f_err} m/s²");
    let w_err = worst(&rec, |k| {
        (rec.angular_rate_device[k] - walk.gyro(tau(k))).norm()
    });
    assert!(w_err < 0.01, "gyro off by {w_err} rad/s");
    let g = worst(&rec, |k| {
        let h = 1e-3;
        let a = (walk.position(tau(k) + h) - 2.0 * walk.position(tau(k))
            + walk.position(tau(k) - h))
            / (h * h);
        (rec.specific_force_world[k] - a - Vector3::z() * G).norm()
    });
    assert!(g < 0.1, "world-frame specific force off by {g} m/s²");
    let w_label = worst(&rec, |k| {
        (gt.angular_velocity[k] - rec.angular_rate_world[k]).norm()
    });
    assert!(w_label < 0.01, "ω labels vs rotated gyro {w_label}");
    let v_label = worst(&rec, |k| {
        let h = 1e-3;
        let v = (walk.position(tau(k) + h) - walk.position(tau(k) - h)) / (2.0 * h);
        (gt.velocity[k] - v).norm()
    });
    assert!(v_label < 0.02, "velocity labels off by {v_label} m/s");

    // Metadata and provenance.
    let m = &rec.metadata;
    assert_eq!(
        (m.dataset.as_str(), m.sequence.as_str()),
        ("ADVIO", "advio-13")
    );
    assert_eq!(m.environment.as_deref(), Some("office"));
    assert_eq!(m.device.as_deref(), Some(advio::DEVICE));
    assert_eq!(m.placement.as_deref(), Some("handheld"));
    assert_eq!(m.person, None);
    assert_eq!(rec.provenance.files.len(), 3);
    assert!((rec.provenance.native_rate_hz - 99.9).abs() < 0.1);
    assert!(
        rec.provenance.repairs.is_empty(),
        "{:?}",
        rec.provenance.repairs
    );
    assert!(details.non_pedestrian.is_empty());
}

#[test]
fn the_alternative_conventions_fail_the_checks() {
    let (_dir, seq) = sequence();
    let options = LoadOptions::default();
    let (_, proven) = advio::load_with(&seq, &options, Conventions::PROVEN).unwrap();
    for q in [
        advio::PoseQuaternion::Wxyz,
        advio::PoseQuaternion::XyzwInverted,
    ] {
        let conventions = Conventions {
            quaternion: q,
            ..Conventions::PROVEN
        };
        // The gyro no longer follows the ground truth: the loader refuses, or fits far worse.
        match advio::load_with(&seq, &options, conventions) {
            Err(e) => assert!(e.to_string().contains("pose.csv"), "{e}"),
            Ok((_, d)) => assert!(
                d.gyro_only_residual_rad_s > 10.0 * proven.gyro_only_residual_rad_s.max(0.005),
                "{q:?}: {d:?}"
            ),
        }
    }
    // x, y, z, w fits the gyro (a fixed turn of the proven rotations) but its z is not up.
    let conventions = Conventions {
        quaternion: advio::PoseQuaternion::Xyzw,
        ..Conventions::PROVEN
    };
    let (rec, d) = advio::load_with(&seq, &options, conventions).unwrap();
    assert!(d.gyro_only_residual_rad_s < 0.01);
    assert!(d.tilt_residual_deg > 20.0, "{d:?}");
    let f = rec.mean_world_specific_force();
    assert!((f - Vector3::z() * G).norm() > 3.0, "{f:?}");
}

#[test]
fn device_source_is_heading_aligned_at_the_start() {
    let (_dir, seq) = sequence();
    let options = LoadOptions {
        orientation: Some(OrientationSource::Device),
    };
    let rec = load(&seq, None, &options).unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::Device);
    let gt = rec.ground_truth.as_ref().unwrap();
    let start = pdnav_core::trajectory::yaw(&(rec.orientation[0] * gt.orientation[0].inverse()));
    assert!(start.abs() < 0.01, "{start}");
    // Gravity-aligned: the filter's tilt stays within a few degrees of the truth.
    let tilt = worst(&rec, |k| {
        let up = |q: &UnitQuaternion<f64>| q.inverse_transform_vector(&Vector3::z());
        up(&rec.orientation[k]).angle(&up(&gt.orientation[k]))
    });
    assert!(tilt < 0.1, "device tilt off by {tilt} rad");
}

#[test]
fn a_ride_faster_than_walking_is_flagged_and_metro_named() {
    let dir = tempfile::tempdir().unwrap();
    let seq = write_sequence(dir.path(), "advio-11", &Walk { ride_speed: 8.0 });
    let rec = load_advio(&seq).unwrap();
    assert_eq!(rec.metadata.environment.as_deref(), Some("metro station"));
    let flag: Vec<_> = rec
        .provenance
        .repairs
        .iter()
        .filter(|r| r.kind == RepairKind::NonPedestrianSpeed)
        .collect();
    assert_eq!(flag.len(), 1, "{:?}", rec.provenance.repairs);
    assert!(flag[0].file.ends_with("ground-truth/pose.csv"));
    // 5 s at 8 m/s plus 3 s of margin either side.
    let s = flag[0].samples as f64 / 100.0;
    assert!((s - 11.0).abs() < 1.0, "{s} s flagged");
    let spans = advio::non_pedestrian_spans(&rec.ground_truth.as_ref().unwrap().velocity);
    let first = rec.t[spans[0].start] + IMU_EARLY_S;
    // The one-second mean passes 3 m/s about 0.2 s before the ride's 15 s; 3 s of margin.
    assert!((first - 11.8).abs() < 0.2, "flag starts at {first} s");
}

#[test]
fn arkit_is_a_z_up_track_on_the_ground_truth_clock() {
    let (_dir, seq) = sequence();
    let rec = load_advio(&seq).unwrap();
    let arkit = advio::arkit_trajectory(&seq).unwrap();
    assert!(arkit.q.is_none());
    // The zero rows before tracking are dropped.
    assert!((arkit.t[0] - 4.0).abs() < 0.02, "{}", arkit.t[0]);
    // z up: the bob is on z; relative to its start, the track is the walk's.
    let walk = walking();
    let err = (0..arkit.len())
        .map(|k| (arkit.p[k] - (walk.position(arkit.t[k]) - walk.position(4.0))).norm())
        .fold(0.0, f64::max);
    assert!(err < 0.02, "{err}");
    assert_eq!(
        advio::arkit_trajectory(&iphone(&seq, "arkit.csv"))
            .unwrap()
            .len(),
        arkit.len()
    );
    // Its quaternions follow the gyro with the ground truth's lag.
    let cal = advio::calibrate_arkit(&rec, &seq).unwrap();
    assert!(
        (cal.imu_lag_s + IMU_EARLY_S).abs() < 0.011,
        "{}",
        cal.imu_lag_s
    );
    assert!(cal.imu_to_body.angle_to(&imu_to_camera()).to_degrees() < 0.5);
}

#[test]
fn missing_values_and_short_gaps_are_repaired_and_reported() {
    let (_dir, seq) = sequence();
    let gyro = iphone(&seq, "gyro.csv");
    edit_line(&gyro, 500, |l| {
        let f: Vec<&str> = l.split(',').collect();
        format!("{},nan,{},{}", f[0], f[2], f[3])
    });
    // Two rows gone: a 30 ms gap, bridged.
    let text = std::fs::read_to_string(&gyro).unwrap();
    let kept: Vec<&str> = text
        .lines()
        .enumerate()
        .filter(|(i, _)| *i != 900 && *i != 901)
        .map(|(_, l)| l)
        .collect();
    std::fs::write(&gyro, kept.join("\n") + "\n").unwrap();
    let rec = load_advio(&seq).unwrap();
    let kinds: Vec<_> = rec
        .provenance
        .repairs
        .iter()
        .map(|r| (r.kind, r.samples, r.file.file_name().unwrap().to_owned()))
        .collect();
    assert!(
        kinds.contains(&(RepairKind::MissingValues, 1, "gyro.csv".into()))
            && kinds.iter().any(|k| k.0 == RepairKind::TimestampGap),
        "{kinds:?}"
    );
}

/// The error of loading `seq` after `edit`, as text.
fn error_after(edit: impl FnOnce(&Path)) -> String {
    let (_dir, seq) = sequence();
    edit(&seq);
    load_advio(&seq).unwrap_err().to_string()
}

#[test]
fn bad_files_are_errors_naming_the_file_and_line() {
    // Truncated: a short last line.
    let e = error_after(|s| {
        let f = iphone(s, "accelerometer.csv");
        let mut text = std::fs::read_to_string(&f).unwrap();
        text.push_str("41.0,0.1\n");
        std::fs::write(&f, text).unwrap();
    });
    assert!(
        e.contains("accelerometer.csv:") && e.contains("truncated"),
        "{e}"
    );
    // A malformed value.
    let e = error_after(|s| edit_line(&iphone(s, "gyro.csv"), 77, |_| "0.77,0.1,abc,0.3".into()));
    assert!(e.contains("gyro.csv:77:") && e.contains("column 3"), "{e}");
    // Unsorted and duplicated timestamps.
    let e = error_after(|s| edit_line(&iphone(s, "gyro.csv"), 300, |_| "1.0,0,0,0".into()));
    assert!(e.contains("gyro.csv:300:") && e.contains("unsorted"), "{e}");
    let e = error_after(|s| {
        let f = pose(s);
        let prev = std::fs::read_to_string(&f)
            .unwrap()
            .lines()
            .nth(40)
            .unwrap()
            .to_owned();
        let t = prev.split(',').next().unwrap().to_owned();
        edit_line(&f, 42, |l| {
            let rest: Vec<&str> = l.split(',').skip(1).collect();
            format!("{t},{}", rest.join(","))
        });
    });
    assert!(e.contains("pose.csv:42:") && e.contains("duplicate"), "{e}");
    // A quaternion of zero norm.
    let e = error_after(|s| edit_line(&pose(s), 10, |_| "0.09009,0,0,0,0,0,0,0".into()));
    assert!(
        e.contains("pose.csv:10:") && e.contains("quaternion"),
        "{e}"
    );
    // A missing timestamp.
    let e = error_after(|s| edit_line(&pose(s), 12, |_| ",0,0,0,1,0,0,0".into()));
    assert!(e.contains("pose.csv:12:") && e.contains("timestamp"), "{e}");
    // A gap too long to bridge.
    let e = error_after(|s| {
        let f = iphone(s, "accelerometer.csv");
        let text = std::fs::read_to_string(&f).unwrap();
        let kept: Vec<&str> = text
            .lines()
            .enumerate()
            .filter(|(i, _)| !(1000..1030).contains(i))
            .map(|(_, l)| l)
            .collect();
        std::fs::write(&f, kept.join("\n") + "\n").unwrap();
    });
    assert!(
        e.contains("accelerometer.csv:1001:") && e.contains("gap"),
        "{e}"
    );
    // An empty file.
    let e = error_after(|s| std::fs::write(pose(s), "").unwrap());
    assert!(e.contains("pose.csv") && e.contains("no data rows"), "{e}");
    // Ground truth covering too little of the IMU.
    let e = error_after(|s| {
        let f = pose(s);
        let text = std::fs::read_to_string(&f).unwrap();
        let kept: Vec<&str> = text.lines().take(300).collect();
        std::fs::write(&f, kept.join("\n") + "\n").unwrap();
    });
    assert!(e.contains("pose.csv") && e.contains("at least"), "{e}");
    // Accelerometer and gyroscope that barely overlap.
    let e = error_after(|s| {
        let f = iphone(s, "gyro.csv");
        let text = std::fs::read_to_string(&f).unwrap();
        let kept: Vec<&str> = text.lines().take(200).collect();
        std::fs::write(&f, kept.join("\n") + "\n").unwrap();
    });
    assert!(e.contains("gyro.csv") && e.contains("in common"), "{e}");
}

#[test]
fn missing_files_are_named() {
    let (_dir, seq) = sequence();
    std::fs::remove_file(iphone(&seq, "gyro.csv")).unwrap();
    assert!(detect(&seq).is_err());
    let e = load_advio(&seq).unwrap_err().to_string();
    assert!(
        e.contains("not an ADVIO sequence") && e.contains("gyro.csv"),
        "{e}"
    );
    let (_dir, seq) = sequence();
    std::fs::remove_file(iphone(&seq, "arkit.csv")).unwrap();
    assert!(
        load_advio(&seq).is_ok(),
        "ARKit is not needed for the recording"
    );
    let e = advio::arkit_trajectory(&seq).unwrap_err().to_string();
    assert!(e.contains("arkit.csv"), "{e}");
    // An ARKit file that never tracked.
    let (_dir, seq) = sequence();
    std::fs::write(
        iphone(&seq, "arkit.csv"),
        "0.3,0,0,0,1,0,0,0\n0.4,0,0,0,1,0,0,0\n",
    )
    .unwrap();
    let e = advio::arkit_trajectory(&seq).unwrap_err().to_string();
    assert!(
        e.contains("arkit.csv") && e.contains("never tracked"),
        "{e}"
    );
}
