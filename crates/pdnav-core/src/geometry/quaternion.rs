//! Quaternion component order, named at every boundary.
//!
//! Datasets disagree on where the scalar goes (RoNIN and RIDI store w,x,y,z; OxIOD, TLIO and TUM
//! files store x,y,z,w; scipy's `Rotation.from_quat` expects x,y,z,w). The authors' RoNIN loader
//! mixed the two, which silently rotated its angular-velocity labels. Every conversion between raw
//! numbers and a [`UnitQuaternion`] therefore takes a [`QuatOrder`], so a loader cannot get the order
//! wrong without writing the wrong name.

use nalgebra::{Quaternion, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Smallest norm accepted before normalising: below it the direction is rounding noise, not data.
pub const MIN_QUAT_NORM: f64 = 1e-9;

/// Where the scalar part sits in four raw quaternion components.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum QuatOrder {
    /// Scalar first: `[w, x, y, z]` (RoNIN, RIDI, EuRoC, numpy-quaternion, evo).
    Wxyz,
    /// Scalar last: `[x, y, z, w]` (OxIOD, TLIO, TUM files, scipy).
    Xyzw,
}

/// Parses four raw components in the given order into a normalised unit quaternion.
///
/// Errors on a non-finite component or a norm below [`MIN_QUAT_NORM`]: normalising either would
/// invent an orientation.
pub fn parse_quat(v: [f64; 4], order: QuatOrder) -> Result<UnitQuaternion<f64>> {
    if v.iter().any(|c| !c.is_finite()) {
        return Err(Error::invalid(format!(
            "quaternion {v:?} ({order:?}) has a non-finite component"
        )));
    }
    let q = match order {
        QuatOrder::Wxyz => Quaternion::new(v[0], v[1], v[2], v[3]),
        QuatOrder::Xyzw => Quaternion::new(v[3], v[0], v[1], v[2]),
    };
    let norm = q.norm();
    if norm < MIN_QUAT_NORM {
        return Err(Error::invalid(format!(
            "quaternion {v:?} ({order:?}) has norm {norm:e}, too small to normalise"
        )));
    }
    Ok(UnitQuaternion::new_unchecked(q / norm))
}

/// The four components of `q` in the given order (the inverse of [`parse_quat`]).
pub fn quat_components(q: &UnitQuaternion<f64>, order: QuatOrder) -> [f64; 4] {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    match order {
        QuatOrder::Wxyz => [w, x, y, z],
        QuatOrder::Xyzw => [x, y, z, w],
    }
}

/// Flips signs (q -> -q, the same rotation) so that consecutive quaternions have a dot product
/// >= 0.
///
/// Sources hand out either sign freely; component-wise operations (finite differences,
/// interpolation, averaging, plotting) need one continuous branch. Each sample is compared with its
/// already-corrected predecessor, so the first sample keeps its sign.
pub fn make_sign_continuous(q: &mut [UnitQuaternion<f64>]) {
    for i in 1..q.len() {
        if q[i - 1].coords.dot(&q[i].coords) < 0.0 {
            q[i] = UnitQuaternion::new_unchecked(-q[i].into_inner());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_support::{assert_quat_close, assert_vec_close};
    use approx::assert_relative_eq;
    use nalgebra::Vector3;

    #[test]
    fn orders_place_the_scalar_where_they_say() {
        // 90 degrees about z: w = cos 45, z = sin 45.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let a = parse_quat([h, 0.0, 0.0, h], QuatOrder::Wxyz).unwrap();
        let b = parse_quat([0.0, 0.0, h, h], QuatOrder::Xyzw).unwrap();
        assert_quat_close(&a, &b, 1e-15);
        let x_to_y = a * Vector3::x();
        assert_vec_close(&x_to_y, &Vector3::y(), 1e-15);
    }

    #[test]
    fn mixing_orders_gives_a_different_rotation() {
        let raw = [0.9, 0.1, -0.3, 0.2];
        let a = parse_quat(raw, QuatOrder::Wxyz).unwrap();
        let b = parse_quat(raw, QuatOrder::Xyzw).unwrap();
        assert!(a.angle_to(&b) > 0.5);
    }

    #[test]
    fn parse_normalises_and_components_round_trip() {
        let raw = [2.0, -1.0, 0.5, 3.0];
        let norm = raw.iter().map(|c| c * c).sum::<f64>().sqrt();
        for order in [QuatOrder::Wxyz, QuatOrder::Xyzw] {
            let q = parse_quat(raw, order).unwrap();
            let back = quat_components(&q, order);
            for (b, r) in back.iter().zip(raw) {
                assert_relative_eq!(*b, r / norm, epsilon = 1e-15);
            }
        }
    }

    #[test]
    fn bad_components_are_errors() {
        for raw in [
            [f64::NAN, 0.0, 0.0, 1.0],
            [0.0, f64::INFINITY, 0.0, 1.0],
            [0.0, 0.0, 0.0, 0.0],
            [1e-12, 0.0, 0.0, 0.0],
        ] {
            let err = parse_quat(raw, QuatOrder::Wxyz).unwrap_err();
            assert!(matches!(err, Error::Invalid(_)), "{raw:?}: {err}");
        }
    }

    #[test]
    fn sign_continuity_removes_flips_and_keeps_rotations() {
        let original: Vec<_> = (0..20)
            .map(|i| UnitQuaternion::from_scaled_axis(Vector3::new(0.1, 0.3, -0.2) * i as f64))
            .collect();
        let mut q = original.clone();
        for i in [3, 4, 9, 15] {
            q[i] = UnitQuaternion::new_unchecked(-q[i].into_inner());
        }
        make_sign_continuous(&mut q);
        for (a, b) in q.windows(2).map(|w| (w[0], w[1])) {
            assert!(a.coords.dot(&b.coords) >= 0.0);
        }
        for (a, b) in q.iter().zip(&original) {
            assert_quat_close(a, b, 1e-15);
        }
    }
}
