//! Sizes of the VAE: the paper's and a tiny one for tests.

use serde::{Deserialize, Serialize};

use crate::spectra::{StftConfig, COMPLEX_PARTS, SPECTRUM_CHANNELS};
use crate::{Error, Result};

/// The paper's latent size, `z ∈ R^{512×1}`.
pub(super) const PAPER_LATENT: usize = 512;
/// Channels of the authors' full-extent convolution.
const PAPER_HIDDEN: usize = 1024;
/// GroupNorm groups (the authors' `GroupNorm(32, 1024)`).
const PAPER_GROUPS: usize = 32;
/// torch's GroupNorm epsilon.
const GROUP_NORM_EPS: f64 = 1e-5;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VaeConfig {
    /// Input spectrum channels (3 accel + 3 gyro).
    pub channels: usize,
    /// Spectrum extent `[bins, frames, 2]`; the convolution kernel and stride equal it.
    pub extent: [usize; 3],
    /// Channels after the convolution (and before the decoder's transposed convolution).
    pub hidden: usize,
    /// Latent dimension.
    pub latent: usize,
    /// GroupNorm groups; must divide `hidden`.
    pub groups: usize,
    pub norm_eps: f64,
}

impl VaeConfig {
    /// The paper's VAE: 6 × (16, 8, 2) → 1024 → 512; its encoder has 2,625,536 parameters.
    pub fn paper() -> Self {
        let stft = StftConfig::paper();
        Self {
            channels: SPECTRUM_CHANNELS,
            extent: [stft.bins(), stft.frames(), COMPLEX_PARTS],
            hidden: PAPER_HIDDEN,
            latent: PAPER_LATENT,
            groups: PAPER_GROUPS,
            norm_eps: GROUP_NORM_EPS,
        }
    }

    /// The paper's input shape with a small network (hidden 32, latent 8, 4 groups), for fast tests.
    pub fn tiny() -> Self {
        Self {
            hidden: 32,
            latent: 8,
            groups: 4,
            ..Self::paper()
        }
    }

    /// Shape of one input spectrum, `[channels, bins, frames, 2]`.
    pub fn input_shape(&self) -> [usize; 4] {
        let [f, t, p] = self.extent;
        [self.channels, f, t, p]
    }

    pub(crate) fn validate(&self) -> Result<()> {
        let sizes = [self.channels, self.hidden, self.latent, self.groups];
        if sizes.contains(&0) || self.extent.contains(&0) {
            return Err(Error::invalid_config(format!(
                "VAE config: sizes must be positive, got {self:?}"
            )));
        }
        if !self.hidden.is_multiple_of(self.groups) {
            return Err(Error::invalid_config(format!(
                "VAE config: {} GroupNorm groups do not divide {} channels",
                self.groups, self.hidden
            )));
        }
        Ok(())
    }
}
