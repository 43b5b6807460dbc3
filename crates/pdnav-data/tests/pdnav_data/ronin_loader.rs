//! The RoNIN loader on the synthetic HDF5 fixture (tests/fixtures/ronin, written by h5py, two of
//! its datasets gzip-chunked): calibration, frames, quaternion order, start_frame, labels,
//! metadata, split lists and bad input.

use std::path::{Path, PathBuf};

use pdnav_data::loaders::ronin::read_info;
use pdnav_data::loaders::split::{split_list, Split};
use pdnav_data::loaders::{detect, load, Format, LoadOptions};
use pdnav_data::{OrientationSource, Recording, RepairKind};

use crate::synthetic_walk::*;

/// Time of the file's first row (s); `start_frame` = 20 rows (0.1 s) are dropped.
const T0: f64 = 5123.456;
const START_FRAME: usize = 20;

fn root() -> PathBuf {
    fixtures().join("ronin")
}

fn sequence() -> PathBuf {
    root().join("Data").join("a000_1")
}

fn load_ronin(path: &Path) -> pdnav_data::Result<Recording> {
    load(path, Some(Format::Ronin), &LoadOptions::default())
}

#[test]
fn calibrated_imu_and_aligned_game_rv_put_gravity_on_plus_z() {
    assert_eq!(detect(&sequence()).unwrap(), Format::Ronin);
    let rec = load(&sequence(), None, &LoadOptions::default()).unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::Device);
    // start_frame: the first sample is row 20.
    assert!((rec.t[0] - (T0 + START_FRAME as f64 / 200.0)).abs() < 1e-9);
    assert_eq!(rec.len(), 240);
    // Biases and scales removed: the device-frame IMU is what the phone felt.
    let w = worst(&rec, |k| {
        (rec.angular_rate_device[k] - state(rec.t[k] - T0).w_body()).norm()
    });
    assert!(
        w < 2e-3,
        "gyro {w} rad/s off after removing imu_init_gyro_bias"
    );
    let f = worst(&rec, |k| {
        (rec.specific_force_device[k] - state(rec.t[k] - T0).specific_force_body()).norm()
    });
    assert!(f < 0.02, "accelerometer {f} m/s² off after bias and scale");
    // The fixture's start_calibration carries a 0.02 rad tilt error; RoNIN's full init_rotor
    // would tilt every world vector by it (≈ 0.2 m/s² on gravity); the heading-only alignment
    // does not.
    let g = gravity_error(&rec, T0);
    assert!(
        g < 0.03,
        "world specific force {g} m/s² off gravity + motion"
    );
    // The orientation is the IMU phone's, not the harness-mounted Tango phone's.
    let e = orientation_error(&rec, &rec.orientation, T0);
    assert!(e < 1e-3, "{e} rad");
}

#[test]
fn labels_integrate_back_and_agree_with_the_gyro() {
    let rec = load_ronin(&sequence()).unwrap();
    check_labels(&rec, T0);
}

#[test]
fn metadata_and_sources() {
    let rec = load_ronin(&sequence().join("data.hdf5")).unwrap();
    let m = &rec.metadata;
    assert_eq!(
        (m.dataset.as_str(), m.sequence.as_str()),
        ("RoNIN", "a000_1")
    );
    assert_eq!(m.device.as_deref(), Some("asus4"));
    assert_eq!(m.annotation.as_deref(), Some("Tango"));
    assert_eq!(m.placement, None);
    let options = LoadOptions {
        orientation: Some(OrientationSource::GroundTruth),
    };
    let e = load(&sequence(), Some(Format::Ronin), &options)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no ground-truth orientation of the IMU phone"),
        "{e}"
    );
}

#[test]
fn info_json_is_read_with_its_quaternion_w_first() {
    let info = read_info(&sequence().join("info.json")).unwrap();
    assert_eq!(info.start_frame, START_FRAME);
    assert_eq!(
        info.imu_acce_scale,
        nalgebra::Vector3::new(1.01, 0.99, 1.02)
    );
    // The stored [w, x, y, z] = [0.974, 0.193, 0.096, -0.073]: w is the large component.
    assert!((info.start_calibration.w - 0.9737725772747964).abs() < 1e-12);
    assert!((info.start_calibration.i - 0.19290113017092017).abs() < 1e-12);
}

#[test]
fn split_lists_resolve_and_report_missing_sequences() {
    for split in [Split::Train, Split::Val, Split::TestSeen] {
        let l = split_list(Format::Ronin, &root(), split).unwrap();
        assert_eq!(l.require_all().unwrap(), vec![sequence()]);
    }
    let unseen = split_list(Format::Ronin, &root(), Split::TestUnseen).unwrap();
    assert_eq!(unseen.sequences, vec![sequence()]);
    let e = unseen.require_all().unwrap_err().to_string();
    assert!(
        e.contains("list_test_unseen.txt:2:") && e.contains("a999_9"),
        "{e}"
    );
    let e = split_list(Format::Ronin, &root(), Split::Test)
        .unwrap_err()
        .to_string();
    assert!(e.contains("test-seen"), "{e}");
}

fn broken(case: &str) -> PathBuf {
    root().join("broken").join(case)
}

fn error(seq: &Path) -> String {
    load_ronin(seq).unwrap_err().to_string()
}

#[test]
fn broken_hdf5_files_are_errors_naming_file_and_dataset() {
    let e = error(&broken("missing_dataset"));
    assert!(
        e.contains("data.hdf5") && e.contains("pose/tango_ori"),
        "{e}"
    );
    let e = error(&broken("wrong_shape"));
    assert!(e.contains("synced/game_rv") && e.contains("(N, 4)"), "{e}");
    let e = error(&broken("unsorted"));
    assert!(e.contains("data.hdf5: row 31: unsorted"), "{e}");
    let e = error(&broken("nan_run"));
    assert!(e.contains("data.hdf5: row 45: gap"), "{e}");
    let rec = load_ronin(&broken("nan_single")).unwrap();
    let r = &rec.provenance.repairs;
    assert!(
        r.iter()
            .any(|r| r.kind == RepairKind::MissingValues && r.samples == 1),
        "{r:?}"
    );

    let dir = tempfile::tempdir().unwrap();
    copy_dir(&sequence(), dir.path());
    let h5 = dir.path().join("data.hdf5");
    let bytes = std::fs::read(&h5).unwrap();
    std::fs::write(&h5, &bytes[..bytes.len() / 3]).unwrap();
    let e = error(dir.path());
    assert!(e.contains("data.hdf5"), "{e}");
}

#[test]
fn info_json_problems_name_the_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&sequence(), dir.path());
    let info = dir.path().join("info.json");
    let text = std::fs::read_to_string(&info).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json.as_object_mut().unwrap().remove("imu_acce_bias");
    std::fs::write(&info, json.to_string()).unwrap();
    let e = error(dir.path());
    assert!(
        e.contains("info.json") && e.contains("\"imu_acce_bias\""),
        "{e}"
    );
    json["imu_acce_bias"] = serde_json::json!([0.1, 0.2]);
    std::fs::write(&info, json.to_string()).unwrap();
    let e = error(dir.path());
    assert!(e.contains("info.json") && e.contains("3 numbers"), "{e}");
    json["imu_acce_bias"] = serde_json::json!([0.1, 0.2, 0.3]);
    json["start_frame"] = serde_json::json!(100_000);
    std::fs::write(&info, json.to_string()).unwrap();
    let e = error(dir.path());
    assert!(e.contains("info.json") && e.contains("start_frame"), "{e}");
    std::fs::write(&info, "{ not json").unwrap();
    let e = error(dir.path());
    assert!(e.contains("info.json:1:"), "{e}");
    std::fs::remove_file(&info).unwrap();
    let e = error(dir.path());
    assert!(e.contains("info.json"), "{e}");
}
