//! The RIDI loader on the synthetic fixture (tests/fixtures/ridi): frames, quaternion order,
//! labels, metadata, split lists and bad input.

use std::path::{Path, PathBuf};

use pdnav_data::loaders::split::{split_list, Split};
use pdnav_data::loaders::{detect, load, ridi, Format, LoadOptions};
use pdnav_data::{OrientationSource, Recording, RepairKind};
use strum::VariantArray;

use crate::synthetic_walk::*;

/// Time of the fixture's first row (s).
const T0: f64 = 81_234_567_890_123e-9;

fn root() -> PathBuf {
    fixtures().join("ridi")
}

fn sequence() -> PathBuf {
    root().join("data_publish_v2").join("dan_bag1")
}

fn load_with(path: &Path, source: Option<OrientationSource>) -> pdnav_data::Result<Recording> {
    load(
        path,
        Some(Format::Ridi),
        &LoadOptions {
            orientation: source,
        },
    )
}

/// A copy of the fixture's data.csv in a temporary folder laid out as a sequence.
fn broken_copy(edit: impl FnMut(usize, &mut Vec<String>)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("dan_bag1");
    copy_dir(&sequence(), &seq);
    edit_csv(&seq.join("processed").join("data.csv"), edit);
    (dir, seq)
}

#[test]
fn device_orientation_puts_gravity_on_plus_z_and_matches_the_truth() {
    assert_eq!(detect(&sequence()).unwrap(), Format::Ridi);
    let rec = load(&sequence(), None, &LoadOptions::default()).unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::Device);
    assert_eq!(rec.len(), 250);
    assert!((rec.t[0] - T0).abs() < 1e-6);
    assert!((rec.provenance.native_rate_hz - 200.0).abs() < 0.01);
    let g = gravity_error(&rec, T0);
    assert!(
        g < 0.02,
        "world specific force is {g} m/s² off gravity + motion"
    );
    // The game rotation vector's world is 1.1 rad off the Tango world; the heading alignment
    // removes it, so the device orientation is the true one.
    let e = orientation_error(&rec, &rec.orientation, T0);
    assert!(e < 1e-3, "device orientation is {e} rad off");
    // Device frame: what the phone measured.
    let f = worst(&rec, |k| {
        (rec.specific_force_device[k] - state(rec.t[k] - T0).specific_force_body()).norm()
    });
    assert!(f < 0.02, "{f}");
    assert!(rec.provenance.repairs.is_empty());
}

#[test]
fn ground_truth_orientation_is_the_tango_orientation() {
    let rec = load_with(
        &sequence().join("processed"),
        Some(OrientationSource::GroundTruth),
    )
    .unwrap();
    assert_eq!(rec.orientation_source, OrientationSource::GroundTruth);
    assert!(gravity_error(&rec, T0) < 0.02);
    let gt = rec.ground_truth.as_ref().unwrap();
    assert!(orientation_error(&rec, &gt.orientation, T0) < 1e-3);
    assert!(orientation_error(&rec, &rec.orientation, T0) < 1e-3);
}

#[test]
fn quaternions_are_read_w_first() {
    // The same file with ori and rv written x, y, z, w under the w, x, y, z names: the world
    // frame the loader builds is then tilted far from the truth, so the test above would fail
    // for a loader that read the order wrong.
    let csv = sequence().join("processed").join("data.csv");
    let groups: Vec<Vec<usize>> = ["ori", "rv"]
        .iter()
        .map(|g| {
            ["w", "x", "y", "z"]
                .iter()
                .map(|c| column(&csv, &format!("{g}_{c}")))
                .collect()
        })
        .collect();
    let (_dir, seq) = broken_copy(|i, f| {
        if i > 0 {
            for g in &groups {
                let (w, x, y, z) = (
                    f[g[0]].clone(),
                    f[g[1]].clone(),
                    f[g[2]].clone(),
                    f[g[3]].clone(),
                );
                f[g[0]] = x;
                f[g[1]] = y;
                f[g[2]] = z;
                f[g[3]] = w;
            }
        }
    });
    for &source in OrientationSource::VARIANTS {
        let rec = load_with(&seq, Some(source)).unwrap();
        let g = gravity_error(&rec, T0);
        assert!(g > 1.0, "{source}: swapped order still gives {g} m/s²");
    }
}

#[test]
fn labels_integrate_back_and_agree_with_the_gyro() {
    let rec = load_with(&sequence(), None).unwrap();
    check_labels(&rec, T0);
}

#[test]
fn metadata_comes_from_the_folder_name() {
    let rec = load_with(&sequence(), None).unwrap();
    let m = &rec.metadata;
    assert_eq!(
        (m.dataset.as_str(), m.sequence.as_str()),
        ("RIDI", "dan_bag1")
    );
    assert_eq!(m.person.as_deref(), Some("dan"));
    assert_eq!(m.placement.as_deref(), Some("bag"));
    assert_eq!(m.annotation.as_deref(), Some("Tango"));
    assert_eq!(m.device.as_deref(), Some(ridi::DEVICE));
}

#[test]
fn split_lists_resolve_and_report_missing_sequences() {
    let train = split_list(Format::Ridi, &root(), Split::Train).unwrap();
    assert_eq!(train.list_file, root().join("train_list.txt"));
    assert_eq!(train.require_all().unwrap(), vec![sequence()]);
    let test = split_list(Format::Ridi, &root(), Split::Test).unwrap();
    assert_eq!(test.sequences, vec![sequence()]);
    assert_eq!(
        (test.missing[0].line, test.missing[0].name.as_str()),
        (2, "hang_leg2")
    );
    let e = test.require_all().unwrap_err().to_string();
    assert!(
        e.contains("test_list.txt:2:") && e.contains("hang_leg2"),
        "{e}"
    );
    assert!(split_list(Format::Ridi, &root(), Split::TestSeen).is_err());
    let e = split_list(Format::Ridi, Path::new("/nonexistent"), Split::Val)
        .unwrap_err()
        .to_string();
    assert!(e.contains("val_list.txt"), "{e}");
}

fn error(seq: &Path) -> String {
    load_with(seq, None).unwrap_err().to_string()
}

#[test]
fn a_missing_column_names_the_file_and_the_column() {
    let csv = sequence().join("processed").join("data.csv");
    let rv_x = column(&csv, "rv_x");
    let (_dir, seq) = broken_copy(|_, f| {
        f.remove(rv_x);
    });
    let e = error(&seq);
    assert!(e.contains("data.csv:1:") && e.contains("\"rv_x\""), "{e}");
}

#[test]
fn a_truncated_file_names_its_last_line() {
    let (_dir, seq) = broken_copy(|_, _| {});
    let csv = seq.join("processed").join("data.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let cut = text.len() - text.lines().last().unwrap().len() / 2 - 1;
    std::fs::write(&csv, &text[..cut]).unwrap();
    let e = error(&seq);
    assert!(
        e.contains("data.csv:501:") && e.contains("truncated"),
        "{e}"
    );
}

#[test]
fn missing_values_are_repaired_when_short_and_errors_when_long() {
    let csv = sequence().join("processed").join("data.csv");
    let acce_y = column(&csv, "acce_y");
    // One NaN row: dropped, bridged and reported.
    let (_dir, seq) = broken_copy(|i, f| {
        if i == 200 {
            f[acce_y] = "nan".into();
        }
    });
    let rec = load_with(&seq, None).unwrap();
    let r = &rec.provenance.repairs;
    assert!(
        r.iter()
            .any(|r| r.kind == RepairKind::MissingValues && r.samples == 1),
        "{r:?}"
    );
    assert!(gravity_error(&rec, T0) < 0.05);
    // 30 empty rows (0.15 s): too long to bridge; the error names the line after the gap.
    let (_dir, seq) = broken_copy(|i, f| {
        if (100..130).contains(&i) {
            f[acce_y].clear();
        }
    });
    let e = error(&seq);
    assert!(e.contains("data.csv:131:") && e.contains("gap"), "{e}");
}

#[test]
fn unsorted_timestamps_and_zero_quaternions_are_errors_naming_the_line() {
    let (_dir, seq) = broken_copy(|_, _| {});
    let csv = seq.join("processed").join("data.csv");
    let mut lines: Vec<String> = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    lines.swap(40, 41);
    std::fs::write(&csv, lines.join("\n")).unwrap();
    let e = error(&seq);
    assert!(e.contains("data.csv:42:") && e.contains("unsorted"), "{e}");

    let ori: Vec<usize> = ["ori_w", "ori_x", "ori_y", "ori_z"]
        .iter()
        .map(|c| column(&csv, c))
        .collect();
    let (_dir, seq) = broken_copy(|i, f| {
        if i == 10 {
            for &j in &ori {
                f[j] = "0".into();
            }
        }
    });
    let e = error(&seq);
    assert!(
        e.contains("data.csv:11:") && e.contains("ori_w,x,y,z"),
        "{e}"
    );
    let e = error(Path::new("/nonexistent/ridi_seq"));
    assert!(e.contains("/nonexistent/ridi_seq"), "{e}");
}
