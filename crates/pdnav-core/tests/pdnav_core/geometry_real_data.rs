//! Frame conventions on real data: EuRoC V1_02_medium, whose ground-truth orientation q_RS maps
//! the IMU (body) frame to the world and whose gyroscope measures the body rate.
//! Only the body-frame rate, and only the right-multiplying body integrator, agree with the gyro.

use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::{
    angular_velocity, integrate_angular_velocity, parse_quat, AngularVelocityFrame, QuatOrder,
};
use pdnav_core::io::shared_data::shared_data_or_skip;

const SEQUENCE: &str = "euroc/V1_02_medium/mav0";
/// EuRoC IMU interval (200 Hz).
const IMU_DT: f64 = 0.005;
/// Ground-truth and IMU rows closer than this are the same instant.
const MATCH_NS: i64 = 1_000_000;
/// 10 s of gyro integration.
const INTEGRATION_SAMPLES: usize = 2000;

struct GroundTruth {
    t_ns: Vec<i64>,
    q: Vec<UnitQuaternion<f64>>,
    gyro_bias: Vec<Vector3<f64>>,
}

struct Imu {
    t_ns: Vec<i64>,
    gyro: Vec<Vector3<f64>>,
}

fn rows(path: &Path) -> Vec<(i64, Vec<f64>)> {
    let text = std::fs::read_to_string(path).expect("EuRoC csv readable");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let mut fields = l.split(',').map(str::trim);
            let t = fields
                .next()
                .and_then(|f| f.parse().ok())
                .expect("timestamp");
            let values = fields.map(|f| f.parse().expect("number")).collect();
            (t, values)
        })
        .collect()
}

fn load(root: &Path) -> (GroundTruth, Imu) {
    let base = root.join(SEQUENCE);
    let gt_rows = rows(&base.join("state_groundtruth_estimate0/data.csv"));
    let gt = GroundTruth {
        t_ns: gt_rows.iter().map(|r| r.0).collect(),
        q: gt_rows
            .iter()
            .map(|r| parse_quat([r.1[3], r.1[4], r.1[5], r.1[6]], QuatOrder::Wxyz).unwrap())
            .collect(),
        gyro_bias: gt_rows
            .iter()
            .map(|r| Vector3::new(r.1[10], r.1[11], r.1[12]))
            .collect(),
    };
    let imu_rows = rows(&base.join("imu0/data.csv"));
    let imu = Imu {
        t_ns: imu_rows.iter().map(|r| r.0).collect(),
        gyro: imu_rows
            .iter()
            .map(|r| Vector3::new(r.1[0], r.1[1], r.1[2]))
            .collect(),
    };
    (gt, imu)
}

/// (ground-truth index, IMU index) pairs at the same instant; both streams are sorted.
fn matches(gt: &[i64], imu: &[i64]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut j = 0;
    for (i, t) in gt.iter().enumerate() {
        while j + 1 < imu.len() && imu[j + 1] <= *t + MATCH_NS {
            j += 1;
        }
        if (imu[j] - t).abs() < MATCH_NS {
            out.push((i, j));
        }
    }
    out
}

fn seconds_since_start(t_ns: &[i64]) -> Vec<f64> {
    t_ns.iter().map(|t| (t - t_ns[0]) as f64 * 1e-9).collect()
}

#[test]
fn ground_truth_body_rate_matches_the_gyroscope() {
    let Some(root) = shared_data_or_skip("ground_truth_body_rate_matches_the_gyroscope") else {
        return;
    };
    let (gt, imu) = load(&root);
    let t = seconds_since_start(&gt.t_ns);
    let pairs = matches(&gt.t_ns, &imu.t_ns);
    assert!(pairs.len() > gt.t_ns.len() / 2);
    let rms_against_gyro = |frame| {
        let w = angular_velocity(&gt.q, &t, frame).unwrap();
        let sum: f64 = pairs
            .iter()
            .map(|&(i, j)| (w[i] - (imu.gyro[j] - gt.gyro_bias[i])).norm_squared())
            .sum();
        (sum / pairs.len() as f64).sqrt()
    };
    let body = rms_against_gyro(AngularVelocityFrame::Body);
    let world = rms_against_gyro(AngularVelocityFrame::World);
    // The body-frame rate differs from the gyro by its noise and the 6-digit quaternions only.
    assert!(body < 0.07, "body-frame rate vs gyro: rms {body}");
    assert!(world > 10.0 * body, "world {world} vs body {body}");
}

#[test]
fn body_integration_of_the_gyroscope_tracks_ground_truth() {
    let Some(root) = shared_data_or_skip("body_integration_of_the_gyroscope_tracks_ground_truth")
    else {
        return;
    };
    let (gt, imu) = load(&root);
    let pairs = matches(&gt.t_ns, &imu.t_ns);
    let (g0, i0) = pairs[0];
    let span = i0..i0 + INTEGRATION_SAMPLES;
    let steps_ns = imu.t_ns[span.clone()].windows(2).map(|w| w[1] - w[0]);
    assert!(
        steps_ns.clone().all(|s| (s - 5_000_000).abs() < 10_000),
        "IMU segment must be gap-free"
    );
    let w: Vec<_> = imu.gyro[span.clone()]
        .iter()
        .map(|g| g - gt.gyro_bias[g0])
        .collect();
    let worst_error = |frame| {
        let q = integrate_angular_velocity(&w, IMU_DT, gt.q[g0], frame);
        pairs
            .iter()
            .filter(|(_, j)| span.contains(j))
            .map(|&(i, j)| q[j - i0].angle_to(&gt.q[i]))
            .fold(0.0, f64::max)
    };
    let body = worst_error(AngularVelocityFrame::Body);
    let world = worst_error(AngularVelocityFrame::World);
    assert!(body < 0.02, "body integration drift {body} rad");
    assert!(
        world > 0.3,
        "world rule on body rates should fail, got {world} rad"
    );
}
