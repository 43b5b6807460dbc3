//! `pdnav inspect` and `pdnav convert` on pdnav-data's synthetic fixtures (and, where present, the
//! real OxIOD files).

use std::path::PathBuf;
use std::process::{Command, Output};

use pdnav_core::io::shared_data::shared_data_or_skip;
use pdnav_core::io::tum::read_tum;
use serde_json::Value;

fn oxiod_imu() -> PathBuf {
    crate::fixture_layout::oxiod_imu()
}

fn euroc_seq() -> PathBuf {
    crate::fixture_layout::euroc_sequence()
}

fn pdnav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(args)
        .output()
        .unwrap()
}

fn json(args: &[&str]) -> Value {
    let out = pdnav(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn inspect_json_reports_the_oxiod_calibration() {
    let imu = oxiod_imu();
    let v = json(&["inspect", imu.to_str().unwrap(), "--json"]);
    assert_eq!(v["format"], "oxiod");
    assert_eq!(v["samples"], 1997);
    assert!((v["rate_hz"].as_f64().unwrap() - 100.0).abs() < 1e-6);
    assert!((v["duration_s"].as_f64().unwrap() - 19.96).abs() < 1e-9);
    assert!(v["path_length_m"].as_f64().unwrap() > 9.0);
    let f = &v["mean_world_specific_force"];
    assert!(
        f[0].as_f64().unwrap().abs() < 0.05 && (f[2].as_f64().unwrap() - 9.81).abs() < 0.05,
        "{f}"
    );
    let c = &v["calibration"];
    assert_eq!(c["method"], "estimated");
    assert_eq!(c["lag_samples"], 3);
    // The generator's IMU-to-body rotation is 162.46 degrees.
    assert!(
        (c["imu_to_body_angle_deg"].as_f64().unwrap() - 162.46).abs() < 0.5,
        "{c}"
    );
    assert_eq!(v["orientation_source"], "ground-truth");
    assert!(v["repairs"]
        .as_array()
        .unwrap()
        .iter()
        .any(|r| r["kind"] == "ground-truth-glitch"));
}

#[test]
fn inspect_json_on_euroc_and_the_orientation_option() {
    let seq = euroc_seq();
    let v = json(&[
        "inspect",
        seq.to_str().unwrap(),
        "--json",
        "--format",
        "euroc",
    ]);
    assert_eq!(v["format"], "euroc");
    assert_eq!(v["native_rate_hz"], 200.0);
    assert_eq!(v["calibration"]["method"], "dataset");
    assert_eq!(v["calibration"]["imu_lag_s"], 0.0);
    let out = pdnav(&["inspect", seq.to_str().unwrap(), "--orientation", "device"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no device orientation"));
    let d = json(&[
        "inspect",
        oxiod_imu().to_str().unwrap(),
        "--json",
        "--orientation",
        "device",
    ]);
    assert_eq!(d["orientation_source"], "device");
}

#[test]
fn inspect_prints_a_table() {
    let out = pdnav(&["inspect", oxiod_imu().to_str().unwrap()]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for key in [
        "format           oxiod",
        "path length",
        "mean world f",
        "calibration      estimated",
    ] {
        assert!(text.contains(key), "missing {key:?} in\n{text}");
    }
}

#[test]
fn convert_writes_the_ground_truth_as_tum() {
    let dir = tempfile::tempdir().unwrap();
    for (input, samples) in [(euroc_seq(), None), (oxiod_imu(), Some(1997))] {
        let out_path = dir.path().join("gt.txt");
        let out = pdnav(&[
            "convert",
            input.to_str().unwrap(),
            "--to",
            "tum",
            out_path.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let traj = read_tum(&out_path).unwrap();
        let v = json(&["inspect", input.to_str().unwrap(), "--json"]);
        assert_eq!(traj.len() as u64, v["samples"].as_u64().unwrap());
        if let Some(n) = samples {
            assert_eq!(traj.len(), n);
        }
        assert!(traj.has_orientation());
        let path = v["path_length_m"].as_f64().unwrap();
        assert!((traj.path_length() - path).abs() < 1e-6 * path);
    }
}

#[test]
fn bad_paths_and_formats_are_clear_errors() {
    let out = pdnav(&["inspect", "/no/such/recording"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/recording"));
    let out = pdnav(&[
        "inspect",
        euroc_seq().to_str().unwrap(),
        "--format",
        "kitti",
    ]);
    assert!(!out.status.success());
    let out = pdnav(&[
        "inspect",
        euroc_seq().to_str().unwrap(),
        "--format",
        "oxiod",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("OxIOD"));
}

#[test]
fn inspect_real_oxiod_pair_beside_its_vicon_file() {
    let Some(root) = shared_data_or_skip("inspect_real_oxiod_pair_beside_its_vicon_file") else {
        return;
    };
    let imu = root.join("oxiod/trolley/data2/syn/imu2.csv");
    let v = json(&["inspect", imu.to_str().unwrap(), "--json"]);
    let f = &v["mean_world_specific_force"];
    for (axis, want) in [0.0, 0.0, 9.81].iter().enumerate() {
        assert!((f[axis].as_f64().unwrap() - want).abs() <= 0.35, "{f}");
    }
    assert_eq!(v["metadata"]["placement"], "trolley");
}
