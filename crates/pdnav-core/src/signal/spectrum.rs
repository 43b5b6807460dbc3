//! A one-sided complex spectrogram, laid out like the authors' tensors.

use realfft::num_complex::Complex;

use crate::{Error, Result};

/// Complex STFT of one channel: `bins` one-sided frequencies by `frames` time frames, stored
/// bin-major (`data[bin * frames + frame]`) like torch's `(freq, frames)` output.
///
/// Every value is finite: constructors reject NaN and infinities so they cannot reach the inverse.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    bins: usize,
    frames: usize,
    data: Vec<Complex<f32>>,
}

impl Spectrum {
    /// Builds a spectrum from bin-major complex values.
    pub fn from_complex(bins: usize, frames: usize, data: Vec<Complex<f32>>) -> Result<Spectrum> {
        if bins == 0 || frames == 0 {
            return Err(Error::invalid(format!(
                "spectrum needs at least one bin and one frame, got {bins} x {frames}"
            )));
        }
        if data.len() != bins * frames {
            return Err(Error::invalid(format!(
                "spectrum of {bins} bins x {frames} frames needs {} complex values, got {}",
                bins * frames,
                data.len()
            )));
        }
        if let Some(i) = data
            .iter()
            .position(|c| !(c.re.is_finite() && c.im.is_finite()))
        {
            return Err(Error::invalid(format!(
                "spectrum value at bin {}, frame {} is not finite: {}",
                i / frames,
                i % frames,
                data[i]
            )));
        }
        Ok(Spectrum { bins, frames, data })
    }

    /// Reads the authors' `view_as_real` layout: `(bins, frames, 2 = [re, im])`, row-major.
    pub fn from_real_imag(bins: usize, frames: usize, values: &[f32]) -> Result<Spectrum> {
        if values.len() != bins * frames * 2 {
            return Err(Error::invalid(format!(
                "real/imag spectrum of {bins} bins x {frames} frames x 2 needs {} values, got {}",
                bins * frames * 2,
                values.len()
            )));
        }
        let data = values
            .chunks_exact(2)
            .map(|c| Complex::new(c[0], c[1]))
            .collect();
        Spectrum::from_complex(bins, frames, data)
    }

    /// Writes the authors' `view_as_real` layout: `(bins, frames, 2 = [re, im])`, row-major.
    pub fn to_real_imag(&self) -> Vec<f32> {
        self.data.iter().flat_map(|c| [c.re, c.im]).collect()
    }

    pub fn bins(&self) -> usize {
        self.bins
    }

    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The value at `(bin, frame)`; panics when out of range, like slice indexing.
    pub fn get(&self, bin: usize, frame: usize) -> Complex<f32> {
        assert!(
            bin < self.bins && frame < self.frames,
            "spectrum index ({bin}, {frame}) out of range for {} x {}",
            self.bins,
            self.frames
        );
        self.data[bin * self.frames + frame]
    }

    /// All values, bin-major.
    pub fn as_slice(&self) -> &[Complex<f32>] {
        &self.data
    }
}
