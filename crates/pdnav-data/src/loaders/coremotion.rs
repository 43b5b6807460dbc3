//! iOS CoreMotion conventions, as found in OxIOD's `imuN.csv` (and any iPhone recording).
//!
//! * Acceleration is in g with the opposite sign to the specific-force convention of Android and
//!   of this crate: at rest `gravity + userAcceleration` points *down* (about −1 g on the axis
//!   facing up). Specific force is therefore `−(gravity + userAcceleration) · g`.
//! * `CMAttitude` roll, pitch and yaw (rad) compose as `R = Rz(yaw) · Rx(pitch) · Ry(roll)`
//!   (device -> reference frame, z vertical): on the OxIOD files this order maps the
//!   device-frame `gravity` column onto (0, 0, −1) and makes the attitude's body rate match the
//!   gyro; other orders and signs fail one check or the other.

use nalgebra::{UnitQuaternion, Vector3};

/// m/s² per g used to convert CoreMotion accelerations (the authors' factor).
pub(crate) const G_TO_M_S2: f64 = 9.81;

/// Specific force (m/s², +g up at rest) from CoreMotion `gravity` and `userAcceleration` (g).
pub(crate) fn specific_force(
    gravity: Vector3<f64>,
    user_acceleration: Vector3<f64>,
) -> Vector3<f64> {
    -(gravity + user_acceleration) * G_TO_M_S2
}

/// Device -> reference orientation of a `CMAttitude` given as roll, pitch, yaw (rad).
pub(crate) fn attitude(roll: f64, pitch: f64, yaw: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), roll)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn flat_phone_reads_plus_g_up() {
        // A phone lying flat, screen up: CoreMotion reports gravity (0, 0, -1) g.
        let f = specific_force(Vector3::new(0.0, 0.0, -1.0), Vector3::zeros());
        assert!((f - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-12);
    }

    #[test]
    fn attitude_order_is_yaw_pitch_roll_about_z_x_y() {
        // Pure pitch (about x) tilts the device y axis up.
        let q = attitude(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        assert!((q * Vector3::y() - Vector3::z()).norm() < 1e-12);
        // Golden value: scipy 1.17.1 `Rotation.from_euler("ZXY", [yaw, pitch, roll]).as_quat()`
        // (x, y, z, w) for roll 0.3, pitch -0.2, yaw 1.1.
        let q = attitude(0.3, -0.2, 1.1);
        let scipy = [-0.16187392, 0.0751675, 0.50151733, 0.84653827];
        assert_relative_eq!(q.i, scipy[0], epsilon = 1e-8);
        assert_relative_eq!(q.j, scipy[1], epsilon = 1e-8);
        assert_relative_eq!(q.k, scipy[2], epsilon = 1e-8);
        assert_relative_eq!(q.w, scipy[3], epsilon = 1e-8);
        // Device gravity as CoreMotion reports it, R^T (0, 0, -1), maps back to straight down.
        let g_dev = q.inverse_transform_vector(&-Vector3::z());
        assert!((q * g_dev + Vector3::z()).norm() < 1e-12);
    }
}
