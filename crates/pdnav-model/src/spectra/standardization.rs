//! The paper's standardisation of IMU and target spectra.
//!
//! The authors divide channels by fixed constants (mean 0): accelerometer and gyroscope channels of the
//! IMU input, velocity and angular-velocity channels of the target. Each constant is a standard
//! deviation ×5 (the paper: "scaled 5× to maximise dynamic range coverage"), applied alike to the real
//! and imaginary parts. The scaling is linear and per channel, so it commutes with the (linear) STFT:
//! the same methods scale time-domain windows `(B, 6, samples)` and spectra `(B, 6, bins, frames, 2)`.

use burn::prelude::*;
use pdnav_data::windows::{
    AXES, PAPER_ACC_STD, PAPER_ANG_VEL_STD, PAPER_GYRO_STD, PAPER_STD_SCALING, PAPER_VEL_STD,
};
use serde::{Deserialize, Serialize};

use super::shape;
use crate::{Error, Result};

/// Per-quantity divisors: `normalised = physical / constant`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Standardization {
    /// Accelerometer channels 0-2 of the IMU input (m/s²).
    pub acc: f64,
    /// Gyroscope channels 3-5 of the IMU input (rad/s).
    pub gyro: f64,
    /// Velocity channels 0-2 of the target (m/s).
    pub vel: f64,
    /// Angular-velocity channels 3-5 of the target (rad/s).
    pub ang_vel: f64,
}

impl Standardization {
    /// The authors' constants: 28.911, 11.917, 65.762 and 14.014 (std × 5).
    pub fn paper() -> Self {
        let scaled = |std: f64| std * f64::from(PAPER_STD_SCALING);
        Self {
            acc: scaled(PAPER_ACC_STD),
            gyro: scaled(PAPER_GYRO_STD),
            vel: scaled(PAPER_VEL_STD),
            ang_vel: scaled(PAPER_ANG_VEL_STD),
        }
    }

    /// IMU (accel, gyro) physical → normalised. `x` is `(B, 6, ...)`.
    pub fn normalize_imu<const D: usize>(&self, x: Tensor<D>) -> Result<Tensor<D>> {
        scale_channels("IMU", x, 1.0 / self.acc, 1.0 / self.gyro)
    }

    /// IMU normalised → physical.
    pub fn denormalize_imu<const D: usize>(&self, x: Tensor<D>) -> Result<Tensor<D>> {
        scale_channels("IMU", x, self.acc, self.gyro)
    }

    /// Target (velocity, angular velocity) physical → normalised. `y` is `(B, 6, ...)`.
    pub fn normalize_target<const D: usize>(&self, y: Tensor<D>) -> Result<Tensor<D>> {
        scale_channels("target", y, 1.0 / self.vel, 1.0 / self.ang_vel)
    }

    /// Target normalised → physical.
    pub fn denormalize_target<const D: usize>(&self, y: Tensor<D>) -> Result<Tensor<D>> {
        scale_channels("target", y, self.vel, self.ang_vel)
    }
}

/// The divisors computed on the data side (`pdnav_data::windows::Standardization::from_windows`).
impl From<pdnav_data::windows::Standardization> for Standardization {
    fn from(s: pdnav_data::windows::Standardization) -> Self {
        Self {
            acc: f64::from(s.acc),
            gyro: f64::from(s.gyro),
            vel: f64::from(s.vel),
            ang_vel: f64::from(s.ang_vel),
        }
    }
}

/// Multiplies channels 0-2 by `first` and 3-5 by `second`.
fn scale_channels<const D: usize>(
    what: &str,
    x: Tensor<D>,
    first: f64,
    second: f64,
) -> Result<Tensor<D>> {
    let dims = x.dims();
    if D < 2 {
        return Err(Error::invalid_input(format!(
            "{what}: a tensor of rank {D} has no channel axis"
        )));
    }
    let mut expected = [None; D];
    expected[1] = Some(2 * AXES);
    shape::check(&format!("{what} channels (batch, 6, ...)"), dims, expected)?;
    let factors: Vec<f32> = [first; AXES]
        .into_iter()
        .chain([second; AXES])
        .map(|f| f as f32)
        .collect();
    let mut broadcast = [1; D];
    broadcast[1] = 2 * AXES;
    let factors = Tensor::<1>::from_data(TensorData::new(factors, [2 * AXES]), &x.device())
        .reshape(broadcast);
    Ok(x.mul(factors))
}
