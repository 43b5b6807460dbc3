//! The device's own orientation estimate (what Android reports as the game rotation vector): the
//! measured gyro integrated, with the accelerometer pulling the tilt toward gravity.
//!
//! A proportional complementary filter (Mahony without the integral term): with the estimated
//! up direction in the device frame `v = q⁻¹ ẑ` and the measured one `â = f / |f|`, the body rate
//! used is `ω_gyro + k (â × v)`, applied only while `| |f| − g |` is under a gate so that hard
//! accelerations do not tilt the estimate. The correction axis is horizontal, so roll and pitch
//! stay close to the truth while the heading drifts with the gyro's vertical bias and scale
//! errors, as a real game rotation vector does. Its world frame differs from the ground truth's by
//! a heading offset chosen at the start.

use nalgebra::{UnitQuaternion, Vector3};

/// Tilt correction gain (rad/s per rad of tilt error): a 10 s time constant, long against the
/// gait cycle so that the walking accelerations average out.
pub const TILT_GAIN_PER_S: f64 = 0.1;
/// Gyro bias learning gain (rad/s² per rad of tilt error): with the tilt gain, a critically
/// damped loop (ζ ≈ 1.1) that learns the horizontal gyro bias in some ten seconds of rest.
pub const BIAS_GAIN_PER_S2: f64 = 0.002;
/// The accelerometer's weight falls linearly to 0 as `| |f| − g |` reaches this (m/s²)...
pub const ACCEL_GATE_M_S2: f64 = 1.5;
/// ... and as the measured rotation rate reaches this (rad/s): a turning or swinging device
/// feels centripetal and tangential accelerations that are not gravity.
pub const RATE_GATE_RAD_S: f64 = 1.5;

/// Running state of the filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationFilter {
    q: UnitQuaternion<f64>,
    /// Estimated gyro bias (rad/s), learnt about the horizontal axes only.
    bias: Vector3<f64>,
    gravity_m_s2: f64,
}

impl OrientationFilter {
    /// Starts at `initial` (device → filter world).
    pub fn new(initial: UnitQuaternion<f64>, gravity_m_s2: f64) -> OrientationFilter {
        OrientationFilter {
            q: initial,
            bias: Vector3::zeros(),
            gravity_m_s2,
        }
    }

    pub fn orientation(&self) -> UnitQuaternion<f64> {
        self.q
    }

    /// The estimated gravity in the device frame (what Android reports as `gravity`).
    pub fn gravity(&self) -> Vector3<f64> {
        self.q
            .inverse_transform_vector(&Vector3::new(0.0, 0.0, self.gravity_m_s2))
    }

    /// Advances by `dt_s` with the measured gyro (rad/s) and specific force (m/s²).
    pub fn update(&mut self, gyro: &Vector3<f64>, specific_force: &Vector3<f64>, dt_s: f64) {
        let norm = specific_force.norm();
        let weight = (1.0 - (norm - self.gravity_m_s2).abs() / ACCEL_GATE_M_S2).max(0.0)
            * (1.0 - gyro.norm() / RATE_GATE_RAD_S).max(0.0);
        let mut rate = gyro - self.bias;
        if weight > 0.0 {
            let measured_up = specific_force / norm;
            let estimated_up = self.q.inverse_transform_vector(&Vector3::z());
            let error = measured_up.cross(&estimated_up) * weight;
            self.bias -= error * (BIAS_GAIN_PER_S2 * dt_s);
            rate += error * TILT_GAIN_PER_S;
        }
        self.q = self.q * UnitQuaternion::from_scaled_axis(rate * dt_s);
        self.q.renormalize_fast();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.81;

    #[test]
    fn tilt_converges_to_gravity_and_heading_is_left_alone() {
        let truth = UnitQuaternion::from_euler_angles(0.2, -0.1, 0.8);
        let f = truth.inverse_transform_vector(&Vector3::new(0.0, 0.0, G));
        let start = UnitQuaternion::from_euler_angles(0.3, 0.05, 0.8);
        let mut filter = OrientationFilter::new(start, G);
        for _ in 0..(120 * 200) {
            filter.update(&Vector3::zeros(), &f, 1.0 / 200.0);
        }
        let up = filter.orientation() * f / G;
        assert!((up - Vector3::z()).norm() < 1e-4, "{up}");
        assert!((filter.gravity() - f).norm() < 1e-3);
    }

    #[test]
    fn a_vertical_gyro_bias_drifts_the_heading_at_its_rate() {
        let bias = 0.002;
        let f = Vector3::new(0.0, 0.0, G);
        let mut filter = OrientationFilter::new(UnitQuaternion::identity(), G);
        let seconds = 60.0;
        for _ in 0..(seconds as usize * 200) {
            filter.update(&Vector3::new(0.0, 0.0, bias), &f, 1.0 / 200.0);
        }
        let (roll, pitch, yaw) = filter.orientation().euler_angles();
        assert!((yaw - bias * seconds).abs() < 1e-9, "{yaw}");
        assert!(roll.abs() < 1e-12 && pitch.abs() < 1e-12);
    }

    #[test]
    fn strong_accelerations_are_ignored() {
        let f = Vector3::new(8.0, 0.0, G);
        let mut filter = OrientationFilter::new(UnitQuaternion::identity(), G);
        filter.update(&Vector3::zeros(), &f, 0.005);
        assert_eq!(filter.orientation(), UnitQuaternion::identity());
    }
}
