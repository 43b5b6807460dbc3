//! How the training labels are made from ground-truth poses, the same way for every source.
//!
//! * Velocity: world-frame derivative of the positions, second-order central differences
//!   (weighted for uneven steps), one-sided at the two ends. Unlike the authors' backward
//!   difference with `v[0] = 0`, it is centred (no half-sample delay) and trapezoidal
//!   integration of it gives the positions back up to the curvature of the path.
//! * Angular velocity: world-frame (spatial) rate of the device -> world orientations, from
//!   [`pdnav_core::geometry::angular_velocity`] (relative rotations, so q/-q flips do no harm).

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::{angular_velocity, AngularVelocityFrame};

use crate::{Error, Result};

/// World-frame velocity (m/s) at every sample of the positions `p` (m) taken at times `t` (s,
/// strictly increasing): `v_i = (h_i d_{i-1} + h_{i-1} d_i) / (h_{i-1} + h_i)` with the step
/// velocities `d_k = (p_{k+1} - p_k) / h_k`; `v_0 = d_0`, `v_last = d_last`.
pub fn velocity_labels(t: &[f64], p: &[Vector3<f64>]) -> Result<Vec<Vector3<f64>>> {
    if t.len() != p.len() {
        return Err(Error::invalid(format!(
            "velocity labels: {} timestamps but {} positions",
            t.len(),
            p.len()
        )));
    }
    if p.len() < 2 {
        return Err(Error::invalid(format!(
            "velocity labels need at least 2 positions, got {}",
            p.len()
        )));
    }
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if let Some(i) = h.iter().position(|h| !(*h > 0.0 && h.is_finite())) {
        return Err(Error::invalid(format!(
            "velocity labels: timestamps must increase strictly: t[{}] = {} after t[{i}] = {}",
            i + 1,
            t[i + 1],
            t[i]
        )));
    }
    let d: Vec<Vector3<f64>> = p
        .windows(2)
        .zip(&h)
        .map(|(w, h)| (w[1] - w[0]) / *h)
        .collect();
    let n = p.len();
    let mut v = Vec::with_capacity(n);
    v.push(d[0]);
    for i in 1..n - 1 {
        v.push((d[i - 1] * h[i] + d[i] * h[i - 1]) / (h[i - 1] + h[i]));
    }
    v.push(d[n - 2]);
    Ok(v)
}

/// World-frame angular velocity (rad/s) of device -> world orientations `q` at times `t`.
pub fn angular_velocity_labels(t: &[f64], q: &[UnitQuaternion<f64>]) -> Result<Vec<Vector3<f64>>> {
    Ok(angular_velocity(q, t, AngularVelocityFrame::World)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn velocity_is_exact_for_a_parabola_on_an_uneven_grid() {
        // p(t) = a t² + b t: the weighted central difference is exact for quadratics inside.
        let t = [0.0, 0.01, 0.025, 0.03, 0.05, 0.06];
        let (a, b) = (Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, 0.0, -1.0));
        let p: Vec<_> = t.iter().map(|&s| a * s * s + b * s).collect();
        let v = velocity_labels(&t, &p).unwrap();
        for i in 1..t.len() - 1 {
            assert!((v[i] - (a * (2.0 * t[i]) + b)).norm() < 1e-9, "{i}");
        }
        // One-sided ends: the chord slope.
        assert!((v[0] - (p[1] - p[0]) / 0.01).norm() < 1e-12);
    }

    #[test]
    fn velocity_rejects_bad_input() {
        let p = vec![Vector3::zeros(); 3];
        assert!(velocity_labels(&[0.0, 1.0], &p).is_err());
        assert!(velocity_labels(&[0.0, 1.0, 1.0], &p).is_err());
        assert!(velocity_labels(&[0.0, f64::NAN, 1.0], &p).is_err());
        assert!(velocity_labels(&[0.0], &p[..1]).is_err());
    }
}
