//! Synthetic windows shared by the PedestrianDiffusion tests.
// The `global_rng` test binary includes this module too and uses only part of it.
#![allow(dead_code)]

use std::f64::consts::TAU;

use burn::prelude::*;

/// Standard gravity on the world z axis of the accelerometer (the authors keep gravity in).
const GRAVITY: f64 = 9.81;
/// Samples per window (1 s at 100 Hz).
pub const SAMPLES: usize = 100;
/// The learnable relation: velocity = this × gravity-free acceleration, angular velocity = gyro.
pub const VELOCITY_PER_ACC: f64 = 0.5;

/// `batch` IMU windows and their targets (B, 6, 100): each axis a sinusoid whose amplitude,
/// frequency (0.5–3 Hz) and phase depend on (window, axis); velocity = 0.5 · (acc − g ẑ),
/// angular velocity = gyro. Deterministic in `salt`.
pub fn windows(batch: usize, salt: u64, device: &Device) -> (Tensor<3>, Tensor<3>) {
    let mut imu = Vec::with_capacity(batch * 6 * SAMPLES);
    let mut target = Vec::with_capacity(batch * 6 * SAMPLES);
    for b in 0..batch {
        for axis in 0..6 {
            let k = (salt * 1000 + (b * 6 + axis) as u64) as f64;
            let amplitude = if axis < 3 {
                1.0 + (k * 0.37).sin().abs() * 2.0
            } else {
                0.3 + (k * 0.53).cos().abs()
            };
            let freq = 0.5 + 2.5 * (k * 0.71).sin().abs();
            let phase = TAU * (k * 0.29).cos().abs();
            for n in 0..SAMPLES {
                let t = n as f64 / SAMPLES as f64;
                let motion = amplitude * (TAU * freq * t + phase).sin();
                let (measured, label) = match axis {
                    0 | 1 => (motion, VELOCITY_PER_ACC * motion),
                    2 => (motion + GRAVITY, VELOCITY_PER_ACC * motion),
                    _ => (motion, motion),
                };
                imu.push(measured as f32);
                target.push(label as f32);
            }
        }
    }
    let shape = [batch, 6, SAMPLES];
    (
        Tensor::from_data(TensorData::new(imu, shape), device),
        Tensor::from_data(TensorData::new(target, shape), device),
    )
}

/// Prompts in the authors' sentence, one per window, alternating between two profiles.
pub fn prompts(batch: usize) -> Vec<String> {
    (0..batch)
        .map(|b| {
            let mounted = if b % 2 == 0 { "handheld" } else { "pocket" };
            format!(
                "This collected by unknown personnel doing walking with unknown device mounted on \
                 {mounted} in unknown environment with VICON annotation."
            )
        })
        .collect()
}

pub fn max_abs_diff<const D: usize>(a: Tensor<D>, b: Tensor<D>) -> f32 {
    (a - b).abs().max().into_scalar::<f32>()
}
