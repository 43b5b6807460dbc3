//! The few SO(3) operations the filter needs: the hat map, Exp, the right Jacobian and the yaw and
//! pitch of extrinsic x-y-z Euler angles (TLIO's `compute_euler_from_matrix(R, "xyz",
//! extrinsic=True)`), in one place so that every module linearises the same way.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// Below this angle (rad) the closed forms of [`right_jacobian`] lose digits to cancellation and
/// its Taylor series is exact to rounding.
const SMALL_ANGLE: f64 = 1e-4;

/// `[v]×`, the matrix with `[v]× w = v × w`.
pub(crate) fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Exp: the rotation by `|phi|` about `phi`.
pub(crate) fn exp(phi: &Vector3<f64>) -> Rotation3<f64> {
    Rotation3::from_scaled_axis(*phi)
}

/// Log, accurate at small angles: nalgebra's `scaled_axis` takes the angle from an arccosine,
/// which loses half the digits near the identity, where finite differences live.
#[cfg(test)]
pub(crate) fn log(r: &Rotation3<f64>) -> Vector3<f64> {
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(r);
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    if s == 0.0 {
        return Vector3::zeros();
    }
    v * (2.0 * s.atan2(w) / s)
}

/// The right Jacobian `Jr(φ)`: `Exp(φ + δ) ≈ Exp(φ) Exp(Jr(φ) δ)`.
pub(crate) fn right_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let k = skew(phi);
    let k2 = k * k;
    if theta < SMALL_ANGLE {
        Matrix3::identity() - 0.5 * k + k2 / 6.0
    } else {
        let t2 = theta * theta;
        Matrix3::identity() - (1.0 - theta.cos()) / t2 * k
            + (theta - theta.sin()) / (t2 * theta) * k2
    }
}

/// Yaw γ and pitch β of `R = R_z(γ) R_y(β) R_x(α)`: `γ = atan2(R₁₀, R₀₀)`, `β ∈ [−π/2, π/2]`.
pub(crate) fn yaw_pitch(r: &Rotation3<f64>) -> (f64, f64) {
    let m = r.matrix();
    let yaw = m[(1, 0)].atan2(m[(0, 0)]);
    let pitch = (-m[(2, 0)]).atan2(m[(0, 0)].hypot(m[(1, 0)]));
    (yaw, pitch)
}

/// `R_z(γ)`, the rotation by `γ` about the world z axis.
pub(crate) fn rot_z(yaw: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn skew_is_the_cross_product() {
        let (a, b) = (Vector3::new(0.3, -1.2, 2.0), Vector3::new(-0.7, 0.4, 1.1));
        assert_relative_eq!(skew(&a) * b, a.cross(&b), epsilon = 1e-15);
    }

    #[test]
    fn right_jacobian_matches_finite_differences_at_large_and_small_angles() {
        for phi in [
            Vector3::new(0.4, -1.1, 0.7),
            Vector3::new(2e-5, -1e-5, 3e-5),
        ] {
            let jr = right_jacobian(&phi);
            let eps = 1e-6;
            for c in 0..3 {
                let d = Vector3::ith(c, eps);
                // Exp(φ)⁻¹ Exp(φ ± δ) = Exp(±Jr δ): the log over 2ε is column c of Jr.
                let plus = log(&(exp(&phi).inverse() * exp(&(phi + d))));
                let minus = log(&(exp(&phi).inverse() * exp(&(phi - d))));
                let column = (plus - minus) / (2.0 * eps);
                assert_relative_eq!(column, jr.column(c).into_owned(), epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn log_inverts_exp_from_tiny_to_large_angles() {
        for phi in [
            Vector3::new(1e-9, -2e-9, 3e-10),
            Vector3::new(0.3, 0.2, -0.1),
            Vector3::new(-2.0, 1.0, 1.5),
        ] {
            assert_relative_eq!(log(&exp(&phi)), phi, max_relative = 1e-12);
        }
    }

    #[test]
    fn yaw_and_pitch_recover_the_extrinsic_xyz_angles() {
        let (roll, pitch, yaw) = (0.3, -0.6, 2.5);
        // nalgebra's from_euler_angles is R_z(yaw) R_y(pitch) R_x(roll), built here by hand.
        let r = rot_z(yaw)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
        let (g, b) = yaw_pitch(&r);
        assert_relative_eq!(g, yaw, epsilon = 1e-14);
        assert_relative_eq!(b, pitch, epsilon = 1e-14);
    }
}
