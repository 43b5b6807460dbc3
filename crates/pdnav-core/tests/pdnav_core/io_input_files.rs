//! Input files a user cannot see the fault of (issue 15): an invisible byte-order mark, text that
//! is not UTF-8, a path that is a pipe or a device, coordinates so large that the metrics would
//! overflow, a quaternion whose norm overflows. Each is read correctly or refused by name.

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use nalgebra::Vector3;
use pdnav_core::io::tum::read_tum;
use pdnav_core::metrics::{evaluate, MetricsConfig};
use pdnav_core::trajectory::Trajectory;
use pdnav_core::Error;

const POSES: &str = "0.0 0 0 0 0 0 0 1\n0.1 1 0 0 0 0 0 1\n0.2 2 0 0 0 0 0 1\n";

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

fn tum_error(path: &Path) -> String {
    read_tum(path).map(|_| ()).unwrap_err().to_string()
}

#[test]
fn a_byte_order_mark_is_dropped() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "bom.tum", format!("\u{feff}{POSES}").as_bytes());
    let tr = read_tum(&path).unwrap();
    assert_eq!(tr.t, vec![0.0, 0.1, 0.2]);
    // Further in, an invisible character (a zero-width space) is shown escaped.
    let path = write(
        dir.path(),
        "zwsp.tum",
        format!("{POSES}0.3 3\u{200b} 0 0 0 0 0 1\n").as_bytes(),
    );
    let e = tum_error(&path);
    assert!(
        e.contains("zwsp.tum:4:") && e.contains("\\u{200b}") && e.contains("beyond plain ASCII"),
        "{e}"
    );
}

#[test]
fn text_that_is_not_utf8_is_named_by_line() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = POSES.as_bytes().to_vec();
    bytes.extend_from_slice(b"# caf\xe9\n");
    let path = write(dir.path(), "latin1.tum", &bytes);
    match read_tum(&path) {
        Err(e @ Error::Parse { line: 4, .. }) => {
            let e = e.to_string();
            assert!(
                e.contains("latin1.tum:4:") && e.contains("not UTF-8") && e.contains("0xe9"),
                "{e}"
            );
        }
        other => panic!("expected a parse error on line 4, got {other:?}"),
    }
}

/// `read_tum(path)`'s error, failing the test if it takes longer than 20 s (reading a FIFO
/// would wait for a writer forever).
fn error_within_seconds(path: PathBuf) -> String {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(read_tum(&path).map(|_| ()).map_err(|e| e.to_string()));
    });
    match receive.recv_timeout(Duration::from_secs(20)) {
        Ok(result) => result.unwrap_err(),
        Err(_) => panic!("reading the path did not return: it waits on the FIFO"),
    }
}

#[cfg(unix)]
#[test]
fn pipes_devices_and_folders_are_no_trajectory_files() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.tum");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let e = error_within_seconds(fifo);
        assert!(
            e.contains("pipe.tum") && e.contains("named pipe (FIFO)"),
            "{e}"
        );
        assert!(!e.contains("Not a directory"), "{e}");
    } else {
        eprintln!("SKIPPED the FIFO case: mkfifo is not available");
    }
    let e = error_within_seconds(PathBuf::from("/dev/null"));
    assert!(e.contains("/dev/null: is a device"), "{e}");
    let e = error_within_seconds(dir.path().to_path_buf());
    assert!(e.contains("is a folder, not a regular file"), "{e}");
}

#[test]
fn absurd_coordinates_are_refused_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "far.tum",
        format!("{POSES}0.3 1e300 0 0 0 0 0 1\n").as_bytes(),
    );
    let e = tum_error(&path);
    assert!(
        e.contains("far.tum:4:") && e.contains("column 2 (x)") && e.contains("1e300"),
        "{e}"
    );
    // 1 000 km is an ordinary coordinate (UTM northings reach 10 000 km).
    let path = write(
        dir.path(),
        "utm.tum",
        b"0.0 500000 5000000 0\n0.1 500001 5000000 0\n",
    );
    assert_eq!(read_tum(&path).unwrap().p[1].y, 5e6);
}

#[test]
fn an_overflowing_quaternion_is_refused_not_zeroed() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "q.tum",
        format!("{POSES}0.3 3 0 0 0 0 0 1e200\n").as_bytes(),
    );
    let e = tum_error(&path);
    assert!(
        e.contains("q.tum:4:") && e.contains("orientation") && e.contains("norm 1.000000e200"),
        "{e}"
    );
    // Rounded to four digits, a unit quaternion is still read (and normalised).
    let path = write(
        dir.path(),
        "rounded.tum",
        b"0.0 0 0 0 0 0 0.7071 0.7071\n0.1 0 0 0 0 0 0.7071 0.7071\n",
    );
    let q = read_tum(&path).unwrap().q.unwrap()[0];
    assert!((q.into_inner().norm() - 1.0).abs() < 1e-15);
}

#[test]
fn metrics_that_overflow_are_errors_naming_the_metric() {
    let t = vec![0.0, 0.1, 0.2];
    let gt = Trajectory::new(
        t.clone(),
        vec![Vector3::zeros(), Vector3::x(), Vector3::x() * 2.0],
        None,
    )
    .unwrap();
    let est = Trajectory::new(
        t,
        vec![
            Vector3::zeros(),
            Vector3::new(1e300, 0.0, 0.0),
            Vector3::new(-1e300, 0.0, 0.0),
        ],
        None,
    )
    .unwrap();
    let e = evaluate(&gt, &est, &MetricsConfig::default())
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("position ATE is inf") && e.contains("1e300 m in the estimate"),
        "{e}"
    );
}
