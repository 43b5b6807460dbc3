//! The paper's standardisation of IMU and target spectra.
//!
//! The authors divide channels by fixed constants (mean 0): accelerometer and gyroscope channels of the
//! IMU input, velocity and angular-velocity channels of the target. Each constant is a standard
//! deviation ×5 (the paper: "scaled 5× to maximise dynamic range coverage"), applied alike to the real
//! and imaginary parts. The scaling is linear and per channel, so it commutes with the (linear) STFT:
//! the same methods scale time-domain windows `(B, 6, samples)` and spectra `(B, 6, bins, frames, 2)`.

use burn::prelude::*;
use pdnav_core::Result;
use serde::{Deserialize, Serialize};

use super::shape;

/// The authors' `_scaling`: every standard deviation is multiplied by it.
const PAPER_STD_SCALING: f64 = 5.0;
/// Standard deviations of the authors' code (accel m/s², gyro rad/s, velocity m/s, angular velocity rad/s).
const PAPER_ACC_STD: f64 = 5.782_184_123_992_92;
const PAPER_GYRO_STD: f64 = 2.383_342_266_082_764;
const PAPER_VEL_STD: f64 = 13.152_312_278_747_56;
const PAPER_ANG_VEL_STD: f64 = 2.802_832_841_873_169;
/// Channels of one 3-axis quantity; IMU and target tensors hold two of them.
const AXES: usize = 3;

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
        Self {
            acc: PAPER_ACC_STD * PAPER_STD_SCALING,
            gyro: PAPER_GYRO_STD * PAPER_STD_SCALING,
            vel: PAPER_VEL_STD * PAPER_STD_SCALING,
            ang_vel: PAPER_ANG_VEL_STD * PAPER_STD_SCALING,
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

/// Multiplies channels 0-2 by `first` and 3-5 by `second`.
fn scale_channels<const D: usize>(
    what: &str,
    x: Tensor<D>,
    first: f64,
    second: f64,
) -> Result<Tensor<D>> {
    let dims = x.dims();
    if D < 2 {
        return Err(pdnav_core::Error::invalid(format!(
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
