//! The Sensor Logger and phyphox loaders on their fixtures (tests/fixtures/phone_apps/README.md:
//! the circle walk of `synthetic_walk` written in each app's documented export layout, every
//! sensor on its own clock), and on exports broken in the ways real ones are.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use pdnav_data::loaders::phyphox;
use pdnav_data::loaders::sensor_logger::{self, Accelerometer, Platform};
use pdnav_data::loaders::{detect, load, Format, LoadOptions};
use pdnav_data::{OrientationSource, Recording, RepairKind};

use crate::synthetic_walk::*;

fn apps() -> PathBuf {
    fixtures().join("phone_apps")
}

fn android() -> PathBuf {
    apps().join("sensor_logger/android")
}

fn ios_zip() -> PathBuf {
    apps().join("sensor_logger/ios.zip")
}

fn phyphox_zip() -> PathBuf {
    apps().join("phyphox/simple_android.zip")
}

fn phyphox_ios() -> PathBuf {
    apps().join("phyphox/simple_ios")
}

fn defaults() -> LoadOptions {
    LoadOptions::default()
}

/// Largest distance between the recording's device-frame specific force (gyro) and the walk's.
fn device_errors(rec: &Recording) -> (f64, f64) {
    let f = worst(rec, |k| {
        (rec.specific_force_device[k] - state(rec.t[k]).specific_force_body()).norm()
    });
    let w = worst(rec, |k| {
        (rec.angular_rate_device[k] - state(rec.t[k]).w_body()).norm()
    });
    (f, w)
}

/// Checks what every loaded walk must show: the 100 Hz grid from `t0` over the span the sensors
/// share, the device-frame IMU of the walk (Android's sign: +g on the up axis), and pdnav's
/// attitude filter's gravity-aligned world (tilt within the bound its accelerometer allows).
fn check_walk(rec: &Recording, t0: f64, samples: usize) {
    assert_eq!(rec.len(), samples);
    assert!((rec.t[0] - t0).abs() < 1e-9, "{}", rec.t[0]);
    assert!(rec.t.windows(2).all(|w| (w[1] - w[0] - 0.01).abs() < 1e-9));
    let (f, w) = device_errors(rec);
    assert!(f < 0.03, "specific force off the walk's by {f} m/s²");
    assert!(w < 0.01, "gyro off the walk's by {w} rad/s");
    assert_eq!(rec.orientation_source, OrientationSource::Device);
    assert!(rec.ground_truth.is_none());
    // A walk on a circle: the centripetal acceleration a_h looks like a tilt of atan(a_h / g).
    let bound = (state(0.0).a.xy().norm() / G).atan() + 1f64.to_radians();
    let tilt = worst(rec, |k| {
        let est = rec.orientation[k].inverse_transform_vector(&Vector3::z());
        est.angle(&state(rec.t[k]).q.inverse_transform_vector(&Vector3::z()))
    });
    assert!(tilt < bound, "tilt error {}°", tilt.to_degrees());
    let z = worst(rec, |k| {
        (rec.specific_force_world[k].z - state(rec.t[k]).a.z - G).abs()
    });
    assert!(z < 0.1 * G, "world z off gravity by {z}");
}

/// The 100 Hz samples from `t0` to `t1` (both sensors' common span).
fn samples(t0: f64, t1: f64) -> usize {
    ((t1 - t0) * 100.0 + 1e-9).floor() as usize + 1
}

/// The last sample time of a fixture stream (generate.py's `times`).
fn last(rate: f64, start: f64, jitter: f64) -> f64 {
    let k = (4.0 * rate).round() - 1.0;
    start + k / rate + jitter * (1.7 * k).sin()
}

#[test]
fn sensor_logger_android_folder_reads_total_acceleration() {
    let path = android();
    assert_eq!(detect(&path).unwrap(), Format::SensorLogger);
    let (rec, d) = sensor_logger::load_with(&path, &defaults()).unwrap();
    // TotalAcceleration.csv 150 Hz from 0.0021 s, Gyroscope.csv 100 Hz from -0.0043 s.
    let end = last(150.0, 0.0021, 1e-4).min(last(100.0, -0.0043, 2e-4));
    check_walk(&rec, 0.0021, samples(0.0021, end));
    assert_eq!(d.platform, Some(Platform::Android));
    assert_eq!(d.accelerometer, Accelerometer::Total);
    assert!(!d.ios_sign);
    assert_eq!(d.gyroscope, sensor_logger::GYROSCOPE);
    assert_eq!(d.app_version.as_deref(), Some("1.63.0"));
    let rates: Vec<(&str, f64)> = d.rates.iter().map(|(n, r)| (n.as_str(), *r)).collect();
    assert_eq!(rates[0].0, "TotalAcceleration.csv");
    assert!((rates[0].1 - 150.0).abs() < 1.0 && (rates[1].1 - 100.0).abs() < 1.0);
    assert!((rec.provenance.native_rate_hz - 100.0).abs() < 1.0);
    assert!(rec.provenance.repairs.is_empty());
    assert!(d
        .notes
        .iter()
        .any(|n| n.contains("Orientation.csv not used")));
    let m = &rec.metadata;
    assert_eq!(
        (m.dataset.as_str(), m.sequence.as_str(), m.device.as_deref()),
        ("Sensor Logger", "android", Some("Pixel 7"))
    );
    assert_eq!(
        load(&path, None, &defaults()).unwrap(),
        rec,
        "load detects and gives the same"
    );
}

#[test]
fn sensor_logger_ios_zip_sums_acceleration_and_gravity_with_the_ios_sign() {
    let path = ios_zip();
    assert_eq!(detect(&path).unwrap(), Format::SensorLogger);
    let (rec, d) = sensor_logger::load_with(&path, &defaults()).unwrap();
    let end = last(100.0, 0.0093, 1e-5).min(last(100.0, 0.0141, 1e-5));
    check_walk(&rec, 0.0141, samples(0.0141, end));
    assert_eq!(
        (d.platform, d.standardised),
        (Some(Platform::Ios), Some(false))
    );
    assert!(d.ios_sign);
    assert_eq!(d.accelerometer, Accelerometer::UserPlusGravity);
    assert!(d.notes.iter().any(|n| n.contains("negated")));
    assert_eq!(rec.metadata.sequence, "ios");
    assert!(rec.provenance.files[0].ends_with("ios.zip/Accelerometer.csv"));
}

#[test]
fn sensor_logger_android_without_total_acceleration_sums_the_parts() {
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&android(), dir.path());
    std::fs::remove_file(dir.path().join("TotalAcceleration.csv")).unwrap();
    let (rec, d) = sensor_logger::load_with(dir.path(), &defaults()).unwrap();
    assert_eq!(d.accelerometer, Accelerometer::UserPlusGravity);
    assert!(!d.ios_sign);
    let (f, _) = device_errors(&rec);
    assert!(f < 0.03, "{f}");
    // Without the platform, Android's TotalAcceleration.csv still tells the sign; without either
    // the sign cannot be told.
    std::fs::remove_file(dir.path().join("Metadata.csv")).unwrap();
    let e = load(dir.path(), Some(Format::SensorLogger), &defaults())
        .unwrap_err()
        .to_string();
    assert!(e.contains("Metadata.csv") && e.contains("sign"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&android(), dir.path());
    std::fs::remove_file(dir.path().join("Metadata.csv")).unwrap();
    let (_, d) = sensor_logger::load_with(dir.path(), &defaults()).unwrap();
    assert_eq!((d.platform, d.ios_sign), (None, false));
}

#[test]
fn phyphox_android_zip_semicolons_and_decimal_commas() {
    let path = phyphox_zip();
    assert_eq!(detect(&path).unwrap(), Format::Phyphox);
    let (rec, d) = phyphox::load_with(&path, &defaults()).unwrap();
    let end = last(125.0, 0.0034, 1e-4).min(last(100.0, 0.0071, 1e-4));
    check_walk(&rec, 0.0071, samples(0.0071, end));
    assert_eq!(d.separator, ';');
    assert!((d.rates[0] - 125.0).abs() < 1.0 && (d.rates[1] - 100.0).abs() < 1.0);
    assert_eq!(d.app_version.as_deref(), Some("1.2.0"));
    assert!(d
        .accelerometer
        .ends_with("simple_android.zip/Accelerometer.csv"));
    let m = &rec.metadata;
    assert_eq!(
        (m.dataset.as_str(), m.sequence.as_str(), m.device.as_deref()),
        ("phyphox", "simple_android", Some("google Pixel 7"))
    );
}

#[test]
fn phyphox_ios_folder_reads_its_column_names() {
    let path = phyphox_ios();
    assert_eq!(detect(&path).unwrap(), Format::Phyphox);
    let (rec, d) = phyphox::load_with(&path, &defaults()).unwrap();
    let end = last(100.0, 0.0052, 1e-5).min(last(100.0, 0.0108, 1e-5));
    check_walk(&rec, 0.0108, samples(0.0108, end));
    assert_eq!(d.separator, ',');
    assert_eq!(rec.metadata.device.as_deref(), Some("Apple iPhone14,5"));
    // Android's simple experiment names its gravity set's columns as the accelerometer's: a
    // Gravity.csv beside it is left out, not taken for a second accelerometer.
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&path, dir.path());
    let gravity = std::fs::read_to_string(path.join("Accelerometer.csv"))
        .unwrap()
        .replace("\"X (m/s^2)\",\"Y (m/s^2)\",\"Z (m/s^2)\"", GRAVITY_NAMES);
    std::fs::write(dir.path().join("Gravity.csv"), gravity).unwrap();
    assert_eq!(
        phyphox::load(dir.path(), &defaults()).unwrap().len(),
        rec.len()
    );
}

const GRAVITY_NAMES: &str =
    "\"Acceleration x (m/s^2)\",\"Acceleration y (m/s^2)\",\"Acceleration z (m/s^2)\"";

#[test]
fn a_single_phyphox_csv_is_detected_and_needs_a_gyroscope() {
    let path = apps().join("phyphox/acceleration_with_g.csv");
    assert_eq!(detect(&path).unwrap(), Format::Phyphox);
    let e = load(&path, None, &defaults()).unwrap_err().to_string();
    assert!(
        e.contains("acceleration_with_g.csv") && e.contains("no gyroscope"),
        "{e}"
    );
}

#[test]
fn at_rest_gravity_is_plus_g_on_the_axis_pointing_up() {
    // A phone lying flat, screen up, for 3 s: each app's files as its docs describe them.
    let rest = |f: &dyn Fn(usize) -> [f64; 3]| -> String {
        let mut s = String::from("time,seconds_elapsed,z,y,x\n");
        for k in 0..300 {
            let t = k as f64 / 100.0;
            let [x, y, z] = f(k);
            s.push_str(&format!(
                "{},{t},{z},{y},{x}\n",
                1_700_000_000_000_000_000u64 + k as u64 * 10_000_000
            ));
        }
        s
    };
    let meta = |platform: &str, standardised: bool| {
        format!("version,platform,standardisation\n3,{platform},{standardised}\n")
    };
    let g = sensor_logger::APP_G_M_S2;
    let gyro = rest(&|_| [0.0, 0.0, 0.0]);
    let cases: Vec<(&str, Vec<(&str, String)>)> = vec![
        (
            "iOS, not standardised",
            vec![
                ("Metadata.csv", meta("ios", false)),
                ("Accelerometer.csv", rest(&|_| [0.0, 0.0, 0.0])),
                ("Gravity.csv", rest(&|_| [0.0, 0.0, -g])),
            ],
        ),
        (
            "iOS, standardised",
            vec![
                ("Metadata.csv", meta("ios", true)),
                ("Accelerometer.csv", rest(&|_| [0.0, 0.0, 0.0])),
                ("Gravity.csv", rest(&|_| [0.0, 0.0, g])),
            ],
        ),
        (
            "iOS, raw accelerometer in g",
            vec![
                ("Metadata.csv", meta("ios", false)),
                ("AccelerometerUncalibrated.csv", rest(&|_| [0.0, 0.0, -1.0])),
            ],
        ),
        (
            "Android",
            vec![
                ("Metadata.csv", meta("android", false)),
                ("TotalAcceleration.csv", rest(&|_| [0.0, 0.0, g])),
            ],
        ),
    ];
    for (case, files) in cases {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in files.iter().chain([&("Gyroscope.csv", gyro.clone())]) {
            std::fs::write(dir.path().join(name), text).unwrap();
        }
        let rec = load(dir.path(), None, &defaults()).unwrap();
        let mean = rec.specific_force_device.iter().sum::<Vector3<f64>>() / rec.len() as f64;
        assert!(
            (mean - Vector3::new(0.0, 0.0, g)).norm() < 1e-6,
            "{case}: {mean:?}"
        );
        let world = rec.mean_world_specific_force();
        assert!(
            (world - Vector3::new(0.0, 0.0, g)).norm() < 1e-6,
            "{case}: {world:?}"
        );
    }
    // phyphox: m/s² with the Android sign on both platforms.
    let dir = tempfile::tempdir().unwrap();
    let set = |names: &str, v: [f64; 3]| {
        let mut s = format!("\"Time (s)\";{names}\n");
        for k in 0..300 {
            let row = [k as f64 / 100.0, v[0], v[1], v[2]];
            let fields: Vec<String> = row
                .iter()
                .map(|x| format!("{x:.9E}").replace('.', ","))
                .collect();
            s.push_str(&fields.join(";"));
            s.push('\n');
        }
        s
    };
    std::fs::write(
        dir.path().join("Accelerometer.csv"),
        set(&GRAVITY_NAMES.replace(',', ";"), [0.0, 0.0, 9.81]),
    )
    .unwrap();
    std::fs::write(
        dir.path().join("Gyroscope.csv"),
        set(
            "\"Gyroscope x (rad/s)\";\"Gyroscope y (rad/s)\";\"Gyroscope z (rad/s)\"",
            [0.0; 3],
        ),
    )
    .unwrap();
    let rec = load(dir.path(), None, &defaults()).unwrap();
    assert!((rec.mean_world_specific_force() - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-6);
}

/// A copy of the Sensor Logger Android folder with `file` rewritten by `edit` (line 0: header).
fn edited_android(
    file: &str,
    edit: impl FnMut(usize, &mut Vec<String>),
) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("walk");
    copy_dir(&android(), &root);
    edit_csv(&root.join(file), edit);
    (dir, root)
}

fn error(path: &Path) -> String {
    load(path, None, &defaults()).unwrap_err().to_string()
}

#[test]
fn broken_sensor_logger_exports_are_errors_naming_file_and_problem() {
    // A truncated file: the last line cut short.
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&android(), dir.path());
    let gyro = dir.path().join("Gyroscope.csv");
    let text = std::fs::read_to_string(&gyro).unwrap();
    let cut = text.trim_end().rfind(',').unwrap();
    std::fs::write(&gyro, &text[..cut]).unwrap();
    let e = error(dir.path());
    assert!(
        e.contains("Gyroscope.csv:401:") && e.contains("truncated"),
        "{e}"
    );

    // No gyroscope at all.
    std::fs::remove_file(&gyro).unwrap();
    let e = error(dir.path());
    assert!(
        e.contains("no Gyroscope.csv") && e.contains("enable the Gyroscope"),
        "{e}"
    );

    // Unsorted times.
    let (_dir, root) = edited_android("TotalAcceleration.csv", |_, _| {});
    let path = root.join("TotalAcceleration.csv");
    let mut lines: Vec<String> = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    lines.swap(50, 51);
    std::fs::write(&path, lines.join("\n")).unwrap();
    let e = error(&root);
    assert!(
        e.contains("TotalAcceleration.csv:52:") && e.contains("unsorted"),
        "{e}"
    );

    // A wrong header.
    let (_dir, root) = edited_android("Gyroscope.csv", |i, f| {
        if i == 0 {
            f[4] = "X_axis".into();
        }
    });
    let e = error(&root);
    assert!(
        e.contains("Gyroscope.csv:1:") && e.contains("no column \"x\""),
        "{e}"
    );

    // A value that is not a number, and one that is infinite.
    for bad in ["abc", "inf"] {
        let (_dir, root) = edited_android("Gyroscope.csv", |i, f| {
            if i == 30 {
                f[3] = bad.into();
            }
        });
        let e = error(&root);
        assert!(
            e.contains("Gyroscope.csv:31:") && e.contains("\"y\""),
            "{e}"
        );
    }

    // NaN: one row is dropped and reported; a run longer than 0.2 s is an error.
    let (_dir, root) = edited_android("Gyroscope.csv", |i, f| {
        if i == 30 {
            f[2] = "NaN".into();
        }
    });
    let rec = load(&root, None, &defaults()).unwrap();
    let r: Vec<_> = rec
        .provenance
        .repairs
        .iter()
        .map(|r| (r.kind, r.samples, r.file.ends_with("Gyroscope.csv")))
        .collect();
    assert_eq!(
        r,
        [
            (RepairKind::MissingValues, 1, true),
            (RepairKind::TimestampGap, 1, true)
        ]
    );
    let (_dir, root) = edited_android("Gyroscope.csv", |i, f| {
        if (30..60).contains(&i) {
            f[2] = "NaN".into();
        }
    });
    let e = error(&root);
    assert!(e.contains("Gyroscope.csv:61:") && e.contains("gap"), "{e}");

    // A row repeated exactly (the app's documented duplicates) is dropped and reported.
    let (_dir, root) = edited_android("TotalAcceleration.csv", |_, _| {});
    let path = root.join("TotalAcceleration.csv");
    let mut lines: Vec<String> = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    let copy = lines[40].clone();
    lines.insert(41, copy);
    std::fs::write(&path, lines.join("\n")).unwrap();
    let rec = load(&root, None, &defaults()).unwrap();
    let r = &rec.provenance.repairs;
    assert_eq!((r[0].kind, r[0].samples), (RepairKind::HeldSamples, 1));

    // Too slow: every third gyro row kept (33 Hz).
    let (_dir, root) = edited_android("Gyroscope.csv", |_, _| {});
    let path = root.join("Gyroscope.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let kept: Vec<&str> = text
        .lines()
        .enumerate()
        .filter(|(i, _)| *i == 0 || i % 3 == 1)
        .map(|(_, l)| l)
        .collect();
    std::fs::write(&path, kept.join("\n")).unwrap();
    let e = error(&root);
    assert!(e.contains("Gyroscope.csv") && e.contains("33.3 Hz"), "{e}");

    // Clocks that do not overlap.
    let (_dir, root) = edited_android("Gyroscope.csv", |i, f| {
        if i > 0 {
            f[1] = (f[1].parse::<f64>().unwrap() + 10.0).to_string();
        }
    });
    let e = error(&root);
    assert!(
        e.contains("in common") && e.contains("Gyroscope.csv"),
        "{e}"
    );

    // Acceleration without gravity alone.
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&android(), dir.path());
    for f in ["TotalAcceleration.csv", "Gravity.csv"] {
        std::fs::remove_file(dir.path().join(f)).unwrap();
    }
    let e = error(dir.path());
    assert!(
        e.contains("Accelerometer.csv") && e.contains("without gravity"),
        "{e}"
    );

    // An unknown platform.
    let (_dir, root) = edited_android("Metadata.csv", |i, f| {
        if i == 1 {
            f[5] = "symbian".into();
        }
    });
    let e = error(&root);
    assert!(
        e.contains("Metadata.csv:2:") && e.contains("symbian"),
        "{e}"
    );

    // No ground truth to take the orientation from.
    let options = LoadOptions {
        orientation: Some(OrientationSource::GroundTruth),
    };
    assert!(load(&android(), None, &options).is_err());
}

#[test]
fn broken_zips_are_errors_naming_the_archive() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(ios_zip()).unwrap();
    let cut = dir.path().join("cut.zip");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = load(&cut, Some(Format::SensorLogger), &defaults())
        .unwrap_err()
        .to_string();
    assert!(e.contains("cut.zip") && e.contains("zip archive"), "{e}");
    assert!(detect(&cut).is_err());

    // The same files in one folder inside the zip (as some zip tools write them), but no
    // Metadata.csv: the iOS sign cannot be told.
    let mut archive = zip::ZipArchive::new(std::fs::File::open(ios_zip()).unwrap()).unwrap();
    let nested = dir.path().join("nested.zip");
    let mut writer = zip::ZipWriter::new(std::fs::File::create(&nested).unwrap());
    let options =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().unwrap().to_string();
        let mut text = Vec::new();
        std::io::Read::read_to_end(&mut entry, &mut text).unwrap();
        if name != "Metadata.csv" {
            writer.start_file(format!("rec/{name}"), options).unwrap();
            writer.write_all(&text).unwrap();
        }
    }
    writer.finish().unwrap();
    assert_eq!(detect(&nested).unwrap(), Format::SensorLogger);
    let e = load(&nested, None, &defaults()).unwrap_err().to_string();
    assert!(
        e.contains("nested.zip") && e.contains("no Metadata.csv"),
        "{e}"
    );
}

#[test]
fn broken_phyphox_exports_are_errors_naming_file_and_problem() {
    let edited = |file: &str, edit: &dyn Fn(String) -> String| {
        let dir = tempfile::tempdir().unwrap();
        copy_dir(&phyphox_ios(), dir.path());
        let path = dir.path().join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, edit(text)).unwrap();
        dir
    };
    // Truncated.
    let dir = edited("Gyroscope.csv", &|t| {
        let cut = t.rfind(',').unwrap();
        t[..cut].to_string()
    });
    let e = error(dir.path());
    assert!(
        e.contains("Gyroscope.csv:401:") && e.contains("truncated"),
        "{e}"
    );
    // No gyroscope.
    let dir = edited("Gyroscope.csv", &|t| t);
    std::fs::remove_file(dir.path().join("Gyroscope.csv")).unwrap();
    let e = error(dir.path());
    assert!(e.contains("no gyroscope"), "{e}");
    // Unsorted.
    let dir = edited("Accelerometer.csv", &|t| {
        let mut lines: Vec<&str> = t.lines().collect();
        lines.swap(10, 11);
        lines.join("\n")
    });
    let e = error(dir.path());
    assert!(
        e.contains("Accelerometer.csv:12:") && e.contains("unsorted"),
        "{e}"
    );
    // A wrong header: one gyroscope column renamed.
    let dir = edited("Gyroscope.csv", &|t| t.replacen("Z (rad/s)", "Zed", 1));
    let e = error(dir.path());
    assert!(
        e.contains("Gyroscope.csv:1:") && e.contains("\"Z (rad/s)\""),
        "{e}"
    );
    // Not a number.
    let dir = edited("Accelerometer.csv", &|t| {
        let mut lines: Vec<String> = t.lines().map(str::to_owned).collect();
        lines[20] = lines[20].replacen("E0", "E0x", 1);
        lines.join("\n")
    });
    let e = error(dir.path());
    assert!(e.contains("Accelerometer.csv:21:"), "{e}");
    // In g instead of m/s² (an edited file).
    let dir = edited("Accelerometer.csv", &|t| {
        let mut out = Vec::new();
        for (i, line) in t.lines().enumerate() {
            if i == 0 {
                out.push(line.to_string());
                continue;
            }
            let mut f: Vec<String> = line.split(',').map(str::to_owned).collect();
            for v in f.iter_mut().skip(1) {
                *v = format!("{:.9E}", v.parse::<f64>().unwrap() / 9.81);
            }
            out.push(f.join(","));
        }
        out.join("\n")
    });
    let e = error(dir.path());
    assert!(e.contains("Accelerometer.csv") && e.contains("9.81"), "{e}");
}

#[test]
fn formats_are_named_and_exports_told_apart() {
    assert_eq!(
        "sensor-logger".parse::<Format>().unwrap(),
        Format::SensorLogger
    );
    assert_eq!(
        "Sensor Logger".parse::<Format>().unwrap(),
        Format::SensorLogger
    );
    assert_eq!("phyphox".parse::<Format>().unwrap(), Format::Phyphox);
    assert_eq!(Format::SensorLogger.name(), "sensor-logger");
    // One folder holding both apps' files is refused, not guessed.
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&phyphox_ios(), dir.path());
    std::fs::copy(
        android().join("Gyroscope.csv"),
        dir.path().join("TotalAcceleration.csv"),
    )
    .unwrap();
    let e = detect(dir.path()).unwrap_err().to_string();
    assert!(e.contains("both"), "{e}");
    // Each loader, named with --format, says when an export is not its app's.
    let e = load(&phyphox_ios(), Some(Format::SensorLogger), &defaults())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no Sensor Logger sensor file"), "{e}");
    let e = load(&android(), Some(Format::Phyphox), &defaults())
        .unwrap_err()
        .to_string();
    assert!(e.contains("no phyphox CSV"), "{e}");
    // A folder of other CSVs is neither.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("Gyroscope.csv"), "a,b\n1,2\n").unwrap();
    assert!(detect(dir.path()).is_err());
}

/// `Magnetometer.csv` in Sensor Logger's layout: the Earth's field (50 µT, 30° dip) as the
/// walk's phone sees it, at `rate` Hz over the fixture's 4 s.
fn write_magnetometer(dir: &Path, rate: f64) {
    let dip = 30f64.to_radians();
    let world = Vector3::new(50.0 * dip.cos(), 0.0, -50.0 * dip.sin());
    let mut text = String::from("time,seconds_elapsed,z,y,x\n");
    for k in 0..(4.0 * rate) as usize {
        let s = k as f64 / rate;
        let m = state(s).q.inverse_transform_vector(&world);
        let ns = 1_700_000_000_000_000_000u64 + (s * 1e9) as u64;
        text.push_str(&format!("{ns},{s},{},{},{}\n", m.z, m.y, m.x));
    }
    std::fs::write(dir.join(sensor_logger::MAGNETOMETER), text).unwrap();
}

#[test]
fn sensor_logger_magnetometer_steers_the_heading_and_is_said_so() {
    let (rec_plain, d_plain) = sensor_logger::load_with(&android(), &defaults()).unwrap();
    assert!(
        d_plain
            .notes
            .iter()
            .any(|n| n.contains("no Magnetometer.csv") && n.contains("enable the Magnetometer")),
        "{:?}",
        d_plain.notes
    );
    assert_eq!(rec_plain.provenance.notes, d_plain.notes);
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&android(), dir.path());
    // 50 Hz: too slow for the network's input, enough for the heading.
    write_magnetometer(dir.path(), 50.0);
    let (rec, d) = sensor_logger::load_with(dir.path(), &defaults()).unwrap();
    assert!(
        d.notes
            .iter()
            .any(|n| n.contains("corrected by the magnetometer") && n.contains("Magnetometer.csv")),
        "{:?}",
        d.notes
    );
    // The same IMU and the same gravity-aligned world: only the heading may differ.
    assert_eq!(rec.specific_force_device, rec_plain.specific_force_device);
    check_walk(&rec, rec_plain.t[0], rec_plain.len());
    // A broken magnetometer file is an error naming it and its line, as any sensor file.
    edit_csv(&dir.path().join(sensor_logger::MAGNETOMETER), |i, f| {
        if i == 7 {
            f[2] = "north".into();
        }
    });
    let e = error(dir.path());
    assert!(e.contains("Magnetometer.csv") && e.contains("8"), "{e}");
}
