//! The OxIOD loader on the real recordings in ../shared/data/oxiod (skipped where absent).
//!
//! Checks, for every pair and both orientation sources: gravity lands on +z after calibration;
//! the velocity labels integrate back to the Vicon path; the world-frame angular-velocity labels
//! agree with the rotated gyro; the calibration is the 150-180 degree rotation and few-sample lag
//! the reference measurements found.

use std::path::Path;

use nalgebra::Vector3;
use pdnav_core::geometry::{integrate_velocity, Integrator};
use pdnav_core::io::shared_data::shared_data_or_skip;
use pdnav_data::loaders::oxiod;
use pdnav_data::rest::RestDetector;
use pdnav_data::windows::{device_heading, Window, WindowConfig, WindowFrame};
use pdnav_data::{CalibrationMethod, LoadOptions, OrientationSource, Recording, RepairKind};

use crate::real_data::{assert_gravity_up, median, oxiod_imu_files};

/// The tolerance on each axis of the mean world-frame specific force (m/s²).
const GRAVITY_TOLERANCE: f64 = 0.35;
const G: f64 = 9.81;

fn load(imu: &Path, source: OrientationSource) -> Recording {
    let options = LoadOptions {
        orientation: Some(source),
    };
    oxiod::load(imu, &options).unwrap_or_else(|e| panic!("{}: {e}", imu.display()))
}

/// Samples in one second.
const SECOND: usize = 100;

fn path_length(p: &[Vector3<f64>], step: usize) -> f64 {
    let sub: Vec<_> = p.iter().step_by(step).collect();
    sub.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

#[test]
fn every_real_oxiod_recording_calibrates_and_labels_correctly() {
    let Some(root) =
        shared_data_or_skip("every_real_oxiod_recording_calibrates_and_labels_correctly")
    else {
        return;
    };
    let files = oxiod_imu_files(&root);
    assert!(!files.is_empty(), "no OxIOD pairs under {}", root.display());
    for imu in &files {
        let rec = load(imu, OrientationSource::GroundTruth);
        let name = &rec.metadata.sequence;
        let f = rec.mean_world_specific_force();
        let cal = &rec.provenance.calibration;
        let CalibrationMethod::Estimated(fit) = &cal.method else {
            panic!("{name}: OxIOD calibration must be estimated");
        };
        let angle = cal.imu_to_body.angle().to_degrees();
        let glitches = rec
            .provenance
            .repairs
            .iter()
            .filter(|r| r.kind == RepairKind::GroundTruthGlitch)
            .map(|r| r.samples)
            .sum::<usize>();
        let gt = rec.ground_truth.as_ref().unwrap();

        // Velocity labels integrate back to the Vicon path.
        let dt = 1.0 / pdnav_data::RECORDING_RATE_HZ;
        let p = integrate_velocity(&gt.velocity, dt, gt.position[0], Integrator::Trapezoid);
        let path = gt.path_length_m();
        let max_err = p
            .iter()
            .zip(&gt.position)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        // Path lengths over 1 s steps: at 100 Hz the sum of |Δp| mostly measures Vicon jitter,
        // which the centred difference averages out.
        let integrated_path = path_length(&p, SECOND);
        let gt_path = path_length(&gt.position, SECOND);

        // World-frame angular-velocity labels against the gyro rotated by the ground truth.
        let residual: Vec<f64> = gt
            .angular_velocity
            .iter()
            .zip(&rec.angular_rate_world)
            .map(|(a, b)| (a - b).norm())
            .collect();
        let label_rms = (gt
            .angular_velocity
            .iter()
            .map(|w| w.norm_squared())
            .sum::<f64>()
            / gt.len() as f64)
            .sqrt();
        let med = median(residual);
        eprintln!(
            "{name}: n={} f=({:.3},{:.3},{:.3}) R={angle:.1}deg lag={} fitres={:.3} glitches={glitches} \
             path={path:.1}m maxerr={max_err:.4}m path1s={gt_path:.1}/{integrated_path:.1} w_med_res={med:.3} w_rms={label_rms:.2}",
            rec.len(),
            f.x,
            f.y,
            f.z,
            fit.lag_samples,
            fit.median_residual_rad_s
        );
        assert_gravity_up(&f, GRAVITY_TOLERANCE, name);
        // The Vicon world is levelled onto gravity (loaders/levelling.rs): the mean world
        // specific force has no horizontal part left (before levelling: −0.12 m/s² on x in
        // every recording, a 0.7° tilt).
        assert!(
            f.x.hypot(f.y) < 1e-6,
            "{name}: the levelled world keeps a horizontal gravity part {f:?}"
        );
        assert!(
            (150.0..=180.0).contains(&angle),
            "{name}: IMU-to-body angle {angle}"
        );
        assert!(
            fit.lag_samples.abs() <= 10,
            "{name}: lag {}",
            fit.lag_samples
        );
        assert!(fit.median_residual_rad_s < 0.3, "{name}: fit residual");
        assert!(
            max_err < 0.01 * path,
            "{name}: integrated path off by {max_err} m of {path} m"
        );
        assert!(
            (integrated_path - gt_path).abs() < 0.01 * gt_path,
            "{name}: path {integrated_path} vs {gt_path}"
        );
        assert!(
            med < 0.3 && med < 0.35 * label_rms,
            "{name}: ω labels vs gyro {med} (rms {label_rms})"
        );
    }
}

#[test]
fn device_orientation_source_puts_gravity_on_z() {
    let Some(root) = shared_data_or_skip("device_orientation_source_puts_gravity_on_z") else {
        return;
    };
    for imu in oxiod_imu_files(&root) {
        let rec = load(&imu, OrientationSource::Device);
        assert_eq!(rec.orientation_source, OrientationSource::Device);
        let f = rec.mean_world_specific_force();
        let horizontal = Vector3::new(f.x, f.y, 0.0).norm();
        eprintln!(
            "{}: device f=({:.3},{:.3},{:.3}) |h|={horizontal:.3}",
            rec.metadata.sequence, f.x, f.y, f.z
        );
        assert!(
            (f.z - G).abs() <= GRAVITY_TOLERANCE,
            "{}: {f:?}",
            rec.metadata.sequence
        );
        assert!(horizontal <= 0.45, "{}: {f:?}", rec.metadata.sequence);
    }
}

/// Correlation over x and y of the 0.5-s averaged horizontal acceleration in the input's world
/// frame with the 0.5-s averaged derivative of the velocity labels `v`.
fn acceleration_agreement(rec: &Recording, v: &[Vector3<f64>]) -> f64 {
    const HALF: usize = 25;
    let n = rec.len();
    let average = |x: &dyn Fn(usize) -> Vector3<f64>, i: usize| {
        (i - HALF..=i + HALF).map(x).sum::<Vector3<f64>>() / (2 * HALF + 1) as f64
    };
    let a = |i: usize| rec.specific_force_world[i] - Vector3::new(0.0, 0.0, G);
    let dv = |i: usize| (v[i + 1] - v[i - 1]) * (SECOND as f64 / 2.0);
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for i in SECOND..n - SECOND {
        let (x, y) = (average(&a, i), average(&dv, i));
        for axis in 0..2 {
            ab += x[axis] * y[axis];
            aa += x[axis] * x[axis];
            bb += y[axis] * y[axis];
        }
    }
    ab / (aa * bb).sqrt()
}

#[test]
fn device_source_labels_follow_the_drifting_device_heading() {
    let Some(root) = shared_data_or_skip("device_source_labels_follow_the_drifting_device_heading")
    else {
        return;
    };
    let mut drifted = 0;
    for imu in oxiod_imu_files(&root) {
        let rec = load(&imu, OrientationSource::Device);
        let name = &rec.metadata.sequence;
        let v = rec.labels_in_input_frame().unwrap().velocity;
        let gt = rec.ground_truth.as_ref().unwrap();
        // The ground truth's motion turned about z by the heading difference of the two world
        // frames: its vertical velocity and horizontal speed unchanged at every sample, so the
        // labels' integrated height follows Vicon's (the full rotation R·R_gt⁻¹ also carried the
        // markers-to-IMU tilt and gave the trolleys 1.2-1.7 m of vertical drift).
        for (k, (l, g)) in v.iter().zip(&gt.velocity).enumerate() {
            assert!((l.z - g.z).abs() < 1e-12, "{name} sample {k}: {l} vs {g}");
            assert!(
                (l.xy().norm() - g.xy().norm()).abs() < 1e-9,
                "{name} sample {k}"
            );
        }
        for k in (0..rec.len()).step_by(997) {
            let turn = rec.orientation[k] * gt.orientation[k].inverse();
            let (g, l) = (gt.velocity[k], v[k]);
            if g.xy().norm() > 0.3 {
                let turned = (l.y.atan2(l.x) - g.y.atan2(g.x)).sin_cos();
                let want = device_heading(&turn).sin_cos();
                assert!(
                    (turned.0 - want.0).abs() < 0.05 && (turned.1 - want.1).abs() < 0.05,
                    "{name} sample {k}: turned by {turned:?}, heading difference {want:?}"
                );
            }
        }
        let input_frame = acceleration_agreement(&rec, &v);
        let gt_frame = acceleration_agreement(&rec, &gt.velocity);
        eprintln!("{name}: acceleration agreement {input_frame:.2} (labels in the Vicon frame: {gt_frame:.2})");
        assert!(input_frame > 0.55, "{name}: {input_frame}");
        assert!(
            input_frame > gt_frame - 0.05,
            "{name}: {input_frame} vs {gt_frame}"
        );
        if gt_frame < 0.2 {
            drifted += 1;
        }
    }
    // handheld/data1 imu2 and imu4: CoreMotion's heading drifts by 146° and 250° in 4 minutes.
    assert!(drifted >= 2, "{drifted} recordings with a drifted heading");
}

/// How steady the direction of motion is over the 1-s windows of `rec` in `frame`: the length
/// of the mean unit vector of the windows' mean horizontal velocity (1 = always the same way),
/// over windows faster than 0.3 m/s.
fn direction_steadiness(rec: &Recording, frame: WindowFrame) -> f64 {
    let mut windows = Window::from_recording(rec, 0, &WindowConfig::test()).unwrap();
    frame.apply(&mut windows, rec);
    let mut sum = nalgebra::Vector2::zeros();
    let mut count = 0;
    for w in &windows {
        let mean = |c: usize| f64::from(w.y_channel(c).unwrap().iter().sum::<f32>()) / 100.0;
        let v = nalgebra::Vector2::new(mean(0), mean(1));
        if v.norm() > 0.3 {
            sum += v.normalize();
            count += 1;
        }
    }
    sum.norm() / count as f64
}

#[test]
fn heading_frame_holds_the_direction_of_motion_still() {
    let Some(root) = shared_data_or_skip("heading_frame_holds_the_direction_of_motion_still")
    else {
        return;
    };
    for imu in oxiod_imu_files(&root) {
        let rec = load(&imu, OrientationSource::Device);
        let world = direction_steadiness(&rec, WindowFrame::World);
        let heading = direction_steadiness(&rec, WindowFrame::Heading);
        eprintln!(
            "{}: direction steadiness world {world:.3}, heading {heading:.3}",
            rec.metadata.sequence
        );
        // The walks loop around the Vicon room; the phone faces the way it goes.
        assert!(world < 0.3, "{}: {world}", rec.metadata.sequence);
        assert!(heading > 0.9, "{}: {heading}", rec.metadata.sequence);
    }
}

#[test]
fn rest_detector_finds_the_seconds_at_rest_and_nothing_else() {
    let Some(root) =
        shared_data_or_skip("rest_detector_finds_the_seconds_at_rest_and_nothing_else")
    else {
        return;
    };
    let (mut rest, mut found, mut moving, mut false_rest) = (0usize, 0usize, 0usize, 0usize);
    for imu in oxiod_imu_files(&root) {
        let rec = load(&imu, OrientationSource::Device);
        let mask = RestDetector::default().mask(&rec);
        let v = &rec.ground_truth.as_ref().unwrap().velocity;
        // The ground truth's speed averaged over the same centred second.
        let n = rec.len();
        let speed = |i: usize| {
            let (a, b) = (i.saturating_sub(50), (i + 50).min(n));
            (a..b).map(|k| v[k].norm()).sum::<f64>() / (b - a) as f64
        };
        let (mut r, mut f, mut m, mut fr) = (0, 0, 0, 0);
        for (i, &flag) in mask.iter().enumerate() {
            let s = speed(i);
            if s < 0.05 {
                r += 1;
                f += usize::from(flag);
            } else if s > 0.3 {
                m += 1;
                fr += usize::from(flag);
            }
        }
        eprintln!(
            "{}: {f} of {r} samples at rest flagged, {fr} of {m} moving samples",
            rec.metadata.sequence
        );
        (rest, found, moving, false_rest) = (rest + r, found + f, moving + m, false_rest + fr);
    }
    // Most samples at rest are found (few in a standing walker's trembling hand, most on the
    // trolleys), and almost no moving one.
    assert!(found as f64 > 0.6 * rest as f64, "{found} of {rest}");
    assert!(
        (false_rest as f64) < 0.001 * moving as f64,
        "{false_rest} of {moving}"
    );
}
