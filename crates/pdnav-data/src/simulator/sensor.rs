//! Per-device sensor error models: what turns the ideal specific force, angular rate and magnetic
//! field into what a phone reports.
//!
//! For each 3-axis sensor, `measured = (I + M) · diag(1 + s) · true + b₀ + b_gm + b_rw + n`:
//! misalignment `M` (off-diagonal, rad), scale errors `s`, a constant (turn-on) bias `b₀`, a
//! first-order Gauss–Markov bias `b_gm` (the bias instability: stationary standard deviation
//! `σ_b`, correlation time `τ`), a bias random walk `b_rw` (standard deviation `σ_rw √t` after `t`
//! seconds, starting at 0) and white noise `n` of density `σ_n` (per-sample standard deviation
//! `σ_n √f_s`, the convention of Kalibr and of IMU data sheets).
//!
//! A [`DeviceModel`] is a kind of phone (typical levels and unit-to-unit spread); each sequence
//! draws its own unit with [`DeviceModel::draw`].

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The error parameters of one 3-axis sensor, in the sensor's unit (rad/s, m/s² or µT).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorErrors {
    /// White noise density (unit/√Hz).
    pub noise_density: f64,
    /// Bias instability: stationary standard deviation of the Gauss–Markov bias (unit).
    pub bias_instability: f64,
    /// Correlation time of the Gauss–Markov bias (s).
    pub bias_correlation_s: f64,
    /// Bias random walk (unit/√s).
    pub bias_random_walk: f64,
    /// Constant bias (unit).
    pub constant_bias: [f64; 3],
    /// Scale factor errors (fraction of the true value).
    pub scale_error: [f64; 3],
    /// Misalignment: `[i][j]` is the share of true axis `j` seen on axis `i` (diagonal 0).
    pub misalignment: [[f64; 3]; 3],
}

impl SensorErrors {
    /// Per-sample standard deviation of the white noise at `rate_hz`.
    pub fn white_noise_sd(&self, rate_hz: f64) -> f64 {
        self.noise_density * rate_hz.sqrt()
    }

    /// `(I + M) · diag(1 + s)`.
    pub fn axis_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| {
            let mixing = if i == j { 1.0 } else { self.misalignment[i][j] };
            mixing * (1.0 + self.scale_error[j])
        })
    }

    fn validate(&self, what: &str) -> Result<()> {
        let values = [
            self.noise_density,
            self.bias_instability,
            self.bias_random_walk,
        ];
        if values.iter().any(|v| !(v.is_finite() && *v >= 0.0))
            || !(self.bias_correlation_s > 0.0 && self.bias_correlation_s.is_finite())
        {
            return Err(Error::invalid(format!(
                "{what} errors: noise density, bias instability and random walk must be finite and \
                 non-negative, the correlation time positive"
            )));
        }
        let mut all = self
            .constant_bias
            .iter()
            .chain(&self.scale_error)
            .chain(self.misalignment.iter().flatten());
        if all.any(|v| !v.is_finite()) {
            return Err(Error::invalid(format!(
                "{what} errors: non-finite bias, scale or misalignment"
            )));
        }
        Ok(())
    }
}

/// One device's gyroscope, accelerometer and magnetometer errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImuErrors {
    /// The device model's name.
    pub device: String,
    /// Gyroscope (rad/s).
    pub gyro: SensorErrors,
    /// Accelerometer (m/s²).
    pub accel: SensorErrors,
    /// Magnetometer (µT); its constant bias is the hard-iron offset.
    pub magnet: SensorErrors,
}

impl ImuErrors {
    pub fn validate(&self) -> Result<()> {
        self.gyro.validate("gyro")?;
        self.accel.validate("accel")?;
        self.magnet.validate("magnet")
    }
}

/// Typical levels of one sensor of a device model and their unit-to-unit spread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSpec {
    pub noise_density: f64,
    pub bias_instability: f64,
    pub bias_correlation_s: f64,
    pub bias_random_walk: f64,
    /// Standard deviation of the constant bias over units.
    pub constant_bias_sd: f64,
    pub scale_error_sd: f64,
    pub misalignment_sd: f64,
}

/// Relative spread of the noise levels between units of one model (uniform, ±).
const UNIT_NOISE_SPREAD: f64 = 0.2;

impl SensorSpec {
    fn draw<R: Rng>(&self, rng: &mut R) -> SensorErrors {
        let mut normal = |sd: f64| -> f64 {
            let n: f64 = rng.sample(StandardNormal);
            n * sd
        };
        let constant_bias = [(); 3].map(|_| normal(self.constant_bias_sd));
        let scale_error = [(); 3].map(|_| normal(self.scale_error_sd));
        let mut misalignment = [[0.0; 3]; 3];
        for (i, row) in misalignment.iter_mut().enumerate() {
            for (j, m) in row.iter_mut().enumerate() {
                if i != j {
                    *m = normal(self.misalignment_sd);
                }
            }
        }
        let mut spread =
            |x: f64| x * rng.random_range(1.0 - UNIT_NOISE_SPREAD..1.0 + UNIT_NOISE_SPREAD);
        SensorErrors {
            noise_density: spread(self.noise_density),
            bias_instability: spread(self.bias_instability),
            bias_correlation_s: self.bias_correlation_s,
            bias_random_walk: spread(self.bias_random_walk),
            constant_bias,
            scale_error,
            misalignment,
        }
    }
}

/// A kind of device.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceModel {
    pub name: &'static str,
    pub gyro: SensorSpec,
    pub accel: SensorSpec,
    pub magnet: SensorSpec,
}

const MAGNETOMETER: SensorSpec = SensorSpec {
    noise_density: 0.03,
    bias_instability: 0.0,
    bias_correlation_s: 1.0,
    bias_random_walk: 0.0,
    constant_bias_sd: 10.0,
    scale_error_sd: 0.02,
    misalignment_sd: 0.01,
};

/// The simulated phones: levels of consumer MEMS IMUs (gyro noise 0.005–0.015 °/s/√Hz,
/// accelerometer 120–250 µg/√Hz, bias instability 6–16 °/h and 0.05–0.1 mg), with constant
/// gyro biases of 0.1–0.3 mrad/s: the residual after the phone's own bias calibration.
pub const DEVICE_MODELS: [DeviceModel; 3] = [
    DeviceModel {
        name: "sim-phone-a",
        gyro: SensorSpec {
            noise_density: 1.0e-4,
            bias_instability: 3.0e-5,
            bias_correlation_s: 200.0,
            bias_random_walk: 2.0e-6,
            constant_bias_sd: 1.0e-4,
            scale_error_sd: 0.003,
            misalignment_sd: 1.0e-3,
        },
        accel: SensorSpec {
            noise_density: 1.2e-3,
            bias_instability: 5.0e-4,
            bias_correlation_s: 300.0,
            bias_random_walk: 4.0e-5,
            constant_bias_sd: 0.03,
            scale_error_sd: 0.003,
            misalignment_sd: 1.0e-3,
        },
        magnet: MAGNETOMETER,
    },
    DeviceModel {
        name: "sim-phone-b",
        gyro: SensorSpec {
            noise_density: 1.8e-4,
            bias_instability: 5.0e-5,
            bias_correlation_s: 150.0,
            bias_random_walk: 4.0e-6,
            constant_bias_sd: 2.0e-4,
            scale_error_sd: 0.005,
            misalignment_sd: 2.0e-3,
        },
        accel: SensorSpec {
            noise_density: 2.0e-3,
            bias_instability: 8.0e-4,
            bias_correlation_s: 250.0,
            bias_random_walk: 6.0e-5,
            constant_bias_sd: 0.05,
            scale_error_sd: 0.005,
            misalignment_sd: 2.0e-3,
        },
        magnet: MAGNETOMETER,
    },
    DeviceModel {
        name: "sim-phone-c",
        gyro: SensorSpec {
            noise_density: 2.6e-4,
            bias_instability: 8.0e-5,
            bias_correlation_s: 100.0,
            bias_random_walk: 6.0e-6,
            constant_bias_sd: 3.0e-4,
            scale_error_sd: 0.008,
            misalignment_sd: 3.0e-3,
        },
        accel: SensorSpec {
            noise_density: 2.5e-3,
            bias_instability: 1.0e-3,
            bias_correlation_s: 200.0,
            bias_random_walk: 8.0e-5,
            constant_bias_sd: 0.08,
            scale_error_sd: 0.008,
            misalignment_sd: 3.0e-3,
        },
        magnet: MAGNETOMETER,
    },
];

impl DeviceModel {
    /// One unit of this model: its noise levels and fixed errors.
    pub fn draw<R: Rng>(&self, rng: &mut R) -> ImuErrors {
        ImuErrors {
            device: self.name.to_owned(),
            gyro: self.gyro.draw(rng),
            accel: self.accel.draw(rng),
            magnet: self.magnet.draw(rng),
        }
    }
}

/// One sensor running: its errors applied sample by sample at a fixed rate.
#[derive(Debug, Clone)]
pub struct SensorProcess {
    matrix: Matrix3<f64>,
    constant_bias: Vector3<f64>,
    white_sd: f64,
    markov_decay: f64,
    markov_step_sd: f64,
    walk_step_sd: f64,
    markov: Vector3<f64>,
    walk: Vector3<f64>,
}

impl SensorProcess {
    /// Starts the Gauss–Markov bias in its stationary distribution and the random walk at 0.
    pub fn new<R: Rng>(errors: &SensorErrors, rate_hz: f64, rng: &mut R) -> SensorProcess {
        let dt = 1.0 / rate_hz;
        let decay = (-dt / errors.bias_correlation_s).exp();
        SensorProcess {
            matrix: errors.axis_matrix(),
            constant_bias: Vector3::from(errors.constant_bias),
            white_sd: errors.white_noise_sd(rate_hz),
            markov_decay: decay,
            markov_step_sd: errors.bias_instability * (1.0 - decay * decay).sqrt(),
            walk_step_sd: errors.bias_random_walk * dt.sqrt(),
            markov: normal3(rng) * errors.bias_instability,
            walk: Vector3::zeros(),
        }
    }

    /// The measurement of `truth` at the next sample.
    pub fn measure<R: Rng>(&mut self, truth: &Vector3<f64>, rng: &mut R) -> Vector3<f64> {
        self.markov = self.markov * self.markov_decay + normal3(rng) * self.markov_step_sd;
        self.walk += normal3(rng) * self.walk_step_sd;
        self.matrix * truth
            + self.constant_bias
            + self.markov
            + self.walk
            + normal3(rng) * self.white_sd
    }

    /// The current total bias (constant + Gauss–Markov + random walk).
    pub fn bias(&self) -> Vector3<f64> {
        self.constant_bias + self.markov + self.walk
    }
}

fn normal3<R: Rng>(rng: &mut R) -> Vector3<f64> {
    Vector3::from_fn(|_, _| StandardNormal.sample(rng))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn errors() -> SensorErrors {
        SensorErrors {
            noise_density: 0.01,
            bias_instability: 0.02,
            bias_correlation_s: 5.0,
            bias_random_walk: 0.003,
            constant_bias: [0.1, -0.2, 0.3],
            scale_error: [0.01, -0.02, 0.0],
            misalignment: [[0.0, 0.001, 0.0], [0.0, 0.0, -0.002], [0.003, 0.0, 0.0]],
        }
    }

    #[test]
    fn axis_matrix_is_misalignment_times_scale() {
        let m = errors().axis_matrix();
        let expected = Matrix3::new(
            1.01,
            0.001 * 0.98,
            0.0,
            0.0,
            0.98,
            -0.002,
            0.003 * 1.01,
            0.0,
            1.0,
        );
        assert!((m - expected).norm() < 1e-15, "{m}");
    }

    #[test]
    fn noise_and_bias_processes_have_the_configured_levels() {
        let e = errors();
        let rate = 100.0;
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(9);
        let runs = 400;
        let steps = 2000; // 20 s: four correlation times
        let (mut white, mut markov, mut walk) = (0.0, 0.0, 0.0);
        for _ in 0..runs {
            let mut p = SensorProcess::new(&e, rate, &mut rng);
            let mut last = Vector3::zeros();
            for k in 0..steps {
                let m = p.measure(&Vector3::zeros(), &mut rng);
                if k == steps - 1 {
                    last = m - p.bias();
                }
            }
            white += last.norm_squared() / 3.0;
            markov += p.markov.norm_squared() / 3.0;
            walk += p.walk.norm_squared() / 3.0;
        }
        let n = runs as f64;
        let rel = |got: f64, want: f64| (got / n).sqrt() / want - 1.0;
        // 1200 samples of each: about 2 % standard error on a standard deviation.
        assert!(rel(white, e.white_noise_sd(rate)).abs() < 0.07);
        assert!(rel(markov, e.bias_instability).abs() < 0.07);
        assert!(rel(walk, e.bias_random_walk * (steps as f64 / rate).sqrt()).abs() < 0.07);
    }

    #[test]
    fn device_models_draw_valid_units() {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
        for m in DEVICE_MODELS {
            let u = m.draw(&mut rng);
            u.validate().unwrap();
            assert_eq!(u.device, m.name);
        }
        let mut bad = errors();
        bad.bias_correlation_s = 0.0;
        assert!(bad.validate("gyro").is_err());
    }
}
