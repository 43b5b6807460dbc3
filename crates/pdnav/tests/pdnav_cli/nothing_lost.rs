//! Nothing lost (issue 15): every command that writes files is killed (SIGKILL) while it writes,
//! or runs out of room (a file-size limit, `ulimit -f`, with SIGXFSZ ignored so that the write
//! fails with EFBIG as on a full disk), with a previous complete output in place. Afterwards each
//! output is the previous one byte for byte or the new one complete, never a truncated file; what
//! a kill leaves besides is a hidden temporary (`.tmp…`, or a checkpoint's `….partial`) that no
//! command takes for an output; an interrupted simulation or training resumes to a whole result.
//! Ctrl-C in a training saves its checkpoint first, and `track` never writes over its input.
//!
//! The kills land at several points: when a temporary output appears, shortly after, and at
//! fractions of an uninterrupted run's time. Where they land varies from run to run; what is
//! asserted ("old intact or new complete") holds wherever they land.

use std::collections::{BTreeMap, BTreeSet};
use std::ffi::{OsStr, OsString};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

use serde_json::Value;

/// The longest any run here may take before it is killed and the test fails.
const RUN_LIMIT: Duration = Duration::from_secs(120);

fn model() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/pedestrian-small")
}

/// 6 s of a phone at 150 Hz with its orientation and a ground-truth track.
fn phone_fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../pdnav-data/tests/fixtures/phone/walk_150hz.csv")
}

fn args(list: &[&dyn AsRef<OsStr>]) -> Vec<OsString> {
    list.iter().map(|a| a.as_ref().to_os_string()).collect()
}

/// Runs `pdnav args` to its end; panics unless it succeeds. Returns its run time.
fn complete(args: &[OsString]) -> Duration {
    let started = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    started.elapsed()
}

/// Runs `pdnav args` with files limited to `blocks` blocks (512 bytes under dash, 1024 under
/// bash) and SIGXFSZ ignored, so that a write past the limit fails with EFBIG, as on a full disk.
fn limited(blocks: u64, args: &[OsString]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f \"$0\" && exec \"$@\"")
        .arg(blocks.to_string())
        .arg(env!("CARGO_BIN_EXE_pdnav"))
        .args(args)
        .output()
        .unwrap()
}

/// Asserts that `run` failed for want of room, naming `file`.
fn assert_out_of_room(run: &Output, file: &str) {
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        !run.status.success(),
        "ran to its end under the limit: {err}"
    );
    assert!(
        err.contains(file) && err.contains("File too large"),
        "the error should name {file} and the cause: {err}"
    );
}

/// When a run is killed.
#[derive(Debug, Clone, Copy)]
enum At {
    /// This long after a new temporary output (a hidden `.tmp…` file, or a `….partial`
    /// folder) appears in the watched folder (to any depth).
    Temporary(Duration),
    /// This long after the start.
    Time(Duration),
}

/// Kills when a temporary appears, 15 ms after, and at `fractions` of `time`.
fn kill_points(time: Duration, fractions: &[f64]) -> Vec<At> {
    let mut points = vec![
        At::Temporary(Duration::ZERO),
        At::Temporary(Duration::from_millis(15)),
    ];
    points.extend(fractions.iter().map(|f| At::Time(time.mul_f64(*f))));
    points
}

/// Whether a name is one of the hidden temporaries the atomic writes use.
fn is_temporary(name: &str) -> bool {
    name.starts_with(".tmp") || name.ends_with(".partial")
}

/// The temporaries under `dir` (to any depth), with their modification times (a folder
/// created again under the same name is another one).
fn temporaries(dir: &Path) -> BTreeSet<(PathBuf, Option<SystemTime>)> {
    let mut found = BTreeSet::new();
    let Ok(entries) = std::fs::read_dir(dir) else {
        return found;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if is_temporary(&entry.file_name().to_string_lossy()) {
            let modified = entry.metadata().ok().and_then(|m| m.modified().ok());
            found.insert((path.clone(), modified));
        }
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            found.extend(temporaries(&path));
        }
    }
    found
}

/// Runs `pdnav args` in its own process group and kills the group (children included) with
/// SIGKILL `delay` after `due` first holds, polled every millisecond; returns whether it was
/// killed before it ended by itself.
fn run_until(args: &[OsString], mut due: impl FnMut(Duration) -> bool, delay: Duration) -> bool {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .process_group(0)
        .spawn()
        .unwrap();
    let started = Instant::now();
    let mut since: Option<Instant> = None;
    loop {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        if since.is_none() && due(started.elapsed()) {
            since = Some(Instant::now());
        }
        let overdue = started.elapsed() > RUN_LIMIT;
        if overdue || since.is_some_and(|s| s.elapsed() >= delay) {
            let group = format!("-{}", child.id());
            let killed = Command::new("kill")
                .args(["-KILL", "--", &group])
                .status()
                .unwrap();
            assert!(killed.success(), "kill -KILL -- {group}");
            child.wait().unwrap();
            assert!(!overdue, "{args:?} ran past {RUN_LIMIT:?}");
            return true;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// Runs `pdnav args` and kills it `at`, watching `dir` for temporaries (what happened is
/// printed: `--nocapture` shows it).
fn run_killed(args: &[OsString], dir: &Path, at: At) -> bool {
    let started = Instant::now();
    let killed = match at {
        At::Time(t) => run_until(args, |elapsed| elapsed >= t, Duration::ZERO),
        At::Temporary(delay) => {
            let before = temporaries(dir);
            run_until(
                args,
                |_| temporaries(dir).difference(&before).next().is_some(),
                delay,
            )
        }
    };
    println!(
        "{:?} {at:?}: {} after {:.3} s",
        args.first().cloned().unwrap_or_default(),
        if killed { "killed" } else { "ended by itself" },
        started.elapsed().as_secs_f64()
    );
    killed
}

/// Runs `pdnav args` and presses Ctrl-C (SIGINT) once a new temporary appears under `dir`;
/// returns what it printed when it ended.
fn run_interrupted(args: &[OsString], dir: &Path) -> Output {
    let before = temporaries(dir);
    let mut child = Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while temporaries(dir).difference(&before).next().is_none() {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        assert!(
            started.elapsed() < RUN_LIMIT,
            "{args:?}: no temporary appeared"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    let sent = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait_with_output().unwrap()
}

/// Asserts that `dir` holds no entry but `expected` names and hidden temporaries.
fn assert_only(dir: &Path, expected: &[&str]) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(
            expected.contains(&name.as_str()) || is_temporary(&name),
            "{}: unexpected {name}",
            dir.display()
        );
    }
}

/// Asserts that `path` holds `old` or `new` exactly.
fn assert_old_or_new(path: &Path, old: &[u8], new: &[u8], at: At) {
    let now = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e} ({at:?})", path.display()));
    assert!(
        now == old || now == new,
        "{} is neither the previous output nor the new one ({} bytes; previous {}, new {}) after \
         a kill {at:?}",
        path.display(),
        now.len(),
        old.len(),
        new.len()
    );
}

/// A fresh folder holding `files` (name, bytes).
fn folder_with(files: &[(&str, &[u8])]) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    for (name, bytes) in files {
        std::fs::write(d.path().join(name), bytes).unwrap();
    }
    d
}

/// A previous trajectory: a complete TUM file of another run.
const OLD_TUM: &[u8] = b"# t x y z qx qy qz qw\n0 0 0 0 0 0 0 1\n1 1 0 0 0 0 0 1\n";

#[test]
fn infer_keeps_the_previous_trajectory_and_velocity_or_writes_both_whole() {
    let old_dense: &[u8] = b"t,vx,vy,vz,wx,wy,wz\n0,1,0,0,0,0,0\n";
    let infer = |out: &Path| {
        args(&[
            &"infer",
            &"--model",
            &model(),
            &"--input",
            &phone_fixture(),
            &"--format",
            &"phone",
            &"--out",
            &out,
        ])
    };
    let d = tempfile::tempdir().unwrap();
    let time = complete(&infer(&d.path().join("new.tum")));
    let new_tum = std::fs::read(d.path().join("new.tum")).unwrap();
    let new_dense = std::fs::read(d.path().join("new.dense.csv")).unwrap();

    let names = ["out.tum", "out.dense.csv"];
    let previous = || folder_with(&[(names[0], OLD_TUM), (names[1], old_dense)]);
    for at in kill_points(time, &[]) {
        let dir = previous();
        run_killed(&infer(&dir.path().join(names[0])), dir.path(), at);
        assert_old_or_new(&dir.path().join(names[0]), OLD_TUM, &new_tum, at);
        assert_old_or_new(&dir.path().join(names[1]), old_dense, &new_dense, at);
        assert_only(dir.path(), &names);
    }

    // No room for the new files: the run fails, the previous ones stay, no temporary is left.
    let dir = previous();
    let run = limited(16, &infer(&dir.path().join(names[0])));
    assert_out_of_room(&run, "out.");
    assert_eq!(std::fs::read(dir.path().join(names[0])).unwrap(), OLD_TUM);
    assert_eq!(std::fs::read(dir.path().join(names[1])).unwrap(), old_dense);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn convert_and_metrics_keep_the_previous_file_or_write_the_new_one_whole() {
    let d = tempfile::tempdir().unwrap();
    let convert = |input: &Path, out: &Path| args(&[&"convert", &input, &"--to", &"tum", &out]);
    let oxiod = crate::fixture_layout::oxiod_imu();
    let (old_path, new_path) = (d.path().join("old.tum"), d.path().join("new.tum"));
    complete(&convert(
        &crate::fixture_layout::euroc_sequence(),
        &old_path,
    ));
    let convert_time = complete(&convert(&oxiod, &new_path));
    let metrics = |csv: &Path, align: &str| {
        args(&[
            &"metrics", &new_path, &new_path, &"--align", &align, &"--csv", &csv,
        ])
    };
    complete(&metrics(&d.path().join("old.csv"), "se3"));
    let metrics_time = complete(&metrics(&d.path().join("new.csv"), "none"));
    let read = |name: &str| std::fs::read(d.path().join(name)).unwrap();
    let (old, new) = (read("old.tum"), read("new.tum"));
    let (old_csv, new_csv) = (read("old.csv"), read("new.csv"));
    assert!(old != new && old_csv != new_csv);

    let previous = || folder_with(&[("out.tum", &old), ("out.csv", &old_csv)]);
    for at in kill_points(convert_time, &[0.3, 0.6, 0.9]) {
        let dir = previous();
        run_killed(
            &convert(&oxiod, &dir.path().join("out.tum")),
            dir.path(),
            at,
        );
        assert_old_or_new(&dir.path().join("out.tum"), &old, &new, at);
        assert_only(dir.path(), &["out.tum", "out.csv"]);
    }
    for at in kill_points(metrics_time, &[0.3, 0.6, 0.9]) {
        let dir = previous();
        run_killed(
            &metrics(&dir.path().join("out.csv"), "none"),
            dir.path(),
            at,
        );
        assert_old_or_new(&dir.path().join("out.csv"), &old_csv, &new_csv, at);
        assert_only(dir.path(), &["out.tum", "out.csv"]);
    }

    // No room: both fail naming their file, and leave the previous file and nothing else.
    let dir = previous();
    let run = limited(8, &convert(&oxiod, &dir.path().join("out.tum")));
    assert_out_of_room(&run, "out.tum");
    let run = limited(0, &metrics(&dir.path().join("out.csv"), "none"));
    assert_out_of_room(&run, "out.csv");
    assert_eq!(std::fs::read(dir.path().join("out.tum")).unwrap(), old);
    assert_eq!(std::fs::read(dir.path().join("out.csv")).unwrap(), old_csv);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

/// A report file without its creation time, the one line two runs differ in.
fn report_text(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.contains("Created") && !l.contains("\"created\""))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn eval_keeps_the_previous_report_or_writes_the_new_one_whole() {
    const FILES: [&str; 3] = ["report.html", "report.md", "report.json"];
    let old: [&[u8]; 3] = [
        b"<!DOCTYPE html>\n<html><body>previous</body></html>\n",
        b"# previous report\n",
        b"{\"runs\": []}\n",
    ];
    let eval = |out: &Path| {
        args(&[
            &"eval",
            &"--model",
            &model(),
            &"--data",
            &phone_fixture(),
            &"--no-sweep",
            &"--no-ablation",
            &"--no-computation",
            &"--quiet",
            &"--out",
            &out,
        ])
    };
    let d = tempfile::tempdir().unwrap();
    let new_dir = d.path().join("new");
    let time = complete(&eval(&new_dir));
    let previous = || folder_with(&[(FILES[0], old[0]), (FILES[1], old[1]), (FILES[2], old[2])]);
    for at in kill_points(time, &[]) {
        let dir = previous();
        run_killed(&eval(dir.path()), dir.path(), at);
        for (f, bytes) in FILES.iter().zip(old) {
            let path = dir.path().join(f);
            assert!(
                std::fs::read(&path).unwrap() == bytes
                    || report_text(&path) == report_text(&new_dir.join(f)),
                "{f} is neither the previous report nor the new one after a kill {at:?}"
            );
        }
        assert_only(dir.path(), &FILES);
    }

    // No room for the report: the previous one stays, and nothing else is there.
    let dir = previous();
    let run = limited(8, &eval(dir.path()));
    assert_out_of_room(&run, "report.");
    for (f, bytes) in FILES.iter().zip(old) {
        assert_eq!(std::fs::read(dir.path().join(f)).unwrap(), bytes, "{f}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
}

/// Every file under `dir` (relative paths), hidden temporaries left out.
fn files_under(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, into: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let entry = entry.unwrap();
            let path = entry.path();
            if is_temporary(&entry.file_name().to_string_lossy()) {
                continue;
            }
            if path.is_dir() {
                walk(root, &path, into);
            } else {
                let bytes = std::fs::read(&path).unwrap();
                into.insert(path.strip_prefix(root).unwrap().to_path_buf(), bytes);
            }
        }
    }
    let mut files = BTreeMap::new();
    if dir.is_dir() {
        walk(dir, dir, &mut files);
    }
    files
}

#[test]
fn an_interrupted_simulation_keeps_whole_sequences_and_resumes_to_the_same_files() {
    let d = tempfile::tempdir().unwrap();
    let simulate = |out: &Path| {
        args(&[
            &"simulate",
            &"--out",
            &out,
            &"--minutes",
            &"3",
            &"--sequence-minutes",
            &"1",
            &"--seed",
            &"4",
        ])
    };
    let reference_dir = d.path().join("reference");
    let time = complete(&simulate(&reference_dir));
    let reference = files_under(&reference_dir);

    // Every file there is the uninterrupted run's, and the manifest lists as done only
    // sequences whose data is whole.
    let out = d.path().join("sim");
    let check = |what: &str| {
        for (path, bytes) in files_under(&out) {
            if path == Path::new("simulation.json") {
                let manifest: Value = serde_json::from_slice(&bytes)
                    .unwrap_or_else(|e| panic!("simulation.json after {what}: {e}"));
                for s in manifest["sequences"].as_array().unwrap() {
                    if let Some(size) = s["data_csv_bytes"].as_u64() {
                        let csv = Path::new("datasets/data_publish_v2")
                            .join(s["name"].as_str().unwrap())
                            .join("processed/data.csv");
                        assert_eq!(reference[&csv].len() as u64, size, "{csv:?} after {what}");
                    }
                }
            } else {
                assert!(
                    reference.get(&path) == Some(&bytes),
                    "{path:?} is not whole after {what}"
                );
            }
        }
    };
    // Out of room for the first sequence's data: the run fails naming it.
    let run = limited(256, &simulate(&out));
    assert_out_of_room(&run, "data.csv");
    check("the file-size limit");
    // Crash after crash into the same folder, then a run to the end.
    for at in kill_points(time, &[0.2, 0.5, 0.8]) {
        run_killed(&simulate(&out), &out, at);
        check(&format!("a kill {at:?}"));
    }
    complete(&simulate(&out));
    assert!(
        files_under(&out) == reference,
        "the resumed simulation differs from the uninterrupted one"
    );
}

#[test]
fn track_keeps_the_previous_trajectory_until_its_first_stretch_and_ends_whole() {
    let track = |out: &Path| {
        args(&[
            &"track",
            &"--model",
            &model(),
            &"--input",
            &phone_fixture(),
            &"--stop-at-eof",
            &"--out",
            &out,
        ])
    };
    let d = tempfile::tempdir().unwrap();
    let time = complete(&track(&d.path().join("new.tum")));
    let new = std::fs::read(d.path().join("new.tum")).unwrap();
    // The header and the first pose: the least that the first stretch brings.
    let first_pose = 1 + new
        .iter()
        .enumerate()
        .filter(|(_, b)| **b == b'\n')
        .nth(1)
        .unwrap()
        .0;

    for at in kill_points(time, &[0.6]) {
        let dir = folder_with(&[("out.tum", OLD_TUM)]);
        let out = dir.path().join("out.tum");
        run_killed(&track(&out), dir.path(), at);
        // A log as it goes: the previous file until the first stretch is there whole, then
        // the start of the new log, at least that stretch.
        let now = std::fs::read(&out).unwrap();
        assert!(
            now == OLD_TUM || (now.len() >= first_pose && new.starts_with(&now)),
            "out.tum ({} bytes) is neither the previous trajectory nor the start of the new one \
             after a kill {at:?}",
            now.len()
        );
        assert_only(dir.path(), &["out.tum"]);
    }

    // No room for the first stretch: the previous trajectory stays.
    let dir = folder_with(&[("out.tum", OLD_TUM)]);
    let out = dir.path().join("out.tum");
    let run = limited(8, &track(&out));
    assert_out_of_room(&run, "out.tum");
    assert_eq!(std::fs::read(&out).unwrap(), OLD_TUM);
    // Room for a few stretches: the file ends with the last one written whole.
    let run = limited(64, &track(&out));
    assert_out_of_room(&run, "out.tum");
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        err.contains("it ends with the last stretch written whole"),
        "{err}"
    );
    let now = std::fs::read(&out).unwrap();
    assert!(
        now.len() >= first_pose
            && now.len() < new.len()
            && now.ends_with(b"\n")
            && new.starts_with(&now),
        "out.tum ({} bytes of {}) should be whole stretches of the new trajectory",
        now.len(),
        new.len()
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// Asserts that a checkpoint folder is whole: its weights match their digest, its
/// configuration and state parse, the optimiser state is there; returns its step.
fn assert_whole_checkpoint(dir: &Path, what: &str) -> u64 {
    let digest = std::fs::read_to_string(dir.join("model.safetensors.sha256"))
        .unwrap_or_else(|e| panic!("{}: {e} after {what}", dir.display()));
    let found = Command::new("sha256sum")
        .arg(dir.join("model.safetensors"))
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&found.stdout)
            .split_whitespace()
            .next(),
        digest.split_whitespace().next(),
        "{}: weights and digest differ after {what}",
        dir.display()
    );
    let json = |name: &str| -> Value {
        let text = std::fs::read_to_string(dir.join(name))
            .unwrap_or_else(|e| panic!("{}/{name} after {what}: {e}", dir.display()));
        serde_json::from_str(&text)
            .unwrap_or_else(|e| panic!("{}/{name} after {what}: {e}", dir.display()))
    };
    json("config.json");
    if dir.join("best.json").exists() {
        return json("best.json")["step"].as_u64().unwrap();
    }
    assert!(dir.join("optimizer.bpk").is_file(), "{}", dir.display());
    json("state.json")["step"].as_u64().unwrap()
}

/// The checkpoint `name` of a run as loading finds it: the folder, or the previous one moved
/// aside by a swap that a kill interrupted (`NAME.old`, which loading puts back).
fn checkpoint(run: &Path, name: &str) -> Option<PathBuf> {
    let dir = run.join("checkpoints").join(name);
    let old = run.join("checkpoints").join(format!("{name}.old"));
    if dir.is_dir() {
        Some(dir)
    } else {
        old.is_dir().then_some(old)
    }
}

#[test]
fn a_training_killed_or_interrupted_while_it_saves_keeps_a_whole_checkpoint_and_resumes() {
    let d = tempfile::tempdir().unwrap();
    let config = d.path().join("tiny.toml");
    std::fs::write(
        &config,
        format!(
            "[data]\nsources = [{{ kind = \"simulator\", root = \"{}\", minutes = 1.0, seed = 5 \
             }}]\nmax_val_windows = 8\n[model]\npreset = \"tiny\"\n[train]\nsteps = 6\nbatch = \
             4\nvalidate_every = 3\ncheckpoint_every = 1\n",
            d.path().join("sim").display()
        ),
    )
    .unwrap();
    let run = d.path().join("run");
    let train = |extra: &[&str]| {
        let mut list = args(&[
            &"train",
            &"pd",
            &"--config",
            &config,
            &"--run",
            &run,
            &"--quiet",
        ]);
        list.extend(extra.iter().map(OsString::from));
        list
    };
    // The previous complete output: the checkpoint of step 2.
    complete(&train(&["--stop-after", "2"]));
    let last = run.join("checkpoints/last");
    let before = files_under(&last);
    assert_eq!(assert_whole_checkpoint(&last, "--stop-after 2"), 2);

    // No room for the next checkpoint's weights: the run fails naming them, the checkpoint of
    // step 2 is as it was, and the failed one's part is gone.
    let run_limited = limited(2048, &train(&["--resume"]));
    assert_out_of_room(&run_limited, "model.safetensors");
    assert!(files_under(&last) == before, "the last checkpoint changed");
    assert!(temporaries(&run).is_empty(), "{:?}", temporaries(&run));

    // Ctrl-C while a checkpoint is written: the step ends, its checkpoint is saved, and the run
    // stops with status 130 saying how to go on.
    let checkpoints = run.join("checkpoints");
    let interrupted = run_interrupted(&train(&["--resume"]), &checkpoints);
    let err = String::from_utf8_lossy(&interrupted.stderr);
    assert_eq!(interrupted.status.code(), Some(130), "{err}");
    assert!(
        err.contains("interrupted at step") && err.contains("continue with --resume"),
        "{err}"
    );
    let mut step = assert_whole_checkpoint(&last, "Ctrl-C");
    assert!((3..6).contains(&step), "Ctrl-C left step {step}");

    // Killed while a checkpoint is written: a whole checkpoint, never an older one.
    for delay in [0, 30] {
        let at = At::Temporary(Duration::from_millis(delay));
        run_killed(&train(&["--resume"]), &checkpoints, at);
        let what = format!("a kill {at:?}");
        let found = checkpoint(&run, "last").expect("no last checkpoint");
        let now = assert_whole_checkpoint(&found, &what);
        assert!(now >= step, "step {now} after step {step}");
        step = now;
        if let Some(best) = checkpoint(&run, "best") {
            assert_whole_checkpoint(&best, &what);
        }
    }
    // The run goes on to its end from what the kills left.
    complete(&train(&["--resume"]));
    assert_eq!(assert_whole_checkpoint(&last, "the last resume"), 6);
    let state: Value =
        serde_json::from_str(&std::fs::read_to_string(last.join("state.json")).unwrap()).unwrap();
    assert_eq!(state["finished"], Value::Bool(true));
    let log = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap();
    for (i, line) in log.lines().enumerate() {
        serde_json::from_str::<Value>(line)
            .unwrap_or_else(|e| panic!("metrics.jsonl:{}: {e}: {line}", i + 1));
    }
}

#[test]
fn the_demo_plan_is_whole_or_absent_and_a_previous_one_is_kept() {
    let d = tempfile::tempdir().unwrap();
    let demo = |out: &Path| args(&[&"demo", &"--quick", &"--quiet", &"--out", &out]);
    // Killed when the plan's temporary appears, 15 ms after, and once the plan is there.
    let mut plan = None;
    for (i, delay) in [Some(0), Some(15), None].into_iter().enumerate() {
        let out = d.path().join(format!("fresh{i}"));
        let path = out.join("demo.json");
        match delay {
            Some(ms) => run_killed(&demo(&out), &out, At::Temporary(Duration::from_millis(ms))),
            None => run_until(&demo(&out), |_| path.is_file(), Duration::ZERO),
        };
        if let Ok(bytes) = std::fs::read(&path) {
            let value: Value = serde_json::from_slice(&bytes)
                .unwrap_or_else(|e| panic!("demo.json after a kill {delay:?}: {e}"));
            assert_eq!(value["preset"], "tiny", "{value}");
            plan = Some(String::from_utf8(bytes).unwrap());
        }
    }
    // A previous plan (another batch size) is read, never written over.
    let plan = plan.expect("no plan written");
    let previous = plan.replace("\"batch\": 8", "\"batch\": 4");
    assert_ne!(previous, plan);
    let out = d.path().join("planned");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("demo.json"), &previous).unwrap();
    run_killed(&demo(&out), &out, At::Time(Duration::from_millis(300)));
    assert_eq!(
        std::fs::read_to_string(out.join("demo.json")).unwrap(),
        previous
    );
}

#[test]
fn track_never_writes_its_trajectory_over_the_log_it_reads() {
    let d = tempfile::tempdir().unwrap();
    let log = d.path().join("walk.csv");
    std::fs::copy(phone_fixture(), &log).unwrap();
    let before = std::fs::read(&log).unwrap();
    // The same file under another name, too.
    let other_name = d.path().join(".").join("walk.csv");
    for out in [&log, &other_name] {
        let run = Command::new(env!("CARGO_BIN_EXE_pdnav"))
            .args(args(&[
                &"track",
                &"--model",
                &model(),
                &"--input",
                &log,
                &"--stop-at-eof",
                &"--out",
                out,
            ]))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert!(
            !run.status.success() && err.contains("is the input log"),
            "{err}"
        );
        assert_eq!(std::fs::read(&log).unwrap(), before);
    }
}
