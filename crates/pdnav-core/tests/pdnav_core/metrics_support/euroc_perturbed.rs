//! The evo fixture's trajectory pair, rebuilt from the real EuRoC ground truth.
//!
//! Mirrors the generator described in tests/fixtures/metrics/README.md exactly: every 10th pose
//! of V1_02_medium is the ground truth; the estimate drops the first 5 and last 3 poses, jitters
//! the timestamps by −0.3/0/+0.3 ms, and applies p̂ = s·R0·p + t0 + d(τ),
//! q̂ = q0 ⊗ q ⊗ Exp(a(τ)·axis) with the closed-form drift below (τ = seconds since the first
//! ground-truth pose). The quaternion arithmetic is spelled out, in the generator's order of
//! operations, so the numbers agree with the Python side to the last bits.

use std::path::{Path, PathBuf};

pub const SEQUENCE: &str = "V1_02_medium";
const SUBSAMPLE: usize = 10;
const DROP_HEAD: usize = 5;
const DROP_TAIL: usize = 3;
const JITTER_NS: i64 = 300_000;
const AXIS0: [f64; 3] = [0.2, -0.3, 0.9];
const ANGLE0: f64 = 0.7;
const SCALE: f64 = 1.07;
const T0: [f64; 3] = [1.5, -2.0, 0.4];
const AXIS_DRIFT: [f64; 3] = [1.0, 2.0, -1.0];

type Quat = [f64; 4]; // w x y z

fn axis_angle_quat(axis: [f64; 3], angle: f64) -> Quat {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let s = (0.5 * angle).sin() / n;
    [(0.5 * angle).cos(), axis[0] * s, axis[1] * s, axis[2] * s]
}

fn qmul(a: Quat, b: Quat) -> Quat {
    let [aw, ax, ay, az] = a;
    let [bw, bx, by, bz] = b;
    [
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ]
}

fn qrot(q: Quat, v: [f64; 3]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let r = [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ];
    [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

fn drift(tau: f64) -> [f64; 3] {
    [
        0.30 * (0.05 * tau).sin() + 0.004 * tau + 0.002 * (3.1 * tau).sin(),
        0.20 * (1.0 - (0.07 * tau).cos()),
        0.10 * (0.11 * tau + 0.3).sin(),
    ]
}

fn drift_angle(tau: f64) -> f64 {
    0.05 * (0.09 * tau).sin() + 0.002 * tau
}

fn stamp(ns: i64) -> String {
    format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000)
}

/// The EuRoC ground-truth CSV below the shared data folder.
pub fn ground_truth_csv(shared: &Path) -> PathBuf {
    shared
        .join("euroc")
        .join(SEQUENCE)
        .join("mav0")
        .join("state_groundtruth_estimate0")
        .join("data.csv")
}

/// TUM texts (ground truth, estimate) built from the EuRoC CSV.
pub fn tum_pair(csv: &Path) -> (String, String) {
    let text = std::fs::read_to_string(csv).expect("read EuRoC ground truth");
    let rows: Vec<(i64, Vec<f64>)> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let c: Vec<&str> = l.trim().split(',').collect();
            let v = c[1..8].iter().map(|s| s.parse().expect("number")).collect();
            (c[0].parse().expect("timestamp"), v)
        })
        .step_by(SUBSAMPLE)
        .collect();
    let ts0 = rows[0].0;
    let q0 = axis_angle_quat(AXIS0, ANGLE0);
    let header = "# t x y z qx qy qz qw\n";
    let (mut gt, mut est) = (header.to_string(), header.to_string());
    for (k, (ts, v)) in rows.iter().enumerate() {
        let p = [v[0], v[1], v[2]];
        let q = [v[3], v[4], v[5], v[6]];
        gt += &format!(
            "{} {} {} {} {} {} {} {}\n",
            stamp(*ts),
            p[0],
            p[1],
            p[2],
            q[1],
            q[2],
            q[3],
            q[0]
        );
        if k < DROP_HEAD || k >= rows.len() - DROP_TAIL {
            continue;
        }
        let tau = (ts - ts0) as f64 / 1e9;
        let rp = qrot(q0, p);
        let d = drift(tau);
        let pe = [0, 1, 2].map(|i| SCALE * rp[i] + T0[i] + d[i]);
        let qe = qmul(qmul(q0, q), axis_angle_quat(AXIS_DRIFT, drift_angle(tau)));
        let te = ts + ((k % 3) as i64 - 1) * JITTER_NS;
        est += &format!(
            "{} {} {} {} {} {} {} {}\n",
            stamp(te),
            pe[0],
            pe[1],
            pe[2],
            qe[1],
            qe[2],
            qe[3],
            qe[0]
        );
    }
    (gt, est)
}
