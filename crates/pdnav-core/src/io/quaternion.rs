//! Quaternions read from files: a file's orientation must be a unit quaternion up to the rounding
//! of its printed digits. Normalising anything else would turn wrong columns, a scaled export or
//! an overflowing norm (components beyond 1e154, whose squares are infinite, normalised to
//! (0, 0, 0, 0)) into a rotation nobody recorded.

use nalgebra::UnitQuaternion;

use crate::geometry::{parse_quat, QuatOrder};
use crate::{Error, Result};

/// Largest distance of a file quaternion's norm from 1 that is rounding, normalised silently.
pub const QUAT_NORM_TOLERANCE: f64 = 0.05;

/// The unit quaternion of four components read from a file in `order`: a non-finite component
/// or a norm farther than [`QUAT_NORM_TOLERANCE`] from 1 is an error saying what was found;
/// callers add the file and line.
pub fn unit_quat_from_file(v: [f64; 4], order: QuatOrder) -> Result<UnitQuaternion<f64>> {
    if v.iter().any(|c| !c.is_finite()) {
        return parse_quat(v, order);
    }
    let norm = robust_norm(&v);
    if (norm - 1.0).abs() > QUAT_NORM_TOLERANCE {
        return Err(Error::invalid(format!(
            "quaternion {v:?} ({order:?}) has norm {norm:.6e}, not 1 (within \
             {QUAT_NORM_TOLERANCE}): it is no unit quaternion; check that these columns hold the \
             orientation, unscaled"
        )));
    }
    parse_quat(v, order)
}

/// The Euclidean norm of `v`, scaled by its largest component first so that no square
/// overflows or underflows.
fn robust_norm(v: &[f64; 4]) -> f64 {
    let largest = v.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    if largest == 0.0 {
        return 0.0;
    }
    largest * v.iter().map(|c| (c / largest).powi(2)).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounded_quaternions_pass_and_others_are_named() {
        let q = unit_quat_from_file([0.0, 0.0, 0.0, 1.004], QuatOrder::Xyzw).unwrap();
        assert!((q.w - 1.0).abs() < 1e-15);
        for (v, norm) in [
            ([1e200, 0.0, 0.0, 0.0], "1.000000e200"),
            ([2.0, 0.0, 0.0, 0.0], "2.000000e0"),
            ([0.0; 4], "0.000000e0"),
        ] {
            let e = unit_quat_from_file(v, QuatOrder::Wxyz)
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("norm {norm}")), "{e}");
        }
        assert!(unit_quat_from_file([f64::NAN, 0.0, 0.0, 1.0], QuatOrder::Wxyz).is_err());
        assert!((robust_norm(&[1e300, 1e300, 0.0, 0.0]) / 1e300 - 2f64.sqrt()).abs() < 1e-12);
    }
}
