//! The paper's short-time Fourier transform and its inverse, matching the authors' `torch.stft` /
//! `torch.istft` calls: periodic Hann window, centred with zero padding, one-sided, not normalised.

use std::fmt;
use std::sync::Arc;

use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

use super::config::{HOP_LENGTH, N_FFT};
use super::spectrum::Spectrum;
use crate::{Error, Result};

/// torch's NOLA threshold: `istft` refuses to divide by a window-square envelope below this.
const NOLA_TOLERANCE: f64 = 1e-11;

/// STFT with `win_length = n_fft`, a periodic Hann window and `n_fft / 2` zeros on each side.
///
/// Arithmetic runs in f64 (window included: a float32 window alone costs ~6e-7); only the
/// interface is f32, because the network consumes and produces f32 spectra.
#[derive(Clone)]
pub struct Stft {
    n_fft: usize,
    hop_length: usize,
    pad: usize,
    window: Vec<f64>,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
}

impl fmt::Debug for Stft {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Stft")
            .field("n_fft", &self.n_fft)
            .field("hop_length", &self.hop_length)
            .field("pad", &self.pad)
            .finish()
    }
}

/// `torch.hann_window(n)` (periodic): the symmetric Hann of `n + 1` points without its last point.
fn periodic_hann(n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos())
        .collect()
}

impl Stft {
    /// The paper's settings: n_fft 30, hop 14 (16 bins x 8 frames per 100-sample window).
    pub fn paper() -> Stft {
        Stft::build(N_FFT, HOP_LENGTH)
    }

    /// Any `n_fft >= 2` and `1 <= hop_length <= n_fft`, with the paper's window and padding rules.
    pub fn new(n_fft: usize, hop_length: usize) -> Result<Stft> {
        if n_fft < 2 {
            return Err(Error::invalid(format!(
                "STFT n_fft must be at least 2, got {n_fft}"
            )));
        }
        if hop_length == 0 || hop_length > n_fft {
            return Err(Error::invalid(format!(
                "STFT hop_length must be in 1..={n_fft} (n_fft), got {hop_length}"
            )));
        }
        Ok(Stft::build(n_fft, hop_length))
    }

    fn build(n_fft: usize, hop_length: usize) -> Stft {
        let mut planner = RealFftPlanner::<f64>::new();
        Stft {
            n_fft,
            hop_length,
            pad: n_fft / 2,
            window: periodic_hann(n_fft),
            r2c: planner.plan_fft_forward(n_fft),
            c2r: planner.plan_fft_inverse(n_fft),
        }
    }

    /// One-sided bins per frame.
    pub fn bins(&self) -> usize {
        self.n_fft / 2 + 1
    }

    /// Frames produced for a signal of `samples` samples (as torch counts them).
    pub fn frames_for(&self, samples: usize) -> usize {
        (samples + 2 * self.pad)
            .checked_sub(self.n_fft)
            .map_or(0, |rest| 1 + rest / self.hop_length)
    }

    /// Longest signal that `frames` frames can reconstruct (torch would pad the rest with zeros).
    pub fn max_length(&self, frames: usize) -> usize {
        match frames {
            0 => 0,
            _ => self.n_fft + self.hop_length * (frames - 1) - self.pad,
        }
    }

    /// `torch.stft(x, center=True, pad_mode="constant", onesided=True, normalized=False)`.
    pub fn forward(&self, x: &[f32]) -> Result<Spectrum> {
        if x.is_empty() {
            return Err(Error::invalid("STFT input is empty"));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(format!(
                "STFT input sample {i} is not finite: {}",
                x[i]
            )));
        }
        let frames = self.frames_for(x.len());
        let bins = self.bins();
        let mut data = vec![Complex::new(0.0f32, 0.0); bins * frames];
        let mut frame_buf = self.r2c.make_input_vec();
        let mut spec_buf = self.r2c.make_output_vec();
        for f in 0..frames {
            for (k, slot) in frame_buf.iter_mut().enumerate() {
                // Index into the signal padded with `pad` zeros on the left.
                let sample = (f * self.hop_length + k)
                    .checked_sub(self.pad)
                    .and_then(|j| x.get(j))
                    .map_or(0.0, |&v| f64::from(v));
                *slot = sample * self.window[k];
            }
            self.r2c
                .process(&mut frame_buf, &mut spec_buf)
                .map_err(|e| Error::invalid(format!("STFT forward FFT failed: {e}")))?;
            for (b, c) in spec_buf.iter().enumerate() {
                data[b * frames + f] = Complex::new(c.re as f32, c.im as f32);
            }
        }
        Spectrum::from_complex(bins, frames, data)
    }

    /// `torch.istft(s, center=True, onesided=True, normalized=False, length=length)`: inverse FFT
    /// of each frame (imaginary parts of the DC and Nyquist bins ignored, as `irfft` does),
    /// windowed overlap-add, division by the overlap-added squared window, padding removed.
    pub fn inverse(&self, s: &Spectrum, length: usize) -> Result<Vec<f32>> {
        if s.bins() != self.bins() {
            return Err(Error::invalid(format!(
                "iSTFT with n_fft {} needs {} bins, spectrum has {}",
                self.n_fft,
                self.bins(),
                s.bins()
            )));
        }
        let frames = s.frames();
        if length == 0 || length > self.max_length(frames) {
            return Err(Error::invalid(format!(
                "iSTFT length must be in 1..={} for {frames} frames, got {length}",
                self.max_length(frames)
            )));
        }
        let total = self.n_fft + self.hop_length * (frames - 1);
        let mut signal = vec![0.0f64; total];
        let mut envelope = vec![0.0f64; total];
        let mut spec_buf = self.c2r.make_input_vec();
        let mut frame_buf = self.c2r.make_output_vec();
        let scale = 1.0 / self.n_fft as f64;
        let last_bin = spec_buf.len() - 1;
        for f in 0..frames {
            for (b, slot) in spec_buf.iter_mut().enumerate() {
                let c = s.get(b, f);
                *slot = Complex::new(f64::from(c.re), f64::from(c.im));
            }
            spec_buf[0].im = 0.0;
            if self.n_fft.is_multiple_of(2) {
                spec_buf[last_bin].im = 0.0;
            }
            self.c2r
                .process(&mut spec_buf, &mut frame_buf)
                .map_err(|e| Error::invalid(format!("iSTFT inverse FFT failed: {e}")))?;
            let start = f * self.hop_length;
            for (k, (&v, &w)) in frame_buf.iter().zip(&self.window).enumerate() {
                signal[start + k] += v * scale * w;
                envelope[start + k] += w * w;
            }
        }
        (self.pad..self.pad + length)
            .map(|i| {
                if envelope[i] < NOLA_TOLERANCE {
                    Err(Error::invalid(format!(
                        "iSTFT window overlap-add envelope is {:.3e} at sample {} \
                         (NOLA condition fails for n_fft {}, hop {})",
                        envelope[i],
                        i - self.pad,
                        self.n_fft,
                        self.hop_length
                    )))
                } else {
                    Ok((signal[i] / envelope[i]) as f32)
                }
            })
            .collect()
    }

    /// [`Stft::forward`] of each row of a row-major `(channels, samples)` array.
    pub fn forward_batch(
        &self,
        x: &[f32],
        channels: usize,
        samples: usize,
    ) -> Result<Vec<Spectrum>> {
        if channels == 0 || samples == 0 || x.len() != channels * samples {
            return Err(Error::invalid(format!(
                "STFT batch of {channels} channels x {samples} samples needs {} values \
                 (both at least 1), got {}",
                channels * samples,
                x.len()
            )));
        }
        x.chunks_exact(samples)
            .enumerate()
            .map(|(c, row)| {
                self.forward(row)
                    .map_err(|e| Error::invalid(format!("channel {c}: {e}")))
            })
            .collect()
    }

    /// [`Stft::inverse`] of each spectrum, returned as a row-major `(channels, length)` array.
    pub fn inverse_batch(&self, s: &[Spectrum], length: usize) -> Result<Vec<f32>> {
        if s.is_empty() {
            return Err(Error::invalid("iSTFT batch has no spectra"));
        }
        let mut out = Vec::with_capacity(s.len() * length);
        for (c, spectrum) in s.iter().enumerate() {
            let row = self
                .inverse(spectrum, length)
                .map_err(|e| Error::invalid(format!("channel {c}: {e}")))?;
            out.extend(row);
        }
        Ok(out)
    }
}
