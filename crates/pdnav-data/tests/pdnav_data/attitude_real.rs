//! pdnav's attitude filter (`pdnav_data::attitude`) on the device-frame IMU of every shared
//! recording with a ground-truth orientation (skipped where absent; a data set whose format is
//! not detected yet is skipped with a message): its tilt error and heading drift against the
//! ground truth, with and without the magnetometer where the data have one, without the gyro
//! bias learned at rest, and OxIOD's own CoreMotion attitude beside it. The table printed with
//! `--nocapture` is docs/DATA.md's "The attitude filter".

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::io::shared_data::shared_data_or_skip;
use pdnav_core::trajectory::yaw;
use pdnav_data::attitude::{estimate_attitude, AttitudeConfig, AttitudeEstimate};
use pdnav_data::{detect, load, Format, LoadOptions, OrientationSource, Recording};

use crate::real_data::oxiod_imu_files;

const DT: f64 = 1.0 / pdnav_data::RECORDING_RATE_HZ;
/// Samples averaged for the heading offset at the start and at the end (1 s).
const EDGE: usize = 100;

/// Tilt and heading errors of one orientation series against the ground truth.
#[derive(Debug, Clone, Copy)]
struct Score {
    tilt_median_deg: f64,
    tilt_p95_deg: f64,
    /// Heading offset (ground truth against estimate) at the end minus at the start (°).
    drift_deg: f64,
    /// Largest |offset − offset at the start| (°).
    max_drift_deg: f64,
    minutes: f64,
}

impl Score {
    fn drift_per_minute(&self) -> f64 {
        self.drift_deg.abs() / self.minutes
    }
}

fn percentile(mut x: Vec<f64>, p: f64) -> f64 {
    let k = ((x.len() - 1) as f64 * p).round() as usize;
    *x.select_nth_unstable_by(k, f64::total_cmp).1
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

fn score(est: &[UnitQuaternion<f64>], gt: &[UnitQuaternion<f64>]) -> Score {
    let n = est.len().min(gt.len());
    let tilt: Vec<f64> = (0..n)
        .map(|k| {
            let a = est[k].inverse_transform_vector(&Vector3::z());
            let b = gt[k].inverse_transform_vector(&Vector3::z());
            a.angle(&b).to_degrees()
        })
        .collect();
    // The heading of the world-to-world offset, unwrapped.
    let mut offset = Vec::with_capacity(n);
    let mut last = 0.0;
    for k in 0..n {
        let o = yaw(&(gt[k] * est[k].inverse()));
        let unwrapped = if k == 0 { o } else { last + wrap(o - last) };
        offset.push(unwrapped);
        last = unwrapped;
    }
    let edge = EDGE.min(n / 4).max(1);
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let start = mean(&offset[..edge]);
    let end = mean(&offset[n - edge..]);
    Score {
        tilt_median_deg: percentile(tilt.clone(), 0.5),
        tilt_p95_deg: percentile(tilt, 0.95),
        drift_deg: (end - start).to_degrees(),
        max_drift_deg: offset
            .iter()
            .map(|o| (o - start).abs().to_degrees())
            .fold(0.0, f64::max),
        minutes: n as f64 * DT / 60.0,
    }
}

/// One recording: its device-frame IMU, ground truth and, where measured, magnetic field on the
/// recording's grid, and the data set's own fused orientation where it has one.
struct Case {
    dataset: &'static str,
    name: String,
    rec: Recording,
    magnet: Option<Vec<Vector3<f64>>>,
    own: Option<(&'static str, Vec<UnitQuaternion<f64>>)>,
}

fn read_rows(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

/// OxIOD's magnetic field (imuN.csv columns 13-15, µT) on the recording's samples: the rows are
/// paired with the samples by the gyro columns (the loader drops the rows that lose their
/// Vicon partner to the lag and keeps the rest, one per sample).
fn oxiod_magnet(imu: &Path, rec: &Recording) -> Vec<Vector3<f64>> {
    let rows = read_rows(imu);
    let v = |r: &[f64], at: usize| Vector3::new(r[at], r[at + 1], r[at + 2]);
    let probe = 2000.min(rec.len());
    let mismatch = |first: usize| {
        (0..probe)
            .map(|k| (v(&rows[first + k], 4) - rec.angular_rate_device[k]).norm())
            .filter(|d| d.is_finite())
            .sum::<f64>()
            / probe as f64
    };
    let first = (0..=30)
        .filter(|&f| f + rec.len() <= rows.len())
        .min_by(|&a, &b| mismatch(a).total_cmp(&mismatch(b)))
        .expect("OxIOD rows for every sample");
    assert!(
        mismatch(first) < 1e-3,
        "{}: rows and samples do not pair ({})",
        imu.display(),
        mismatch(first)
    );
    (0..rec.len()).map(|k| v(&rows[first + k], 13)).collect()
}

/// ADVIO's magnetic field (iphone/magnetometer.csv: t, x, y, z in µT, uncalibrated, on the
/// IMU's clock, which is the recording's) interpolated linearly onto the recording's samples.
fn advio_magnet(folder: &Path, rec: &Recording) -> Option<Vec<Vector3<f64>>> {
    let path = folder.join("iphone").join("magnetometer.csv");
    if !path.is_file() {
        return None;
    }
    let rows: Vec<Vec<f64>> = read_rows(&path)
        .into_iter()
        .filter(|r| r.len() >= 4 && r.iter().all(|v| v.is_finite()))
        .collect();
    let mut j = 0;
    let out = rec
        .t
        .iter()
        .map(|&t| {
            while j + 2 < rows.len() && rows[j + 1][0] <= t {
                j += 1;
            }
            let (a, b) = (&rows[j], &rows[j + 1]);
            let u = ((t - a[0]) / (b[0] - a[0])).clamp(0.0, 1.0);
            let v = |r: &[f64]| Vector3::new(r[1], r[2], r[3]);
            v(a) * (1.0 - u) + v(b) * u
        })
        .collect();
    Some(out)
}

fn load_default(path: &Path) -> Recording {
    load(path, None, &LoadOptions::default()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The sequence folders under `root/<dir>`, or none (with a message) where the data set is
/// absent or its format is not detected yet.
fn detected_folders(root: &Path, dir: &str) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
        eprintln!("SKIPPED {dir}: not in {}", root.display());
        return Vec::new();
    };
    let mut out: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir())
        .collect();
    out.sort();
    if let Some(first) = out.first() {
        if let Err(e) = detect(first) {
            eprintln!("SKIPPED {dir}: its format is not known yet ({e})");
            return Vec::new();
        }
    }
    out
}

fn cases(root: &Path) -> Vec<Case> {
    let mut out = Vec::new();
    for imu in oxiod_imu_files(root) {
        let rec = load(
            &imu,
            Some(Format::Oxiod),
            &LoadOptions {
                orientation: Some(OrientationSource::Device),
            },
        )
        .unwrap_or_else(|e| panic!("{}: {e}", imu.display()));
        let magnet = Some(oxiod_magnet(&imu, &rec));
        let own = Some(("CoreMotion", rec.orientation.clone()));
        out.push(Case {
            dataset: "OxIOD",
            name: rec.metadata.sequence.clone(),
            rec,
            magnet,
            own,
        });
    }
    for dir in detected_folders(root, "euroc") {
        let rec = load_default(&dir);
        out.push(Case {
            dataset: "EuRoC",
            name: rec.metadata.sequence.clone(),
            rec,
            magnet: None,
            own: None,
        });
    }
    for (dataset, dir) in [("ADVIO", "advio"), ("TUM-VI", "tumvi")] {
        for folder in detected_folders(root, dir) {
            let rec = load_default(&folder);
            let magnet = if dataset == "ADVIO" {
                advio_magnet(&folder, &rec)
            } else {
                None
            };
            out.push(Case {
                dataset,
                name: rec.metadata.sequence.clone(),
                rec,
                magnet,
                own: None,
            });
        }
    }
    out
}

fn estimate(case: &Case, config: &AttitudeConfig, magnet: bool) -> AttitudeEstimate {
    let m = if magnet { case.magnet.as_deref() } else { None };
    estimate_attitude(
        config,
        &case.rec.specific_force_device,
        &case.rec.angular_rate_device,
        m,
        DT,
    )
}

fn run(case: &Case, config: &AttitudeConfig, magnet: bool) -> Vec<UnitQuaternion<f64>> {
    estimate(case, config, magnet).orientation
}

fn row(case: &Case, variant: &str, s: &Score) {
    eprintln!(
        "| {} | {} | {:.1} | {variant} | {:.2} | {:.2} | {:+.1} | {:.1} | {:.1} |",
        case.dataset,
        case.name,
        s.minutes,
        s.tilt_median_deg,
        s.tilt_p95_deg,
        s.drift_deg,
        s.drift_per_minute(),
        s.max_drift_deg
    );
}

/// Distance (m/s²) of the mean specific force rotated by the ground truth from (0, 0, g): a
/// ground truth whose world is not gravity-aligned (z up) has no tilt or heading to compare.
fn ground_truth_gravity_error(rec: &Recording, gt: &[UnitQuaternion<f64>]) -> f64 {
    let n = gt.len().min(rec.len());
    let mean = (0..n)
        .map(|k| gt[k] * rec.specific_force_device[k])
        .sum::<Vector3<f64>>()
        / n as f64;
    (mean - Vector3::new(0.0, 0.0, 9.81)).norm()
}

/// Per data set: the median over its recordings of the tilt median and p95, and the median and
/// largest heading drift per minute.
fn summary(label: &str, scores: &[Score]) {
    if scores.is_empty() {
        return;
    }
    let median = |f: &dyn Fn(&Score) -> f64| {
        let mut x: Vec<f64> = scores.iter().map(f).collect();
        x.sort_by(f64::total_cmp);
        let m = x.len() / 2;
        if x.len() % 2 == 1 {
            x[m]
        } else {
            0.5 * (x[m - 1] + x[m])
        }
    };
    let max = scores
        .iter()
        .map(Score::drift_per_minute)
        .fold(0.0, f64::max);
    eprintln!(
        "| {label} | {} | {:.2} | {:.2} | {:.1} | {:.1} |",
        scores.len(),
        median(&|s| s.tilt_median_deg),
        median(&|s| s.tilt_p95_deg),
        median(&|s| s.drift_per_minute()),
        max
    );
}

#[test]
fn the_attitude_filter_against_the_ground_truth_of_every_real_data_set() {
    let Some(root) =
        shared_data_or_skip("the_attitude_filter_against_the_ground_truth_of_every_real_data_set")
    else {
        return;
    };
    let cases = cases(&root);
    assert!(!cases.is_empty(), "no recordings under {}", root.display());
    let with_magnet = AttitudeConfig::default();
    let config = AttitudeConfig {
        magnetometer: None,
        ..with_magnet
    };
    let no_rest = AttitudeConfig {
        rest: None,
        ..config
    };
    eprintln!(
        "| data set | recording | min | orientation | tilt median (°) | tilt p95 (°) | heading drift (°) | drift (°/min) | max heading offset (°) |"
    );
    eprintln!("|---|---|---|---|---|---|---|---|---|");
    // (data set, variant) -> scores.
    let mut all: Vec<(String, Score)> = Vec::new();
    for case in &cases {
        let gt = &case
            .rec
            .ground_truth
            .as_ref()
            .expect("ground truth")
            .orientation;
        let name = format!("{} {}", case.dataset, case.name);
        let gravity = ground_truth_gravity_error(&case.rec, gt);
        if gravity > 1.0 {
            eprintln!(
                "SKIPPED {name}: its ground truth is not gravity-aligned (the rotated specific force \
                 averages {gravity:.2} m/s² from (0, 0, 9.81))"
            );
            continue;
        }
        let mut add = |variant: &str, s: Score| {
            row(case, variant, &s);
            all.push((format!("{} | {variant}", case.dataset), s));
            s
        };
        let ours = add("filter", score(&run(case, &config, false), gt));
        let plain = add(
            "filter, no rest bias",
            score(&run(case, &no_rest, false), gt),
        );
        if case.magnet.is_some() {
            let est = estimate(case, &with_magnet, true);
            add("filter + magnetometer", score(&est.orientation, gt));
            eprintln!(
                "  {name}: the magnetometer corrected {} of {} samples (hard-iron offset {:?})",
                est.magnetometer_samples,
                case.rec.len(),
                est.hard_iron_offset
                    .map(|c| [c.x.round(), c.y.round(), c.z.round()])
            );
        }
        let own = case.own.as_ref().map(|(label, q)| add(label, score(q, gt)));

        // Bounds. Tilt: the filter's medians are 0.3-1.7° (OxIOD's 0.2° higher against the raw
        // Vicon world, which leans 0.7°, than against the levelled one) and CoreMotion's own on
        // OxIOD 1.2-4.3°; the filter must be as good as CoreMotion (within 0.3°).
        // ADVIO's ground truth is a visual-inertial track with fix points, not motion capture,
        // and its IMU-to-camera rotation is the loader's estimate: the filter's tilt against it
        // is 1.7-9.6° where it is 0.3-1.5° against motion capture, so its bound is loose.
        let (median, p95) = match case.dataset {
            "OxIOD" => (2.0, 4.0),
            "TUM-VI" => (1.0, 2.0),
            "ADVIO" => (12.0, 16.0),
            _ => (2.0, 4.0),
        };
        assert!(ours.tilt_median_deg < median, "{name}: {ours:?}");
        assert!(ours.tilt_p95_deg < p95, "{name}: {ours:?}");
        if let Some(own) = own {
            assert!(
                ours.tilt_median_deg < own.tilt_median_deg + 0.3,
                "{name}: {ours:?} against {own:?}"
            );
        }
        // The gyro bias learned at rest: EuRoC's 0.08 rad/s vertical bias drifts the heading by
        // 100°/min without it.
        if case.dataset == "EuRoC" {
            assert!(ours.drift_per_minute() < 5.0, "{name}: {ours:?}");
            assert!(plain.drift_per_minute() > 50.0, "{name}: {plain:?}");
        }
        // Where nothing rests, the gyro's own drift: TUM-VI's calibrated rig 0.3-1.9 °/min,
        // ADVIO's iPhone 2-17 °/min.
        match case.dataset {
            "TUM-VI" => assert!(ours.drift_per_minute() < 5.0, "{name}: {ours:?}"),
            "ADVIO" => assert!(ours.drift_per_minute() < 25.0, "{name}: {ours:?}"),
            _ => {}
        }
    }
    eprintln!();
    eprintln!(
        "| data set | orientation | recordings | tilt median (°) | tilt p95 (°) | drift (°/min), median | drift (°/min), largest |"
    );
    eprintln!("|---|---|---|---|---|---|---|");
    let mut labels: Vec<&String> = Vec::new();
    for (label, _) in &all {
        if !labels.contains(&label) {
            labels.push(label);
        }
    }
    for label in labels {
        let scores: Vec<Score> = all
            .iter()
            .filter(|(l, _)| l == label)
            .map(|(_, s)| *s)
            .collect();
        summary(label, &scores);
    }
    // The magnetometer, where there is one and a ground truth: OxIOD's drift at least halved.
    let mean_drift = |label: &str| {
        let d: Vec<f64> = all
            .iter()
            .filter(|(l, _)| l == label)
            .map(|(_, s)| s.drift_per_minute())
            .collect();
        (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
    };
    if let (Some(with), Some(without)) = (
        mean_drift("OxIOD | filter + magnetometer"),
        mean_drift("OxIOD | filter"),
    ) {
        eprintln!("OxIOD mean drift: {without:.1} °/min, {with:.1} with the magnetometer");
        assert!(
            with < 0.5 * without,
            "OxIOD drift {with} °/min with the magnetometer, {without} without"
        );
    }
}
