//! Sensor-error augmentation: the errors a real phone adds to a window's input, drawn per window
//! and applied to the input only (the labels stay the ground truth's).
//!
//! * tilt error of the attitude source: the whole input turned by a random angle about a random
//!   horizontal axis (a gravity direction that is a few degrees off leaks g·sin θ of gravity into
//!   the horizontal specific force, and turns the rates alike);
//! * accelerometer and gyroscope bias (a constant vector per window) and scale error (one factor
//!   per window and sensor);
//! * white sensor noise.
//!
//! The errors are applied in the window's frame, not the device's: over one second a phone that
//! turns slowly carries a device-frame bias as a nearly constant vector, and the per-axis scale
//! errors of a phone average to an isotropic one over orientations. Every draw comes from the
//! window's seed, so a resumed run repeats it.

use nalgebra::{Rotation3, Unit, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::window::{Window, AXES};
use crate::{Error, Result};

/// `[data.augmentation]`: the size of each error (0: off). Bounds are the half-widths of uniform
/// draws, noise levels are standard deviations.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorAugmentation {
    /// Largest tilt error of the attitude source (degrees), drawn uniformly in [0, tilt_deg].
    pub tilt_deg: f64,
    /// Accelerometer bias per axis (m/s²), uniform in ±accel_bias.
    pub accel_bias: f64,
    /// Gyroscope bias per axis (rad/s), uniform in ±gyro_bias.
    pub gyro_bias: f64,
    /// Relative accelerometer scale error, uniform in ±accel_scale.
    pub accel_scale: f64,
    /// Relative gyroscope scale error, uniform in ±gyro_scale.
    pub gyro_scale: f64,
    /// Accelerometer white noise (m/s² per sample).
    pub accel_noise: f64,
    /// Gyroscope white noise (rad/s per sample).
    pub gyro_noise: f64,
}

impl SensorAugmentation {
    /// Whether any error is switched on.
    pub fn is_active(&self) -> bool {
        self.values().iter().any(|(_, v)| *v > 0.0)
    }

    fn values(&self) -> [(&'static str, f64); 7] {
        [
            ("tilt_deg", self.tilt_deg),
            ("accel_bias", self.accel_bias),
            ("gyro_bias", self.gyro_bias),
            ("accel_scale", self.accel_scale),
            ("gyro_scale", self.gyro_scale),
            ("accel_noise", self.accel_noise),
            ("gyro_noise", self.gyro_noise),
        ]
    }

    /// Refuses negative or non-finite sizes, tilts of 90° or more and scale errors of 100 % or
    /// more (they would flip a sensor's sign).
    pub fn validate(&self) -> Result<()> {
        for (name, v) in self.values() {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(format!(
                    "[data.augmentation] {name} must be a finite value ≥ 0, got {v}"
                )));
            }
        }
        if self.tilt_deg >= 90.0 || self.accel_scale >= 1.0 || self.gyro_scale >= 1.0 {
            return Err(Error::invalid(
                "[data.augmentation] tilt_deg must be below 90 and the scale errors below 1",
            ));
        }
        Ok(())
    }

    /// Applies one draw of every active error to `window`'s input, seeded by `seed`.
    pub fn apply(&self, window: &mut Window, seed: u64) {
        if !self.is_active() {
            return;
        }
        let mut rng = StdRng::seed_from_u64(seed);
        let length = window.length;
        let (accel, gyro) = window.x.split_at_mut(AXES * length);
        if self.tilt_deg > 0.0 {
            let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
            let angle = rng.random_range(0.0..=self.tilt_deg).to_radians();
            let axis = Unit::new_unchecked(Vector3::new(azimuth.cos(), azimuth.sin(), 0.0));
            let tilt = Rotation3::from_axis_angle(&axis, angle);
            rotate(accel, length, &tilt);
            rotate(gyro, length, &tilt);
        }
        let mut uniform = |half: f64| {
            if half > 0.0 {
                rng.random_range(-half..=half)
            } else {
                0.0
            }
        };
        let accel_bias = Vector3::from_fn(|_, _| uniform(self.accel_bias));
        let gyro_bias = Vector3::from_fn(|_, _| uniform(self.gyro_bias));
        let accel_gain = 1.0 + uniform(self.accel_scale);
        let gyro_gain = 1.0 + uniform(self.gyro_scale);
        distort(
            accel,
            length,
            accel_gain,
            &accel_bias,
            self.accel_noise,
            &mut rng,
        );
        distort(
            gyro,
            length,
            gyro_gain,
            &gyro_bias,
            self.gyro_noise,
            &mut rng,
        );
    }
}

/// Turns one `(3, length)` triplet by `r`.
fn rotate(triplet: &mut [f32], length: usize, r: &Rotation3<f64>) {
    for i in 0..length {
        let v = Vector3::new(
            f64::from(triplet[i]),
            f64::from(triplet[length + i]),
            f64::from(triplet[2 * length + i]),
        );
        let w = r * v;
        for axis in 0..AXES {
            triplet[axis * length + i] = w[axis] as f32;
        }
    }
}

/// `gain · x + bias + noise` on one `(3, length)` triplet.
fn distort(
    triplet: &mut [f32],
    length: usize,
    gain: f64,
    bias: &Vector3<f64>,
    noise: f64,
    rng: &mut StdRng,
) {
    let normal = (noise > 0.0).then(|| Normal::new(0.0, noise).expect("a positive finite std"));
    for axis in 0..AXES {
        for v in &mut triplet[axis * length..(axis + 1) * length] {
            let n = normal.as_ref().map_or(0.0, |d| d.sample(rng));
            *v = (gain * f64::from(*v) + bias[axis] + n) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Metadata;
    use std::sync::Arc;

    /// A window at rest: gravity up, no rotation; labels zero.
    fn at_rest(length: usize) -> Window {
        let mut x = vec![0.0f32; 6 * length];
        x[2 * length..3 * length].fill(9.81);
        Window {
            sequence: 0,
            start: 0,
            overlap: 0,
            length,
            x,
            y: Some(vec![0.0; 6 * length]),
            metadata: Arc::new(Metadata::default()),
        }
    }

    fn mean(s: &[f32]) -> f64 {
        s.iter().map(|&v| f64::from(v)).sum::<f64>() / s.len() as f64
    }

    #[test]
    fn off_changes_nothing_and_bad_sizes_are_refused() {
        let mut w = at_rest(10);
        let before = w.clone();
        SensorAugmentation::default().apply(&mut w, 1);
        assert_eq!(w, before);
        assert!(SensorAugmentation::default().validate().is_ok());
        let bad = SensorAugmentation {
            accel_noise: -1.0,
            ..Default::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("accel_noise"));
        let flip = SensorAugmentation {
            gyro_scale: 1.0,
            ..Default::default()
        };
        assert!(flip.validate().is_err());
    }

    #[test]
    fn tilt_leaks_gravity_sideways_by_the_drawn_angle_and_keeps_its_norm() {
        let a = SensorAugmentation {
            tilt_deg: 5.0,
            ..Default::default()
        };
        for seed in 0..20 {
            let mut w = at_rest(4);
            a.apply(&mut w, seed);
            let f = Vector3::new(f64::from(w.x[0]), f64::from(w.x[4]), f64::from(w.x[8]));
            assert!((f.norm() - 9.81).abs() < 1e-4);
            let angle = (f.z / f.norm()).acos().to_degrees();
            assert!(angle <= 5.0 + 1e-3, "tilt {angle}°");
            // The labels are the ground truth's, untouched.
            assert!(w.y.as_ref().unwrap().iter().all(|&v| v == 0.0));
        }
    }

    #[test]
    fn bias_scale_and_noise_have_the_drawn_sizes_and_repeat_with_the_seed() {
        let a = SensorAugmentation {
            accel_bias: 0.2,
            accel_scale: 0.05,
            gyro_noise: 0.01,
            ..Default::default()
        };
        let length = 2000;
        let mut w = at_rest(length);
        a.apply(&mut w, 7);
        let (bx, bz) = (mean(&w.x[..length]), mean(&w.x[2 * length..3 * length]));
        // Constant per window: no noise on the accelerometer, so every sample has the mean.
        assert!(w.x[..length]
            .iter()
            .all(|&v| (f64::from(v) - bx).abs() < 1e-5));
        assert!(bx.abs() <= 0.2 + 1e-6);
        // z = gain · 9.81 + bias with |gain − 1| ≤ 0.05 and |bias| ≤ 0.2.
        assert!((bz - 9.81).abs() <= 0.05 * 9.81 + 0.2 + 1e-5, "{bz}");
        // Gyro: zero-mean noise of std 0.01 (2000 samples: the sample std within 10 %).
        let g = &w.x[3 * length..4 * length];
        let m = mean(g);
        let std =
            (g.iter().map(|&v| (f64::from(v) - m).powi(2)).sum::<f64>() / length as f64).sqrt();
        assert!((std - 0.01).abs() < 0.001 && m.abs() < 0.001, "{m} {std}");
        let mut again = at_rest(length);
        a.apply(&mut again, 7);
        assert_eq!(again, w);
        let mut other = at_rest(length);
        a.apply(&mut other, 8);
        assert_ne!(other, w);
    }
}
