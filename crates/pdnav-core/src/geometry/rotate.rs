//! Rotating vector series between the device frame and the world frame.
//!
//! The paper feeds the network IMU signals expressed in a gravity-aligned world frame, using the
//! orientation that comes with each dataset. Orientations here map device -> world, so
//! `q_i * v_i` takes a device-frame sample to the world frame and `q_i⁻¹ * v_i` goes back.

use nalgebra::{UnitQuaternion, Vector3};

use crate::{Error, Result};

/// World-frame series `q_i * v_i` from device-frame samples `v_i` (`q` maps device -> world).
pub fn rotate_series(q: &[UnitQuaternion<f64>], v: &[Vector3<f64>]) -> Result<Vec<Vector3<f64>>> {
    check_lengths(q, v)?;
    Ok(q.iter().zip(v).map(|(q, v)| q * v).collect())
}

/// Device-frame series `q_i⁻¹ * v_i` from world-frame samples `v_i` (inverse of [`rotate_series`]).
pub fn rotate_series_inverse(
    q: &[UnitQuaternion<f64>],
    v: &[Vector3<f64>],
) -> Result<Vec<Vector3<f64>>> {
    check_lengths(q, v)?;
    Ok(q.iter()
        .zip(v)
        .map(|(q, v)| q.inverse_transform_vector(v))
        .collect())
}

fn check_lengths(q: &[UnitQuaternion<f64>], v: &[Vector3<f64>]) -> Result<()> {
    if q.len() != v.len() {
        return Err(Error::invalid(format!(
            "rotating a series needs one orientation per vector: {} orientations, {} vectors",
            q.len(),
            v.len()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_support::assert_vec_close;
    use approx::assert_relative_eq;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn device_x_becomes_world_y_after_a_quarter_turn_about_z() {
        let q = vec![UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2); 2];
        let v = vec![Vector3::x(), Vector3::new(0.0, 0.0, 9.81)];
        let w = rotate_series(&q, &v).unwrap();
        assert_vec_close(&w[0], &Vector3::y(), 1e-15);
        assert_vec_close(&w[1], &v[1], 1e-15);
        let back = rotate_series_inverse(&q, &w).unwrap();
        assert_vec_close(&back[0], &Vector3::x(), 1e-15);
    }

    #[test]
    fn inverse_undoes_forward_sample_by_sample() {
        let q: Vec<_> = (0..10)
            .map(|i| UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 0.5) * i as f64))
            .collect();
        let v: Vec<_> = (0..10)
            .map(|i| Vector3::new(1.0, i as f64, -2.0 * i as f64))
            .collect();
        let w = rotate_series(&q, &v).unwrap();
        for (i, (wi, vi)) in w.iter().zip(&v).enumerate() {
            assert_relative_eq!(wi.norm(), vi.norm(), epsilon = 1e-12);
            assert_vec_close(wi, &(q[i].to_rotation_matrix() * vi), 1e-12);
        }
        let back = rotate_series_inverse(&q, &w).unwrap();
        for (b, vi) in back.iter().zip(&v) {
            assert_vec_close(b, vi, 1e-12);
        }
    }

    #[test]
    fn length_mismatch_is_an_error() {
        let q = vec![UnitQuaternion::identity(); 3];
        let v = vec![Vector3::x(); 2];
        assert!(matches!(rotate_series(&q, &v), Err(Error::Invalid(_))));
        assert!(matches!(
            rotate_series_inverse(&q, &v),
            Err(Error::Invalid(_))
        ));
    }
}
