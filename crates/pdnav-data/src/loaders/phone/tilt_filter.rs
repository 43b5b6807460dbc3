//! A gravity-aligned, heading-free attitude from the IMU alone, for phone logs without an
//! orientation: the gyro is integrated and the tilt is pulled towards the accelerometer's "up"
//! (a Mahony-style complementary filter without magnetometer).
//!
//! At each sample the estimated up direction in the device frame, `v = q⁻¹ ẑ`, is compared with
//! the measured specific force direction `â` (which points up at rest); the body rate is
//! corrected by `k (â × v)`, which turns `v` towards `â` at rate `k` and has no component about
//! the vertical, so the heading is left to the gyro alone (it starts at 0 and drifts with the gyro
//! bias). Samples whose |a| is more than [`ACCEL_GATE`] g from g (strong accelerations) do not
//! correct. The start is the tilt of the mean specific force over the first [`INIT_S`] seconds
//! (carried into the first sample's frame by the gyro). A sustained horizontal acceleration `a_h`
//! (a tight turn) is indistinguishable from tilt and biases it by about `a_h / g`.

use nalgebra::{UnitQuaternion, Vector3};

/// Tilt correction rate (1/s): errors decay with a time constant of 2 s, long against the
/// accelerations of a step, short against gyro drift.
pub const TILT_GAIN: f64 = 0.5;
/// Relative deviation of |a| from g beyond which a sample does not correct the tilt (impacts,
/// free fall); the vertical accelerations of walking (about ±0.5 g) pass, and do no harm since
/// they are parallel to "up".
pub const ACCEL_GATE: f64 = 0.5;
/// Seconds averaged for the initial tilt.
pub const INIT_S: f64 = 0.5;
/// Standard gravity (m/s²).
pub const G: f64 = 9.81;

/// Device -> world orientations (world z up, heading starting at 0) for specific force `accel`
/// (m/s²) and body rate `gyro` (rad/s) sampled every `dt` seconds.
pub fn tilt_attitude(
    accel: &[Vector3<f64>],
    gyro: &[Vector3<f64>],
    dt: f64,
) -> Vec<UnitQuaternion<f64>> {
    if accel.is_empty() {
        return Vec::new();
    }
    let mut q = UnitQuaternion::rotation_between(&initial_up(accel, gyro, dt), &Vector3::z())
        // Exactly upside down has no unique smallest rotation: any half turn about a horizontal axis.
        .unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
    let mut out = Vec::with_capacity(accel.len());
    out.push(q);
    for k in 1..accel.len() {
        let w = 0.5 * (gyro[k - 1] + gyro[k]);
        let a = accel[k];
        let norm = a.norm();
        let correction = if norm > 0.0 && ((norm - G) / G).abs() <= ACCEL_GATE {
            let v = q.inverse_transform_vector(&Vector3::z());
            TILT_GAIN * (a / norm).cross(&v)
        } else {
            Vector3::zeros()
        };
        q *= UnitQuaternion::from_scaled_axis((w + correction) * dt);
        out.push(q);
    }
    out
}

/// The up direction in the first sample's device frame: the specific force of the first
/// [`INIT_S`] seconds, each sample carried back into the first sample's frame by the integrated
/// gyro, averaged (a swinging phone's accelerations largely cancel over a step or two).
fn initial_up(accel: &[Vector3<f64>], gyro: &[Vector3<f64>], dt: f64) -> Vector3<f64> {
    let n = ((INIT_S / dt).round() as usize).clamp(1, accel.len());
    let mut first_from_k = UnitQuaternion::identity();
    let mut sum = accel[0];
    for k in 1..n {
        first_from_k *= UnitQuaternion::from_scaled_axis(0.5 * (gyro[k - 1] + gyro[k]) * dt);
        sum += first_from_k * accel[k];
    }
    if sum.norm() > 0.0 {
        sum
    } else {
        Vector3::z()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pdnav_core::trajectory::yaw;

    /// True device -> world orientations, accelerometer and gyro.
    type Swinging = (
        Vec<UnitQuaternion<f64>>,
        Vec<Vector3<f64>>,
        Vec<Vector3<f64>>,
    );

    /// A phone swinging in pitch and roll while its carrier turns; returns the true device ->
    /// world orientations with the accelerometer (1 m/s² horizontal sway included) and gyro.
    fn swinging(n: usize, dt: f64) -> Swinging {
        let q = |t: f64| {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3 * t)
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.5 + 0.2 * (2.0 * t).sin())
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3 * (1.3 * t).cos())
        };
        let mut truth = Vec::new();
        let mut accel = Vec::new();
        let mut gyro = Vec::new();
        for i in 0..n {
            let t = i as f64 * dt;
            let h = 1e-5;
            let body = (q(t).inverse() * q(t + h)).scaled_axis() / h;
            let sway = Vector3::new((4.0 * t).sin(), (3.0 * t).cos(), 0.0);
            truth.push(q(t));
            accel.push(q(t).inverse_transform_vector(&(sway + Vector3::new(0.0, 0.0, G))));
            gyro.push(body);
        }
        (truth, accel, gyro)
    }

    fn tilt_error(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
        let up_a = a.inverse_transform_vector(&Vector3::z());
        let up_b = b.inverse_transform_vector(&Vector3::z());
        up_a.angle(&up_b)
    }

    #[test]
    fn tilt_follows_the_truth_and_heading_only_follows_the_gyro() {
        let dt = 0.01;
        let (truth, accel, gyro) = swinging(3000, dt);
        let est = tilt_attitude(&accel, &gyro, dt);
        // The start averages 0.5 s of a moving phone: off by about 10°, then pulled in with a
        // 2 s time constant to the ~1° that the 1 m/s² sway leaves.
        assert!(tilt_error(&est[0], &truth[0]) < 0.2);
        let settled = 600;
        let late = (settled..est.len())
            .map(|k| tilt_error(&est[k], &truth[k]))
            .fold(0.0, f64::max);
        assert!(late < 1.5f64.to_radians(), "{}", late.to_degrees());
        // With an exact gyro the heading offset to the truth stays put (the correction has no
        // vertical component).
        let offset = |k: usize| yaw(&(truth[k] * est[k].inverse()));
        let drift = (settled..est.len())
            .map(|k| (offset(k) - offset(settled)).sin().abs())
            .fold(0.0, f64::max);
        assert!(drift < 1f64.to_radians(), "{}", drift.to_degrees());
    }

    #[test]
    fn a_gyro_bias_tilts_nothing_but_turns_the_heading() {
        let dt = 0.01;
        let n = 2000;
        let accel = vec![Vector3::new(0.0, 0.0, G); n];
        let gyro = vec![Vector3::new(0.0, 0.0, 0.01); n];
        let est = tilt_attitude(&accel, &gyro, dt);
        let last = est[n - 1];
        assert!(
            last.inverse_transform_vector(&Vector3::z())
                .angle(&Vector3::z())
                < 1e-9
        );
        assert!((yaw(&last) - 0.01 * (n - 1) as f64 * dt).abs() < 1e-9);
        // A horizontal bias is held off by the accelerometer: the tilt settles at bias / gain.
        let gyro = vec![Vector3::new(0.01, 0.0, 0.0); n];
        let est = tilt_attitude(&accel, &gyro, dt);
        let tilt = est[n - 1]
            .inverse_transform_vector(&Vector3::z())
            .angle(&Vector3::z());
        assert!((tilt - 0.01 / TILT_GAIN).abs() < 2e-3, "{tilt}");
    }
}
