//! Estimating the fixed rotation from the IMU frame to the ground-truth body frame, and the time
//! lag between the two streams, from the data alone.
//!
//! A motion-capture body frame is defined by the markers, not by the phone's IMU axes (OxIOD's
//! Vicon frame is turned far away from the iPhone's), and the two clocks can be a few samples
//! apart. Both show in the angular rate: the gyro reads `ω_imu`, the ground-truth orientations
//! give the body rate `ω_body`, and `ω_body(t) = R ω_imu(t + lag) + b` with the fixed rotation R
//! and a gyro bias b. For every lag in the search range, R and b come from the least-squares
//! (Wahba / Kabsch, solved by pdnav-core's Umeyama alignment without scale) fit over the samples
//! not suspected of glitches; the lag with the smallest median residual wins.

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::align::umeyama;
use pdnav_core::geometry::{angular_velocity, AngularVelocityFrame};

/// Fewest samples a fit may use: below it R is not determined reliably.
pub(crate) const MIN_FIT_SAMPLES: usize = 200;

/// The estimate, with its quality.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ImuToBody {
    /// Rotation taking IMU-frame vectors into the body frame.
    pub rotation: UnitQuaternion<f64>,
    /// IMU row `i + lag` pairs with ground-truth row `i`.
    pub lag: i64,
    /// Gyro bias in the body frame (rad/s).
    pub bias_body: Vector3<f64>,
    pub median_residual: f64,
    pub samples_used: usize,
    pub samples_excluded: usize,
}

/// The body rate of ground-truth orientations `q` (body -> world) sampled at `t`.
pub(crate) fn body_rate(
    q: &[UnitQuaternion<f64>],
    t: &[f64],
) -> pdnav_core::Result<Vec<Vector3<f64>>> {
    angular_velocity(q, t, AngularVelocityFrame::Body)
}

/// Fits `body_rate[i] ≈ R gyro[i + lag] + b` for each lag in `-max_lag..=max_lag`, skipping
/// ground-truth samples flagged in `exclude_gt` and IMU samples flagged in `exclude_imu`; both
/// streams are row-paired at the same rate.
pub(crate) fn estimate(
    body_rate: &[Vector3<f64>],
    gyro: &[Vector3<f64>],
    exclude_gt: &[bool],
    exclude_imu: &[bool],
    max_lag: i64,
) -> pdnav_core::Result<ImuToBody> {
    if body_rate.len() != exclude_gt.len() || gyro.len() != exclude_imu.len() {
        return Err(pdnav_core::Error::invalid(
            "IMU-to-body calibration: each stream needs one exclusion flag per sample",
        ));
    }
    let mut best: Option<ImuToBody> = None;
    for lag in -max_lag..=max_lag {
        let pairs: Vec<usize> = (0..body_rate.len())
            .filter(|&i| {
                let j = i as i64 + lag;
                j >= 0 && (j as usize) < gyro.len() && !exclude_gt[i] && !exclude_imu[j as usize]
            })
            .collect();
        if pairs.len() < MIN_FIT_SAMPLES {
            continue;
        }
        let imu: Vec<Vector3<f64>> = pairs
            .iter()
            .map(|&i| gyro[(i as i64 + lag) as usize])
            .collect();
        let body: Vec<Vector3<f64>> = pairs.iter().map(|&i| body_rate[i]).collect();
        let fit = umeyama(&imu, &body, false)?;
        let mut residual: Vec<f64> = imu
            .iter()
            .zip(&body)
            .map(|(w, b)| (b - fit.transform_point(w)).norm())
            .collect();
        let mid = residual.len() / 2;
        let median = *residual.select_nth_unstable_by(mid, f64::total_cmp).1;
        if best.as_ref().is_none_or(|b| median < b.median_residual) {
            best = Some(ImuToBody {
                rotation: fit.rotation,
                lag,
                bias_body: fit.translation,
                median_residual: median,
                samples_used: pairs.len(),
                samples_excluded: body_rate.len() - pairs.len(),
            });
        }
    }
    best.ok_or_else(|| {
        pdnav_core::Error::invalid(format!(
            "IMU-to-body calibration: fewer than {MIN_FIT_SAMPLES} usable sample pairs at every lag"
        ))
    })
}

/// Flags every sample within `dilation` samples of a step whose rate exceeds `max_rate`.
pub(crate) fn flag_fast_steps(rate: &[Vector3<f64>], max_rate: f64, dilation: usize) -> Vec<bool> {
    let mut flags = vec![false; rate.len()];
    for (i, w) in rate.iter().enumerate() {
        // NaN counts as fast: it is no evidence of a good sample.
        if w.norm().is_nan() || w.norm() > max_rate {
            let lo = i.saturating_sub(dilation);
            let hi = (i + dilation + 1).min(rate.len());
            flags[lo..hi].fill(true);
        }
    }
    flags
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use pdnav_core::geometry::{integrate_angular_velocity, AngularVelocityFrame};

    /// A wobbling body rate rich enough in all three axes.
    fn rate(t: f64) -> Vector3<f64> {
        Vector3::new(
            1.5 * (2.1 * t).sin(),
            1.0 * (3.3 * t + 0.4).sin(),
            0.8 * (1.3 * t + 1.0).cos(),
        )
    }

    #[test]
    fn recovers_a_known_rotation_lag_and_bias_despite_glitches() {
        let dt = 0.01;
        let n = 3000;
        let true_lag = 4_i64;
        let r = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -2.9, 0.5));
        let b = Vector3::new(0.01, -0.02, 0.005);
        // Ground-truth orientations from the body rate, then differentiated back.
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let w_body: Vec<_> = t.iter().map(|&s| rate(s)).collect();
        let mut q = integrate_angular_velocity(
            &w_body,
            dt,
            UnitQuaternion::identity(),
            AngularVelocityFrame::Body,
        );
        // Glitches: 20 samples flipped by half a turn.
        let flip = UnitQuaternion::from_scaled_axis(Vector3::new(3.1, 0.0, 0.0));
        for qi in &mut q[1000..1020] {
            *qi *= flip;
        }
        let w_gt = body_rate(&q, &t).unwrap();
        // Gyro: IMU row i + lag sees the body rate of row i: gyro[j] = R⁻¹ (ω_body[j - lag] - b).
        let gyro: Vec<_> = (0..n)
            .map(|j| {
                let i = (j as i64 - true_lag).clamp(0, n as i64 - 1) as usize;
                r.inverse_transform_vector(&(w_body[i] - b))
            })
            .collect();
        let exclude = flag_fast_steps(&w_gt, 20.0, 3);
        assert!(exclude[1000] && exclude[1020] && !exclude[1010]);
        let mut exclude_gt = exclude.clone();
        exclude_gt[997..1024].fill(true);
        let est = estimate(&w_gt, &gyro, &exclude_gt, &vec![false; n], 10).unwrap();
        assert_eq!(est.lag, true_lag);
        assert_relative_eq!(est.rotation.angle_to(&r), 0.0, epsilon = 1e-3);
        assert!((est.bias_body - b).norm() < 1e-3, "{}", est.bias_body);
        // The forward-Euler integration holds each rate for a step, the central difference reads
        // it half a step later: a residual of about |dω/dt| dt / 2 ≈ 0.016 rad/s.
        assert!(est.median_residual < 0.03, "{}", est.median_residual);
    }

    #[test]
    fn too_few_samples_is_an_error() {
        let w = vec![Vector3::x(); 50];
        assert!(estimate(&w, &w, &[false; 50], &[false; 50], 2).is_err());
    }
}
