//! Shared by the geometry unit tests: rotational motions with closed-form world and body rates,
//! and closeness checks for nalgebra values (the `approx` in dev-dependencies is not the version
//! nalgebra implements).

use nalgebra::{UnitQuaternion, Vector3};

/// A motion sampled at given times: orientations (device -> world), world rates, body rates.
pub type Motion = (
    Vec<UnitQuaternion<f64>>,
    Vec<Vector3<f64>>,
    Vec<Vector3<f64>>,
);

pub fn uniform_times(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|i| i as f64 * dt).collect()
}

/// `i dt` plus a deterministic jitter of up to ±0.3 dt, so steps range over 0.4..1.6 dt.
pub fn jittered_times(n: usize, dt: f64) -> Vec<f64> {
    (0..n)
        .map(|i| (i as f64 + 0.3 * (i as f64 * 12.9898).sin()) * dt)
        .collect()
}

/// `q(t) = A ⊗ Exp(t ω_b)`: a constant body rate ω_b behind a fixed world offset A, so the body
/// rate is ω_b and the world rate is the constant `A ω_b`.
pub fn offset_body_spin(t: &[f64]) -> Motion {
    let offset = UnitQuaternion::from_scaled_axis(Vector3::new(1.0, -0.8, 0.5));
    let body_rate = Vector3::new(0.3, 1.2, -0.6);
    let q = t
        .iter()
        .map(|t| offset * UnitQuaternion::from_scaled_axis(body_rate * *t))
        .collect();
    (
        q,
        vec![offset * body_rate; t.len()],
        vec![body_rate; t.len()],
    )
}

/// `q(t) = Exp(t ω₁) ⊗ Exp(t ω₂)`: a world-axis spin ω₁ composed with a body-axis spin ω₂ that
/// does not commute with it. From `q̇ = ½ ω₁ ⊗ q + ½ q ⊗ ω₂`:
/// world rate `ω₁ + R(Exp tω₁) ω₂`, body rate `R(Exp tω₂)ᵀ ω₁ + ω₂`, both time-varying.
pub fn two_spins(t: &[f64]) -> Motion {
    let w1 = Vector3::new(0.0, 0.2, 0.9);
    let w2 = Vector3::new(1.1, 0.3, 0.0);
    let mut q = Vec::with_capacity(t.len());
    let mut world = Vec::with_capacity(t.len());
    let mut body = Vec::with_capacity(t.len());
    for t in t {
        let a = UnitQuaternion::from_scaled_axis(w1 * *t);
        let b = UnitQuaternion::from_scaled_axis(w2 * *t);
        q.push(a * b);
        world.push(w1 + a * w2);
        body.push(b.inverse_transform_vector(&w1) + w2);
    }
    (q, world, body)
}

/// Panics unless `|a - b| <= eps`.
#[track_caller]
pub fn assert_vec_close(a: &Vector3<f64>, b: &Vector3<f64>, eps: f64) {
    let d = (a - b).norm();
    assert!(d <= eps, "|{a:?} - {b:?}| = {d:e} > {eps:e}");
}

/// Panics unless the quaternions' components (not just their rotations) differ by at most `eps`.
#[track_caller]
pub fn assert_quat_close(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, eps: f64) {
    let d = (a.coords - b.coords).norm();
    assert!(d <= eps, "|{a:?} - {b:?}| = {d:e} > {eps:e}");
}
