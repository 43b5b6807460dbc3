//! `Recording` and `GroundTruth` on closed-form motions: rotation into the world frame, label
//! formulas, invariants and the summary `pdnav inspect` prints.

use std::f64::consts::FRAC_PI_2;
use std::path::PathBuf;

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_data::{
    Calibration, Error, GroundTruth, Metadata, OrientationSource, Provenance, Recording,
    RECORDING_RATE_HZ,
};
use strum::VariantArray;

const DT: f64 = 1.0 / RECORDING_RATE_HZ;

fn times(n: usize) -> Vec<f64> {
    (0..n).map(|i| 10.0 + i as f64 * DT).collect()
}

fn provenance() -> Provenance {
    Provenance {
        files: vec![PathBuf::from("synthetic")],
        native_rate_hz: RECORDING_RATE_HZ,
        calibration: Calibration::from_dataset(),
        repairs: Vec::new(),
        notes: Vec::new(),
    }
}

fn metadata() -> Metadata {
    Metadata {
        dataset: "test".into(),
        sequence: "closed-form".into(),
        ..Metadata::default()
    }
}

/// A helix walked at constant speed while spinning about z at rate `spin`.
fn helix(n: usize, spin: f64) -> (Vec<f64>, GroundTruth) {
    let t = times(n);
    let (r, w, climb) = (2.0, 0.5, 0.1);
    let p = t
        .iter()
        .map(|&s| Vector3::new(r * (w * s).cos(), r * (w * s).sin(), climb * s))
        .collect();
    let q = t
        .iter()
        .map(|&s| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spin * s))
        .collect();
    (t.clone(), GroundTruth::from_poses(&t, p, q).unwrap())
}

#[test]
fn labels_follow_their_closed_forms() {
    let spin = 1.3;
    let (t, gt) = helix(500, spin);
    let (r, w, climb) = (2.0, 0.5, 0.1);
    for (i, &s) in t.iter().enumerate().take(t.len() - 1).skip(1) {
        let v = Vector3::new(-r * w * (w * s).sin(), r * w * (w * s).cos(), climb);
        // Central difference: error (r w³ dt²) / 6 ≈ 4e-6.
        assert!((gt.velocity[i] - v).norm() < 1e-5, "velocity at {i}");
        assert!(
            (gt.angular_velocity[i] - Vector3::new(0.0, 0.0, spin)).norm() < 1e-9,
            "ω at {i}"
        );
    }
    // Path length of a helix: sqrt((r w)² + climb²) per second (chords: short by ~(w dt)² / 24).
    let want = ((r * w).powi(2) + climb * climb).sqrt() * (t[t.len() - 1] - t[0]);
    assert!((gt.path_length_m() - want).abs() < 1e-5 * want);
}

#[test]
fn world_frame_series_are_the_rotated_device_series() {
    let n = 50;
    let t = times(n);
    let q = vec![UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2); n];
    let f = vec![Vector3::new(1.0, 0.0, 9.81); n];
    let w = vec![Vector3::new(0.0, 0.2, 0.0); n];
    let rec = Recording::from_device_frame(
        t,
        f,
        w,
        q,
        OrientationSource::GroundTruth,
        None,
        metadata(),
        provenance(),
    )
    .unwrap();
    // A quarter turn about z takes device x to world y and device y to world -x.
    assert!((rec.specific_force_world[3] - Vector3::new(0.0, 1.0, 9.81)).norm() < 1e-12);
    assert!((rec.angular_rate_world[7] - Vector3::new(-0.2, 0.0, 0.0)).norm() < 1e-12);
    assert!((rec.mean_world_specific_force() - Vector3::new(0.0, 1.0, 9.81)).norm() < 1e-12);
    assert!((rec.duration_s() - 0.49).abs() < 1e-9);
    assert!(rec.ground_truth_trajectory().is_none() && rec.path_length_m().is_none());
}

#[test]
fn invariants_are_checked() {
    let n = 20;
    let build = |t: Vec<f64>, f: Vec<Vector3<f64>>, gt: Option<GroundTruth>| {
        let m = t.len();
        Recording::from_device_frame(
            t,
            f,
            vec![Vector3::zeros(); m],
            vec![UnitQuaternion::identity(); m],
            OrientationSource::Device,
            gt,
            metadata(),
            provenance(),
        )
    };
    let ok = vec![Vector3::z(); n];
    assert!(build(times(n), ok.clone(), None).is_ok());
    // Lengths.
    assert!(matches!(
        build(times(n), ok[..n - 1].to_vec(), None),
        Err(Error::CoreValue(_) | Error::Invalid(_))
    ));
    // Not 100 Hz.
    let mut t = times(n);
    t[5] += 0.003;
    let e = build(t, ok.clone(), None).unwrap_err().to_string();
    assert!(
        e.contains("t[6] - t[5]") || e.contains("t[5] - t[4]"),
        "{e}"
    );
    let t200: Vec<f64> = (0..n).map(|i| i as f64 * 0.005).collect();
    assert!(build(t200, ok.clone(), None).is_err());
    // Non-finite samples.
    let mut bad = ok.clone();
    bad[3].y = f64::NAN;
    let e = build(times(n), bad, None).unwrap_err().to_string();
    assert!(e.contains("specific_force_device[3]"), "{e}");
    // Ground truth of the wrong length; too few samples.
    let (_, gt) = helix(n + 1, 0.1);
    assert!(build(times(n), ok.clone(), Some(gt)).is_err());
    assert!(build(times(1), ok[..1].to_vec(), None).is_err());
}

#[test]
fn summary_has_what_inspect_reports() {
    let n = 301;
    let (t, gt) = helix(n, 0.4);
    let q = gt.orientation.clone();
    let rec = Recording::from_device_frame(
        t,
        vec![Vector3::new(0.0, 0.0, 9.81); n],
        vec![Vector3::new(0.0, 0.0, 0.4); n],
        q,
        OrientationSource::GroundTruth,
        Some(gt),
        metadata(),
        provenance(),
    )
    .unwrap();
    let s = rec.summary();
    assert_eq!(s.samples, n);
    assert!((s.rate_hz - 100.0).abs() < 1e-6 && (s.duration_s - 3.0).abs() < 1e-9);
    assert!((s.path_length_m.unwrap() - rec.path_length_m().unwrap()).abs() < 1e-12);
    let json = serde_json::to_value(&s).unwrap();
    for key in [
        "samples",
        "rate_hz",
        "duration_s",
        "path_length_m",
        "mean_world_specific_force",
        "calibration",
    ] {
        assert!(json.get(key).is_some(), "summary JSON lacks {key}");
    }
    assert_eq!(json["orientation_source"], "ground-truth");
    assert_eq!(json["calibration"]["method"], "dataset");
    assert!((json["mean_world_specific_force"][2].as_f64().unwrap() - 9.81).abs() < 1e-9);
    let traj = rec.ground_truth_trajectory().unwrap();
    assert_eq!(traj.len(), n);
    assert!(traj.validate().is_ok());
}

#[test]
fn orientation_source_names_round_trip() {
    let names: Vec<_> = OrientationSource::VARIANTS
        .iter()
        .map(|s| s.name())
        .collect();
    assert_eq!(names, ["device", "ground-truth"]);
    for &s in OrientationSource::VARIANTS {
        assert_eq!(s.name().parse::<OrientationSource>().unwrap(), s);
        assert_eq!(s.to_string(), s.name());
        assert_eq!(serde_json::to_string(&s).unwrap(), format!("\"{s}\""));
    }
    assert_eq!(
        "vicon"
            .parse::<OrientationSource>()
            .unwrap_err()
            .to_string(),
        "unknown orientation source \"vicon\" (expected device or ground-truth)"
    );
}
