//! The closed-form motion behind the RIDI, RoNIN, TLIO and phone fixtures (tests/fixtures/*/
//! README.md): a pedestrian walking a circle of radius 2 m at 1.2 m/s with a 3 cm, 2 Hz vertical
//! bob, the phone swinging in pitch and roll. The fixtures were written from these formulas by a
//! Python script (numpy/scipy); the tests compare what the loaders make of them with the same
//! formulas evaluated here.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::{integrate_velocity, Integrator};
use pdnav_data::Recording;

pub const G: f64 = 9.81;
const RADIUS: f64 = 2.0;
const OMEGA: f64 = 0.6;
const BOB_A: f64 = 0.03;
const BOB_F: f64 = 2.0;
const PSI0: f64 = 0.3;
const THETA0: f64 = 0.4;
const THETA_A: f64 = 0.15;
const THETA_F: f64 = 1.0;
const PHI_A: f64 = 0.25;
const PHI_F: f64 = 0.5;
/// Heading of the game rotation vector's world in the true world.
#[allow(dead_code)] // Part of the motion the fixtures were written from; no test reads it.
pub const GAME_RV_YAW: f64 = 1.1;

/// The state at time `tau` (s) after the first row of a fixture.
pub struct State {
    #[allow(dead_code)] // Part of the motion the fixtures were written from; no test reads it.
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    pub a: Vector3<f64>,
    /// Device -> world: Rz(ψ) Rx(θ) Ry(φ).
    pub q: UnitQuaternion<f64>,
    pub w_world: Vector3<f64>,
}

impl State {
    /// The device-frame specific force the accelerometer reads.
    pub fn specific_force_body(&self) -> Vector3<f64> {
        self.q
            .inverse_transform_vector(&(self.a + Vector3::z() * G))
    }

    pub fn w_body(&self) -> Vector3<f64> {
        self.q.inverse_transform_vector(&self.w_world)
    }
}

pub fn state(tau: f64) -> State {
    let wb = 2.0 * PI * BOB_F;
    let (s, c) = (OMEGA * tau).sin_cos();
    let p = Vector3::new(RADIUS * s, RADIUS * (1.0 - c), BOB_A * (wb * tau).sin());
    let v = Vector3::new(
        RADIUS * OMEGA * c,
        RADIUS * OMEGA * s,
        BOB_A * wb * (wb * tau).cos(),
    );
    let a = Vector3::new(
        -RADIUS * OMEGA * OMEGA * s,
        RADIUS * OMEGA * OMEGA * c,
        -BOB_A * wb * wb * (wb * tau).sin(),
    );
    let (wt, wp) = (2.0 * PI * THETA_F, 2.0 * PI * PHI_F);
    let psi = PSI0 + OMEGA * tau;
    let theta = THETA0 + THETA_A * (wt * tau).sin();
    let phi = PHI_A * (wp * tau).cos();
    let (dpsi, dtheta, dphi) = (
        OMEGA,
        THETA_A * wt * (wt * tau).cos(),
        -PHI_A * wp * (wp * tau).sin(),
    );
    let rz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), psi);
    let rx = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), theta);
    let ry = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), phi);
    let w_world = Vector3::z() * dpsi + rz * Vector3::x() * dtheta + rz * rx * Vector3::y() * dphi;
    State {
        p,
        v,
        a,
        q: rz * rx * ry,
        w_world,
    }
}

pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
}

/// Copies a folder tree (fixtures into a temporary folder, to be broken there).
pub fn copy_dir(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).unwrap();
    for entry in std::fs::read_dir(src).unwrap() {
        let entry = entry.unwrap();
        let to = dst.join(entry.file_name());
        if entry.path().is_dir() {
            copy_dir(&entry.path(), &to);
        } else {
            std::fs::copy(entry.path(), to).unwrap();
        }
    }
}

/// Samples this far from either end are compared with the closed forms (the decimation filter's
/// edge effects stay within about 0.1 s).
pub const EDGE: usize = 15;

/// Indices of the samples away from both ends.
pub fn interior(rec: &Recording) -> std::ops::Range<usize> {
    EDGE..rec.len() - EDGE
}

/// Largest norm of `f(k)` over the interior samples.
pub fn worst(rec: &Recording, f: impl Fn(usize) -> f64) -> f64 {
    interior(rec).map(f).fold(0.0, f64::max)
}

/// The world frame is the true one: world specific force minus the true acceleration is gravity
/// on +z, at every interior sample; returns the worst deviation (m/s²).
pub fn gravity_error(rec: &Recording, t_first_row: f64) -> f64 {
    worst(rec, |k| {
        let s = state(rec.t[k] - t_first_row);
        (rec.specific_force_world[k] - s.a - Vector3::z() * G).norm()
    })
}

/// Checks the labels: velocity against the closed form and integrating back to the path within
/// 1 %, angular velocity against the closed form and against the rotated gyro.
pub fn check_labels(rec: &Recording, t_first_row: f64) {
    let gt = rec.ground_truth.as_ref().expect("ground truth");
    let v_err = worst(rec, |k| {
        (gt.velocity[k] - state(rec.t[k] - t_first_row).v).norm()
    });
    assert!(v_err < 5e-3, "velocity label error {v_err} m/s");
    let p = integrate_velocity(&gt.velocity, 0.01, gt.position[0], Integrator::Trapezoid);
    let drift = p
        .iter()
        .zip(&gt.position)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    let path = gt.path_length_m();
    assert!(path > 1.0, "path {path} m");
    assert!(
        drift < 0.01 * path,
        "integrated velocity is {drift} m off a {path} m path"
    );
    let w_err = worst(rec, |k| {
        (gt.angular_velocity[k] - state(rec.t[k] - t_first_row).w_world).norm()
    });
    assert!(w_err < 5e-3, "angular-velocity label error {w_err} rad/s");
    let w_gyro = worst(rec, |k| {
        (gt.angular_velocity[k] - rec.angular_rate_world[k]).norm()
    });
    assert!(
        w_gyro < 5e-3,
        "angular-velocity label vs rotated gyro {w_gyro} rad/s"
    );
}

/// Largest angle (rad) between the recording's orientation and the true one.
pub fn orientation_error(rec: &Recording, q: &[UnitQuaternion<f64>], t_first_row: f64) -> f64 {
    worst(rec, |k| q[k].angle_to(&state(rec.t[k] - t_first_row).q))
}

/// Rewrites a CSV file line by line with `f(line_index, fields)` (index 0 is the header).
pub fn edit_csv(path: &Path, mut f: impl FnMut(usize, &mut Vec<String>)) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let mut fields: Vec<String> = line.split(',').map(str::to_owned).collect();
        f(i, &mut fields);
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    std::fs::write(path, out).unwrap();
}

/// The index of `name` in a CSV header.
pub fn column(path: &Path, name: &str) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    let header = text.lines().next().unwrap();
    header.split(',').position(|n| n == name).unwrap()
}
