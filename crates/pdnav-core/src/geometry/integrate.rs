//! Integration of the network's dense outputs: velocity -> position and angular velocity ->
//! orientation, at a fixed sample interval.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::AngularVelocityFrame;

/// Quadrature rule for velocity -> position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// `p_0 = p0`, `p_i = p_{i-1} + dt (v_{i-1} + v_i) / 2`: exact for piecewise-linear velocity.
    Trapezoid,
    /// `p_i = p0 + dt Σ_{k<=i} v_k`: the authors' `cumsum(v)/fs`, kept to reproduce their numbers.
    /// Note that already `p_0 = p0 + dt v_0`.
    Rectangle,
}

/// Positions (m) from velocities (m/s) sampled every `dt` seconds, one position per velocity.
pub fn integrate_velocity(
    v: &[Vector3<f64>],
    dt: f64,
    p0: Vector3<f64>,
    method: Integrator,
) -> Vec<Vector3<f64>> {
    let mut p = Vec::with_capacity(v.len());
    let mut acc = p0;
    match method {
        Integrator::Trapezoid => {
            if !v.is_empty() {
                p.push(acc);
            }
            for w in v.windows(2) {
                acc += (w[0] + w[1]) * (0.5 * dt);
                p.push(acc);
            }
        }
        Integrator::Rectangle => {
            for vi in v {
                acc += vi * dt;
                p.push(acc);
            }
        }
    }
    p
}

/// Orientations (device -> world) from angular velocities (rad/s) sampled every `dt` seconds,
/// one orientation per rate: `q_0 = q0`, then one step per sample (the last rate is not needed).
///
/// * World frame: `q_{i+1} = Exp(ω_i dt) ⊗ q_i`, multiplying on the LEFT. A world-frame rate
///   rotates the already-mapped world axes, so its increment acts after `q_i` (which maps
///   device -> world); this integrates `q̇ = ½ ω ⊗ q`.
/// * Body frame: `q_{i+1} = q_i ⊗ Exp(ω_i dt)`, multiplying on the RIGHT. A body rate (a gyro
///   reading) rotates the device's own axes, so its increment acts before `q_i` maps them to the
///   world; this integrates `q̇ = ½ q ⊗ ω_b`.
///
/// Each step holds the rate of its starting sample (forward Euler on the rotation group: exact
/// for a constant rate, first-order otherwise). The authors' `integrate_orientation` is the Body
/// rule applied to their world-frame labels; it yields a pseudo-orientation, not the device's.
pub fn integrate_angular_velocity(
    w: &[Vector3<f64>],
    dt: f64,
    q0: UnitQuaternion<f64>,
    frame: AngularVelocityFrame,
) -> Vec<UnitQuaternion<f64>> {
    let mut q = Vec::with_capacity(w.len());
    let Some((_, steps)) = w.split_last() else {
        return q;
    };
    q.push(q0);
    let mut current = q0;
    for wi in steps {
        let increment = UnitQuaternion::from_scaled_axis(wi * dt);
        current = match frame {
            AngularVelocityFrame::World => increment * current,
            AngularVelocityFrame::Body => current * increment,
        };
        current.renormalize_fast();
        q.push(current);
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::angular_velocity;
    use crate::geometry::test_support::{
        assert_vec_close, offset_body_spin, two_spins, uniform_times,
    };
    use AngularVelocityFrame::{Body, World};

    const DT: f64 = 0.01;

    fn max_angle(a: &[UnitQuaternion<f64>], b: &[UnitQuaternion<f64>]) -> f64 {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .map(|(a, b)| a.angle_to(b))
            .fold(0.0, f64::max)
    }

    #[test]
    fn trapezoid_is_exact_for_constant_acceleration() {
        let (p0, v0, a) = (
            Vector3::new(1.0, -2.0, 0.5),
            Vector3::new(0.3, 1.0, -0.2),
            Vector3::new(0.5, -0.1, 9.81),
        );
        let t = uniform_times(300, DT);
        let v: Vec<_> = t.iter().map(|t| v0 + a * *t).collect();
        let p = integrate_velocity(&v, DT, p0, Integrator::Trapezoid);
        assert_eq!(p.len(), v.len());
        for (p, t) in p.iter().zip(&t) {
            assert_vec_close(p, &(p0 + v0 * *t + a * (0.5 * t * t)), 1e-11);
        }
    }

    #[test]
    fn rectangle_is_the_authors_cumsum() {
        let v: Vec<_> = (0..50)
            .map(|i| Vector3::new((i as f64).sin(), i as f64 * 0.1, -1.0))
            .collect();
        let p0 = Vector3::new(3.0, 0.0, -1.0);
        let p = integrate_velocity(&v, DT, p0, Integrator::Rectangle);
        let mut cumsum = Vector3::zeros();
        for (pi, vi) in p.iter().zip(&v) {
            cumsum += vi;
            assert_vec_close(pi, &(p0 + cumsum * DT), 1e-13);
        }
        // Constant acceleration: p_i = p0 + dt ((i+1) v0 + a dt i(i+1)/2).
        let (v0, a) = (Vector3::new(1.0, 0.0, 2.0), Vector3::new(0.0, 3.0, -1.0));
        let v: Vec<_> = (0..100).map(|k| v0 + a * (k as f64 * DT)).collect();
        let p = integrate_velocity(&v, DT, p0, Integrator::Rectangle);
        for (i, pi) in p.iter().enumerate() {
            let n = i as f64;
            let want = p0 + (v0 * (n + 1.0) + a * (DT * n * (n + 1.0) / 2.0)) * DT;
            assert_vec_close(pi, &want, 1e-12);
        }
    }

    #[test]
    fn empty_series_integrate_to_empty() {
        for method in [Integrator::Trapezoid, Integrator::Rectangle] {
            assert!(integrate_velocity(&[], DT, Vector3::zeros(), method).is_empty());
        }
        assert!(integrate_angular_velocity(&[], DT, UnitQuaternion::identity(), World).is_empty());
    }

    #[test]
    fn constant_body_rate_integrates_exactly_in_its_own_frame_only() {
        let t = uniform_times(200, DT);
        let (q, world, body) = offset_body_spin(&t);
        let from_body = integrate_angular_velocity(&body, DT, q[0], Body);
        let from_world = integrate_angular_velocity(&world, DT, q[0], World);
        assert!(max_angle(&from_body, &q) < 1e-12);
        assert!(max_angle(&from_world, &q) < 1e-12);
        // Body rates pushed through the world rule (left multiplication) go astray.
        let swapped = integrate_angular_velocity(&body, DT, q[0], World);
        assert!(max_angle(&swapped, &q) > 1.0);
    }

    #[test]
    fn integrating_the_measured_rate_reproduces_the_orientations() {
        let t = uniform_times(201, DT);
        let (q, _, _) = two_spins(&t);
        for (frame, wrong) in [(World, Body), (Body, World)] {
            let w = angular_velocity(&q, &t, frame).unwrap();
            let back = integrate_angular_velocity(&w, DT, q[0], frame);
            let err = max_angle(&back, &q);
            // Forward Euler on the group is first order: about 8e-3 rad after 2 s here.
            assert!(err < 1e-2, "{frame:?}: max angle error {err}");
            // Integrating with the other frame's rule must fail on this non-commuting motion,
            // which is what makes this test pin the left/right convention.
            let swapped = integrate_angular_velocity(&w, DT, q[0], wrong);
            let swapped_err = max_angle(&swapped, &q);
            assert!(
                swapped_err > 0.5,
                "{frame:?} rates, {wrong:?} rule: {swapped_err}"
            );
        }
    }
}
