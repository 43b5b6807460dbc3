//! The paper's STFT and iSTFT as fixed linear maps inside the burn graph.
//!
//! burn-signal's `stft` only accepts power-of-two FFT sizes, and the paper's is 30. For a fixed window
//! length the whole torch-style STFT (zero padding, framing, periodic Hann, one-sided DFT) is one linear
//! map from `samples` values to `bins × frames × 2` values, and the iSTFT (inverse DFT, synthesis
//! window, overlap-add, division by the squared-window envelope, trimming) is another. Both are built
//! once in f64 and applied as one matmul each, so they are exact to f32 rounding, differentiable under
//! autodiff, and fast on every backend.

use std::f64::consts::PI;

use burn::prelude::*;
use pdnav_core::signal::{HOP_LENGTH, N_FFT, WINDOW_SAMPLES};

use super::shape;
use crate::{Error, Result};

/// Size of the last spectrum axis: `[real, imaginary]`.
pub const COMPLEX_PARTS: usize = 2;

/// torch rejects an iSTFT whose squared-window envelope falls below this anywhere in the output.
const MIN_ENVELOPE: f64 = 1e-11;

/// STFT settings. torch conventions: periodic Hann window of length `n_fft`, `center = true` with
/// `n_fft / 2` zeros on each side (the authors' `pad_mode = "constant"`), one-sided, not normalised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StftConfig {
    /// FFT size and window length.
    pub n_fft: usize,
    /// Stride between frames.
    pub hop: usize,
    /// Length of the time-domain window (the signal) the transform is built for.
    pub samples: usize,
}

impl StftConfig {
    /// The paper's settings (those of [`pdnav_core::signal`]): `n_fft = 30`, hop 14, 100 samples,
    /// giving 16 bins × 8 frames.
    pub fn paper() -> Self {
        Self {
            n_fft: N_FFT,
            hop: HOP_LENGTH,
            samples: WINDOW_SAMPLES,
        }
    }

    /// Zeros padded on each side before framing (torch `center = true`).
    pub fn pad(&self) -> usize {
        self.n_fft / 2
    }

    /// One-sided frequency bins, `n_fft / 2 + 1`.
    pub fn bins(&self) -> usize {
        self.n_fft / 2 + 1
    }

    /// Frames that fit in the padded signal.
    pub fn frames(&self) -> usize {
        (self.samples + 2 * self.pad() - self.n_fft) / self.hop + 1
    }

    /// Periodic Hann window, `0.5 - 0.5 cos(2π n / n_fft)`, as `torch.hann_window` builds it.
    fn hann_window(&self) -> Vec<f64> {
        (0..self.n_fft)
            .map(|n| 0.5 - 0.5 * (2.0 * PI * n as f64 / self.n_fft as f64).cos())
            .collect()
    }

    fn validate(&self) -> Result<()> {
        if self.n_fft < 2 || self.hop == 0 || self.hop > self.n_fft {
            return Err(Error::invalid_config(format!(
                "STFT: need n_fft >= 2 and 1 <= hop <= n_fft, got n_fft {} and hop {}",
                self.n_fft, self.hop
            )));
        }
        if self.samples + 2 * self.pad() < self.n_fft {
            return Err(Error::invalid_config(format!(
                "STFT: {} samples are too short for n_fft {}",
                self.samples, self.n_fft
            )));
        }
        Ok(())
    }
}

/// Differentiable STFT/iSTFT between `(B, C, samples)` signals and `(B, C, bins, frames, 2)` spectra.
///
/// The two bases are graph constants: gradients flow to the input, never into the bases.
#[derive(Module, Debug)]
pub struct Stft {
    /// `(samples, bins·frames·2)`: row `j` is the spectrum of a unit impulse at sample `j`.
    analysis: Tensor<2>,
    /// `(bins·frames·2, samples)`: row `r` is the iSTFT of a unit spectrum at flat index `r`.
    synthesis: Tensor<2>,
    #[module(skip)]
    config: StftConfig,
}

impl Stft {
    /// Builds both bases on `device`. Fails for settings torch would reject (window envelope
    /// vanishing inside the output).
    pub fn new(config: StftConfig, device: &Device) -> Result<Self> {
        config.validate()?;
        let (analysis, synthesis) = bases(&config)?;
        let spectrum_len = config.bins() * config.frames() * COMPLEX_PARTS;
        let to_tensor = |values: Vec<f64>, shape: [usize; 2]| {
            let values: Vec<f32> = values.into_iter().map(|v| v as f32).collect();
            Tensor::<2>::from_data(TensorData::new(values, shape), device)
        };
        Ok(Self {
            analysis: to_tensor(analysis, [config.samples, spectrum_len]),
            synthesis: to_tensor(synthesis, [spectrum_len, config.samples]),
            config,
        })
    }

    /// The paper's transform (see [`StftConfig::paper`]).
    pub fn paper(device: &Device) -> Result<Self> {
        Self::new(StftConfig::paper(), device)
    }

    pub fn config(&self) -> StftConfig {
        self.config
    }

    /// `(B, C, samples)` → `(B, C, bins, frames, 2)`, equal to `torch.view_as_real(torch.stft(...))`.
    pub fn forward(&self, signal: Tensor<3>) -> Result<Tensor<5>> {
        let [b, c, _] = signal.dims();
        shape::check(
            "STFT input (batch, channels, samples)",
            signal.dims(),
            [None, None, Some(self.config.samples)],
        )?;
        let flat = signal.reshape([b * c, self.config.samples]);
        Ok(flat.matmul(self.analysis.clone()).reshape([
            b,
            c,
            self.config.bins(),
            self.config.frames(),
            COMPLEX_PARTS,
        ]))
    }

    /// `(B, C, bins, frames, 2)` → `(B, C, samples)`, equal to `torch.istft(..., length = samples)` for
    /// any spectrum, consistent or not (imaginary parts of the DC and Nyquist bins are ignored, as
    /// torch's inverse real FFT does).
    pub fn inverse(&self, spectrum: Tensor<5>) -> Result<Tensor<3>> {
        let [b, c, bins, frames, parts] = spectrum.dims();
        shape::check(
            "iSTFT input (batch, channels, bins, frames, 2)",
            spectrum.dims(),
            [
                None,
                None,
                Some(self.config.bins()),
                Some(self.config.frames()),
                Some(COMPLEX_PARTS),
            ],
        )?;
        let flat = spectrum.reshape([b * c, bins * frames * parts]);
        Ok(flat
            .matmul(self.synthesis.clone())
            .reshape([b, c, self.config.samples]))
    }
}

/// The analysis and synthesis matrices, row-major, spectrum index `(bin·frames + frame)·2 + part`.
fn bases(config: &StftConfig) -> Result<(Vec<f64>, Vec<f64>)> {
    let (n_fft, hop, pad, samples) = (config.n_fft, config.hop, config.pad(), config.samples);
    let (bins, frames) = (config.bins(), config.frames());
    let window = config.hann_window();
    let width = bins * frames * COMPLEX_PARTS;
    let flat =
        |bin: usize, frame: usize, part: usize| (bin * frames + frame) * COMPLEX_PARTS + part;
    // Angle of DFT bin k at frame tap m; reduced modulo n_fft to keep f64 exact for large products.
    let angle = |k: usize, m: usize| 2.0 * PI * ((k * m) % n_fft) as f64 / n_fft as f64;

    // Sample j sits at padded position j + pad; frame t covers padded positions [t·hop, t·hop + n_fft).
    let covering = |j: usize| {
        let p = j + pad;
        (0..frames).filter_map(move |t| {
            let m = p.checked_sub(t * hop)?;
            (m < n_fft).then_some((t, m))
        })
    };

    let mut analysis = vec![0.0; samples * width];
    for j in 0..samples {
        for (t, m) in covering(j) {
            for k in 0..bins {
                let a = angle(k, m);
                analysis[j * width + flat(k, t, 0)] = window[m] * a.cos();
                analysis[j * width + flat(k, t, 1)] = -window[m] * a.sin();
            }
        }
    }

    let mut synthesis = vec![0.0; width * samples];
    for j in 0..samples {
        let envelope: f64 = covering(j).map(|(_, m)| window[m] * window[m]).sum();
        if envelope < MIN_ENVELOPE {
            return Err(Error::invalid_config(format!(
                "iSTFT: window envelope vanishes at sample {j} (n_fft {n_fft}, hop {hop}); \
                 the transform is not invertible"
            )));
        }
        for (t, m) in covering(j) {
            let gain = window[m] / envelope / n_fft as f64;
            for k in 0..bins {
                // Inverse real DFT: DC and (even n_fft) Nyquist count once, the other bins twice.
                let multiplicity = if k == 0 || 2 * k == n_fft { 1.0 } else { 2.0 };
                let a = angle(k, m);
                synthesis[flat(k, t, 0) * samples + j] = gain * multiplicity * a.cos();
                synthesis[flat(k, t, 1) * samples + j] = -gain * multiplicity * a.sin();
            }
        }
    }
    Ok((analysis, synthesis))
}
