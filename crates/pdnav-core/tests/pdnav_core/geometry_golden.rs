//! Geometry against scipy.spatial.transform.Rotation on a random smooth rotation series
//! (fixture and provenance: tests/fixtures/geometry/README.md).

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::{
    angular_velocity, integrate_angular_velocity, make_sign_continuous, parse_quat,
    quat_components, rotate_series, AngularVelocityFrame, QuatOrder,
};
use serde::Deserialize;

#[derive(Deserialize)]
struct SmoothRotation {
    dt_nominal: f64,
    t: Vec<f64>,
    quat_xyzw: Vec<[f64; 4]>,
    sign_flipped: Vec<bool>,
    omega_world: Vec<[f64; 3]>,
    omega_body: Vec<[f64; 3]>,
    integrated_world_xyzw: Vec<[f64; 4]>,
    integrated_body_xyzw: Vec<[f64; 4]>,
}

struct Golden {
    raw: SmoothRotation,
    q: Vec<UnitQuaternion<f64>>,
    world: Vec<Vector3<f64>>,
    body: Vec<Vector3<f64>>,
}

fn golden() -> Golden {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/geometry/smooth_rotation.json"
    );
    let text = std::fs::read_to_string(path).expect("fixture readable");
    let raw: SmoothRotation = serde_json::from_str(&text).expect("fixture parses");
    let q = quats(&raw.quat_xyzw);
    let vecs = |v: &[[f64; 3]]| v.iter().map(|v| Vector3::from(*v)).collect::<Vec<_>>();
    let (world, body) = (vecs(&raw.omega_world), vecs(&raw.omega_body));
    Golden {
        raw,
        q,
        world,
        body,
    }
}

fn quats(raw: &[[f64; 4]]) -> Vec<UnitQuaternion<f64>> {
    raw.iter()
        .map(|v| parse_quat(*v, QuatOrder::Xyzw).expect("fixture quaternion"))
        .collect()
}

fn errors(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> Vec<f64> {
    a.iter().zip(b).map(|(a, b)| (a - b).norm()).collect()
}

fn max(x: &[f64]) -> f64 {
    x.iter().copied().fold(0.0, f64::max)
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|e| e * e).sum::<f64>() / x.len() as f64).sqrt()
}

#[test]
fn angular_velocity_matches_scipy_in_both_frames() {
    let g = golden();
    let n = g.q.len();
    for (frame, want) in [
        (AngularVelocityFrame::World, &g.world),
        (AngularVelocityFrame::Body, &g.body),
    ] {
        let got = angular_velocity(&g.q, &g.raw.t, frame).unwrap();
        let err = errors(&got, want);
        // Interior: second-order central step (h = 10 ms ± 2 ms, |ω| up to 6 rad/s).
        let interior = &err[1..n - 1];
        assert!(
            max(interior) < 5e-3,
            "{frame:?}: interior max {}",
            max(interior)
        );
        assert!(
            rms(interior) < 2.5e-3,
            "{frame:?}: interior rms {}",
            rms(interior)
        );
        // Ends: first-order one-sided step.
        assert!(err[0] < 0.1 && err[n - 1] < 0.1, "{frame:?}: ends {err:?}");
    }
}

#[test]
fn world_rate_is_the_rotated_body_rate_for_scipy_and_for_us() {
    let g = golden();
    let scipy_rotated = rotate_series(&g.q, &g.body).unwrap();
    assert!(max(&errors(&scipy_rotated, &g.world)) < 1e-8);

    let world = angular_velocity(&g.q, &g.raw.t, AngularVelocityFrame::World).unwrap();
    let body = angular_velocity(&g.q, &g.raw.t, AngularVelocityFrame::Body).unwrap();
    let rotated = rotate_series(&g.q, &body).unwrap();
    assert!(max(&errors(&rotated, &world)) < 1e-12);
}

#[test]
fn orientation_integration_composes_like_scipy() {
    let g = golden();
    let dt = g.raw.dt_nominal;
    for (frame, w, want) in [
        (
            AngularVelocityFrame::World,
            &g.world,
            &g.raw.integrated_world_xyzw,
        ),
        (
            AngularVelocityFrame::Body,
            &g.body,
            &g.raw.integrated_body_xyzw,
        ),
    ] {
        let got = integrate_angular_velocity(w, dt, g.q[0], frame);
        let want = quats(want);
        let worst = got
            .iter()
            .zip(&want)
            .map(|(a, b)| a.angle_to(b))
            .fold(0.0, f64::max);
        assert!(worst < 1e-10, "{frame:?}: worst angle {worst}");
    }
}

#[test]
fn fixture_sign_flips_are_undone_and_orders_round_trip() {
    let g = golden();
    let flips_seen =
        g.q.windows(2)
            .filter(|w| w[0].coords.dot(&w[1].coords) < 0.0)
            .count();
    assert!(flips_seen > 10, "fixture should exercise q/-q flips");
    let mut q = g.q.clone();
    make_sign_continuous(&mut q);
    assert!(q.windows(2).all(|w| w[0].coords.dot(&w[1].coords) >= 0.0));
    // The continuous branch is the unflipped scipy output up to one global sign.
    let sign = if g.raw.sign_flipped[0] { -1.0 } else { 1.0 };
    for (i, (fixed, raw)) in q.iter().zip(&g.raw.quat_xyzw).enumerate() {
        let unflipped = if g.raw.sign_flipped[i] { -1.0 } else { 1.0 };
        let c = quat_components(fixed, QuatOrder::Xyzw);
        for (a, b) in c.iter().zip(raw) {
            assert!((a - sign * unflipped * b).abs() < 1e-12, "sample {i}");
        }
        let wxyz = quat_components(fixed, QuatOrder::Wxyz);
        let again = parse_quat(wxyz, QuatOrder::Wxyz).unwrap();
        assert!((again.coords - fixed.coords).norm() < 1e-15);
    }
}
