//! The ADVIO loader on the real sequences in ../shared/data/advio (skipped where absent).
//!
//! Proves the conventions the loader reads the ground truth with, against the alternatives:
//! the quaternion read `w, x, y, z` and inverted is the one the gyro follows and whose world has
//! gravity on +z; the positions' y-up axes are left-handed (`(x, z, y)` is the right-handed z-up
//! world, the proper turn mirrors the walk); then checks every sequence: calibration, gravity,
//! labels against the gyro, the heading, the metro flag and ARKit's track.
//! `cargo test -p pdnav-data --test pdnav_data -- advio_real --nocapture` prints the tables of
//! docs/DATA.md.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use pdnav_core::geometry::align::{align_trajectory, Alignment};
use pdnav_core::io::shared_data::shared_data_or_skip;
use pdnav_core::trajectory::Trajectory;
use pdnav_data::loaders::advio::{
    self, Conventions, Details, HeadingMethod, PoseQuaternion, PositionAxes,
};
use pdnav_data::loaders::{detect, Format};
use pdnav_data::{CalibrationMethod, LoadOptions, OrientationSource, Recording, RepairKind};

use crate::real_data::median;

const G: f64 = 9.81;
/// Samples in one second.
const SECOND: usize = 100;

fn sequences(root: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(root.join("advio"))
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    out.retain(|p| p.join("ground-truth").join("pose.csv").is_file());
    out.sort();
    out
}

fn load(dir: &Path, conventions: Conventions) -> (Recording, Details) {
    advio::load_with(dir, &LoadOptions::default(), conventions)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
}

fn fit_residual(rec: &Recording) -> f64 {
    match &rec.provenance.calibration.method {
        CalibrationMethod::Estimated(fit) => fit.median_residual_rad_s,
        CalibrationMethod::Dataset => panic!("ADVIO's calibration must be estimated"),
    }
}

/// Median |ω_label − R_gt ω_gyro| (rad/s): the world-frame angular-velocity labels against the
/// gyro rotated by the ground truth, bias included.
fn label_vs_gyro(rec: &Recording) -> f64 {
    let gt = rec.ground_truth.as_ref().unwrap();
    median(
        gt.angular_velocity
            .iter()
            .zip(&rec.angular_rate_world)
            .map(|(a, b)| (a - b).norm())
            .collect(),
    )
}

/// Length of the mean unit vector of the ground truth's horizontal one-second velocity carried
/// into the device frame by the ground-truth orientation, over the samples faster than
/// 0.5 m/s: 1 when the rig keeps one direction to the walk, as a held rig does. It does not
/// depend on any heading between the positions and the orientations, only on their handedness.
fn device_frame_walk_concentration(rec: &Recording) -> f64 {
    let gt = rec.ground_truth.as_ref().unwrap();
    let half = SECOND / 2;
    let (mut sum, mut count) = (Vector3::zeros(), 0);
    for k in half..rec.len() - half {
        let mut v = gt.position[k + half] - gt.position[k - half];
        v.z = 0.0;
        if v.norm() < 0.5 {
            continue;
        }
        sum += gt.orientation[k].inverse_transform_vector(&v.normalize());
        count += 1;
    }
    sum.norm() / count.max(1) as f64
}

/// Median angle (°) between the one-second mean world-frame specific force and +z.
fn world_tilt_deg(rec: &Recording) -> f64 {
    let n = rec.len();
    median(
        (SECOND..n - SECOND)
            .step_by(10)
            .map(|k| {
                let m = rec.specific_force_world[k - SECOND / 2..k + SECOND / 2]
                    .iter()
                    .sum::<Vector3<f64>>();
                m.angle(&Vector3::z()).to_degrees()
            })
            .collect(),
    )
}

/// RMS position error (m) of ARKit's track against the recording's ground truth after a
/// yaw + translation alignment, both on the recording's clock.
fn arkit_posyaw_rms(rec: &Recording, arkit: &Trajectory) -> f64 {
    let lag = rec.provenance.calibration.imu_lag_s;
    let gt = rec.ground_truth_trajectory().unwrap();
    let (t0, t1) = (gt.t[0], gt.t[gt.len() - 1]);
    let idx: Vec<usize> = (0..arkit.len())
        .filter(|&k| (t0..=t1).contains(&(arkit.t[k] + lag)))
        .collect();
    let times: Vec<f64> = idx.iter().map(|&k| arkit.t[k] + lag).collect();
    let gt_p = pdnav_core::signal::resample_linear(&gt.t, &gt.p, &times).unwrap();
    let est = Trajectory::new(
        times.clone(),
        idx.iter().map(|&k| arkit.p[k]).collect(),
        None,
    )
    .unwrap();
    let reference = Trajectory::new(times, gt_p, None).unwrap();
    let (aligned, _) = align_trajectory(&reference, &est, Alignment::PosYaw).unwrap();
    let sq: f64 = aligned
        .p
        .iter()
        .zip(&reference.p)
        .map(|(a, b)| (a - b).norm_squared())
        .sum();
    (sq / aligned.len() as f64).sqrt()
}

fn with_quaternion(quaternion: PoseQuaternion) -> Conventions {
    Conventions {
        quaternion,
        ..Conventions::PROVEN
    }
}

/// The proof of the conventions, on a mall and an office sequence.
#[test]
fn real_advio_ground_truth_conventions_are_the_only_consistent_ones() {
    let Some(root) =
        shared_data_or_skip("real_advio_ground_truth_conventions_are_the_only_consistent_ones")
    else {
        return;
    };
    for seq in ["advio-02", "advio-13"] {
        let dir = root.join("advio").join(seq);
        let (rec, details) = load(&dir, Conventions::PROVEN);
        let f = rec.mean_world_specific_force();
        let gyro_only = details.gyro_only_residual_rad_s;

        // 1. The gyro follows the inverse of the w, x, y, z reading (or x, y, z, w as given,
        //    the same rotations up to a fixed turn of the world), not the other two.
        let mut line = format!("{seq}: gyro-only residual (rad/s) wxyz-inverted {gyro_only:.3}");
        for q in [
            PoseQuaternion::Wxyz,
            PoseQuaternion::XyzwInverted,
            PoseQuaternion::Xyzw,
        ] {
            let (_, d) = load(&dir, with_quaternion(q));
            line += &format!(", {q:?} {:.3}", d.gyro_only_residual_rad_s);
            match q {
                PoseQuaternion::Xyzw => {
                    assert!(
                        (d.gyro_only_residual_rad_s - gyro_only).abs() < 0.01,
                        "{seq}: x,y,z,w should fit the gyro as well"
                    );
                    // ... but its world has gravity along x: its z is no "up" for the
                    // accelerometer.
                    assert!(d.tilt_residual_deg > 20.0, "{seq}: {}", d.tilt_residual_deg);
                }
                _ => assert!(
                    d.gyro_only_residual_rad_s > 1.5 * gyro_only,
                    "{seq}: {q:?} fits the gyro too well: {} vs {gyro_only}",
                    d.gyro_only_residual_rad_s
                ),
            }
        }
        eprintln!("{line}");

        // 2. In the proven reading's world gravity is on +z: the one-second mean specific
        //    force stays within 2.5° of the ground truth's "up" (the accelerometer's tilt
        //    refinement cannot make that true of a world whose z is not up, as x,y,z,w shows).
        assert!(details.tilt_residual_deg < 2.5, "{seq}: {details:?}");
        assert!(world_tilt_deg(&rec) < 3.0, "{seq}");
        assert!(
            Vector3::new(f.x, f.y, 0.0).norm() < 0.25 && (f.z - G).abs() < 0.15,
            "{seq}: {f:?}"
        );

        // 3. The positions: with (x, z, y) the rig keeps one direction to the walk; with the
        //    proper turn of a right-handed y-up frame it turns against it.
        let (mirrored, _) = load(
            &dir,
            Conventions {
                positions: PositionAxes::RotateYUp,
                ..Conventions::PROVEN
            },
        );
        let (c_swap, c_turn) = (
            device_frame_walk_concentration(&rec),
            device_frame_walk_concentration(&mirrored),
        );
        // 4. ARKit (right-handed, y up) agrees: after a yaw + translation alignment its track
        //    lies on the (x, z, y) ground truth, not on the turned one.
        let arkit = advio::arkit_trajectory(&dir).unwrap();
        let (rms_swap, rms_turn) = (
            arkit_posyaw_rms(&rec, &arkit),
            arkit_posyaw_rms(&mirrored, &arkit),
        );
        eprintln!(
            "{seq}: walk direction in the device frame: concentration (x,z,y) {c_swap:.3}, \
             proper turn {c_turn:.3}; ARKit posyaw RMS (x,z,y) {rms_swap:.2} m, proper turn \
             {rms_turn:.2} m"
        );
        assert!(c_swap > 0.85 && c_turn < 0.5, "{seq}: {c_swap} {c_turn}");
        assert!(rms_swap < 0.5 * rms_turn, "{seq}: {rms_swap} {rms_turn}");
    }
}

#[test]
fn every_real_advio_sequence_calibrates_with_gravity_on_z() {
    let Some(root) = shared_data_or_skip("every_real_advio_sequence_calibrates_with_gravity_on_z")
    else {
        return;
    };
    let dirs = sequences(&root);
    assert!(
        !dirs.is_empty(),
        "no ADVIO sequences under {}",
        root.display()
    );
    eprintln!(
        "| sequence | venue | samples | IMU -> camera | tilt refinement | lag (s) | gyro residual (rad/s) | \
         tilt residual | mean world f, ground-truth source (m/s²) | heading | camera-walk \
         concentration | velocity-change heading (corr.) | faster than 3 m/s (s) |"
    );
    let (mut concentrations, mut disagreements) = (Vec::new(), Vec::new());
    for dir in &dirs {
        assert_eq!(detect(dir).unwrap(), Format::Advio);
        let (rec, d) = load(dir, Conventions::PROVEN);
        let name = rec.metadata.sequence.clone();
        let cal = &rec.provenance.calibration;
        let f = rec.mean_world_specific_force();
        let residual = fit_residual(&rec);
        let labels = label_vs_gyro(&rec);
        let platform: usize = d.non_pedestrian.iter().map(|r| r.len()).sum();
        let method = match d.heading_method {
            HeadingMethod::CameraAxis => "camera",
            HeadingMethod::VelocityChange => "velocity",
        };
        let diff = (d.heading_rad - d.velocity_change_heading_rad)
            .sin()
            .atan2((d.heading_rad - d.velocity_change_heading_rad).cos())
            .to_degrees();
        eprintln!(
            "| {name} | {} | {} | {:.1}° | {:.1}° | {:.2} | {residual:.3} (gyro-only {:.3}) | \
             {:.1}° | ({:.2}, {:.2}, {:.2}) | {:.0}° ({method}) | {:.2} | {:.0}° ({:.2}) | {:.1} |",
            rec.metadata.environment.as_deref().unwrap_or("-"),
            rec.len(),
            cal.imu_to_body.angle().to_degrees(),
            cal.imu_to_body.angle_to(&d.gyro_only_rotation).to_degrees(),
            cal.imu_lag_s,
            d.gyro_only_residual_rad_s,
            d.tilt_residual_deg,
            f.x,
            f.y,
            f.z,
            d.heading_rad.to_degrees(),
            d.camera_concentration,
            d.velocity_change_heading_rad.to_degrees(),
            d.velocity_change_correlation,
            platform as f64 / SECOND as f64,
        );
        assert_eq!(rec.metadata.dataset, "ADVIO");
        assert_eq!(rec.orientation_source, OrientationSource::GroundTruth);
        // The IMU's stamps are 0.29-0.32 s early on every sequence.
        assert!(
            (-0.35..=-0.25).contains(&cal.imu_lag_s),
            "{name}: lag {}",
            cal.imu_lag_s
        );
        assert!(residual < 0.15, "{name}: gyro residual {residual}");
        assert!(labels < 0.15, "{name}: ω labels vs rotated gyro {labels}");
        // Gravity: ADVIO's accelerometer biases are 0.04-0.10 m/s² per axis (its calibration
        // table) and the refined tilt is good to about 1°, 0.17 m/s² horizontally.
        assert!(
            Vector3::new(f.x, f.y, 0.0).norm() < 0.25 && (f.z - G).abs() < 0.15,
            "{name}: mean world specific force {f:?}"
        );
        assert!(d.tilt_residual_deg < 2.5, "{name}: {}", d.tilt_residual_deg);
        concentrations.push(device_frame_walk_concentration(&rec));
        if d.heading_method == HeadingMethod::CameraAxis {
            disagreements.push(diff.abs());
        }
    }
    // The rig keeps one direction to the walk (it films the way ahead), and the assumption-free
    // velocity-change heading agrees with the camera-axis one within its own noise.
    let (c, dis) = (median(concentrations), median(disagreements));
    eprintln!("median walk concentration {c:.3}; median heading disagreement {dis:.1}°");
    assert!(c > 0.9, "{c}");
    assert!(dis < 25.0, "{dis}");
}

#[test]
fn real_advio_device_source_is_the_attitude_filter_heading_aligned() {
    let Some(root) =
        shared_data_or_skip("real_advio_device_source_is_the_attitude_filter_heading_aligned")
    else {
        return;
    };
    for seq in ["advio-02", "advio-13"] {
        let dir = root.join("advio").join(seq);
        let options = LoadOptions {
            orientation: Some(OrientationSource::Device),
        };
        let rec = advio::load(&dir, &options).unwrap();
        assert_eq!(rec.orientation_source, OrientationSource::Device);
        let f = rec.mean_world_specific_force();
        let gt = rec.ground_truth.as_ref().unwrap();
        // Aligned at the first sample: the heading offset to the ground truth starts at zero.
        let offset =
            pdnav_core::trajectory::yaw(&(rec.orientation[0] * gt.orientation[0].inverse()));
        eprintln!(
            "{seq}: device source f=({:.3},{:.3},{:.3}) first heading offset {:.2}°",
            f.x,
            f.y,
            f.z,
            offset.to_degrees()
        );
        assert!(offset.abs() < 0.01, "{seq}: {offset}");
        // The filter integrates the gyro through the walk (the accelerometer only corrects the
        // tilt when the rig is quiet) and ADVIO's gyro is not bias-corrected: its tilt error is
        // several times the ground truth's (measured: 1.2 m/s² horizontal on advio-02).
        assert!(
            Vector3::new(f.x, f.y, 0.0).norm() < 1.5 && (f.z - G).abs() < 0.3,
            "{seq}: {f:?}"
        );
        assert!(rec.labels_in_input_frame().is_some());
    }
}

#[test]
fn real_advio_speeds_beyond_walking_are_flagged_and_metro_is_named() {
    let Some(root) =
        shared_data_or_skip("real_advio_speeds_beyond_walking_are_flagged_and_metro_is_named")
    else {
        return;
    };
    for dir in sequences(&root) {
        let rec = advio::load(&dir, &LoadOptions::default()).unwrap();
        let name = &rec.metadata.sequence;
        let n = advio::sequence_number(name).unwrap();
        let gt = rec.ground_truth.as_ref().unwrap();
        // One-second mean speeds, every 0.1 s, and where they are.
        let speeds: Vec<(usize, f64)> = (0..gt.len().saturating_sub(SECOND))
            .step_by(10)
            .map(|k| {
                let s = gt.velocity[k..k + SECOND]
                    .iter()
                    .map(|v| v.norm())
                    .sum::<f64>();
                (k + SECOND / 2, s / SECOND as f64)
            })
            .collect();
        let top = speeds.iter().map(|s| s.1).fold(0.0, f64::max);
        let flagged: usize = rec
            .provenance
            .repairs
            .iter()
            .filter(|r| r.kind == RepairKind::NonPedestrianSpeed)
            .map(|r| r.samples)
            .sum();
        let spans = advio::non_pedestrian_spans(&gt.velocity);
        eprintln!(
            "{name}: top 1-s speed {top:.1} m/s, flagged {:.1} s in {} spans {:?}",
            flagged as f64 / SECOND as f64,
            spans.len(),
            spans
                .iter()
                .map(|r| format!(
                    "{:.0}-{:.0} s",
                    r.start as f64 / 100.0,
                    r.end as f64 / 100.0
                ))
                .collect::<Vec<_>>()
        );
        assert_eq!(flagged, spans.iter().map(|r| r.len()).sum::<usize>());
        // Every second faster than a walk is flagged, and every flag holds one.
        for &(k, s) in &speeds {
            if s > advio::PEDESTRIAN_SPEED_M_S + 0.05 {
                assert!(
                    spans.iter().any(|r| r.contains(&k)),
                    "{name}: {s} m/s at {k}"
                );
            }
        }
        for r in &spans {
            assert!(
                speeds
                    .iter()
                    .any(|&(k, s)| r.contains(&k) && s > advio::PEDESTRIAN_SPEED_M_S - 0.05),
                "{name}: span {r:?} without a fast second"
            );
        }
        let venue = rec.metadata.environment.as_deref();
        assert_eq!(advio::is_metro(n), venue == Some("metro station"), "{name}");
    }
}

#[test]
fn real_advio_arkit_track_shares_the_ground_truth_clock() {
    let Some(root) = shared_data_or_skip("real_advio_arkit_track_shares_the_ground_truth_clock")
    else {
        return;
    };
    for dir in sequences(&root) {
        let rec = advio::load(&dir, &LoadOptions::default()).unwrap();
        let name = &rec.metadata.sequence;
        let arkit = advio::arkit_trajectory(&dir).unwrap();
        let cal = advio::calibrate_arkit(&rec, &dir).unwrap();
        let CalibrationMethod::Estimated(fit) = &cal.method else {
            unreachable!()
        };
        let rms = arkit_posyaw_rms(&rec, &arkit);
        let path = rec.path_length_m().unwrap();
        eprintln!(
            "{name}: ARKit {} poses from {:.2} s, lag {:.2} s (ground truth {:.2} s), gyro \
             residual {:.3} rad/s, posyaw RMS {rms:.2} m over {path:.0} m",
            arkit.len(),
            arkit.t[0],
            cal.imu_lag_s,
            rec.provenance.calibration.imu_lag_s,
            fit.median_residual_rad_s
        );
        // The zero rows before tracking are gone.
        assert!(arkit.p[0] != Vector3::zeros() && arkit.t[0] > 1.0, "{name}");
        assert!(fit.median_residual_rad_s < 0.05, "{name}");
        assert!(
            (cal.imu_lag_s - rec.provenance.calibration.imu_lag_s).abs() <= 0.021,
            "{name}: ARKit and the ground truth are on different clocks"
        );
    }
}
