//! The OxIOD loader on a synthetic pair with known truth (tests/fixtures/oxiod, made by an
//! independent numpy/scipy generator: see tests/fixtures/oxiod/README.md), and on broken copies of it.

use std::fs;
use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use pdnav_core::geometry::{integrate_velocity, Integrator};
use pdnav_data::loaders::oxiod;
use pdnav_data::{
    CalibrationMethod, Error, LoadOptions, OrientationSource, Recording, Repair, RepairKind,
    RECORDING_RATE_HZ,
};
use serde_json::Value;

use crate::fixture_layout;

fn fixture_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/oxiod")
}

fn imu_path() -> PathBuf {
    fixture_layout::oxiod_imu()
}

fn expected() -> Value {
    let text = fs::read_to_string(fixture_dir().join("expected.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn vec3(v: &Value) -> Vector3<f64> {
    Vector3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}

fn quat_wxyz(v: &Value) -> UnitQuaternion<f64> {
    let c: Vec<f64> = (0..4).map(|i| v[i].as_f64().unwrap()).collect();
    UnitQuaternion::from_quaternion(Quaternion::new(c[0], c[1], c[2], c[3]))
}

fn load(imu: &Path, source: Option<OrientationSource>) -> pdnav_data::Result<Recording> {
    oxiod::load(
        imu,
        &LoadOptions {
            orientation: source,
        },
    )
}

fn repair(rec: &Recording, kind: RepairKind) -> Vec<&Repair> {
    rec.provenance
        .repairs
        .iter()
        .filter(|r| r.kind == kind)
        .collect()
}

#[test]
fn recovers_the_known_calibration_lag_and_glitches() {
    let exp = expected();
    let rec = load(&imu_path(), None).unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::GroundTruth);
    assert_eq!(rec.len(), exp["samples"].as_u64().unwrap() as usize);
    let cal = &rec.provenance.calibration;
    let truth = quat_wxyz(&exp["imu_to_body_wxyz"]);
    let err_deg = cal.imu_to_body.angle_to(&truth).to_degrees();
    assert!(err_deg < 0.5, "IMU-to-body off by {err_deg} deg");
    let CalibrationMethod::Estimated(fit) = &cal.method else {
        panic!("OxIOD calibration must be estimated");
    };
    assert_eq!(fit.lag_samples, exp["lag_samples"].as_i64().unwrap());
    assert!((cal.imu_lag_s - 0.03).abs() < 1e-12);
    // The gyro bias is R b_device in the body frame.
    let bias = cal.imu_to_body * vec3(&exp["gyro_bias_device"]);
    assert!(
        (fit.gyro_bias_body + bias).norm() < 0.002,
        "{} vs {}",
        fit.gyro_bias_body,
        -bias
    );

    // 20 flipped Vicon rows, 2 held Vicon rows, 1 held IMU row, 3 rows lost to the lag.
    let glitch = repair(&rec, RepairKind::GroundTruthGlitch);
    assert_eq!(glitch.len(), 1);
    assert!((20..=24).contains(&glitch[0].samples), "{:?}", glitch[0]);
    let held: Vec<_> = repair(&rec, RepairKind::HeldSamples);
    assert_eq!(held.len(), 2);
    assert!(held
        .iter()
        .any(|r| r.file.ends_with("vi1.csv") && r.samples == 2));
    assert!(held
        .iter()
        .any(|r| r.file.ends_with("imu1.csv") && r.samples == 1));
    assert!(repair(&rec, RepairKind::UnpairedByLag)
        .iter()
        .all(|r| r.samples == 3));
    assert!(repair(&rec, RepairKind::MissingValues).is_empty());

    // Ground truth equals the generator's truth, glitches repaired.
    let gt = rec.ground_truth.as_ref().unwrap();
    let checks = exp["check_samples"].as_array().unwrap();
    for (j, k) in checks.iter().enumerate() {
        let k = k.as_u64().unwrap() as usize;
        let dp = (gt.position[k] - vec3(&exp["check_position"][j])).norm();
        let dq = gt.orientation[k].angle_to(&quat_wxyz(&exp["check_orientation_wxyz"][j]));
        let dw = (gt.angular_velocity[k] - vec3(&exp["check_world_angular_velocity"][j])).norm();
        // Near repaired samples (held rows 500-501, glitches 800-819) the poses are interpolated.
        let repaired = (495..506).contains(&k) || (795..825).contains(&k);
        // Elsewhere within 3 mm: the loader levels the Vicon world by the fixture's own mean
        // specific force, which its sensor errors and 20 s of walking tilt by a few thousandths
        // of a degree (a millimetre at the walk's few metres from the origin).
        let (p_tol, q_tol) = if repaired { (0.02, 0.03) } else { (3e-3, 1e-3) };
        assert!(dp < p_tol, "sample {k}: position off by {dp} m");
        assert!(dq < q_tol, "sample {k}: orientation off by {dq} rad");
        // The first label is a one-sided difference (off by about |dω/dt| dt / 2).
        let w_tol = if k == 0 || repaired { 0.1 } else { 0.02 };
        assert!(dw < w_tol, "sample {k}: angular velocity off by {dw} rad/s");
    }
    let f = rec.mean_world_specific_force();
    let want = vec3(&exp["mean_world_specific_force"]);
    assert!(
        (f - want).norm() < 0.02,
        "mean world specific force {f} vs {want}"
    );
}

#[test]
fn labels_integrate_back_and_match_the_rotated_gyro() {
    let exp = expected();
    let rec = load(&imu_path(), None).unwrap();
    let gt = rec.ground_truth.as_ref().unwrap();
    let p = integrate_velocity(
        &gt.velocity,
        1.0 / RECORDING_RATE_HZ,
        gt.position[0],
        Integrator::Trapezoid,
    );
    let path: f64 = gt
        .position
        .iter()
        .step_by(100)
        .collect::<Vec<_>>()
        .windows(2)
        .map(|w| (w[1] - w[0]).norm())
        .sum();
    let want_path = exp["path_length_1s_m"].as_f64().unwrap();
    assert!(
        (path - want_path).abs() < 0.01 * want_path,
        "{path} vs {want_path}"
    );
    let max_err = p
        .iter()
        .zip(&gt.position)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(
        max_err < 0.01 * path,
        "integrated velocity off by {max_err} m"
    );
    // World-frame labels vs q * gyro: only noise (0.01 rad/s per axis) and bias remain.
    let mut res: Vec<f64> = gt
        .angular_velocity
        .iter()
        .zip(&rec.angular_rate_world)
        .map(|(a, b)| (a - b).norm())
        .collect();
    res.sort_by(f64::total_cmp);
    assert!(
        res[res.len() / 2] < 0.05,
        "median ω residual {}",
        res[res.len() / 2]
    );
}

#[test]
fn device_source_is_the_heading_aligned_coremotion_attitude() {
    let exp = expected();
    let rec = load(&imu_path(), Some(OrientationSource::Device)).unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::Device);
    let gt = rec.ground_truth.as_ref().unwrap();
    // Aligned at the first sample, then CoreMotion's yaw drift (0.002 rad/s) accumulates.
    assert!(rec.orientation[0].angle_to(&gt.orientation[0]) < 1e-3);
    let drift = exp["device_heading_drift_rad_s"].as_f64().unwrap() * rec.duration_s();
    let end = rec.orientation[rec.len() - 1].angle_to(&gt.orientation[rec.len() - 1]);
    assert!(
        (end - drift).abs() < 2e-3,
        "end disagreement {end} rad, drift {drift} rad"
    );
    let f = rec.mean_world_specific_force();
    assert!((f.z - 9.81).abs() < 0.05 && f.xy().norm() < 0.05, "{f}");
}

#[test]
fn metadata_comes_from_the_folders() {
    let rec = load(&imu_path(), None).unwrap();
    let m = &rec.metadata;
    assert_eq!(m.dataset, "OxIOD");
    assert_eq!(m.sequence, "handheld/data1/imu1");
    assert_eq!(m.placement.as_deref(), Some("handheld"));
    assert_eq!(m.annotation.as_deref(), Some("VICON"));
    assert_eq!(rec.provenance.files.len(), 2);
    // Loading the syn folder (one pair) is the same.
    let by_dir = load(imu_path().parent().unwrap(), None).unwrap();
    assert_eq!(by_dir.len(), rec.len());
}

/// A copy of the fixture pair in a temporary folder, with `edit` applied to the lines of one file.
fn broken_copy(file: &str, edit: impl FnOnce(&mut Vec<String>)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let syn = dir.path().join("pocket/data2/syn");
    fs::create_dir_all(&syn).unwrap();
    let src = imu_path().parent().unwrap().to_path_buf();
    let mut edit = Some(edit);
    for name in ["imu1.csv", "vi1.csv"] {
        let text = fs::read_to_string(src.join(name)).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        if name == file {
            if let Some(f) = edit.take() {
                f(&mut lines);
            }
        }
        fs::write(syn.join(name), lines.join("\n") + "\n").unwrap();
    }
    (dir, syn.join("imu1.csv"))
}

fn set_field(lines: &mut [String], row: usize, column: usize, value: &str) {
    let mut fields: Vec<String> = lines[row].split(',').map(str::to_owned).collect();
    fields[column] = value.to_owned();
    lines[row] = fields.join(",");
}

fn err_text(imu: &Path) -> String {
    match load(imu, None) {
        Ok(_) => panic!("{} loaded, an error was expected", imu.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn missing_columns_and_truncated_files_name_the_line() {
    let (_d, imu) = broken_copy("imu1.csv", |l| {
        l[99] = l[99].rsplit_once(',').unwrap().0.to_owned();
    });
    let e = err_text(&imu);
    assert!(
        e.contains("imu1.csv:100:") && e.contains("expected 16"),
        "{e}"
    );

    let (_d, imu) = broken_copy("vi1.csv", |l| {
        let last = l.len() - 1;
        l[last].truncate(20);
    });
    let e = err_text(&imu);
    assert!(
        e.contains("vi1.csv:2000:") && e.contains("truncated"),
        "{e}"
    );

    let (_d, imu) = broken_copy("vi1.csv", |l| set_field(l, 10, 3, "abc"));
    let e = err_text(&imu);
    assert!(e.contains("vi1.csv:11:") && e.contains("column 4"), "{e}");
}

#[test]
fn short_nan_runs_are_repaired_and_long_ones_rejected() {
    let (_d, imu) = broken_copy("imu1.csv", |l| {
        for row in 300..303 {
            set_field(l, row, 5, "NaN");
        }
    });
    let rec = load(&imu, None).unwrap();
    let missing = repair(&rec, RepairKind::MissingValues);
    assert_eq!(missing.len(), 1);
    assert_eq!((missing[0].samples, missing[0].longest_run), (3, 3));

    let (_d, imu) = broken_copy("imu1.csv", |l| {
        for row in 300..340 {
            set_field(l, row, 5, "");
        }
    });
    let e = err_text(&imu);
    assert!(
        e.contains("imu1.csv:301:") && e.contains("lines 301-340"),
        "{e}"
    );

    // Vicon may be repaired over longer runs (motion capture drops out), up to 2 s.
    let (_d, imu) = broken_copy("vi1.csv", |l| {
        for row in 1000..1050 {
            set_field(l, row, 2, "nan");
        }
    });
    let rec = load(&imu, None).unwrap();
    assert_eq!(repair(&rec, RepairKind::MissingValues)[0].samples, 50);
    let (_d, imu) = broken_copy("vi1.csv", |l| {
        for row in 1000..1300 {
            set_field(l, row, 2, "nan");
        }
    });
    assert!(err_text(&imu).contains("vi1.csv:1001:"));
}

#[test]
fn mismatched_lengths_are_cut_or_rejected() {
    let (_d, imu) = broken_copy("vi1.csv", |l| l.truncate(l.len() - 5));
    let rec = load(&imu, None).unwrap();
    let cut = repair(&rec, RepairKind::LengthMismatch);
    assert_eq!(cut.len(), 1);
    assert!(cut[0].file.ends_with("imu1.csv") && cut[0].samples == 5);

    let (_d, imu) = broken_copy("imu1.csv", |l| l.truncate(l.len() - 100));
    let e = err_text(&imu);
    assert!(e.contains("has 2000 rows") && e.contains("1900"), "{e}");
}

#[test]
fn degenerate_input_is_an_error_not_a_panic() {
    // A zero quaternion.
    let (_d, imu) = broken_copy("vi1.csv", |l| {
        for c in 5..9 {
            set_field(l, 41, c, "0");
        }
    });
    let e = err_text(&imu);
    assert!(e.contains("vi1.csv:42:") && e.contains("norm"), "{e}");
    // Empty files, one-row files, a phone that never moves.
    let (_d, imu) = broken_copy("imu1.csv", |l| l.clear());
    assert!(err_text(&imu).contains("no data rows"));
    let (_d, imu) = broken_copy("imu1.csv", |l| l.truncate(1));
    let vi = imu.with_file_name("vi1.csv");
    let text = fs::read_to_string(&vi).unwrap();
    fs::write(&vi, text.lines().next().unwrap()).unwrap();
    assert!(matches!(
        load(&imu, None),
        Err(Error::Core { .. } | Error::File { .. })
    ));
    let (_d, imu) = broken_copy("imu1.csv", |l| {
        let first = l[0].clone();
        l.iter_mut().for_each(|x| x.clone_from(&first));
    });
    let e = err_text(&imu);
    assert!(e.contains("imu1.csv"), "{e}");
    // Not an OxIOD pair at all.
    let d = tempfile::tempdir().unwrap();
    let lone = d.path().join("imu1.csv");
    fs::write(&lone, "1,2\n").unwrap();
    assert!(err_text(&lone).contains("viN.csv"));
}
