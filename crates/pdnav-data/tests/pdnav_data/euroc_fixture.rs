//! The EuRoC loader on a synthetic sequence with known truth (tests/fixtures/euroc, made by an
//! independent numpy/scipy generator: see tests/fixtures/euroc/README.md), and on broken copies of it.

use std::fs;
use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use pdnav_data::loaders::euroc;
use pdnav_data::{LoadOptions, Recording, RepairKind, RECORDING_RATE_HZ};
use serde_json::Value;

use crate::fixture_layout;

const IMU: &str = "mav0/imu0/data.csv";
const GT: &str = "mav0/state_groundtruth_estimate0/data.csv";
/// Half the anti-alias filter's reach at 200 Hz (41 taps), and some.
const GAP_MARGIN_S: f64 = 0.15;

fn fixture_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/euroc")
}

fn sequence() -> PathBuf {
    fixture_layout::euroc_sequence()
}

fn expected() -> Value {
    serde_json::from_str(&fs::read_to_string(fixture_root().join("expected.json")).unwrap())
        .unwrap()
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

fn load(dir: &Path) -> pdnav_data::Result<Recording> {
    euroc::load(dir, &LoadOptions::default())
}

#[test]
fn resamples_to_100_hz_on_the_ground_truth_span() {
    let exp = expected();
    let rec = load(&sequence()).unwrap();
    assert_eq!(rec.len(), exp["samples"].as_u64().unwrap() as usize);
    assert_eq!(rec.metadata.sequence, "V9_01_synthetic");
    let t0 = exp["t0_s"].as_f64().unwrap() + exp["first_time_offset_s"].as_f64().unwrap();
    assert!(
        (rec.t[0] - t0).abs() < 1e-6,
        "first sample at {} s, expected {t0}",
        rec.t[0]
    );
    let dt = 1.0 / RECORDING_RATE_HZ;
    assert!(rec.t.windows(2).all(|w| ((w[1] - w[0]) - dt).abs() < 1e-6));
    // The three dropped IMU rows are a bridged gap, reported.
    let gaps: Vec<_> = rec
        .provenance
        .repairs
        .iter()
        .filter(|r| r.kind == RepairKind::TimestampGap)
        .collect();
    assert_eq!(gaps.len(), 1);
    assert_eq!(
        gaps[0].samples,
        exp["imu_gap_rows"].as_u64().unwrap() as usize
    );
    // Loading the mav0 folder is the same.
    assert_eq!(load(&sequence().join("mav0")).unwrap().len(), rec.len());
}

#[test]
fn ground_truth_and_world_frame_imu_match_the_truth() {
    let exp = expected();
    let rec = load(&sequence()).unwrap();
    let gt = rec.ground_truth.as_ref().unwrap();
    let n = rec.len();
    let checks = exp["check_samples"].as_array().unwrap();
    let t0 = exp["t0_s"].as_f64().unwrap();
    let gap_time = exp["imu_gap_time_s"].as_f64().unwrap();
    let mut f_err2 = 0.0;
    let mut f_count = 0;
    for (j, k) in checks.iter().enumerate() {
        let k = k.as_u64().unwrap() as usize;
        let dp = (gt.position[k] - vec3(&exp["check_position"][j])).norm();
        let dq = gt.orientation[k].angle_to(&quat_wxyz(&exp["check_orientation_wxyz"][j]));
        assert!(dp < 1e-4, "sample {k}: position off by {dp} m");
        assert!(dq < 1e-4, "sample {k}: orientation off by {dq} rad");
        if k > 0 && k + 1 < n {
            let dw =
                (gt.angular_velocity[k] - vec3(&exp["check_world_angular_velocity"][j])).norm();
            assert!(dw < 0.01, "sample {k}: angular velocity off by {dw} rad/s");
        }
        // Interpolating across the 3 dropped rows cannot restore the vibration they held.
        if (rec.t[k] - t0 - gap_time).abs() > GAP_MARGIN_S {
            f_err2 += (rec.specific_force_world[k] - vec3(&exp["check_world_specific_force"][j]))
                .norm_squared();
            f_count += 1;
        }
    }
    // The 80 Hz, 2 m/s² vibration is above the new Nyquist frequency: the anti-alias filter must
    // remove it (plain [::2] decimation would fold it to 20 Hz at full amplitude).
    let f_rms = (f_err2 / f_count as f64).sqrt();
    assert!(
        f_count > 40 && f_rms < 0.01,
        "world specific force off by {f_rms} m/s² rms"
    );
    let f = rec.mean_world_specific_force();
    let want = vec3(&exp["mean_world_specific_force"]);
    assert!((f - want).norm() < 0.01, "{f} vs {want}");
    // World-frame labels agree with the rotated gyro.
    let mut res: Vec<f64> = gt
        .angular_velocity
        .iter()
        .zip(&rec.angular_rate_world)
        .map(|(a, b)| (a - b).norm())
        .collect();
    res.sort_by(f64::total_cmp);
    assert!(
        res[res.len() / 2] < 0.01,
        "median ω residual {}",
        res[res.len() / 2]
    );
}

/// A copy of the fixture sequence with `edit` applied to the lines of one of its files.
fn broken_copy(file: &str, edit: impl FnOnce(&mut Vec<String>)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("MH_99_broken");
    let mut edit = Some(edit);
    for name in [IMU, GT] {
        let text = fs::read_to_string(sequence().join(name)).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        if name == file {
            if let Some(f) = edit.take() {
                f(&mut lines);
            }
        }
        let out = seq.join(name);
        fs::create_dir_all(out.parent().unwrap()).unwrap();
        fs::write(out, lines.join("\n") + "\n").unwrap();
    }
    (dir, seq)
}

fn err_text(dir: &Path) -> String {
    match load(dir) {
        Ok(_) => panic!("{} loaded, an error was expected", dir.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unsorted_and_duplicate_timestamps_name_the_line() {
    let (_d, seq) = broken_copy(IMU, |l| l.swap(100, 101));
    let e = err_text(&seq);
    assert!(
        e.contains("imu0/data.csv:102:") && e.contains("unsorted"),
        "{e}"
    );
    let (_d, seq) = broken_copy(GT, |l| {
        let dup = l[50].clone();
        l[51] = dup;
    });
    let e = err_text(&seq);
    assert!(e.contains("data.csv:52:") && e.contains("duplicate"), "{e}");
}

#[test]
fn gaps_are_bridged_or_rejected() {
    // 0.5 s of IMU missing: too long to bridge.
    let (_d, seq) = broken_copy(IMU, |l| {
        l.drain(1000..1100);
    });
    let e = err_text(&seq);
    assert!(
        e.contains("imu0/data.csv:1001:") && e.contains("gap"),
        "{e}"
    );
    // 0.25 s of ground truth missing: bridged and reported.
    let (_d, seq) = broken_copy(GT, |l| {
        l.drain(1000..1050);
    });
    let rec = load(&seq).unwrap();
    let gap = rec
        .provenance
        .repairs
        .iter()
        .find(|r| r.kind == RepairKind::TimestampGap && r.file.ends_with(GT))
        .unwrap();
    assert_eq!(gap.samples, 50);
}

#[test]
fn nan_rows_are_dropped_and_reported() {
    let (_d, seq) = broken_copy(IMU, |l| {
        for line in &mut l[500..504] {
            let mut f: Vec<String> = line.split(',').map(str::to_owned).collect();
            f[4] = "nan".into();
            *line = f.join(",");
        }
    });
    let rec = load(&seq).unwrap();
    let missing = rec
        .provenance
        .repairs
        .iter()
        .find(|r| r.kind == RepairKind::MissingValues)
        .unwrap();
    assert_eq!((missing.samples, missing.longest_run), (4, 4));
    assert!(rec
        .specific_force_world
        .iter()
        .all(|v| v.iter().all(|c| c.is_finite())));
}

#[test]
fn bad_files_are_errors_not_panics() {
    // Missing columns.
    let (_d, seq) = broken_copy(GT, |l| {
        l[10] = l[10].split(',').take(8).collect::<Vec<_>>().join(",")
    });
    let e = err_text(&seq);
    assert!(
        e.contains("data.csv:11:") && e.contains("expected 17"),
        "{e}"
    );
    // Truncated file.
    let (_d, seq) = broken_copy(IMU, |l| {
        let last = l.len() - 1;
        l[last].truncate(30);
    });
    assert!(err_text(&seq).contains("truncated"));
    // A zero quaternion.
    let (_d, seq) = broken_copy(GT, |l| {
        let mut f: Vec<String> = l[20].split(',').map(str::to_owned).collect();
        for c in &mut f[4..8] {
            *c = "0".into();
        }
        l[20] = f.join(",");
    });
    let e = err_text(&seq);
    assert!(
        e.contains("data.csv:21:") && e.contains("quaternion"),
        "{e}"
    );
    // Ground truth that does not overlap the IMU.
    let (_d, seq) = broken_copy(GT, |l| l.truncate(100));
    assert!(err_text(&seq).contains("overlap"));
    let (_d, seq) = broken_copy(GT, |l| {
        for line in l.iter_mut().skip(1) {
            let (ts, rest) = line.split_once(',').unwrap();
            let ts: u64 = ts.parse().unwrap();
            *line = format!("{},{rest}", ts + 100_000_000_000);
        }
    });
    assert!(err_text(&seq).contains("overlap"));
    // A header only.
    let (_d, seq) = broken_copy(IMU, |l| l.truncate(1));
    assert!(err_text(&seq).contains("no data rows"));
    // Not a EuRoC folder.
    let d = tempfile::tempdir().unwrap();
    assert!(err_text(d.path()).contains("not a EuRoC sequence"));
}
