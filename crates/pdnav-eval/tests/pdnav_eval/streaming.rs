//! The streaming engine against the batch path it mirrors: phone logs at several rates, with and
//! without quaternions, pushed line by line, give the phone loader's 100 Hz series bit for bit;
//! the rest detection streams exactly; and a windowed toy estimator tracked sample by sample
//! gives `infer`'s trajectory exactly, for every batch size and for tails of every kind.

use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::io::tum::tum_text;
use pdnav_core::trajectory::Trajectory;
use pdnav_data::attitude::{AttitudeConfig, RestConfig};
use pdnav_data::windows::WindowFrame;
use pdnav_data::{Format, LoadOptions, Recording};
use pdnav_eval::inference::{infer, InferOptions};
use pdnav_eval::integration::integrate;
use pdnav_eval::streaming::{
    PhoneCsv, PhoneResampler, PhoneTracker, Resampled, Sample, StreamingAttitude, StreamingRest,
    Tracker,
};
use pdnav_eval::windowing::dense_from_windows;
use pdnav_eval::{EstimatorInfo, Motion, MotionEstimator, PredictRequest, Prediction, Result};

/// What a log holds besides time, accelerometer and gyroscope.
#[derive(Clone, Copy)]
struct Log {
    rate_hz: f64,
    seconds: f64,
    quaternions: bool,
    /// Seconds at rest (phone lying still) starting at 2 s, and again at 6 s for half as long.
    rest_s: f64,
}

/// A phone log: walking-like IMU (or a device lying still where `log` says), timestamps with
/// jitter in milliseconds, a text column, and one row with a missing value.
fn phone_log(log: Log) -> String {
    let mut text = String::from("time_ms,note,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z");
    if log.quaternions {
        text.push_str(",qw,qx,qy,qz");
    }
    text.push('\n');
    let rows = (log.seconds * log.rate_hz) as usize;
    let still =
        |t: f64| (2.0..2.0 + log.rest_s).contains(&t) || (6.0..6.0 + log.rest_s / 2.0).contains(&t);
    for k in 0..rows {
        let t = 5.0 + k as f64 / log.rate_hz + 1e-4 * ((k * 7) % 5) as f64;
        let s = |f: f64, phase: f64| (std::f64::consts::TAU * f * t + phase).sin();
        let (world, gyro) = if still(t - 5.0) {
            (
                Vector3::new(0.1, 0.2, 9.8) + 0.002 * Vector3::new(s(23.0, 0.0), s(17.0, 1.0), 0.0),
                Vector3::new(0.01, -0.005, 0.02) + 0.0005 * Vector3::new(s(19.0, 0.0), 0.0, 0.0),
            )
        } else {
            (
                Vector3::new(
                    0.8 * s(1.9, 0.0),
                    0.5 * s(1.9, 1.2),
                    9.81 + 1.2 * s(3.8, 0.3),
                ),
                Vector3::new(
                    0.3 * s(1.9, 1.0),
                    0.2 * s(0.7, 0.0),
                    0.1 + 0.4 * s(0.95, 2.0),
                ),
            )
        };
        let q = UnitQuaternion::from_euler_angles(0.1 * s(1.9, 0.5), 0.05, 0.2 * t);
        let accel = if log.quaternions {
            q.inverse_transform_vector(&world)
        } else {
            world
        };
        let gyro_x = if k == rows / 3 {
            String::new()
        } else {
            gyro.x.to_string()
        };
        text.push_str(&format!(
            "{},step,{},{},{},{gyro_x},{},{}",
            t * 1e3,
            accel.x,
            accel.y,
            accel.z,
            gyro.y,
            gyro.z
        ));
        if log.quaternions {
            let c = q.coords;
            text.push_str(&format!(",{},{},{},{}", c.w, c.x, c.y, c.z));
        }
        text.push('\n');
    }
    text
}

fn write_log(dir: &Path, name: &str, log: Log) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, phone_log(log)).unwrap();
    path
}

fn load(path: &Path) -> Recording {
    pdnav_data::load(path, Some(Format::Phone), &LoadOptions::default()).unwrap()
}

/// The streaming front end on `path`'s lines: 100 Hz device-frame samples with orientations.
fn stream_front_end(path: &Path) -> Vec<Resampled> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let (n, header) = lines.next().unwrap();
    let csv = PhoneCsv::from_header(path, n, header).unwrap();
    let mut resampler = PhoneResampler::new(path);
    let mut attitude =
        (!csv.has_orientation()).then(|| StreamingAttitude::new(AttitudeConfig::default()));
    let mut out = Vec::new();
    let mut orient = |samples: Vec<Resampled>, out: &mut Vec<Resampled>| match &mut attitude {
        Some(a) => samples.into_iter().for_each(|s| out.extend(a.push(s))),
        None => out.extend(samples),
    };
    for (n, line) in lines {
        if let Some(row) = csv.parse(n, line).unwrap() {
            let samples = resampler.push(row).unwrap();
            orient(samples, &mut out);
        }
    }
    let samples = resampler.finish().unwrap();
    orient(samples, &mut out);
    if let Some(a) = &mut attitude {
        out.extend(a.finish());
    }
    out
}

#[test]
fn the_front_end_gives_the_phone_loaders_samples_bit_for_bit() {
    let d = tempfile::tempdir().unwrap();
    let logs = [
        // 100 Hz without quaternions (the attitude filter, no rest); 200 Hz and 150 Hz (onto a
        // 200 Hz grid) with them; 50 Hz (interpolated up) and 400 Hz without.
        (100.0, false),
        (200.0, true),
        (150.0, true),
        (50.0, false),
        (400.0, false),
    ];
    for (rate_hz, quaternions) in logs {
        let log = Log {
            rate_hz,
            seconds: 6.3,
            quaternions,
            rest_s: 0.0,
        };
        let path = write_log(d.path(), &format!("log{rate_hz}.csv"), log);
        let batch = load(&path);
        let stream = stream_front_end(&path);
        assert_eq!(stream.len(), batch.len(), "{rate_hz} Hz");
        for (i, s) in stream.iter().enumerate() {
            let what = format!("{rate_hz} Hz, sample {i}");
            assert_eq!(s.t, batch.t[i], "{what}");
            assert_eq!(s.specific_force, batch.specific_force_device[i], "{what}");
            assert_eq!(s.angular_rate, batch.angular_rate_device[i], "{what}");
            assert_eq!(
                s.orientation.unwrap().coords,
                batch.orientation[i].coords,
                "{what}"
            );
        }
    }
}

/// With rests the batch filter starts its gyro bias at the mean over every rest of the
/// recording, the streaming one at 0: the same 100 Hz IMU, and orientations that part by the
/// integrated bias until the first rest teaches it.
#[test]
fn with_rests_only_the_starting_gyro_bias_differs() {
    let d = tempfile::tempdir().unwrap();
    let log = Log {
        rate_hz: 100.0,
        seconds: 12.0,
        quaternions: false,
        rest_s: 3.0,
    };
    let path = write_log(d.path(), "rest.csv", log);
    let batch = load(&path);
    let rest = RestConfig::default().mask(
        &batch.specific_force_device,
        &batch.angular_rate_device,
        0.01,
    );
    // The detector's centred second and the smoothing leave about 1.8 s of the 3 s rest (and
    // too little of the 1.5 s one).
    assert!(rest.iter().filter(|r| **r).count() > 150);
    let stream = stream_front_end(&path);
    assert_eq!(stream.len(), batch.len());
    let mut largest: f64 = 0.0;
    for (i, s) in stream.iter().enumerate() {
        assert_eq!(
            (s.t, s.specific_force, s.angular_rate),
            (
                batch.t[i],
                batch.specific_force_device[i],
                batch.angular_rate_device[i]
            )
        );
        largest = largest.max(s.orientation.unwrap().angle_to(&batch.orientation[i]));
    }
    // The rests' bias of 0.023 rad/s, integrated until the first rest (at 2.6 s), and what the
    // rest leaves of it (the bias follows the gyro with a 2 s time constant): 8° here.
    println!(
        "largest orientation difference with rests: {:.2}°",
        largest.to_degrees()
    );
    assert!(largest > 0.0 && largest.to_degrees() < 15.0, "{largest}");
}

#[test]
fn the_rest_detection_streams_exactly() {
    // Rests of 0.5, 0.99, 1.0, 1.5 and 3 s between motion, one at each end.
    let mut f = Vec::new();
    let mut w = Vec::new();
    let mut still = true;
    for (k, seconds) in [1.5, 2.0, 0.5, 1.0, 0.99, 1.0, 1.0, 2.0, 3.0, 1.0, 1.2]
        .iter()
        .enumerate()
    {
        for i in 0..(seconds * 100.0_f64).round() as usize {
            let t = (f.len() + i) as f64 / 100.0;
            let s = |a: f64| (std::f64::consts::TAU * a * t).sin();
            if still {
                f.push(Vector3::new(0.1, 0.0, 9.8) + 0.003 * Vector3::new(s(31.0), 0.0, 0.0));
                w.push(Vector3::new(0.01, 0.0, 0.02 + 0.001 * k as f64));
            } else {
                f.push(Vector3::new(s(1.9), 0.4 * s(2.3), 9.81 + s(3.8)));
                w.push(Vector3::new(0.3 * s(1.9), 0.0, 0.5));
            }
        }
        still = !still;
    }
    let config = RestConfig::default();
    let batch = config.mask(&f, &w, 0.01);
    assert!(batch.iter().any(|r| *r) && !batch.iter().all(|r| *r));
    let mut stream = StreamingRest::new(Some(config));
    let mut flags = Vec::new();
    let mut lag = 0;
    for (i, (f, w)) in f.iter().zip(&w).enumerate() {
        flags.extend(stream.push(*f, *w));
        lag = lag.max(i + 1 - flags.len());
    }
    // The detector's half window and the smoothing (62 samples), and a rest that has not yet
    // lasted the shortest run (up to 99 more).
    assert!((62..=161).contains(&lag), "{lag}");
    flags.extend(stream.finish());
    assert_eq!(flags, batch);
    let mut none = StreamingRest::new(None);
    assert_eq!(none.push(f[0], w[0]), vec![false]);
}

/// Predicts from each window's IMU and its batch's seed (`seed + k`) and place in the batch, as
/// PD's noise depends on them: a window-local estimator in the heading frame.
#[derive(Debug)]
struct WindowToy(EstimatorInfo);

impl MotionEstimator for WindowToy {
    fn info(&self) -> &EstimatorInfo {
        &self.0
    }

    fn predict(&self, r: &Recording, request: &PredictRequest) -> Result<Prediction> {
        let (dense, windows) =
            dense_from_windows(r, self.0.frame, request.batch, &mut |chunk, k| {
                let seed = request.seed.wrapping_add(k as u64) as f32;
                Ok(chunk
                    .iter()
                    .enumerate()
                    .flat_map(|(b, w)| {
                        w.x.iter().enumerate().map(move |(i, x)| {
                            0.01 * x + 1e-3 * seed + 1e-4 * b as f32 + 1e-6 * i as f32
                        })
                    })
                    .collect())
            })?;
        Ok(Prediction {
            windows,
            ..Prediction::plain(Motion::Dense(dense))
        })
    }
}

fn toy() -> WindowToy {
    WindowToy(EstimatorInfo {
        frame: WindowFrame::Heading,
        ..EstimatorInfo::reference("toy")
    })
}

/// The first `n` samples of `r`.
fn first(r: &Recording, n: usize) -> Recording {
    Recording {
        t: r.t[..n].to_vec(),
        specific_force_world: r.specific_force_world[..n].to_vec(),
        angular_rate_world: r.angular_rate_world[..n].to_vec(),
        specific_force_device: r.specific_force_device[..n].to_vec(),
        angular_rate_device: r.angular_rate_device[..n].to_vec(),
        orientation: r.orientation[..n].to_vec(),
        ground_truth: None,
        ..r.clone()
    }
}

/// Stretches joined into one trajectory.
fn join(stretches: Vec<Trajectory>) -> Trajectory {
    let mut t = Vec::new();
    let mut p = Vec::new();
    let mut q = Vec::new();
    for s in stretches {
        t.extend(s.t);
        p.extend(s.p);
        q.extend(s.q.unwrap());
    }
    Trajectory::new(t, p, Some(q)).unwrap()
}

#[test]
fn the_tracker_gives_infers_trajectory_for_every_batch_and_tail() {
    let d = tempfile::tempdir().unwrap();
    let log = Log {
        rate_hz: 100.0,
        seconds: 12.5,
        quaternions: true,
        rest_s: 0.0,
    };
    let full = load(&write_log(d.path(), "walk.csv", log));
    let toy = toy();
    for n in [100, 150, 199, 200, 999, 1000, 1001, full.len()] {
        let recording = first(&full, n);
        for batch in [1, 2, 3, 32] {
            let request = PredictRequest {
                batch,
                seed: 7,
                ..PredictRequest::default()
            };
            let options = InferOptions {
                request: request.clone(),
                ..InferOptions::default()
            };
            let expected = integrate(
                &infer(&toy, &recording, &options).unwrap().motion,
                &recording,
            )
            .unwrap();
            let mut tracker = Tracker::new(
                &toy,
                request,
                recording.metadata.clone(),
                100.0,
                Vector3::zeros(),
            );
            let mut stretches = Vec::new();
            for i in 0..n {
                let sample = Sample {
                    t: recording.t[i],
                    specific_force: recording.specific_force_device[i],
                    angular_rate: recording.angular_rate_device[i],
                    orientation: recording.orientation[i],
                };
                if let Some(s) = tracker.push(sample).unwrap() {
                    // A batch's stretch comes as soon as its last window is complete.
                    assert_eq!(i + 1, tracker.stats().samples, "n {n} batch {batch}");
                    assert_eq!(s.len(), 100 * batch);
                    stretches.push(s);
                }
            }
            stretches.extend(tracker.finish().unwrap());
            assert_eq!(join(stretches), expected, "n {n} batch {batch}");
        }
    }
}

/// The whole engine on a file's lines equals `infer` on the file, in TUM text.
#[test]
fn a_phone_log_tracked_line_by_line_is_infers_tum_file() {
    let d = tempfile::tempdir().unwrap();
    let toy = toy();
    for (name, rate_hz, quaternions) in [("attitude.csv", 100.0, false), ("own.csv", 200.0, true)] {
        let log = Log {
            rate_hz,
            seconds: 10.37,
            quaternions,
            rest_s: 0.0,
        };
        let path = write_log(d.path(), name, log);
        let recording = pdnav_eval::inference::load_recording(&path, None, None).unwrap();
        let request = PredictRequest {
            batch: 4,
            ..PredictRequest::default()
        };
        let options = InferOptions {
            request: request.clone(),
            ..InferOptions::default()
        };
        let motion = infer(&toy, &recording, &options).unwrap().motion;
        let expected = tum_text(&integrate(&motion, &recording).unwrap()).unwrap();

        let mut tracker = PhoneTracker::new(&toy, request, &path);
        let mut stretches = Vec::new();
        for (i, line) in std::fs::read_to_string(&path).unwrap().lines().enumerate() {
            stretches.extend(tracker.push_line(i + 1, line).unwrap());
        }
        stretches.extend(tracker.finish().unwrap());
        assert!(stretches.len() >= 3, "{name}");
        assert_eq!(tum_text(&join(stretches)).unwrap(), expected, "{name}");
        assert_eq!(tracker.resampler().dropped_rows(), 1);
    }
}

#[test]
fn bad_lines_are_errors_that_name_them() {
    let source = Path::new("live.csv");
    let header = "time_s,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z";
    let csv = PhoneCsv::from_header(source, 1, header).unwrap();
    let e = csv.parse(5, "0.1,1,abc,9.8,0,0,0").unwrap_err().to_string();
    assert!(
        e.starts_with("live.csv:5:") && e.contains("\"acc_y\"") && e.contains("not a number"),
        "{e}"
    );
    let e = csv.parse(6, "0.1,1,2,9.8,0,0").unwrap_err().to_string();
    assert!(
        e.starts_with("live.csv:6:") && e.contains("truncated"),
        "{e}"
    );
    let e = csv.parse(7, ",1,2,9.8,0,0,0").unwrap_err().to_string();
    assert!(
        e.starts_with("live.csv:7:") && e.contains("timestamp"),
        "{e}"
    );
    assert_eq!(csv.parse(8, "  ").unwrap(), None);
    let e = PhoneCsv::from_header(source, 1, "time_s,acc_x,acc_y,acc_z")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("live.csv:1:") && e.contains("gyro_x"), "{e}");

    let mut resampler = PhoneResampler::new(source);
    let row = |line: usize, t: f64| {
        csv.parse(line, &format!("{t},0,0,9.8,0,0,0"))
            .unwrap()
            .unwrap()
    };
    resampler.push(row(2, 0.0)).unwrap();
    resampler.push(row(3, 0.01)).unwrap();
    let e = resampler.push(row(4, 0.005)).unwrap_err().to_string();
    assert!(
        e.starts_with("live.csv:4:") && e.contains("unsorted"),
        "{e}"
    );
    let e = resampler.push(row(5, 0.5)).unwrap_err().to_string();
    assert!(e.starts_with("live.csv:5:") && e.contains("gap"), "{e}");

    // Seconds under a nanosecond column: refused before any filter is built for them.
    let ns = PhoneCsv::from_header(source, 1, &header.replace("time_s", "time_ns")).unwrap();
    let mut resampler = PhoneResampler::new(source);
    for k in 0..5 {
        let row = ns.parse(k + 2, &format!("{},0,0,9.8,0,0,0", k as f64 * 0.01));
        resampler.push(row.unwrap().unwrap()).unwrap();
    }
    let e = resampler.finish().unwrap_err().to_string();
    assert!(e.contains("time column") && e.contains("2000 Hz"), "{e}");
}
