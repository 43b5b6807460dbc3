//! Angular velocity from a timed series of orientations, in the world or the body frame.
//!
//! With `q` mapping device -> world, the two rates are defined by
//! * World (spatial): `q̇ = ½ ω ⊗ q`, i.e. `ω = vec(2 q̇ ⊗ q*)`, the rate seen from the world frame.
//!   This is what the paper's labels are (the authors' `quaternion_to_angular_velocity`).
//! * Body: `q̇ = ½ q ⊗ ω_b`, i.e. `ω_b = vec(2 q* ⊗ q̇)`, the rate in the device's own axes. This is
//!   what a gyroscope measures.
//!
//! They are related by `ω = R(q) ω_b`.
//!
//! Instead of differencing quaternion components (the authors' way, which leaves the unit sphere
//! and breaks on q/-q flips), each step uses the rotation vector (Log) of the relative rotation
//! between neighbours, divided by its time span:
//! World `d_k = Log(q_{k+1} ⊗ q_k⁻¹) / h_k`, Body `d_k = Log(q_k⁻¹ ⊗ q_{k+1}) / h_k`,
//! with `h_k = t_{k+1} - t_k`. The Log takes the shortest rotation, so a q -> -q flip between
//! samples changes nothing: that is the sign-continuity fix, built in. It is exact for a
//! constant rate. Sample i combines its two neighbouring steps with the weights of the
//! second-order central difference on an irregular grid,
//! `ω_i = (h_i d_{i-1} + h_{i-1} d_i) / (h_{i-1} + h_i)` (the plain average for uniform steps);
//! the first and last samples take their single one-sided step. Because both frames use
//! relative rotations anchored at sample i, `ω_i = R(q_i) ω_b,i` holds to rounding.
//!
//! A step of more than half a turn between samples cannot be told from the shorter turn the other
//! way; sample fast enough for that not to happen.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Which frame an angular velocity is expressed in (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AngularVelocityFrame {
    /// Spatial rate ω, `q̇ = ½ ω ⊗ q`: the paper's label frame.
    World,
    /// Body rate ω_b, `q̇ = ½ q ⊗ ω_b`: the gyroscope's frame.
    Body,
}

/// Angular velocity (rad/s) at every sample of the orientation series `q` (device -> world) taken
/// at times `t` (s, strictly increasing), in the requested frame.
///
/// Errors when the lengths differ, there are fewer than two samples, a timestamp is not finite or
/// not strictly increasing, or a quaternion is not finite.
pub fn angular_velocity(
    q: &[UnitQuaternion<f64>],
    t: &[f64],
    frame: AngularVelocityFrame,
) -> Result<Vec<Vector3<f64>>> {
    check_series(q, t)?;
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let d: Vec<Vector3<f64>> = q
        .windows(2)
        .zip(&h)
        .map(|(w, h)| relative_rotation(&w[0], &w[1], frame).scaled_axis() / *h)
        .collect();
    let n = q.len();
    let mut omega = Vec::with_capacity(n);
    omega.push(d[0]);
    for i in 1..n - 1 {
        let (h_back, h_fwd) = (h[i - 1], h[i]);
        omega.push((d[i - 1] * h_fwd + d[i] * h_back) / (h_back + h_fwd));
    }
    omega.push(d[n - 2]);
    Ok(omega)
}

/// The rotation taking `from` to `to`, expressed in the frame the rate is wanted in.
fn relative_rotation(
    from: &UnitQuaternion<f64>,
    to: &UnitQuaternion<f64>,
    frame: AngularVelocityFrame,
) -> UnitQuaternion<f64> {
    match frame {
        AngularVelocityFrame::World => to * from.inverse(),
        AngularVelocityFrame::Body => from.inverse() * to,
    }
}

fn check_series(q: &[UnitQuaternion<f64>], t: &[f64]) -> Result<()> {
    if q.len() != t.len() {
        return Err(Error::invalid(format!(
            "angular velocity needs one timestamp per orientation: {} orientations, {} timestamps",
            q.len(),
            t.len()
        )));
    }
    if q.len() < 2 {
        return Err(Error::invalid(format!(
            "angular velocity needs at least 2 orientations, got {}",
            q.len()
        )));
    }
    if let Some(i) = t.iter().position(|t| !t.is_finite()) {
        return Err(Error::invalid(format!(
            "timestamp {i} is not finite ({})",
            t[i]
        )));
    }
    if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
        return Err(Error::invalid(format!(
            "timestamps must increase strictly: t[{}] = {} then t[{}] = {}",
            i,
            t[i],
            i + 1,
            t[i + 1]
        )));
    }
    if let Some(i) = q
        .iter()
        .position(|q| q.coords.iter().any(|c| !c.is_finite()))
    {
        return Err(Error::invalid(format!("orientation {i} is not finite")));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_support::{
        assert_vec_close, jittered_times, offset_body_spin, two_spins, uniform_times,
    };
    use AngularVelocityFrame::{Body, World};

    fn max_error(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
    }

    #[test]
    fn constant_rate_about_a_fixed_axis_is_exact_in_both_frames() {
        let w = Vector3::new(0.4, -1.1, 0.7);
        let t = jittered_times(150, 0.01);
        let q: Vec<_> = t
            .iter()
            .map(|t| UnitQuaternion::from_scaled_axis(w * *t))
            .collect();
        for frame in [World, Body] {
            for got in angular_velocity(&q, &t, frame).unwrap() {
                assert_vec_close(&got, &w, 1e-11);
            }
        }
    }

    #[test]
    fn constant_body_rate_with_world_offset_separates_the_frames() {
        let t = jittered_times(120, 0.01);
        let (q, world, body) = offset_body_spin(&t);
        let got_world = angular_velocity(&q, &t, World).unwrap();
        let got_body = angular_velocity(&q, &t, Body).unwrap();
        assert!(max_error(&got_world, &world) < 1e-11);
        assert!(max_error(&got_body, &body) < 1e-11);
        // The offset is a large rotation, so the frames really differ.
        assert!((world[0] - body[0]).norm() > 0.5);
    }

    #[test]
    fn time_varying_rates_match_closed_forms_to_second_order() {
        for frame in [World, Body] {
            let mut interior_errors = Vec::new();
            for dt in [0.01, 0.005] {
                let t = uniform_times(((2.0 / dt) as usize) + 1, dt);
                let (q, world, body) = two_spins(&t);
                let want = if frame == World { world } else { body };
                let got = angular_velocity(&q, &t, frame).unwrap();
                let n = t.len();
                interior_errors.push(max_error(&got[1..n - 1], &want[1..n - 1]));
                // One-sided ends are first order.
                assert!(max_error(&got[..1], &want[..1]) < 2.0 * dt);
                assert!(max_error(&got[n - 1..], &want[n - 1..]) < 2.0 * dt);
            }
            assert!(interior_errors[0] < 1e-4, "{frame:?}: {interior_errors:?}");
            let order = interior_errors[0] / interior_errors[1];
            assert!(
                order > 3.5,
                "{frame:?}: error ratio {order} when halving dt"
            );
        }
    }

    #[test]
    fn irregular_timestamps_keep_second_order_accuracy() {
        let t = jittered_times(201, 0.01);
        let (q, world, body) = two_spins(&t);
        let n = t.len();
        let got_world = angular_velocity(&q, &t, World).unwrap();
        let got_body = angular_velocity(&q, &t, Body).unwrap();
        assert!(max_error(&got_world[1..n - 1], &world[1..n - 1]) < 2e-4);
        assert!(max_error(&got_body[1..n - 1], &body[1..n - 1]) < 2e-4);
    }

    #[test]
    fn world_rate_is_body_rate_rotated_to_the_world() {
        let t = jittered_times(100, 0.01);
        let (q, _, _) = two_spins(&t);
        let world = angular_velocity(&q, &t, World).unwrap();
        let body = angular_velocity(&q, &t, Body).unwrap();
        for ((w, b), q) in world.iter().zip(&body).zip(&q) {
            assert_vec_close(w, &(q * b), 1e-12);
        }
    }

    #[test]
    fn random_sign_flips_give_the_same_rates() {
        let t = jittered_times(100, 0.01);
        let (q, _, _) = two_spins(&t);
        let mut flipped = q.clone();
        for i in (0..flipped.len()).filter(|i| (i * 7919) % 5 < 2) {
            flipped[i] = UnitQuaternion::new_unchecked(-flipped[i].into_inner());
        }
        for frame in [World, Body] {
            let a = angular_velocity(&q, &t, frame).unwrap();
            let b = angular_velocity(&flipped, &t, frame).unwrap();
            for (a, b) in a.iter().zip(&b) {
                assert_vec_close(a, b, 1e-14);
            }
        }
    }

    #[test]
    fn bad_series_are_errors() {
        let q = vec![UnitQuaternion::identity(); 3];
        let nan_q =
            UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
        let cases: [(&[UnitQuaternion<f64>], &[f64]); 6] = [
            (&q, &[0.0, 0.01]),
            (&q[..1], &[0.0]),
            (&q, &[0.0, 0.01, 0.01]),
            (&q, &[0.0, 0.02, 0.01]),
            (&q, &[0.0, f64::NAN, 0.02]),
            (&[q[0], nan_q, q[2]], &[0.0, 0.01, 0.02]),
        ];
        for (q, t) in cases {
            let err = angular_velocity(q, t, World).unwrap_err();
            assert!(matches!(err, Error::Invalid(_)), "{t:?}: {err}");
        }
    }
}
