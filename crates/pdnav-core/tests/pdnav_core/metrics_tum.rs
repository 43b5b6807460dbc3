//! TUM reading and writing, and CSV export: round trips and one error per kind of bad input.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::io::csv_export::{write_metrics_csv, write_trajectory_csv, MetricsRow};
use pdnav_core::io::tum::{read_tum, write_tum};
use pdnav_core::metrics::{evaluate, MetricsConfig, RpeDelta};
use pdnav_core::trajectory::Trajectory;
use pdnav_core::Error;

fn sample() -> Trajectory {
    let t = vec![
        1403715524.907143,
        1403715524.957143,
        1403715525.1,
        1403715525.25,
    ];
    let p = vec![
        Vector3::new(0.515356, 1.996773, 0.971104),
        Vector3::new(1e-7, -2.5, 3.0),
        Vector3::new(0.1 + 0.2, 1.0 / 3.0, -0.0),
        Vector3::new(12345.678, 0.0, 1e-300),
    ];
    let q = p
        .iter()
        .enumerate()
        .map(|(i, _)| UnitQuaternion::from_euler_angles(0.1 * i as f64, -0.3, 2.0 + i as f64))
        .collect();
    Trajectory::new(t, p, Some(q)).unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn write_then_read_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let tr = sample();
    let path = dir.path().join("a.tum");
    write_tum(&path, &tr).unwrap();
    let back = read_tum(&path).unwrap();
    assert_eq!(back.t, tr.t);
    assert_eq!(back.p, tr.p);
    for (a, b) in back.q.unwrap().iter().zip(tr.q.as_ref().unwrap()) {
        assert!(a.angle_to(b) < 1e-15);
    }
    // Position-only trajectories are written and read with four columns.
    let pos = Trajectory { q: None, ..tr };
    write_tum(&path, &pos).unwrap();
    assert_eq!(read_tum(&path).unwrap(), pos);
}

#[test]
fn comments_blank_lines_and_spacing_are_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let text = "# timestamp tx ty tz qx qy qz qw\n\n  1.0 0 0 0 0 0 0 1\n# a comment\n2.0\t1 2 3  0 0 0.7071067811865476 0.7071067811865476  \n\n";
    let tr = read_tum(write(dir.path(), "c.tum", text)).unwrap();
    assert_eq!(tr.t, vec![1.0, 2.0]);
    assert_eq!(tr.p[1], Vector3::new(1.0, 2.0, 3.0));
    let yaw = tr.q.unwrap()[1].euler_angles().2;
    assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
}

/// `text` must fail with a parse error on `line` whose message contains `needle`.
fn parse_error(text: &str, line: usize, needle: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "bad.tum", text);
    match read_tum(&path) {
        Err(e @ Error::Parse { .. }) => {
            let shown = e.to_string();
            let Error::Parse {
                path: p,
                line: l,
                msg,
            } = e
            else {
                unreachable!()
            };
            assert_eq!(p, path);
            assert_eq!(l, line, "{msg}");
            assert!(msg.contains(needle), "'{msg}' lacks '{needle}'");
            assert!(
                shown.starts_with(&format!("{}:{line}:", path.display())),
                "{shown}"
            );
        }
        other => panic!("expected a parse error for {text:?}, got {other:?}"),
    }
}

#[test]
fn malformed_lines_name_file_and_line() {
    let ok = "0.0 0 0 0 0 0 0 1\n";
    parse_error(&format!("{ok}1.0 0 0 0 0 0 1\n"), 2, "found 7");
    parse_error("# c\n1.0 0 0\n", 2, "expected 8 columns");
    parse_error(&format!("{ok}1.0 0 0 0\n"), 2, "like line 1");
    parse_error(
        &format!("{ok}1.0 0 abc 0 0 0 0 1\n"),
        2,
        "column 3 (y): 'abc' is not a number",
    );
    parse_error(
        &format!("{ok}\n1.0 0 0 0 0 0 0 NaN\n"),
        3,
        "column 8 (qw): 'NaN' is not finite",
    );
    parse_error(&format!("{ok}1.0 inf 0 0 0 0 0 1\n"), 2, "not finite");
    parse_error(
        &format!("{ok}0.0 1 0 0 0 0 0 1\n"),
        2,
        "duplicate timestamp",
    );
    parse_error(
        &format!("{ok}2.0 0 0 0 0 0 0 1\n1.5 0 0 0 0 0 0 1\n"),
        3,
        "earlier than the previous",
    );
    parse_error(&format!("{ok}1.0 0 0 0 0 0 0 0\n"), 2, "orientation");
}

#[test]
fn empty_or_missing_files_are_whole_file_errors() {
    let dir = tempfile::tempdir().unwrap();
    for text in ["", "\n\n", "# only a comment\n"] {
        let path = write(dir.path(), "empty.tum", text);
        match read_tum(&path) {
            Err(Error::File { path: p, msg }) => {
                assert_eq!(p, path);
                assert!(msg.contains("no poses"), "{msg}");
            }
            other => panic!("expected a file error, got {other:?}"),
        }
    }
    let missing = dir.path().join("missing.tum");
    assert!(matches!(read_tum(&missing), Err(Error::Io { path, .. }) if path == missing));
}

#[test]
fn csv_exports() {
    let dir = tempfile::tempdir().unwrap();
    let tr = sample();
    let path = dir.path().join("traj.csv");
    write_trajectory_csv(&path, &tr).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,x,y,z,qx,qy,qz,qw");
    assert_eq!(lines.len(), 5);
    let first: Vec<f64> = lines[1].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(first[0], tr.t[0]);
    assert_eq!(first[1], tr.p[0].x);

    let cfg = MetricsConfig {
        rpe_deltas: vec![RpeDelta::Frames(1), RpeDelta::Frames(2)],
        ..MetricsConfig::default()
    };
    let m = evaluate(&tr, &tr, &cfg).unwrap();
    let path = dir.path().join("metrics.csv");
    let row = MetricsRow {
        sequence: "seq A",
        config: &cfg,
        metrics: &m,
    };
    write_metrics_csv(&path, &[row, row]).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header = rd.headers().unwrap().clone();
    assert_eq!(&header[0], "sequence");
    assert!(header.iter().any(|h| h == "rpe_m[2 frames]"));
    assert!(header.iter().any(|h| h == "ate_rad"));
    let rec = rd.records().next().unwrap().unwrap();
    assert_eq!(&rec[1], "euclidean");
    assert_eq!(&rec[2], "none");
    assert_eq!(rec[6].parse::<f64>().unwrap(), 0.0);
}
