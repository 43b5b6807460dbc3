//! The TUM-VI loader on synthetic sequences written here, in temporary folders, from the closed-form
//! walk of `synthetic_walk` (IMU at 200 Hz with clock jitter and an 80 Hz vibration the
//! decimation must remove, motion capture at 120 Hz on the same clock), and on broken copies:
//! interpolated gaps and IMU-bridged dropouts and their reports, the device source, and bad input.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use pdnav_core::trajectory::yaw;
use pdnav_data::loaders::{detect, load, tumvi, Format, LoadOptions};
use pdnav_data::{CalibrationMethod, OrientationSource, Recording, RepairKind, RECORDING_RATE_HZ};

use crate::synthetic_walk::*;

/// The first IMU timestamp (ns), as large as the real files'.
const T0_NS: u64 = 1_520_530_308_181_901_469;
/// The motion capture starts this much after the IMU (ns).
const MOCAP_OFFSET_NS: u64 = 8_000_000;
const DURATION_S: f64 = 20.0;
const MOCAP_HZ: f64 = 120.0;
const VIBRATION_HZ: f64 = 80.0;
const VIBRATION_M_S2: f64 = 2.0;
const SEQ: &str = "dataset-room9_512";
const IMU: &str = "mav0/imu0/data.csv";
const MOCAP: &str = "mav0/mocap0/data.csv";

fn t0() -> f64 {
    T0_NS as f64 * 1e-9
}

/// The two files' lines (header first) for a gyro bias `bias` (rad/s).
fn lines(bias: Vector3<f64>) -> (Vec<String>, Vec<String>) {
    let mut imu = vec![
        "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],\
         a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]"
            .to_owned(),
    ];
    let rows = (DURATION_S * 200.0) as u64;
    for k in 0..=rows {
        // A few microseconds of clock jitter, as a real IMU's.
        let ns = T0_NS + k * 5_000_000 + (k * 7 % 5) * 3_000;
        let tau = (ns - T0_NS) as f64 * 1e-9;
        let s = state(tau);
        let w = s.w_body() + bias;
        let f = s.specific_force_body()
            + Vector3::x()
                * VIBRATION_M_S2
                * (2.0 * std::f64::consts::PI * VIBRATION_HZ * tau).sin();
        imu.push(format!(
            "{ns},{:.10},{:.10},{:.10},{:.10},{:.10},{:.10}",
            w.x, w.y, w.z, f.x, f.y, f.z
        ));
    }
    let mut mocap = vec![
        "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], \
              q_RS_y [], q_RS_z []"
            .to_owned(),
    ];
    let rows = ((DURATION_S - 0.05) * MOCAP_HZ) as u64;
    for k in 0..=rows {
        let ns = T0_NS + MOCAP_OFFSET_NS + (k as f64 * 1e9 / MOCAP_HZ).round() as u64;
        let s = state((ns - T0_NS) as f64 * 1e-9);
        let q = s.q.quaternion();
        let mut line = format!("{ns}");
        for v in [s.p.x, s.p.y, 1.2 + s.p.z, q.w, q.i, q.j, q.k] {
            write!(line, ",{v:.10}").unwrap();
        }
        mocap.push(line);
    }
    (imu, mocap)
}

/// A sequence folder in a temporary folder, its files edited first.
fn sequence_with(
    bias: Vector3<f64>,
    edit_imu: impl FnOnce(&mut Vec<String>),
    edit_mocap: impl FnOnce(&mut Vec<String>),
) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join(SEQ);
    let (mut imu, mut mocap) = lines(bias);
    edit_imu(&mut imu);
    edit_mocap(&mut mocap);
    for (name, lines) in [(IMU, imu), (MOCAP, mocap)] {
        let path = seq.join(name);
        fs::create_dir_all(path.parent().unwrap()).unwrap();
        fs::write(path, lines.join("\n") + "\n").unwrap();
    }
    (dir, seq)
}

fn sequence() -> (tempfile::TempDir, PathBuf) {
    sequence_with(Vector3::zeros(), |_| {}, |_| {})
}

fn with_mocap(edit: impl FnOnce(&mut Vec<String>)) -> (tempfile::TempDir, PathBuf) {
    sequence_with(Vector3::zeros(), |_| {}, edit)
}

fn with_imu(edit: impl FnOnce(&mut Vec<String>)) -> (tempfile::TempDir, PathBuf) {
    sequence_with(Vector3::zeros(), edit, |_| {})
}

fn load_tumvi(seq: &Path) -> pdnav_data::Result<Recording> {
    tumvi::load(seq, &LoadOptions::default())
}

fn err_text(seq: &Path) -> String {
    match load_tumvi(seq) {
        Ok(_) => panic!("{} loaded, an error was expected", seq.display()),
        Err(e) => e.to_string(),
    }
}

/// Removes the motion-capture rows whose time after the IMU's start lies in `[from, to)` (s);
/// returns how many.
fn cut(lines: &mut Vec<String>, from: f64, to: f64) -> usize {
    let before = lines.len();
    lines.retain(|l| {
        let Some(Ok(ns)) = l.split(',').next().map(str::parse::<u64>) else {
            return true;
        };
        let tau = (ns - T0_NS) as f64 * 1e-9;
        !(from..to).contains(&tau)
    });
    before - lines.len()
}

/// Replaces field `column` of data line `row` (0 = the first data line) by `value`.
fn set_field(lines: &mut [String], row: usize, column: usize, value: &str) {
    let line = &mut lines[row + 1];
    let mut fields: Vec<String> = line.split(',').map(str::to_owned).collect();
    fields[column] = value.to_owned();
    *line = fields.join(",");
}

fn repairs(rec: &Recording, kind: RepairKind) -> Vec<&pdnav_data::Repair> {
    rec.provenance
        .repairs
        .iter()
        .filter(|r| r.kind == kind)
        .collect()
}

#[test]
fn detected_and_loaded_at_100_hz_on_the_motion_capture_span() {
    let (_d, seq) = sequence();
    assert_eq!(detect(&seq).unwrap(), Format::Tumvi);
    assert_eq!(detect(&seq.join("mav0")).unwrap(), Format::Tumvi);
    let rec = load(&seq, None, &LoadOptions::default()).unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::GroundTruth);
    assert_eq!(rec.provenance.native_rate_hz, 200.0);
    assert_eq!(
        rec.provenance.calibration.method,
        CalibrationMethod::Dataset
    );
    assert!(
        rec.provenance.repairs.is_empty(),
        "{:?}",
        rec.provenance.repairs
    );
    // The 100 Hz grid runs from the IMU's first sample: the first point inside the motion
    // capture (which starts 8 ms later) is at 10 ms; the last is within its last row.
    let dt = 1.0 / RECORDING_RATE_HZ;
    assert!(
        (rec.t[0] - t0() - 0.010).abs() < 1e-6,
        "{}",
        rec.t[0] - t0()
    );
    assert!(rec.t.windows(2).all(|w| ((w[1] - w[0]) - dt).abs() < 1e-6));
    let mocap_end = 0.008 + ((DURATION_S - 0.05) * MOCAP_HZ).floor() / MOCAP_HZ;
    let end = rec.t[rec.len() - 1] - t0();
    assert!(end <= mocap_end + 1e-6 && end > mocap_end - dt, "{end}");
    let m = &rec.metadata;
    assert_eq!(
        (m.dataset.as_str(), m.sequence.as_str()),
        ("TUM-VI", "room9")
    );
    assert_eq!(m.environment.as_deref(), Some("motion-capture room"));
    assert_eq!(m.placement.as_deref(), Some("handheld"));
    assert_eq!(m.device.as_deref(), Some(tumvi::DEVICE));
    assert_eq!(m.person, None);
    // The mav0 folder loads the same recording.
    assert_eq!(load_tumvi(&seq.join("mav0")).unwrap().len(), rec.len());
}

#[test]
fn ground_truth_labels_and_world_imu_match_the_closed_form() {
    let (_d, seq) = sequence();
    let rec = load_tumvi(&seq).unwrap();
    let gt = rec.ground_truth.as_ref().unwrap();
    let p_err = worst(&rec, |k| {
        let s = state(rec.t[k] - t0());
        (gt.position[k] - (s.p + Vector3::z() * 1.2)).norm()
    });
    assert!(p_err < 1e-4, "position {p_err} m off");
    let q_err = orientation_error(&rec, &gt.orientation, t0());
    assert!(q_err < 1e-3, "orientation {q_err} rad off");
    // The 80 Hz vibration is above the new Nyquist frequency: the anti-alias filter removes it
    // (keeping every second sample would fold it to 20 Hz at full amplitude).
    let g = gravity_error(&rec, t0());
    assert!(g < 0.03, "world specific force {g} m/s² off");
    check_labels(&rec, t0());
}

#[test]
fn short_gaps_are_interpolated_and_reported() {
    let mut removed = 0;
    let (_d, seq) = with_mocap(|l| removed = cut(l, 5.0, 5.03));
    let rec = load_tumvi(&seq).unwrap();
    assert_eq!(removed, 3);
    let gaps = repairs(&rec, RepairKind::TimestampGap);
    assert_eq!(gaps.len(), 1);
    assert_eq!((gaps[0].samples, gaps[0].longest_run), (removed, removed));
    assert!(gaps[0].file.ends_with(MOCAP));
    assert!(repairs(&rec, RepairKind::GroundTruthDropout).is_empty());
}

#[test]
fn a_long_dropout_is_bridged_with_the_imu_and_reported() {
    // 2 s without motion capture while the rig turns and swings; the gyro has a bias.
    let bias = Vector3::new(0.01, -0.006, 0.008);
    let (from, to) = (8.0, 10.0);
    let mut removed = 0;
    let (_d, seq) = sequence_with(bias, |_| {}, |l| removed = cut(l, from, to));
    let rec = load_tumvi(&seq).unwrap();
    let drop = repairs(&rec, RepairKind::GroundTruthDropout);
    assert_eq!(drop.len(), 1, "{:?}", rec.provenance.repairs);
    assert_eq!((drop[0].samples, drop[0].longest_run), (removed, removed));
    assert!(drop[0].file.ends_with(MOCAP));
    assert!(repairs(&rec, RepairKind::TimestampGap).is_empty());
    let json = serde_json::to_value(rec.summary()).unwrap();
    assert_eq!(json["repairs"][0]["kind"], "ground-truth-dropout");

    let gt = rec.ground_truth.as_ref().unwrap();
    let inside: Vec<usize> = (0..rec.len())
        .filter(|&k| (from..to).contains(&(rec.t[k] - t0())))
        .collect();
    assert!(inside.len() >= 195, "{}", inside.len());
    let (mut p_err, mut q_err, mut v_err) = (0.0_f64, 0.0_f64, 0.0_f64);
    for &k in &inside {
        let s = state(rec.t[k] - t0());
        p_err = p_err.max((gt.position[k] - (s.p + Vector3::z() * 1.2)).norm());
        q_err = q_err.max(gt.orientation[k].angle_to(&s.q));
        v_err = v_err.max((gt.velocity[k] - s.v).norm());
    }
    assert!(p_err < 0.01, "bridged positions {p_err} m off");
    assert!(q_err < 0.01, "bridged orientations {q_err} rad off");
    assert!(
        v_err < 0.05,
        "velocity labels in the dropout {v_err} m/s off"
    );
    // What plain interpolation would have given: the chord of the 2 s arc, and slerp through the
    // swing, both far off.
    let (a, b) = (state(from - 1.0 / MOCAP_HZ), state(to));
    let mid = state(0.5 * (from + to));
    let chord = (0.5 * (a.p + b.p) - mid.p).norm();
    let slerp = a.q.slerp(&b.q, 0.5).angle_to(&mid.q);
    assert!(chord > 0.2 && slerp > 0.1, "{chord} m, {slerp} rad");
    // The world frame stays right through the dropout.
    let f_err = inside
        .iter()
        .map(|&k| {
            let s = state(rec.t[k] - t0());
            (rec.specific_force_world[k] - s.a - Vector3::z() * G).norm()
        })
        .fold(0.0, f64::max);
    assert!(
        f_err < 0.15,
        "world specific force {f_err} m/s² off in the dropout"
    );
}

#[test]
fn too_long_or_too_many_dropouts_are_errors() {
    // One dropout of 5 s.
    let (_d, seq) = with_mocap(|l| {
        cut(l, 6.0, 11.0);
    });
    let e = err_text(&seq);
    assert!(
        e.contains("mocap0/data.csv:") && e.contains("dropout of 5.0"),
        "{e}"
    );
    // A gap longer than the whole recording: the motion capture has a second at each end only
    // (and the IMU stops before its last rows).
    let (_d, seq) = with_mocap(|l| {
        cut(l, 1.0, 19.0);
    });
    let e = err_text(&seq);
    assert!(e.contains("dropout of 18.0"), "{e}");
    // Three dropouts of 3 s in 20 s: 45 % of the recording.
    let (_d, seq) = with_mocap(|l| {
        for from in [2.0, 7.0, 12.0] {
            cut(l, from, from + 3.0);
        }
    });
    let e = err_text(&seq);
    assert!(
        e.contains("3 dropouts") && e.contains("at most 25 %"),
        "{e}"
    );
    // Only two rows, 19 s apart: nothing to interpolate.
    let (_d, seq) = with_mocap(|l| {
        let last = l.pop().unwrap();
        l.truncate(2);
        l.push(last);
    });
    assert!(err_text(&seq).contains("every interval is a dropout"));
}

#[test]
fn a_dropout_at_either_end_shortens_the_span() {
    // One row, then 2 s without motion capture: the recording starts after the dropout.
    let (_d, seq) = with_mocap(|l| {
        cut(l, 0.01, 2.0);
    });
    let rec = load_tumvi(&seq).unwrap();
    assert!((rec.t[0] - t0() - 2.0).abs() < 0.011, "{}", rec.t[0] - t0());
    assert!(repairs(&rec, RepairKind::GroundTruthDropout).is_empty());
    // Two rows 1.5 ms apart, then the dropout: the first 100 Hz sample (10 ms) would lie inside
    // it; the recording starts after it all the same.
    let (_d, seq) = with_mocap(|l| {
        cut(l, 0.01, 2.0);
        let (ns, rest) = l[1].split_once(',').unwrap();
        let ns: u64 = ns.parse::<u64>().unwrap() + 1_500_000;
        let second = format!("{ns},{rest}");
        l.insert(2, second);
    });
    let rec = load_tumvi(&seq).unwrap();
    assert!((rec.t[0] - t0() - 2.01).abs() < 1e-6, "{}", rec.t[0] - t0());
    assert!(repairs(&rec, RepairKind::GroundTruthDropout).is_empty());
}

#[test]
fn the_device_source_is_the_attitude_filter_heading_aligned() {
    let (_d, seq) = sequence();
    let options = LoadOptions {
        orientation: Some(OrientationSource::Device),
    };
    let rec = load(&seq, Some(Format::Tumvi), &options).unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::Device);
    let gt = rec.ground_truth.as_ref().unwrap();
    // Aligned in heading at the first sample.
    let offset = rec.orientation[0] * gt.orientation[0].inverse();
    assert!(yaw(&offset).abs() < 0.01, "{}", yaw(&offset));
    // Gravity-aligned throughout, within the filter's known limit: this walk turns all the time,
    // so the filter trusts the gyro, and its start took the 0.72 m/s² centripetal acceleration of
    // the circle for tilt (a_h / g = 0.073 rad; docs/DATA.md, the attitude filter).
    let a_h = 2.0 * 0.6 * 0.6;
    let tilt = (0..rec.len())
        .map(|k| {
            let d = rec.orientation[k] * gt.orientation[k].inverse();
            (d * Vector3::z()).angle(&Vector3::z())
        })
        .fold(0.0, f64::max);
    assert!(tilt > 0.0 && tilt < a_h / G + 0.02, "tilt {tilt} rad");
    let f = rec.mean_world_specific_force();
    assert!((f.z - G).abs() < 0.1, "mean world specific force {f}");
    assert!(f.xy().norm() < a_h + 0.1, "mean world specific force {f}");
}

#[test]
fn missing_values_are_dropped_and_reported() {
    let (_d, seq) = with_mocap(|l| {
        for row in 300..304 {
            set_field(l, row, 2, "nan");
        }
        set_field(l, 900, 5, "");
    });
    let rec = load_tumvi(&seq).unwrap();
    let missing = repairs(&rec, RepairKind::MissingValues);
    assert_eq!(missing.len(), 1);
    assert_eq!((missing[0].samples, missing[0].longest_run), (5, 4));
    // The dropped rows are a short gap, bridged by the interpolation.
    assert_eq!(repairs(&rec, RepairKind::TimestampGap).len(), 1);
    // A missing timestamp is an error naming its line.
    let (_d, seq) = with_imu(|l| set_field(l, 40, 0, "nan"));
    let e = err_text(&seq);
    assert!(
        e.contains("imu0/data.csv:42:") && e.contains("missing timestamp"),
        "{e}"
    );
}

#[test]
fn malformed_input_is_an_error_naming_file_and_line() {
    // A truncated last line.
    let (_d, seq) = with_imu(|l| {
        let last = l.len() - 1;
        l[last].truncate(40);
    });
    let e = err_text(&seq);
    assert!(
        e.contains("imu0/data.csv:") && e.contains("truncated"),
        "{e}"
    );
    // A value that is not a number.
    let (_d, seq) = with_mocap(|l| set_field(l, 10, 3, "1.2.3"));
    let e = err_text(&seq);
    assert!(
        e.contains("mocap0/data.csv:12:") && e.contains("column 4"),
        "{e}"
    );
    // Too many columns.
    let (_d, seq) = with_mocap(|l| l[20].push_str(",0.0"));
    let e = err_text(&seq);
    assert!(
        e.contains("mocap0/data.csv:21:") && e.contains("expected 8"),
        "{e}"
    );
    // Infinity.
    let (_d, seq) = with_imu(|l| set_field(l, 7, 4, "inf"));
    let e = err_text(&seq);
    assert!(
        e.contains("imu0/data.csv:9:") && e.contains("not finite"),
        "{e}"
    );
    // A zero quaternion.
    let (_d, seq) = with_mocap(|l| {
        for c in 4..8 {
            set_field(l, 30, c, "0");
        }
    });
    let e = err_text(&seq);
    assert!(
        e.contains("mocap0/data.csv:32:") && e.contains("quaternion"),
        "{e}"
    );
    // A header only.
    let (_d, seq) = with_mocap(|l| l.truncate(1));
    assert!(err_text(&seq).contains("no data rows"));
}

#[test]
fn unsorted_or_duplicate_timestamps_name_the_line() {
    let (_d, seq) = with_imu(|l| l.swap(100, 101));
    let e = err_text(&seq);
    assert!(
        e.contains("imu0/data.csv:102:") && e.contains("unsorted"),
        "{e}"
    );
    let (_d, seq) = with_mocap(|l| {
        let dup = l[50].clone();
        l[51] = dup;
    });
    let e = err_text(&seq);
    assert!(
        e.contains("mocap0/data.csv:52:") && e.contains("duplicate"),
        "{e}"
    );
}

#[test]
fn no_overlap_or_missing_files_are_errors() {
    // Motion capture 100 s after the IMU.
    let (_d, seq) = with_mocap(|l| {
        for line in l.iter_mut().skip(1) {
            let (ns, rest) = line.split_once(',').unwrap();
            let ns: u64 = ns.parse().unwrap();
            *line = format!("{},{rest}", ns + 100_000_000_000);
        }
    });
    let e = err_text(&seq);
    assert!(
        e.contains("mocap0/data.csv") && e.contains("overlap"),
        "{e}"
    );
    // No motion capture: not a TUM-VI sequence (and not detected as one).
    let (_d, seq) = sequence();
    fs::remove_file(seq.join(MOCAP)).unwrap();
    assert!(err_text(&seq).contains("not a TUM-VI sequence"));
    assert!(detect(&seq).is_err());
    // No IMU.
    let (_d, seq) = sequence();
    fs::remove_file(seq.join(IMU)).unwrap();
    assert!(err_text(&seq).contains("not a TUM-VI sequence"));
}
