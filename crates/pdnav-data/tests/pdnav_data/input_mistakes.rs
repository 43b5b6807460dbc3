//! Input mistakes that used to give silently wrong recordings or unreadable messages (issue 15):
//! a time column in another unit than its name says, quaternions whose norm is not 1 (or
//! overflows), an invisible byte-order mark, text that is not UTF-8, a path that is a pipe or a
//! device. Each is read correctly or refused with the file, the line and what to do.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use pdnav_data::loaders::{euroc, load, oxiod, Format, LoadOptions};
use pdnav_data::Recording;

use crate::fixture_layout;
use crate::synthetic_walk::{column, edit_csv, fixtures};

fn phone_copy(edit: impl FnMut(usize, &mut Vec<String>)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("my_walk.csv");
    fs::copy(fixtures().join("phone").join("walk_150hz.csv"), &path).unwrap();
    edit_csv(&path, edit);
    (dir, path)
}

fn load_phone(path: &Path) -> pdnav_data::Result<Recording> {
    load(path, Some(Format::Phone), &LoadOptions::default())
}

fn error(result: pdnav_data::Result<Recording>) -> String {
    match result {
        Ok(_) => panic!("loaded; an error was expected"),
        Err(e) => e.to_string(),
    }
}

/// The phone fixture with its time column renamed to `name` and its values multiplied by
/// `scale`.
fn phone_times(name: &str, scale: f64) -> (tempfile::TempDir, PathBuf) {
    let time = column(&fixtures().join("phone").join("walk_150hz.csv"), "time_s");
    phone_copy(|i, f| {
        f[time] = if i == 0 {
            name.to_owned()
        } else {
            (f[time].parse::<f64>().unwrap() * scale).to_string()
        };
    })
}

#[test]
fn a_time_column_in_another_unit_than_its_name_is_refused() {
    // Seconds under `time_ms`: 150 kHz, which resampling would thin to one sample in a thousand.
    let (_d, path) = phone_times("time_ms", 1.0);
    let e = error(load_phone(&path));
    assert!(
        e.contains("my_walk.csv")
            && e.contains("\"time_ms\" (milliseconds")
            && e.contains("150000 Hz")
            && e.contains("read as seconds, it would be 150 Hz")
            && e.contains("name the column time_s"),
        "{e}"
    );
    // Nanoseconds under `time_s`.
    let (_d, path) = phone_times("time_s", 1e9);
    let e = error(load_phone(&path));
    assert!(
        e.contains("read as nanoseconds, it would be 150 Hz") && e.contains("time_ns"),
        "{e}"
    );
    // Milliseconds under `time_ms` are what the name says.
    let (_d, path) = phone_times("time_ms", 1e3);
    let rec = load_phone(&path).unwrap();
    assert!((rec.provenance.native_rate_hz - 150.0).abs() < 0.01);
}

/// A copy of the synthetic EuRoC sequence with `edit` applied to the lines of `file` (its `#`
/// header is line 0).
fn euroc_copy(file: &str, edit: impl Fn(&mut Vec<String>)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("MH_99_mistakes");
    for name in [
        "mav0/imu0/data.csv",
        "mav0/state_groundtruth_estimate0/data.csv",
    ] {
        let text = fs::read_to_string(fixture_layout::euroc_sequence().join(name)).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        if name == file {
            edit(&mut lines);
        }
        let out = seq.join(name);
        fs::create_dir_all(out.parent().unwrap()).unwrap();
        fs::write(out, lines.join("\n") + "\n").unwrap();
    }
    (dir, seq)
}

#[test]
fn asl_timestamps_that_are_not_nanoseconds_are_refused() {
    let (_d, seq) = euroc_copy("mav0/imu0/data.csv", |lines| {
        for line in lines.iter_mut().skip(1) {
            let (ts, rest) = line.split_once(',').unwrap();
            *line = format!("{},{rest}", ts.parse::<u64>().unwrap() / 1000);
        }
    });
    let e = error(euroc::load(&seq, &LoadOptions::default()));
    assert!(
        e.contains("imu0/data.csv")
            && e.contains("nanoseconds in the ASL format")
            && e.contains("200000 Hz")
            && e.contains("read as microseconds, it would be 200 Hz"),
        "{e}"
    );
}

/// Sets fields `columns` of line `line` (0-based) to `values`.
fn set_fields(lines: &mut [String], line: usize, columns: std::ops::Range<usize>, values: &[&str]) {
    let mut f: Vec<String> = lines[line].split(',').map(str::to_owned).collect();
    for (c, v) in columns.zip(values) {
        f[c] = (*v).to_owned();
    }
    lines[line] = f.join(",");
}

#[test]
fn euroc_quaternions_far_from_unit_are_errors_naming_the_line() {
    let gt = "mav0/state_groundtruth_estimate0/data.csv";
    // (A component beyond ±1e20 is refused before, as a value no file holds: see
    // `huge_values_are_refused_at_their_file_line_and_column`.)
    for (values, norm) in [
        (["1e10", "0", "0", "0"], "norm 1.000000e10"),
        (["2", "0", "0", "0"], "norm 2.000000e0"),
    ] {
        let (_d, seq) = euroc_copy(gt, |l| set_fields(l, 20, 4..8, &values));
        let e = error(euroc::load(&seq, &LoadOptions::default()));
        assert!(
            e.contains("state_groundtruth_estimate0/data.csv:21:")
                && e.contains("quaternion w,x,y,z")
                && e.contains(norm),
            "{e}"
        );
    }
}

/// A copy of the synthetic OxIOD pair with `edit` applied to the lines of `file`; returns the
/// IMU file.
fn oxiod_copy(file: &str, edit: impl Fn(&mut Vec<String>)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let syn = dir.path().join("handheld/data9/syn");
    fs::create_dir_all(&syn).unwrap();
    let src = fixture_layout::oxiod_imu().parent().unwrap().to_path_buf();
    for name in ["imu1.csv", "vi1.csv"] {
        let text = fs::read_to_string(src.join(name)).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        if name == file {
            edit(&mut lines);
        }
        fs::write(syn.join(name), lines.join("\n") + "\n").unwrap();
    }
    (dir, syn.join("imu1.csv"))
}

fn load_oxiod(imu: &Path) -> pdnav_data::Result<Recording> {
    oxiod::load(imu, &LoadOptions::default())
}

#[test]
fn oxiod_quaternions_far_from_unit_are_errors_and_rounded_ones_are_read() {
    let (_d, imu) = oxiod_copy("vi1.csv", |l| {
        set_fields(l, 29, 5..9, &["1e10", "0", "0", "0"])
    });
    let e = error(load_oxiod(&imu));
    assert!(
        e.contains("vi1.csv:30:")
            && e.contains("rotation x,y,z,w")
            && e.contains("norm 1.000000e10")
            && e.contains("unscaled"),
        "{e}"
    );
    // Every quaternion 1 % too long: rounding, normalised without a word.
    let (_d, imu) = oxiod_copy("vi1.csv", |l| {
        for line in l.iter_mut() {
            let mut f: Vec<String> = line.split(',').map(str::to_owned).collect();
            for c in &mut f[5..9] {
                *c = (c.parse::<f64>().unwrap() * 1.01).to_string();
            }
            *line = f.join(",");
        }
    });
    load_oxiod(&imu).unwrap();
}

/// A value no sensor, clock or position gives (1e308, or anything beyond ±1e20) is refused at its
/// file, line and column: it used to overflow later and be reported as an internal series
/// ("ground_truth.velocity[31] is not finite", "the accelerometer averages inf"), under the IMU
/// file for a ground-truth value, or, in a gyroscope or RIDI column, to load as it was.
#[test]
fn huge_values_are_refused_at_their_file_line_and_column() {
    let phone = fixtures().join("phone").join("walk_150hz.csv");
    for name in ["acc_x", "gyro_z", "pos_y"] {
        let c = column(&phone, name);
        let (_d, path) = phone_copy(|i, f| {
            if i == 49 {
                f[c] = "1e308".into();
            }
        });
        let e = error(load_phone(&path));
        assert!(
            e.contains("my_walk.csv:50:")
                && e.contains(&format!("column \"{name}\""))
                && e.contains("1e308 is beyond ±1e20"),
            "{name}: {e}"
        );
    }
    // A ground-truth position of EuRoC: named in the ground-truth file, not the IMU file.
    let gt = "mav0/state_groundtruth_estimate0/data.csv";
    let (_d, seq) = euroc_copy(gt, |l| set_fields(l, 20, 1..2, &["-1e300"]));
    let e = error(euroc::load(&seq, &LoadOptions::default()));
    assert!(
        e.contains("state_groundtruth_estimate0/data.csv:21:")
            && e.contains("column 2")
            && e.contains("-1e300 is beyond"),
        "{e}"
    );
    // A RIDI accelerometer value.
    let dir = tempfile::tempdir().unwrap();
    crate::synthetic_walk::copy_dir(&fixtures().join("ridi"), dir.path());
    let seq = dir.path().join("data_publish_v2/dan_bag1");
    let csv = seq.join("processed/data.csv");
    let acc = column(&csv, "acce_x");
    edit_csv(&csv, |i, f| {
        if i == 49 {
            f[acc] = "1e308".into();
        }
    });
    let e = error(load(&seq, Some(Format::Ridi), &LoadOptions::default()));
    assert!(
        e.contains("data.csv:50:") && e.contains("\"acce_x\"") && e.contains("1e308 is beyond"),
        "{e}"
    );
}

#[test]
fn a_byte_order_mark_is_invisible_and_harmless() {
    let (_d, imu) = oxiod_copy("imu1.csv", |l| l[0].insert(0, '\u{feff}'));
    load_oxiod(&imu).unwrap();
    let (_d, path) = phone_copy(|i, f| {
        if i == 0 {
            f[0].insert(0, '\u{feff}');
        }
    });
    load_phone(&path).unwrap();
}

#[test]
fn text_that_is_not_utf8_names_its_line() {
    let (_d, imu) = oxiod_copy("imu1.csv", |_| {});
    let mut bytes = fs::read(&imu).unwrap();
    let at = bytes
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .nth(9)
        .unwrap()
        .0;
    bytes.splice(at..at, *b"\xe9");
    fs::write(&imu, bytes).unwrap();
    let e = error(load_oxiod(&imu));
    assert!(
        e.contains("imu1.csv:10:") && e.contains("not UTF-8 text") && e.contains("0xe9"),
        "{e}"
    );
    // A phone log with a Latin-1 note column: no raw decoder dump.
    let (_d, path) = phone_copy(|i, f| f.push(if i == 0 { "note" } else { "cafe" }.into()));
    let mut bytes = fs::read(&path).unwrap();
    let e = bytes.windows(4).position(|w| w == b"cafe").unwrap() + 3;
    bytes[e] = 0xe9;
    fs::write(&path, bytes).unwrap();
    let e = error(load_phone(&path));
    assert!(
        e.contains("my_walk.csv:2:") && e.contains("not UTF-8 text") && !e.contains("Utf8"),
        "{e}"
    );
}

/// The error of loading `path` as a phone log, failing the test if loading takes longer than
/// 20 s (reading a FIFO waits for a writer forever).
fn phone_error_within_seconds(path: PathBuf) -> String {
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = send.send(load_phone(&path).map(|_| ()).map_err(|e| e.to_string()));
    });
    match receive.recv_timeout(Duration::from_secs(20)) {
        Ok(result) => result.unwrap_err(),
        Err(_) => panic!("loading did not return: it waits on the FIFO"),
    }
}

#[cfg(unix)]
#[test]
fn pipes_and_devices_are_no_recordings() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("log.csv");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let e = phone_error_within_seconds(fifo.clone());
        assert!(
            e.contains("log.csv: is a named pipe (FIFO)") && !e.contains("Not a directory"),
            "{e}"
        );
        // Format detection (no --format) names it too, instead of probing it as a folder.
        let e = pdnav_data::detect(&fifo).unwrap_err().to_string();
        assert!(
            e.contains("is a named pipe (FIFO)") && !e.contains("Not a directory"),
            "{e}"
        );
    } else {
        eprintln!("SKIPPED the FIFO case: mkfifo is not available");
    }
    let e = phone_error_within_seconds(PathBuf::from("/dev/null"));
    assert!(
        e.contains("/dev/null: is a device, not a regular file"),
        "{e}"
    );
}
