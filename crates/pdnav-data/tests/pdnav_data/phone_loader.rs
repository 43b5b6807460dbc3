//! The phone-log loader on the synthetic fixture (tests/fixtures/phone/walk_150hz.csv: 6 s at
//! 150 Hz, columns in a mixed order, the quaternion written qx, qy, qz, qw): frames with and
//! without an orientation, labels, aliases and the export mistakes it must catch.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use pdnav_data::loaders::{detect, load, Format, LoadOptions};
use pdnav_data::{OrientationSource, Recording};

use crate::synthetic_walk::*;

const T0: f64 = 100.0;

fn csv() -> PathBuf {
    fixtures().join("phone").join("walk_150hz.csv")
}

fn load_phone(path: &Path) -> pdnav_data::Result<Recording> {
    load(path, Some(Format::Phone), &LoadOptions::default())
}

/// A copy of the fixture rewritten by `edit` (line 0 is the header).
fn edited(edit: impl FnMut(usize, &mut Vec<String>)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("my_walk.csv");
    std::fs::copy(csv(), &path).unwrap();
    edit_csv(&path, edit);
    (dir, path)
}

/// A copy without the columns `names`.
fn without(names: &[&str]) -> (tempfile::TempDir, PathBuf) {
    let mut idx: Vec<usize> = names.iter().map(|n| column(&csv(), n)).collect();
    idx.sort_unstable();
    edited(|_, f| {
        for &j in idx.iter().rev() {
            f.remove(j);
        }
    })
}

#[test]
fn a_log_with_orientation_and_positions() {
    assert!(
        detect(&csv()).is_err(),
        "phone logs are never guessed from the layout"
    );
    let rec = load_phone(&csv()).unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::Device);
    assert!((rec.provenance.native_rate_hz - 150.0).abs() < 0.01);
    assert_eq!(rec.len(), 600);
    let g = gravity_error(&rec, T0);
    assert!(g < 0.03, "{g}");
    // Read by component name, so the x, y, z, w column order did no harm.
    assert!(orientation_error(&rec, &rec.orientation, T0) < 1e-3);
    check_labels(&rec, T0);
    let m = &rec.metadata;
    assert_eq!(
        (m.dataset.as_str(), m.sequence.as_str()),
        ("phone", "walk_150hz")
    );
    assert_eq!((m.person.as_ref(), m.placement.as_ref()), (None, None));
}

#[test]
fn without_orientation_the_attitude_filter_finds_gravity_with_a_free_heading() {
    let (_dir, path) = without(&["qw", "qx", "qy", "qz"]);
    let rec = load_phone(&path).unwrap();
    // Tilt: the estimated "up" in the device frame against the true one. Walking a circle, the
    // sustained centripetal acceleration a_h looks like a tilt of atan(a_h / g) = 4.2° to any
    // accelerometer-based filter; the estimate must stay within 1° of that bound.
    let a_h = state(0.0).a.xy().norm();
    let bound = (a_h / G).atan() + 1f64.to_radians();
    let settled = EDGE;
    let tilt = (settled..rec.len() - EDGE)
        .map(|k| {
            let est = rec.orientation[k].inverse_transform_vector(&Vector3::z());
            let truth = state(rec.t[k] - T0)
                .q
                .inverse_transform_vector(&Vector3::z());
            est.angle(&truth)
        })
        .fold(0.0, f64::max);
    assert!(tilt < bound, "tilt error {}°", tilt.to_degrees());
    // The vertical is right, so world z carries gravity plus the bob.
    let z = (settled..rec.len() - EDGE)
        .map(|k| (rec.specific_force_world[k].z - state(rec.t[k] - T0).a.z - G).abs())
        .fold(0.0, f64::max);
    assert!(z < 0.1 * G, "{z}");
    // Positions still give labels (in their own frame).
    assert!(rec.ground_truth.is_some());
}

#[test]
fn without_positions_there_is_no_ground_truth() {
    let (_dir, path) = without(&["pos_x", "pos_y", "pos_z"]);
    let rec = load_phone(&path).unwrap();
    assert!(rec.ground_truth.is_none());
    assert!(gravity_error(&rec, T0) < 0.03);
}

#[test]
fn aliases_are_accepted_and_clashes_refused() {
    let (_dir, path) = edited(|i, f| {
        if i == 0 {
            for n in f.iter_mut() {
                if let Some(c) = n.strip_prefix("acc_") {
                    *n = format!("ACCEL_{c}");
                }
            }
        }
    });
    assert!(load_phone(&path).is_ok());
    let acc = column(&csv(), "acc_x");
    let (_dir, path) = edited(|i, f| {
        let v = f[acc].clone();
        f.push(if i == 0 { "acce_x".into() } else { v });
    });
    let e = load_phone(&path).unwrap_err().to_string();
    assert!(
        e.contains("my_walk.csv:1:") && e.contains("same quantity"),
        "{e}"
    );
}

#[test]
fn export_mistakes_are_errors_naming_the_file() {
    let time = column(&csv(), "time_s");
    let (_dir, path) = edited(|i, f| {
        if i == 0 {
            f[time] = "timestamp".into();
        }
    });
    let e = load_phone(&path).unwrap_err().to_string();
    assert!(e.contains("my_walk.csv:1:") && e.contains("time_ns"), "{e}");

    let acc: Vec<usize> = ["acc_x", "acc_y", "acc_z"]
        .iter()
        .map(|c| column(&csv(), c))
        .collect();
    let (_dir, path) = edited(|i, f| {
        if i > 0 {
            for &j in &acc {
                f[j] = (f[j].parse::<f64>().unwrap() / 9.81).to_string();
            }
        }
    });
    let e = load_phone(&path).unwrap_err().to_string();
    assert!(e.contains("my_walk.csv") && e.contains("9.81"), "{e}");

    // The inverse (world -> device) quaternion: conjugate it.
    let vector: Vec<usize> = ["qx", "qy", "qz"]
        .iter()
        .map(|c| column(&csv(), c))
        .collect();
    let (_dir, path) = edited(|i, f| {
        if i > 0 {
            for &j in &vector {
                f[j] = (-f[j].parse::<f64>().unwrap()).to_string();
            }
        }
    });
    let e = load_phone(&path).unwrap_err().to_string();
    assert!(e.contains("my_walk.csv") && e.contains("z-up world"), "{e}");

    let (_dir, path) = without(&["qz"]);
    let e = load_phone(&path).unwrap_err().to_string();
    assert!(e.contains("my_walk.csv:1:") && e.contains("\"qz\""), "{e}");
    let (_dir, path) = without(&["gyro_y"]);
    let e = load_phone(&path).unwrap_err().to_string();
    assert!(e.contains("my_walk.csv:1:") && e.contains("gyro_y"), "{e}");

    let (_dir, path) = edited(|_, _| {});
    let mut lines: Vec<String> = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    lines.swap(100, 101);
    std::fs::write(&path, lines.join("\n")).unwrap();
    let e = load_phone(&path).unwrap_err().to_string();
    assert!(
        e.contains("my_walk.csv:102:") && e.contains("unsorted"),
        "{e}"
    );

    let options = LoadOptions {
        orientation: Some(OrientationSource::GroundTruth),
    };
    assert!(load(&csv(), Some(Format::Phone), &options).is_err());
}

/// A minute of a phone lying flat and turning about the vertical at 0.2 rad/s, its gyro reading
/// 0.01 rad/s too much about z, written at 100 Hz with the Earth's field (50 µT, 30° dip) in
/// `mag_x..z` when `field`; returns the log and the true yaw at each row.
fn turning_log(dir: &Path, field: bool) -> (PathBuf, Vec<f64>) {
    let (rate, bias, n) = (0.2, 0.01, 6000);
    let dip = 30f64.to_radians();
    let world = Vector3::new(50.0 * dip.cos(), 0.0, -50.0 * dip.sin());
    let mut text = String::from("time_s,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z");
    if field {
        text.push_str(",mag_x,mag_y,mag_z");
    }
    text.push('\n');
    let mut yaw = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * 0.01;
        yaw.push(rate * t);
        text.push_str(&format!("{t:.2},0,0,{G},0,0,{}", rate + bias));
        if field {
            let q = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rate * t);
            let m = q.inverse() * world;
            text.push_str(&format!(",{},{},{}", m.x, m.y, m.z));
        }
        text.push('\n');
    }
    let path = dir.join(if field {
        "with_field.csv"
    } else {
        "gyro_only.csv"
    });
    std::fs::write(&path, text).unwrap();
    (path, yaw)
}

#[test]
fn magnetometer_columns_hold_the_heading_a_gyro_bias_turns() {
    let dir = tempfile::tempdir().unwrap();
    let final_error = |rec: &Recording, yaw: &[f64]| {
        let k = rec.len() - 1;
        let truth = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw[k]);
        (truth.inverse() * rec.orientation[k])
            .euler_angles()
            .2
            .abs()
            .to_degrees()
    };
    let (plain, yaw) = turning_log(dir.path(), false);
    let rec = load_phone(&plain).unwrap();
    // 0.01 rad/s for a minute: about 34° from the gyro alone.
    assert!(
        final_error(&rec, &yaw) > 25.0,
        "{}",
        final_error(&rec, &yaw)
    );
    assert!(
        rec.provenance.notes[0].contains("heading from the gyro alone"),
        "{:?}",
        rec.provenance.notes
    );
    let (with_field, yaw) = turning_log(dir.path(), true);
    let rec = load_phone(&with_field).unwrap();
    // Held at about bias / heading gain (0.01 / 0.1 rad = 5.7°) while the integral term learns
    // the bias (a time constant of minutes), instead of growing with time.
    assert!(final_error(&rec, &yaw) < 8.0, "{}", final_error(&rec, &yaw));
    assert!(
        rec.provenance.notes[0].contains("corrected by the magnetometer")
            && rec.provenance.notes[0].contains("with_field.csv"),
        "{:?}",
        rec.provenance.notes
    );
    assert_eq!(rec.summary().notes, rec.provenance.notes);
    // With the log's own orientation the field is not used, and that is said.
    let (_d, with_both) = edited(|i, f| {
        f.extend(if i == 0 {
            ["mag_x", "mag_y", "mag_z"].map(String::from)
        } else {
            ["20", "0", "-40"].map(String::from)
        })
    });
    let rec = load_phone(&with_both).unwrap();
    assert!(
        rec.provenance.notes[0].contains("magnetometer columns are not used"),
        "{:?}",
        rec.provenance.notes
    );
    // An incomplete set is an error naming the file.
    let (_d, broken) = edited(|i, f| f.push(if i == 0 { "mag_x".into() } else { "1".into() }));
    let e = load_phone(&broken).unwrap_err().to_string();
    assert!(e.contains("my_walk.csv") && e.contains("mag_y"), "{e}");
}
