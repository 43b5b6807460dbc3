//! The TUM-VI loader on the real rooms 1-4 in ../shared/data/tumvi (skipped where absent; rooms 5
//! and 6 are kept aside for evaluation and not read here). Prints its tables with
//! `cargo test -p pdnav-data --test pdnav_data -- tumvi_real --nocapture`.

use std::fs;
use std::path::{Path, PathBuf};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use pdnav_core::geometry::{integrate_velocity, Integrator};
use pdnav_core::io::shared_data::shared_data_or_skip;
use pdnav_core::signal::resample_slerp;
use pdnav_core::trajectory::yaw;
use pdnav_data::loaders::{detect, tumvi, Format};
use pdnav_data::{LoadOptions, OrientationSource, Recording, RepairKind, RECORDING_RATE_HZ};

use crate::real_data::{assert_gravity_up, median};

const ROOMS: [&str; 4] = ["room1", "room2", "room3", "room4"];
const MOCAP: &str = "mav0/mocap0/data.csv";
const IMU: &str = "mav0/imu0/data.csv";
const GRAVITY_TOLERANCE: f64 = 0.35;

/// The rooms on disk, or `None` after a visible skip message.
fn rooms(test: &str) -> Option<Vec<(&'static str, PathBuf)>> {
    let root = shared_data_or_skip(test)?;
    let found: Vec<_> = ROOMS
        .iter()
        .map(|r| (*r, root.join("tumvi").join(format!("dataset-{r}_512"))))
        .filter(|(_, d)| d.join(MOCAP).is_file() && d.join(IMU).is_file())
        .collect();
    if found.is_empty() {
        eprintln!("SKIPPED {test}: no TUM-VI room under {}", root.display());
        return None;
    }
    Some(found)
}

/// Median of |ω_label − R ω_gyro| and the rms of the label (rad/s).
fn gyro_residual(rec: &Recording) -> (f64, f64) {
    let gt = rec.ground_truth.as_ref().unwrap();
    let res: Vec<f64> = gt
        .angular_velocity
        .iter()
        .zip(&rec.angular_rate_world)
        .map(|(a, b)| (a - b).norm())
        .collect();
    let rms = (gt
        .angular_velocity
        .iter()
        .map(Vector3::norm_squared)
        .sum::<f64>()
        / gt.len() as f64)
        .sqrt();
    (median(res), rms)
}

/// The motion capture's rows, straight from the file: time (s), position, orientation.
struct Mocap {
    lines: Vec<String>,
    t: Vec<f64>,
    p: Vec<Vector3<f64>>,
    q: Vec<UnitQuaternion<f64>>,
}

fn read_mocap(seq: &Path) -> Mocap {
    let text = fs::read_to_string(seq.join(MOCAP)).unwrap();
    let lines: Vec<String> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(str::to_owned)
        .collect();
    let mut m = Mocap {
        t: Vec::new(),
        p: Vec::new(),
        q: Vec::new(),
        lines: Vec::new(),
    };
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let v: Vec<f64> = f[1..].iter().map(|x| x.trim().parse().unwrap()).collect();
        m.t.push(f[0].parse::<u64>().unwrap() as f64 * 1e-9);
        m.p.push(Vector3::new(v[0], v[1], v[2]));
        m.q.push(UnitQuaternion::from_quaternion(Quaternion::new(
            v[3], v[4], v[5], v[6],
        )));
        m.lines.push(line);
    }
    m
}

impl Mocap {
    fn rate_hz(&self) -> f64 {
        1.0 / median(self.t.windows(2).map(|w| w[1] - w[0]).collect())
    }

    /// The gaps (intervals longer than 1.5 periods) overlapping `[t0, t1]`, as (start, end).
    fn gaps(&self, t0: f64, t1: f64) -> Vec<(f64, f64)> {
        let limit = 1.5 / self.rate_hz();
        self.t
            .windows(2)
            .filter(|w| w[1] > t0 && w[0] < t1 && w[1] - w[0] > limit)
            .map(|w| (w[0], w[1]))
            .collect()
    }
}

#[test]
fn real_tumvi_rooms_load_with_gravity_up_and_the_gyro_matching_the_motion_capture() {
    let Some(rooms) =
        rooms("real_tumvi_rooms_load_with_gravity_up_and_the_gyro_matching_the_motion_capture")
    else {
        return;
    };
    let limit = tumvi::MAX_INTERPOLATED_GAP_S;
    eprintln!(
        "| room | samples | duration (s) | path (m) | mean world f (m/s²) | ω residual median / rms \
         (rad/s) | gaps ≤ {limit} s: count, rows | dropouts > {limit} s: count, rows, longest (s) \
         | bridged (% of time) |"
    );
    eprintln!("|---|---|---|---|---|---|---|---|---|");
    for (room, seq) in rooms {
        assert_eq!(detect(&seq).unwrap(), Format::Tumvi, "{room}");
        let rec = tumvi::load(&seq, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(rec.metadata.sequence, room);
        assert_eq!(rec.metadata.dataset, "TUM-VI");
        assert_eq!(rec.orientation_source, OrientationSource::GroundTruth);
        assert_eq!(rec.provenance.native_rate_hz, 200.0);
        let s = rec.summary();
        assert!(
            (s.rate_hz - RECORDING_RATE_HZ).abs() < 1e-3,
            "{room}: {} Hz",
            s.rate_hz
        );
        assert!(s.duration_s > 100.0, "{room}: {} s", s.duration_s);

        // Gravity: the motion capture's world is z up and its pose is the IMU's.
        let f = rec.mean_world_specific_force();
        assert_gravity_up(&f, GRAVITY_TOLERANCE, room);
        // The gyro, rotated by the motion capture, is its angular velocity.
        let (med, rms) = gyro_residual(&rec);
        assert!(
            med < 0.15 && med < 0.2 * rms,
            "{room}: ω residual {med} (rms {rms})"
        );

        // The labels integrate back to the path.
        let gt = rec.ground_truth.as_ref().unwrap();
        let p = integrate_velocity(
            &gt.velocity,
            1.0 / RECORDING_RATE_HZ,
            gt.position[0],
            Integrator::Trapezoid,
        );
        let path = gt.path_length_m();
        let max_err = p
            .iter()
            .zip(&gt.position)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(max_err < 0.01 * path, "{room}: {max_err} m of {path} m");

        // The gaps the loader reports are the file's, counted here from the timestamps.
        let mocap = read_mocap(&seq);
        let rate = mocap.rate_hz();
        let gaps: Vec<f64> = mocap
            .gaps(rec.t[0], rec.t[rec.len() - 1])
            .iter()
            .map(|(a, b)| b - a)
            .collect();
        let rows = |g: &[f64]| -> usize {
            g.iter()
                .map(|d| ((d * rate).round() as usize).saturating_sub(1))
                .sum()
        };
        let short: Vec<f64> = gaps
            .iter()
            .copied()
            .filter(|&g| g <= tumvi::MAX_INTERPOLATED_GAP_S)
            .collect();
        let long: Vec<f64> = gaps
            .iter()
            .copied()
            .filter(|&g| g > tumvi::MAX_INTERPOLATED_GAP_S)
            .collect();
        let reported = |kind: RepairKind| {
            rec.provenance
                .repairs
                .iter()
                .find(|r| r.kind == kind)
                .map_or(0, |r| r.samples)
        };
        assert_eq!(reported(RepairKind::TimestampGap), rows(&short), "{room}");
        assert_eq!(
            reported(RepairKind::GroundTruthDropout),
            rows(&long),
            "{room}"
        );
        let longest = long.iter().copied().fold(0.0, f64::max);
        let bridged: f64 = long.iter().fold(0.0, |a, b| a + b);
        eprintln!(
            "| {room} | {} | {:.1} | {path:.1} | ({:.3}, {:.3}, {:.3}) | {med:.3} / {rms:.3} | {}, {} \
             | {}, {}, {longest:.2} | {:.1} |",
            rec.len(),
            s.duration_s,
            f.x,
            f.y,
            f.z,
            short.len(),
            rows(&short),
            long.len(),
            rows(&long),
            100.0 * bridged / s.duration_s
        );
    }
}

/// The quaternion columns are w, x, y, z: read as x, y, z, w (or as their inverse) the same file
/// fails both checks, gravity and the gyro.
#[test]
fn real_tumvi_quaternions_are_w_x_y_z_for_the_imu_pose() {
    let Some(rooms) = rooms("real_tumvi_quaternions_are_w_x_y_z_for_the_imu_pose") else {
        return;
    };
    let (room, seq) = &rooms[0];
    let good = tumvi::load(seq, &LoadOptions::default()).unwrap();
    let (good_med, _) = gyro_residual(&good);
    let mocap = fs::read_to_string(seq.join(MOCAP)).unwrap();
    // Columns 4-7 rewritten so that the loader's w, x, y, z reading sees the other reading.
    type Reorder = fn(&[&str]) -> [String; 4];
    let readings: [(&str, Reorder); 2] = [
        ("x, y, z, w", |q| {
            [q[3].into(), q[0].into(), q[1].into(), q[2].into()]
        }),
        ("inverse (world -> IMU)", |q| {
            [
                q[0].into(),
                format!("{}", -q[1].parse::<f64>().unwrap()),
                format!("{}", -q[2].parse::<f64>().unwrap()),
                format!("{}", -q[3].parse::<f64>().unwrap()),
            ]
        }),
    ];
    for (name, reorder) in readings {
        let dir = tempfile::tempdir().unwrap();
        let copy = dir.path().join("dataset-room1_512");
        fs::create_dir_all(copy.join(MOCAP).parent().unwrap()).unwrap();
        fs::create_dir_all(copy.join(IMU).parent().unwrap()).unwrap();
        fs::copy(seq.join(IMU), copy.join(IMU)).unwrap();
        let mut out = String::new();
        for line in mocap.lines() {
            if line.starts_with('#') {
                out.push_str(line);
            } else {
                let f: Vec<&str> = line.split(',').collect();
                let q = reorder(&f[4..8]);
                out.push_str(&[f[..4].join(","), q.join(",")].join(","));
            }
            out.push('\n');
        }
        fs::write(copy.join(MOCAP), out).unwrap();
        let rec = tumvi::load(&copy, &LoadOptions::default()).unwrap();
        let f = rec.mean_world_specific_force();
        let (med, rms) = gyro_residual(&rec);
        eprintln!(
            "{room} read as {name}: mean world f ({:.2}, {:.2}, {:.2}), ω residual {med:.3} \
             (rms {rms:.3}); as w, x, y, z: residual {good_med:.3}",
            f.x, f.y, f.z
        );
        let tilted =
            (0..3).any(|axis| (f[axis] - [0.0, 0.0, 9.81][axis]).abs() > GRAVITY_TOLERANCE);
        assert!(tilted, "{name}: gravity still up: {f}");
        assert!(med > 5.0 * good_med, "{name}: ω residual {med}");
    }
}

/// Cuts clean stretches of motion capture out of a copy of each room and compares what the loader
/// puts there (interpolation up to `MAX_INTERPOLATED_GAP_S`, the IMU bridge beyond) with the motion capture that was
/// cut out, and with what plain interpolation would have given.
#[test]
fn real_tumvi_dropout_bridge_against_the_motion_capture_it_replaces() {
    let Some(rooms) = rooms("real_tumvi_dropout_bridge_against_the_motion_capture_it_replaces")
    else {
        return;
    };
    const LENGTHS_S: [f64; 8] = [0.03, 0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 3.0];
    const CUTS_PER_ROOM: usize = 3;
    // Per length, the worst over the cuts of every room: velocity rms by interpolation, position
    // error by interpolation and by the loader, angle error by slerp and by the loader, velocity
    // rms by the loader.
    let mut worst = vec![[0.0_f64; 6]; LENGTHS_S.len()];
    let mut bridged = [false; LENGTHS_S.len()];
    for (room, seq) in &rooms {
        let original = tumvi::load(seq, &LoadOptions::default()).unwrap();
        let gt = original.ground_truth.as_ref().unwrap();
        let mocap = read_mocap(seq);
        let bad = mocap.gaps(f64::MIN, f64::MAX);
        let dir = tempfile::tempdir().unwrap();
        let copy = dir.path().join(format!("dataset-{room}_512"));
        fs::create_dir_all(copy.join(MOCAP).parent().unwrap()).unwrap();
        fs::create_dir_all(copy.join(IMU).parent().unwrap()).unwrap();
        fs::copy(seq.join(IMU), copy.join(IMU)).unwrap();
        let (first, last) = (original.t[0], original.t[original.len() - 1]);
        for (li, &length) in LENGTHS_S.iter().enumerate() {
            // Centres every 7 s from 10 s in, whose cut and 1 s either side hold no gap.
            let centres: Vec<f64> = (0..)
                .map(|i| first + 10.0 + 7.0 * i as f64)
                .take_while(|c| *c < last - 10.0)
                .filter(|c| {
                    let (a, b) = (c - 0.5 * length - 1.0, c + 0.5 * length + 1.0);
                    bad.iter().all(|&(g0, g1)| g1 < a || g0 > b)
                })
                .take(CUTS_PER_ROOM)
                .collect();
            assert_eq!(centres.len(), CUTS_PER_ROOM, "{room}: clean stretches");
            for c in centres {
                let (a, b) = (c - 0.5 * length, c + 0.5 * length);
                let kept: Vec<bool> = mocap.t.iter().map(|t| !(a..b).contains(t)).collect();
                let mut out = String::new();
                for (line, _) in mocap.lines.iter().zip(&kept).filter(|(_, k)| **k) {
                    out.push_str(line);
                    out.push('\n');
                }
                fs::write(copy.join(MOCAP), out).unwrap();
                let cut = tumvi::load(&copy, &LoadOptions::default()).unwrap();
                let cut_gt = cut.ground_truth.as_ref().unwrap();
                // The rows either side of the cut, and the 100 Hz samples between them.
                let r0 = kept
                    .iter()
                    .zip(&mocap.t)
                    .rposition(|(k, t)| *k && *t < a)
                    .unwrap();
                let r1 = r0 + 1 + kept[r0 + 1..].iter().position(|k| *k).unwrap();
                let (t0, t1) = (mocap.t[r0], mocap.t[r1]);
                // The gap made is reported as what the loader did with it.
                let kind = if t1 - t0 > tumvi::MAX_INTERPOLATED_GAP_S {
                    RepairKind::GroundTruthDropout
                } else {
                    RepairKind::TimestampGap
                };
                let reported = |rec: &Recording| {
                    rec.provenance
                        .repairs
                        .iter()
                        .filter(|r| r.kind == kind)
                        .map(|r| r.samples)
                        .sum::<usize>()
                };
                let missing = ((t1 - t0) * mocap.rate_hz()).round() as usize - 1;
                assert_eq!(
                    reported(&cut),
                    reported(&original) + missing,
                    "{room} {length} s"
                );
                bridged[li] = kind == RepairKind::GroundTruthDropout;
                assert_eq!(cut.t[0], first, "{room}: the cut moved the start");
                let inside: Vec<usize> = (0..cut.len())
                    .filter(|&k| cut.t[k] > t0 && cut.t[k] < t1)
                    .collect();
                let chord = (mocap.p[r1] - mocap.p[r0]) / (t1 - t0);
                let times: Vec<f64> = inside.iter().map(|&k| cut.t[k]).collect();
                let slerped =
                    resample_slerp(&[t0, t1], &[mocap.q[r0], mocap.q[r1]], &times).unwrap();
                let mut e = [0.0_f64; 6];
                let (mut v_interp, mut v_cut) = (0.0, 0.0);
                for (&k, slerp) in inside.iter().zip(&slerped) {
                    let (truth_p, truth_q) = (gt.position[k], gt.orientation[k]);
                    let s = (cut.t[k] - t0) / (t1 - t0);
                    let lin = mocap.p[r0] + (mocap.p[r1] - mocap.p[r0]) * s;
                    e[1] = e[1].max((lin - truth_p).norm());
                    e[2] = e[2].max((cut_gt.position[k] - truth_p).norm());
                    e[3] = e[3].max(slerp.angle_to(&truth_q).to_degrees());
                    e[4] = e[4].max(cut_gt.orientation[k].angle_to(&truth_q).to_degrees());
                    v_interp += (chord - gt.velocity[k]).norm_squared();
                    v_cut += (cut_gt.velocity[k] - gt.velocity[k]).norm_squared();
                }
                let n = inside.len() as f64;
                e[0] = (v_interp / n).sqrt();
                e[5] = (v_cut / n).sqrt();
                for j in 0..6 {
                    worst[li][j] = worst[li][j].max(e[j]);
                }
            }
        }
    }
    eprintln!(
        "| cut (s) | handled by | position error: interpolation / loader (m) | orientation error: \
         slerp / loader (°) | velocity rms: interpolation / loader (m/s) |"
    );
    eprintln!("|---|---|---|---|---|");
    for (li, &length) in LENGTHS_S.iter().enumerate() {
        let w = worst[li];
        let by = if bridged[li] {
            "IMU bridge"
        } else {
            "interpolation"
        };
        eprintln!(
            "| {length} | {by} | {:.3} / {:.3} | {:.2} / {:.2} | {:.3} / {:.3} |",
            w[1], w[2], w[3], w[4], w[0], w[5]
        );
        if bridged[li] {
            // The bridge is the better repair, by far once the gap is a quarter of a second, and
            // within a few centimetres and degrees.
            let margin = if length >= 0.25 { 0.5 } else { 1.0 };
            assert!(
                w[2] <= margin * w[1] && w[4] <= margin * w[3] && w[5] <= w[0],
                "{length} s: position {} vs {}, angle {} vs {}, velocity {} vs {}",
                w[2],
                w[1],
                w[4],
                w[3],
                w[5],
                w[0]
            );
            assert!(
                w[2] < 0.05 && w[4] < 2.0 && w[5] < 0.05,
                "{length} s: {} m, {}°, {} m/s",
                w[2],
                w[4],
                w[5]
            );
        }
    }
}

/// The `device` source (pdnav's IMU-only attitude filter, heading-aligned at the start) keeps
/// gravity up; its heading drifts away from the motion capture's.
#[test]
fn real_tumvi_device_source_is_gravity_aligned() {
    let Some(rooms) = rooms("real_tumvi_device_source_is_gravity_aligned") else {
        return;
    };
    let options = LoadOptions {
        orientation: Some(OrientationSource::Device),
    };
    eprintln!("| room | mean world f, device source (m/s²) | heading offset device → mocap over time (°) |");
    eprintln!("|---|---|---|");
    for (room, seq) in rooms {
        let rec = tumvi::load(&seq, &options).unwrap();
        assert_eq!(rec.orientation_source, OrientationSource::Device);
        let f = rec.mean_world_specific_force();
        assert_gravity_up(&f, GRAVITY_TOLERANCE, room);
        let gt = rec.ground_truth.as_ref().unwrap();
        let offsets: Vec<String> = (0..=10)
            .map(|i| {
                let k = i * (rec.len() - 1) / 10;
                let d = gt.orientation[k] * rec.orientation[k].inverse();
                format!("{:.0}", yaw(&d).to_degrees())
            })
            .collect();
        eprintln!(
            "| {room} | ({:.3}, {:.3}, {:.3}) | {} |",
            f.x,
            f.y,
            f.z,
            offsets.join(" ")
        );
    }
}
