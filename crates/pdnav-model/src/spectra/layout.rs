//! The UNet's view of a spectrum: `"b c (f1 f2) t I -> b (c I) t f1 f2"` with `f1 = f2 = 4`.
//!
//! The 3D UNet sees the 8 STFT frames as its frames and the 16 frequency bins as a 4×4 image, bin
//! `f = 4·f1 + f2`; real and imaginary parts become separate channels, channel `2·c + I`. Its input is
//! the noisy target (6 channels) followed by the IMU spectrum (6 channels), 24 channels once folded;
//! its output is the clean target x0, 12 channels, unfolded back to `(B, 6, 16, 8, 2)`.

use super::shape;
use super::stft::{StftConfig, COMPLEX_PARTS};
use crate::{Error, Result};
use burn::prelude::*;

/// Side of the square the frequency bins are folded into.
pub const FREQ_GRID: usize = 4;
/// Channels of one spectrum tensor: three axes of two quantities (accel + gyro, or velocity +
/// angular velocity).
pub const SPECTRUM_CHANNELS: usize = 6;
/// UNet input channels: noisy target and IMU spectrum, real and imaginary parts.
pub const UNET_INPUT_CHANNELS: usize = 2 * SPECTRUM_CHANNELS * COMPLEX_PARTS;
/// UNet output channels: the target x0, real and imaginary parts.
pub const UNET_OUTPUT_CHANNELS: usize = SPECTRUM_CHANNELS * COMPLEX_PARTS;

/// `(B, C, 16, T, 2)` → `(B, 2C, T, 4, 4)`; output channel `2·c + I`, pixel `(f / 4, f % 4)`.
pub fn fold_spectrum(x: Tensor<5>) -> Result<Tensor<5>> {
    let [b, c, _, t, _] = x.dims();
    shape::check(
        "spectrum to fold (batch, channels, 16, frames, 2)",
        x.dims(),
        [
            None,
            None,
            Some(FREQ_GRID * FREQ_GRID),
            None,
            Some(COMPLEX_PARTS),
        ],
    )?;
    Ok(x.reshape([b, c, FREQ_GRID, FREQ_GRID, t, COMPLEX_PARTS])
        .permute([0, 1, 5, 4, 2, 3])
        .reshape([b, c * COMPLEX_PARTS, t, FREQ_GRID, FREQ_GRID]))
}

/// The inverse of [`fold_spectrum`]: `(B, 2C, T, 4, 4)` → `(B, C, 16, T, 2)`.
pub fn unfold_spectrum(y: Tensor<5>) -> Result<Tensor<5>> {
    let [b, c2, t, _, _] = y.dims();
    shape::check(
        "UNet volume to unfold (batch, 2·channels, frames, 4, 4)",
        y.dims(),
        [None, None, None, Some(FREQ_GRID), Some(FREQ_GRID)],
    )?;
    if c2 % COMPLEX_PARTS != 0 {
        return Err(Error::ShapeMismatch {
            tensor: "UNet volume to unfold (channel pairs of real and imaginary parts)".into(),
            expected: format!("(_, an even number of channels, _, {FREQ_GRID}, {FREQ_GRID})"),
            actual: y.dims().to_vec(),
        });
    }
    let c = c2 / COMPLEX_PARTS;
    Ok(y.reshape([b, c, COMPLEX_PARTS, t, FREQ_GRID, FREQ_GRID])
        .permute([0, 1, 4, 5, 3, 2])
        .reshape([b, c, FREQ_GRID * FREQ_GRID, t, COMPLEX_PARTS]))
}

/// The UNet input: `concat[noisy_target, imu]` (each `(B, 6, 16, 8, 2)`) folded to `(B, 24, 8, 4, 4)`.
pub fn to_unet_input(noisy_target: Tensor<5>, imu: Tensor<5>) -> Result<Tensor<5>> {
    check_paper_spectrum("noisy target spectrum", &noisy_target)?;
    check_paper_spectrum("IMU spectrum", &imu)?;
    shape::check_same(
        "IMU spectrum",
        imu.dims(),
        "noisy target spectrum",
        noisy_target.dims(),
    )?;
    fold_spectrum(Tensor::cat(vec![noisy_target, imu], 1))
}

/// The inverse of [`to_unet_input`]: `(B, 24, 8, 4, 4)` → `(noisy_target, imu)`.
pub fn split_unet_input(x: Tensor<5>) -> Result<(Tensor<5>, Tensor<5>)> {
    check_paper_volume("UNet input", &x, UNET_INPUT_CHANNELS)?;
    let both = unfold_spectrum(x)?;
    let imu = both.clone().narrow(1, SPECTRUM_CHANNELS, SPECTRUM_CHANNELS);
    Ok((both.narrow(1, 0, SPECTRUM_CHANNELS), imu))
}

/// The UNet output `(B, 12, 8, 4, 4)` as the target x0 spectrum `(B, 6, 16, 8, 2)`.
pub fn from_unet_output(y: Tensor<5>) -> Result<Tensor<5>> {
    check_paper_volume("UNet output", &y, UNET_OUTPUT_CHANNELS)?;
    unfold_spectrum(y)
}

/// The inverse of [`from_unet_output`]: a target spectrum `(B, 6, 16, 8, 2)` as a UNet output volume.
pub fn to_unet_output(x: Tensor<5>) -> Result<Tensor<5>> {
    check_paper_spectrum("target spectrum", &x)?;
    fold_spectrum(x)
}

fn check_paper_spectrum(what: &str, x: &Tensor<5>) -> Result<()> {
    let stft = StftConfig::paper();
    shape::check(
        &format!("{what} (batch, 6, 16, 8, 2)"),
        x.dims(),
        [
            None,
            Some(SPECTRUM_CHANNELS),
            Some(stft.bins()),
            Some(stft.frames()),
            Some(COMPLEX_PARTS),
        ],
    )
}

fn check_paper_volume(what: &str, x: &Tensor<5>, channels: usize) -> Result<()> {
    shape::check(
        &format!("{what} (batch, {channels}, 8, 4, 4)"),
        x.dims(),
        [
            None,
            Some(channels),
            Some(StftConfig::paper().frames()),
            Some(FREQ_GRID),
            Some(FREQ_GRID),
        ],
    )
}
