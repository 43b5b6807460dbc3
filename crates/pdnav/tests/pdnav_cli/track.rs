//! `pdnav track` as a user runs it, with the repository's model: a phone log piped in, and one
//! followed while it is written and stopped with Ctrl-C, give the trajectory `pdnav infer` gives
//! for the finished log (same batch); stretches appear while the log is still being written; a
//! malformed line is an error naming it, after which what was written stays.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn model() -> String {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/pedestrian-small");
    dir.to_str().unwrap().to_string()
}

fn pdnav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(args)
        .output()
        .expect("run pdnav")
}

/// The lines of a phone log of `rows` rows at `rate_hz`: a walking-like IMU that never rests,
/// with its own orientation columns if `quaternions`.
fn phone_log(rate_hz: f64, rows: usize, quaternions: bool) -> Vec<String> {
    let mut lines = vec![format!(
        "time_s,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z{}",
        if quaternions { ",qw,qx,qy,qz" } else { "" }
    )];
    for k in 0..rows {
        let t = 100.0 + k as f64 / rate_hz;
        let s = |f: f64, phase: f64| (std::f64::consts::TAU * f * t + phase).sin();
        let world = [
            0.9 * s(1.9, 0.0),
            0.6 * s(1.9, 1.2),
            9.81 + 1.5 * s(3.8, 0.3),
        ];
        let gyro = [
            0.3 * s(1.9, 1.0),
            0.2 * s(0.7, 0.0),
            0.1 + 0.4 * s(0.95, 2.0),
        ];
        let q = from_euler(0.1 * s(1.9, 0.5), 0.05, 0.2 * t);
        let f = if quaternions {
            device_from_world(q, world)
        } else {
            world
        };
        let mut line = format!(
            "{t},{},{},{},{},{},{}",
            f[0], f[1], f[2], gyro[0], gyro[1], gyro[2]
        );
        if quaternions {
            line.push_str(&format!(",{},{},{},{}", q[0], q[1], q[2], q[3]));
        }
        lines.push(line);
    }
    lines
}

/// The device → world quaternion (w, x, y, z) of roll, pitch and yaw (rad, about x, y, z).
fn from_euler(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (0.5 * roll).sin_cos();
    let (sp, cp) = (0.5 * pitch).sin_cos();
    let (sy, cy) = (0.5 * yaw).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// `v` (world frame) in the device frame of `q`: the transposed rotation matrix times `v`.
fn device_from_world([w, x, y, z]: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    std::array::from_fn(|j| (0..3).map(|i| r[i][j] * v[i]).sum())
}

fn write_log(path: &Path, lines: &[String]) {
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

/// The poses of a TUM text.
fn poses(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// `infer --batch BATCH` on `log`: its TUM text.
fn infer(log: &Path, batch: &str) -> String {
    let out = log.with_extension("infer.tum");
    let run = pdnav(&[
        "infer",
        "--model",
        &model(),
        "--input",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--batch",
        batch,
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    std::fs::read_to_string(out).unwrap()
}

/// The same trajectory to 1e-9 (the streaming path does the same arithmetic, so the two agree
/// exactly in practice); returns whether the texts are identical.
fn assert_same_trajectory(tracked: &str, inferred: &str) -> bool {
    let (a, b) = (poses(tracked), poses(inferred));
    assert_eq!(a.len(), b.len(), "poses");
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x.len(), 8, "pose {i}");
        for (u, v) in x.iter().zip(y) {
            assert!(
                (u - v).abs() <= 1e-9 * v.abs().max(1.0),
                "pose {i}: {x:?} vs {y:?}"
            );
        }
    }
    tracked == inferred
}

#[test]
fn a_log_piped_in_is_tracked_as_infer_infers_it() {
    let d = tempfile::tempdir().unwrap();
    // 10.3 s at 200 Hz with the phone's own orientation: decimated to 100 Hz, 10 windows and a
    // tail of 30 samples, one window per stretch.
    let lines = phone_log(200.0, 2060, true);
    let log = d.path().join("own.csv");
    write_log(&log, &lines);
    let mut child = Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(["track", "--model", &model()])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let text = std::fs::read(&log).unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&text));
    let run = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr),
    );
    assert!(run.status.success(), "{stderr}");
    assert!(
        stderr.contains("processed 10.3 s of IMU (1030 samples, 11 windows in 11 batches")
            && stderr.contains("x real time")
            && stderr.contains("latency"),
        "{stderr}"
    );
    let identical = assert_same_trajectory(&stdout, &infer(&log, "1"));
    println!("piped, 200 Hz with quaternions: identical TUM text: {identical}");
}

/// Waits until `path` has at least `lines` lines (or fails after a generous limit: a debug
/// build of the model is slow).
fn wait_for_lines(path: &Path, lines: usize) -> usize {
    let started = Instant::now();
    loop {
        let n = std::fs::read_to_string(path).map_or(0, |t| t.lines().count());
        if n >= lines {
            return n;
        }
        assert!(
            started.elapsed() < Duration::from_secs(600),
            "{} has {n} of {lines} lines",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Appends `lines` to `path`, each split in two writes, so that the follower sees half lines.
fn append(path: &Path, lines: &[String]) {
    let mut f = std::fs::OpenOptions::new().append(true).open(path).unwrap();
    for chunk in lines.chunks(50) {
        let text = chunk.join("\n") + "\n";
        let (a, b) = text.split_at(text.len() / 2 + 3);
        f.write_all(a.as_bytes()).unwrap();
        f.flush().unwrap();
        std::thread::sleep(Duration::from_millis(5));
        f.write_all(b.as_bytes()).unwrap();
        f.flush().unwrap();
    }
}

#[test]
fn a_growing_log_is_followed_and_ctrl_c_ends_it_whole() {
    let d = tempfile::tempdir().unwrap();
    // 10.5 s at 100 Hz without quaternions (pdnav's attitude filter), four windows per stretch.
    let lines = phone_log(100.0, 1050, false);
    let log = d.path().join("live.csv");
    let out = d.path().join("live.tum");
    write_log(&log, &lines[..200]);
    let child = Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(["track", "--model", &model(), "--batch", "4", "--input"])
        .arg(&log)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    append(&log, &lines[200..700]);
    // The first stretch (4 windows) is written while the log is still being written.
    assert!(wait_for_lines(&out, 401) < 1000);
    append(&log, &lines[700..]);
    wait_for_lines(&out, 801);
    // Give the follower time to read the last lines, then Ctrl-C.
    std::thread::sleep(Duration::from_secs(2));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let run = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(130), "{stderr}");
    assert!(
        stderr.contains("interrupted: the trajectory of every line read is written"),
        "{stderr}"
    );
    let tracked = std::fs::read_to_string(&out).unwrap();
    let identical = assert_same_trajectory(&tracked, &infer(&log, "4"));
    println!("followed, 100 Hz with the attitude filter: identical TUM text: {identical}");
}

#[test]
fn a_bad_line_is_named_and_what_was_written_stays() {
    let d = tempfile::tempdir().unwrap();
    let mut lines = phone_log(100.0, 400, false);
    // Line 322 (row 321) has a word for a number.
    let mut fields: Vec<&str> = lines[321].split(',').collect();
    fields[2] = "abc";
    lines[321] = fields.join(",");
    let log = d.path().join("bad.csv");
    write_log(&log, &lines);
    let out = d.path().join("bad.tum");
    let run = pdnav(&[
        "track",
        "--model",
        &model(),
        "--input",
        log.to_str().unwrap(),
        "--stop-at-eof",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("bad.csv:322: column \"acc_y\": \"abc\" is not a number"),
        "{stderr}"
    );
    // The two windows whose samples were final before line 322 (the attitude filter's
    // lookahead holds back the third).
    let written = std::fs::read_to_string(&out).unwrap();
    assert_eq!(poses(&written).len(), 200, "{written}");

    // A followed log that stops growing ends after --idle seconds.
    let empty: PathBuf = d.path().join("empty.csv");
    write_log(&empty, &lines[..1]);
    let run = pdnav(&[
        "track",
        "--model",
        &model(),
        "--input",
        empty.to_str().unwrap(),
        "--idle",
        "1",
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(
        stderr.contains("no new line for 1 s") && stderr.contains("at least 2 are needed"),
        "{stderr}"
    );
}

/// The phone-app fixtures of `pdnav-data` (tests/fixtures/phone_apps/README.md).
fn app_fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../pdnav-data/tests/fixtures/phone_apps")
        .join(name)
}

fn copy_tree(from: &Path, to: &Path) {
    if from.is_dir() {
        std::fs::create_dir_all(to).unwrap();
        for entry in std::fs::read_dir(from).unwrap() {
            let entry = entry.unwrap();
            copy_tree(&entry.path(), &to.join(entry.file_name()));
        }
    } else {
        std::fs::copy(from, to).unwrap();
    }
}

#[test]
fn app_exports_are_tracked_as_infer_infers_them() {
    let d = tempfile::tempdir().unwrap();
    for (fixture, batch) in [
        ("sensor_logger/android", "1"),
        ("sensor_logger/ios.zip", "2"),
        ("phyphox/simple_android.zip", "1"),
    ] {
        let from = app_fixture(fixture);
        let export = d.path().join(from.file_name().unwrap());
        copy_tree(&from, &export);
        let out = d.path().join("tracked.tum");
        let run = pdnav(&[
            "track",
            "--model",
            &model(),
            "--input",
            export.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--batch",
            batch,
        ]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(run.status.success(), "{fixture}: {stderr}");
        assert!(
            stderr.contains("processed") && stderr.contains("note: "),
            "{fixture}: {stderr}"
        );
        let tracked = std::fs::read_to_string(&out).unwrap();
        let identical = assert_same_trajectory(&tracked, &infer(&export, batch));
        println!("{fixture}, batch {batch}: identical TUM text: {identical}");
    }
}
