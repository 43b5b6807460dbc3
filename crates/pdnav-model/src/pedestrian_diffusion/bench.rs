//! Wall-clock timing of one denoising pass, for `pdnav bench`.
//!
//! A pass is what every inference step repeats: the UNet layout of the noisy target and the IMU
//! spectrum ([`to_unet_input`]), the UNet forward at t = 999 with a (B, 78, D) context, and the
//! layout back to the x0 spectrum ([`from_unet_output`]), on burn's Flex CPU backend without
//! autodiff, with the result read back to host memory (which ends the timed section). Not
//! included: the STFT and iSTFT (two small matmuls), the VAE encoder (once per window, not per
//! step), the text encoder (once per distinct prompt) and the solver's update (a few additions).

use std::time::{Duration, Instant};

use burn::prelude::*;
use rand::rngs::StdRng;
use rand::SeedableRng;
use serde::Serialize;

use super::config::{PdConfig, REGRESSION_TIMESTEP};
use super::noise::standard_normal;
use crate::spectra::{
    from_unet_output, to_unet_input, StftConfig, COMPLEX_PARTS, SPECTRUM_CHANNELS,
};
use crate::text::CONTEXT_LENGTH;
use crate::{Error, Result};

/// The timed iterations of one (configuration, batch) case.
#[derive(Clone, Debug, Serialize)]
pub struct PassTimings {
    pub config: String,
    pub batch: usize,
    pub warmup: usize,
    /// Milliseconds per window (iteration time / batch) of each timed iteration.
    pub per_window_ms: Vec<f64>,
}

impl PassTimings {
    /// Runs `pass` `warmup` times untimed, then `iterations` times, each timed pass's duration
    /// divided over the `batch` windows it ran.
    pub fn measure<E>(
        config: impl Into<String>,
        batch: usize,
        warmup: usize,
        iterations: usize,
        mut pass: impl FnMut() -> std::result::Result<Duration, E>,
    ) -> std::result::Result<PassTimings, E> {
        for _ in 0..warmup {
            pass()?;
        }
        let per_window_ms = (0..iterations)
            .map(|_| pass().map(|d| d.as_secs_f64() * 1e3 / batch as f64))
            .collect::<std::result::Result<Vec<f64>, E>>()?;
        Ok(PassTimings {
            config: config.into(),
            batch,
            warmup,
            per_window_ms,
        })
    }

    /// Median of the timed iterations, in milliseconds per window.
    pub fn median_ms(&self) -> f64 {
        median(&self.per_window_ms)
    }

    pub fn min_ms(&self) -> f64 {
        self.per_window_ms
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    pub fn max_ms(&self) -> f64 {
        self.per_window_ms
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Times `iterations` denoising passes of `cfg`'s UNet at `batch` windows after `warmup`
/// untimed ones (the first pass also initialises the lazily created weights, so use ≥ 1).
pub fn time_denoising_pass(
    cfg: &PdConfig,
    batch: usize,
    warmup: usize,
    iterations: usize,
) -> Result<PassTimings> {
    if batch == 0 || iterations == 0 {
        return Err(Error::invalid_input(format!(
            "bench: batch and iterations must be positive, got {batch} and {iterations}"
        )));
    }
    cfg.validate()?;
    let device = Device::flex();
    let unet = cfg.unet.init(&device)?.valid();
    let mut rng = StdRng::seed_from_u64(0);
    let stft = StftConfig::paper();
    let spectrum = [
        batch,
        SPECTRUM_CHANNELS,
        stft.bins(),
        stft.frames(),
        COMPLEX_PARTS,
    ];
    let noisy: Tensor<5> = standard_normal(&mut rng, spectrum, &device);
    let imu: Tensor<5> = standard_normal(&mut rng, spectrum, &device);
    let context: Tensor<3> = standard_normal(
        &mut rng,
        [batch, 1 + CONTEXT_LENGTH, cfg.unet.cross_attention_dim],
        &device,
    );
    let t = Tensor::<1>::from_floats([REGRESSION_TIMESTEP as f32], &device);
    let pass = || -> Result<Duration> {
        let start = Instant::now();
        let input = to_unet_input(noisy.clone(), imu.clone())?;
        let out = from_unet_output(unet.try_forward(input, t.clone(), context.clone())?)?;
        out.into_data();
        Ok(start.elapsed())
    };
    PassTimings::measure(cfg.name.clone(), batch, warmup, iterations, pass)
}

/// The median of `values` (the mean of the middle two for an even count; NaN for none).
pub fn median(values: &[f64]) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_even_and_no_values() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn measure_runs_the_warm_up_untimed() {
        let mut calls = 0;
        let t = PassTimings::measure("x", 4, 2, 3, || -> std::result::Result<Duration, ()> {
            calls += 1;
            Ok(Duration::from_millis(8))
        })
        .unwrap();
        assert_eq!(calls, 5);
        assert_eq!(t.per_window_ms, vec![2.0; 3]);
    }
}
