//! What a user gets from damaged or mistaken input (issue 15): damaged model weights stop
//! `infer`, an older folder without a digest runs with a warning, and `pdnav metrics` refuses
//! absurd coordinates, reads a file with a byte-order mark and names a FIFO for what it is.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn pdnav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(args)
        .output()
        .expect("run pdnav")
}

/// A copy of the committed model folder the README names.
fn model_copy(dir: &Path) -> PathBuf {
    let from = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/pedestrian-small");
    let to = dir.join("model");
    std::fs::create_dir(&to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
    to
}

/// 3 s of a phone lying still.
fn phone_log(dir: &Path) -> PathBuf {
    let csv = dir.join("phone.csv");
    let mut text = String::from("time_s,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z\n");
    for k in 0..300 {
        let t = k as f64 / 100.0;
        let n = 0.01 * (7.0 * t).sin();
        text.push_str(&format!("{t:.2},{},0.1,9.8,{n},0,0\n", 0.2 + n));
    }
    std::fs::write(&csv, text).unwrap();
    csv
}

fn infer(model: &Path, csv: &Path, out: &Path) -> Output {
    pdnav(&[
        "infer",
        "--model",
        model.to_str().unwrap(),
        "--input",
        csv.to_str().unwrap(),
        "--format",
        "phone",
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn damaged_weights_stop_infer_and_a_folder_without_digest_warns() {
    let d = tempfile::tempdir().unwrap();
    let model = model_copy(d.path());
    let csv = phone_log(d.path());
    let out = d.path().join("out.tum");
    let weights = model.join("model.safetensors");
    let good = std::fs::read(&weights).unwrap();
    let mut bad = good.clone();
    let middle = bad.len() / 2;
    for b in &mut bad[middle..middle + 64] {
        *b ^= 0x01;
    }
    std::fs::write(&weights, &bad).unwrap();
    let run = infer(&model, &csv, &out);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "damaged weights ran: {err}");
    let digest = std::fs::read_to_string(model.join("model.safetensors.sha256")).unwrap();
    assert!(
        err.contains("model.safetensors: the weights do not match their digest")
            && err.contains(&format!("expected SHA-256 {}", &digest[..64]))
            && err.contains("restore it"),
        "{err}"
    );
    assert!(!out.exists());

    std::fs::write(&weights, &good).unwrap();
    std::fs::remove_file(model.join("model.safetensors.sha256")).unwrap();
    let run = infer(&model, &csv, &out);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert!(
        err.contains("warning:") && err.contains("no model.safetensors.sha256"),
        "{err}"
    );
}

/// Sets element 0 of the first F32 tensor (in name order) of a safetensors file to NaN, keeping
/// the file well-formed; returns the tensor's name.
fn poison_first_tensor(weights: &Path) -> String {
    let mut bytes = std::fs::read(weights).unwrap();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header: serde_json::Map<String, serde_json::Value> =
        serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    let (name, info) = header
        .iter()
        .filter(|(k, v)| *k != "__metadata__" && v["dtype"] == "F32")
        .min_by_key(|(k, _)| k.as_str())
        .unwrap();
    let at = 8 + n + info["data_offsets"][0].as_u64().unwrap() as usize;
    bytes[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(weights, &bytes).unwrap();
    name.clone()
}

/// NaN weights whose digest was written again for them (so the digest check passes) are refused
/// when the model loads, naming the file and the tensor; they used to run and surface as a
/// non-finite trajectory.
#[test]
fn nan_weights_with_a_matching_digest_stop_infer_naming_the_tensor() {
    let d = tempfile::tempdir().unwrap();
    let model = model_copy(d.path());
    let csv = phone_log(d.path());
    let out = d.path().join("out.tum");
    let tensor = poison_first_tensor(&model.join("model.safetensors"));
    let digest = Command::new("sh")
        .args([
            "-c",
            "sha256sum model.safetensors > model.safetensors.sha256",
        ])
        .current_dir(&model)
        .status()
        .unwrap();
    assert!(digest.success());
    let run = infer(&model, &csv, &out);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "NaN weights ran: {err}");
    assert!(
        err.contains("model.safetensors: tensor `")
            && err.contains(&format!("`{tensor}` holds NaN at element 0"))
            && err.contains("use an earlier checkpoint"),
        "{err}"
    );
    assert!(!out.exists());
}

/// A model folder without `training.json` runs as a world-frame model, which the committed
/// (heading-frame) models are not: a warning says so, naming the file and what to do; it used
/// to run without a word, its trajectory wrong.
#[test]
fn a_model_folder_without_training_json_runs_with_a_warning() {
    let d = tempfile::tempdir().unwrap();
    let model = model_copy(d.path());
    std::fs::remove_file(model.join("training.json")).unwrap();
    let csv = phone_log(d.path());
    let run = infer(&model, &csv, &d.path().join("out.tum"));
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    assert!(
        err.contains("warning:")
            && err.contains("training.json: missing")
            && err.contains("world-frame windows")
            && err.contains("copy training.json from the checkpoint"),
        "{err}"
    );
}

const GT: &str = "0.0 0 0 0 0 0 0 1\n0.1 1 0 0 0 0 0 1\n0.2 2 0 0 0 0 0 1\n0.3 3 1 0 0 0 0 1\n";

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn metrics_refuses_absurd_coordinates_and_reads_a_bom() {
    let d = tempfile::tempdir().unwrap();
    let gt = write(d.path(), "gt.tum", GT);
    let far = write(
        d.path(),
        "far.tum",
        &GT.replace("0.2 2 0 0", "0.2 1e300 0 0"),
    );
    let run = pdnav(&["metrics", &gt, &far]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(
        !run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stdout)
    );
    assert!(
        err.contains("far.tum:3:") && err.contains("column 2 (x)") && err.contains("1e300"),
        "{err}"
    );
    assert!(!String::from_utf8_lossy(&run.stdout).contains("inf"));

    let bom = write(d.path(), "bom.tum", &format!("\u{feff}{GT}"));
    let run = pdnav(&["metrics", &gt, &bom, "--json"]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
}

#[cfg(unix)]
#[test]
fn metrics_names_a_fifo_instead_of_waiting_on_it() {
    let d = tempfile::tempdir().unwrap();
    let gt = write(d.path(), "gt.tum", GT);
    let fifo = d.path().join("est.tum");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("SKIPPED metrics_names_a_fifo_instead_of_waiting_on_it: no mkfifo");
        return;
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(["metrics", &gt, fifo.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(30) {
            child.kill().unwrap();
            panic!("pdnav metrics waited on the FIFO");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("est.tum: is a named pipe (FIFO)") && !err.contains("Not a directory"),
        "{err}"
    );
}
