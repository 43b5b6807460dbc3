//! The TLIO loader on the synthetic fixture (tests/fixtures/tlio): frames, quaternion order,
//! labels (and the file's own velocity column), metadata, split lists and bad input.

use std::path::{Path, PathBuf};

use ndarray::{Array2, Axis, Slice};
use pdnav_data::loaders::split::{split_list, Split};
use pdnav_data::loaders::{detect, load, Format, LoadOptions};
use pdnav_data::{OrientationSource, Recording, RepairKind};

use crate::synthetic_walk::*;

const T0: f64 = 1_234.567_890;
const ID: &str = "1008221029329889";

fn root() -> PathBuf {
    fixtures().join("tlio")
}

fn sequence() -> PathBuf {
    root().join(ID)
}

fn npy(seq: &Path) -> PathBuf {
    seq.join("imu0_resampled.npy")
}

fn load_tlio(path: &Path) -> pdnav_data::Result<Recording> {
    load(path, Some(Format::Tlio), &LoadOptions::default())
}

fn read(seq: &Path) -> Array2<f64> {
    ndarray_npy::read_npy(npy(seq)).unwrap()
}

/// A copy of the sequence whose data array went through `edit`.
fn edited(edit: impl FnOnce(&mut Array2<f64>)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join(ID);
    copy_dir(&sequence(), &seq);
    let mut data = read(&seq);
    edit(&mut data);
    ndarray_npy::write_npy(npy(&seq), &data).unwrap();
    (dir, seq)
}

#[test]
fn world_frame_is_the_files_and_device_frame_is_recovered() {
    assert_eq!(detect(&sequence()).unwrap(), Format::Tlio);
    let rec = load(&sequence(), None, &LoadOptions::default()).unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::GroundTruth);
    assert_eq!(rec.len(), 250);
    assert!((rec.t[0] - T0).abs() < 1e-6);
    let g = gravity_error(&rec, T0);
    assert!(g < 0.02, "{g}");
    // q⁻¹ v with the x, y, z, w quaternion gives back what the IMU measured.
    let f = worst(&rec, |k| {
        (rec.specific_force_device[k] - state(rec.t[k] - T0).specific_force_body()).norm()
    });
    assert!(f < 0.02, "device-frame specific force {f} m/s² off");
    let w = worst(&rec, |k| {
        (rec.angular_rate_device[k] - state(rec.t[k] - T0).w_body()).norm()
    });
    assert!(w < 2e-3, "device-frame gyro {w} rad/s off");
    assert!(orientation_error(&rec, &rec.orientation, T0) < 1e-3);
}

#[test]
fn quaternions_are_read_x_y_z_w() {
    // The same data with the quaternion stored w, x, y, z: the device-frame IMU and the
    // angular-velocity labels then disagree with the truth, which the checks above would catch.
    let (_dir, seq) = edited(|d| {
        // (`ndarray::s!` expands to an `allow(unsafe_code)`, which the workspace forbids.)
        let q = d.slice_axis(Axis(1), Slice::from(7..11)).to_owned();
        d.column_mut(7).assign(&q.column(3));
        d.slice_axis_mut(Axis(1), Slice::from(8..11))
            .assign(&q.slice_axis(Axis(1), Slice::from(0..3)));
    });
    let rec = load_tlio(&seq).unwrap();
    let f = worst(&rec, |k| {
        (rec.specific_force_device[k] - state(rec.t[k] - T0).specific_force_body()).norm()
    });
    assert!(f > 1.0, "{f}");
    let gt = rec.ground_truth.as_ref().unwrap();
    let w = worst(&rec, |k| {
        (gt.angular_velocity[k] - rec.angular_rate_world[k]).norm()
    });
    assert!(w > 0.1, "{w}");
}

#[test]
fn labels_agree_with_the_files_velocity_column() {
    let rec = load_tlio(&sequence()).unwrap();
    check_labels(&rec, T0);
    // Velocity labels from the positions against `vel_World`: the 100 Hz samples fall on every
    // second row.
    let data = read(&sequence());
    let gt = rec.ground_truth.as_ref().unwrap();
    let worst_rel = worst(&rec, |k| {
        let row = data.row(2 * k);
        let v_file = nalgebra::Vector3::new(row[14], row[15], row[16]);
        (gt.velocity[k] - v_file).norm() / v_file.norm()
    });
    assert!(
        worst_rel < 0.01,
        "labels differ from vel_World by {worst_rel} of the speed"
    );
}

#[test]
fn metadata_says_headset_on_the_head() {
    let rec = load_tlio(&npy(&sequence())).unwrap();
    let m = &rec.metadata;
    assert_eq!((m.dataset.as_str(), m.sequence.as_str()), ("TLIO", ID));
    assert_eq!(m.placement.as_deref(), Some("head"));
    assert_eq!(m.annotation.as_deref(), Some("MSCKF"));
}

#[test]
fn split_lists_and_the_device_source() {
    for split in [Split::Train, Split::Val, Split::Test] {
        let l = split_list(Format::Tlio, &root(), split).unwrap();
        assert_eq!(l.require_all().unwrap(), vec![sequence()]);
    }
    assert!(split_list(Format::Tlio, &root(), Split::TestUnseen).is_err());
    let options = LoadOptions {
        orientation: Some(OrientationSource::Device),
    };
    let e = load(&sequence(), Some(Format::Tlio), &options)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no device orientation"), "{e}");
}

fn error(seq: &Path) -> String {
    load_tlio(seq).unwrap_err().to_string()
}

#[test]
fn bad_arrays_are_errors_naming_the_file() {
    let (_dir, seq) = edited(|d| *d = d.slice_axis(Axis(1), Slice::from(0..16)).to_owned());
    let e = error(&seq);
    assert!(
        e.contains("imu0_resampled.npy") && e.contains("16 columns"),
        "{e}"
    );

    let (_dir, seq) = edited(|_| {});
    let bytes = std::fs::read(npy(&seq)).unwrap();
    std::fs::write(npy(&seq), &bytes[..bytes.len() / 2]).unwrap();
    let e = error(&seq);
    assert!(e.contains("imu0_resampled.npy"), "{e}");

    let (_dir, seq) = edited(|d| d.swap([30, 0], [31, 0]));
    let e = error(&seq);
    assert!(e.contains("imu0_resampled.npy: row 31: unsorted"), "{e}");
}

#[test]
fn nan_rows_are_repaired_when_few_and_errors_when_many() {
    let (_dir, seq) = edited(|d| d[[100, 5]] = f64::NAN);
    let rec = load_tlio(&seq).unwrap();
    let r = &rec.provenance.repairs;
    assert!(
        r.iter()
            .any(|r| r.kind == RepairKind::MissingValues && r.samples == 1),
        "{r:?}"
    );
    let (_dir, seq) = edited(|d| {
        d.column_mut(12)
            .slice_axis_mut(Axis(0), Slice::from(200..230))
            .fill(f64::NAN)
    });
    let e = error(&seq);
    assert!(e.contains("imu0_resampled.npy: row 230: gap"), "{e}");
}

#[test]
fn the_description_must_match_the_layout() {
    let (_dir, seq) = edited(|_| {});
    let desc = seq.join("imu0_resampled_description.json");
    let text = std::fs::read_to_string(&desc)
        .unwrap()
        .replace("qxyzw_World_Device", "qwxyz_World_Device");
    std::fs::write(&desc, text).unwrap();
    let e = error(&seq);
    assert!(
        e.contains("imu0_resampled_description.json") && e.contains("qwxyz"),
        "{e}"
    );
    std::fs::remove_file(&desc).unwrap();
    let e = error(&seq);
    assert!(e.contains("imu0_resampled_description.json"), "{e}");
}
