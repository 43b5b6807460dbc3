//! The device's own orientation estimate (what Android reports as the game rotation vector): the
//! measured gyro integrated, with the accelerometer pulling the tilt toward gravity.
//!
//! A Mahony-type complementary filter: with the estimated up direction in the device frame
//! `v = q⁻¹ ẑ` and the measured one `â = f / |f|`, the error `e = w (â × v)` corrects the body
//! rate, `ω = ω_gyro − b̂ + k_p e`, and teaches the gyro bias estimate, `ḃ̂ = −k_i e`. The weight
//! `w` falls to 0 as `| |f| − g |` or the rotation rate grows, so that turning, swinging or
//! accelerating devices (whose specific force is not gravity) do not tilt the estimate. The
//! correction axis is horizontal, so roll and pitch stay within a degree or two of the truth
//! (off by the accelerometer's own bias and the gait's uncorrected accelerations) while the
//! heading drifts with the gyro's vertical bias and scale errors, as a real game rotation vector
//! does. Its world frame differs from the ground truth's by a heading offset chosen at the start.

use nalgebra::{UnitQuaternion, Vector3};

/// Tilt correction gain (rad/s per rad of tilt error) at full weight: a 10 s time constant, long
/// against the gait cycle so that the walking accelerations average out.
pub const TILT_GAIN_PER_S: f64 = 0.1;
/// Gyro bias learning gain (rad/s² per rad of tilt error): with the tilt gain, a critically
/// damped loop (ζ ≈ 1.1) that learns the horizontal gyro bias in some ten seconds of rest.
pub const BIAS_GAIN_PER_S2: f64 = 0.002;
/// The accelerometer's weight falls linearly to 0 as the recent mean of `| |f| − g |` reaches
/// this (m/s²)...
pub const ACCEL_GATE_M_S2: f64 = 3.0;
/// ... and as the recent mean rotation rate reaches this (rad/s): a turning or swinging device
/// feels centripetal and tangential accelerations that are not gravity.
pub const RATE_GATE_RAD_S: f64 = 2.0;
/// Time constant of those recent means (s): longer than a stride, so that the weight does not
/// follow the gait phase (which would bias the averaged tilt error).
pub const ACTIVITY_TIME_S: f64 = 1.5;
/// The bias is learnt only at rest: while the weight is above this, and the sample itself is
/// within the two following limits of `| |f| − g |` (m/s²) and rotation rate (rad/s).
pub const BIAS_LEARNING_WEIGHT: f64 = 0.8;
pub const REST_ACCEL_M_S2: f64 = 0.5;
pub const REST_RATE_RAD_S: f64 = 0.2;

/// Running state of the filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationFilter {
    q: UnitQuaternion<f64>,
    /// Estimated gyro bias (rad/s), learnt about the horizontal axes only.
    bias: Vector3<f64>,
    /// Recent means of `| |f| − g |` and of the rotation rate.
    acceleration: f64,
    rotation: f64,
    gravity_m_s2: f64,
}

impl OrientationFilter {
    /// Starts at `initial` (device → filter world), at rest.
    pub fn new(initial: UnitQuaternion<f64>, gravity_m_s2: f64) -> OrientationFilter {
        OrientationFilter {
            q: initial,
            bias: Vector3::zeros(),
            acceleration: 0.0,
            rotation: 0.0,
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
        let mut rate = gyro - self.bias;
        let (deviation, spin) = ((norm - self.gravity_m_s2).abs(), rate.norm());
        let smoothing = dt_s / ACTIVITY_TIME_S;
        self.acceleration += (deviation - self.acceleration) * smoothing;
        self.rotation += (spin - self.rotation) * smoothing;
        let weight = (1.0 - self.acceleration / ACCEL_GATE_M_S2).max(0.0)
            * (1.0 - self.rotation / RATE_GATE_RAD_S).max(0.0);
        if weight > 0.0 && norm > 0.0 {
            let measured_up = specific_force / norm;
            let estimated_up = self.q.inverse_transform_vector(&Vector3::z());
            let error = measured_up.cross(&estimated_up) * weight;
            if weight > BIAS_LEARNING_WEIGHT
                && deviation < REST_ACCEL_M_S2
                && spin < REST_RATE_RAD_S
            {
                self.bias -= error * (BIAS_GAIN_PER_S2 * dt_s);
            }
            rate += error * TILT_GAIN_PER_S;
        }
        self.q *= UnitQuaternion::from_scaled_axis(rate * dt_s);
        self.q.renormalize_fast();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.81;
    const DT: f64 = 1.0 / 200.0;

    fn run(filter: &mut OrientationFilter, gyro: Vector3<f64>, f: Vector3<f64>, seconds: f64) {
        for _ in 0..(seconds / DT) as usize {
            filter.update(&gyro, &f, DT);
        }
    }

    fn tilt_error(filter: &OrientationFilter, f: &Vector3<f64>) -> f64 {
        (filter.orientation() * f / f.norm())
            .z
            .clamp(-1.0, 1.0)
            .acos()
    }

    #[test]
    fn tilt_converges_to_gravity_and_heading_is_left_alone() {
        let truth = UnitQuaternion::from_euler_angles(0.2, -0.1, 0.8);
        let f = truth.inverse_transform_vector(&Vector3::new(0.0, 0.0, G));
        let mut filter =
            OrientationFilter::new(UnitQuaternion::from_euler_angles(0.3, 0.05, 0.8), G);
        run(&mut filter, Vector3::zeros(), f, 300.0);
        assert!(
            tilt_error(&filter, &f) < 1e-4,
            "{}",
            tilt_error(&filter, &f)
        );
        assert!((filter.gravity() - f).norm() < 1e-3);
    }

    #[test]
    fn a_horizontal_gyro_bias_is_learnt_at_rest_and_a_vertical_one_drifts_the_heading() {
        let f = Vector3::new(0.0, 0.0, G);
        let mut filter = OrientationFilter::new(UnitQuaternion::identity(), G);
        let bias = Vector3::new(0.003, -0.002, 0.001);
        let seconds = 300.0;
        run(&mut filter, bias, f, seconds);
        // A proportional filter alone would keep a tilt of |b_xy| / k = 0.036 rad.
        assert!(
            tilt_error(&filter, &f) < 1e-3,
            "{}",
            tilt_error(&filter, &f)
        );
        assert!(
            (filter.bias.xy() - bias.xy()).norm() < 1e-4,
            "{}",
            filter.bias
        );
        let (_, _, yaw) = filter.orientation().euler_angles();
        assert!((yaw - bias.z * seconds).abs() < 0.01, "{yaw}");
    }

    #[test]
    fn sustained_accelerations_and_rotations_are_not_taken_for_gravity() {
        // Accelerating at 10 m/s² forward: the specific force leans 45° from the vertical.
        let f = Vector3::new(10.0, 0.0, G);
        let mut filter = OrientationFilter::new(UnitQuaternion::identity(), G);
        run(&mut filter, Vector3::zeros(), f, 10.0);
        let before = filter.orientation();
        run(&mut filter, Vector3::zeros(), f, 1.0);
        assert!(before.angle_to(&filter.orientation()) < 1e-6);
        assert!(filter.bias.norm() < 1e-3, "{}", filter.bias);
        // Spinning fast, with a tilted specific force: no correction either.
        let mut filter = OrientationFilter::new(UnitQuaternion::identity(), G);
        let spin = Vector3::new(0.0, 0.0, 3.0);
        run(&mut filter, spin, Vector3::new(1.0, 0.0, G), 10.0);
        let (roll, pitch, _) = filter.orientation().euler_angles();
        assert!(roll.abs() < 0.02 && pitch.abs() < 0.02, "{roll} {pitch}");
    }
}
