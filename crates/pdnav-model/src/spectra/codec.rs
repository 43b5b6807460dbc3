//! Physical time-domain windows ⇄ normalised spectra: the STFT followed by the standardisation, and
//! back (denormalise, then iSTFT), as the paper's data path and loss need them.

use super::{Standardization, Stft};
use crate::Result;
use burn::prelude::*;

/// The STFT and the standardisation constants, applied in the authors' order.
#[derive(Module, Debug)]
pub struct SpectralCodec {
    stft: Stft,
    #[module(skip)]
    standardization: Standardization,
}

impl SpectralCodec {
    pub fn new(stft: Stft, standardization: Standardization) -> Self {
        Self {
            stft,
            standardization,
        }
    }

    /// The paper's STFT and constants.
    pub fn paper(device: &Device) -> Result<Self> {
        Ok(Self::new(Stft::paper(device)?, Standardization::paper()))
    }

    pub fn stft(&self) -> &Stft {
        &self.stft
    }

    pub fn standardization(&self) -> Standardization {
        self.standardization
    }

    /// IMU window `(B, 6, samples)` in m/s² and rad/s → normalised spectrum `(B, 6, bins, frames, 2)`.
    pub fn imu_spectrum(&self, imu: Tensor<3>) -> Result<Tensor<5>> {
        self.standardization.normalize_imu(self.stft.forward(imu)?)
    }

    /// Target window `(B, 6, samples)` in m/s and rad/s → normalised spectrum.
    pub fn target_spectrum(&self, target: Tensor<3>) -> Result<Tensor<5>> {
        self.standardization
            .normalize_target(self.stft.forward(target)?)
    }

    /// Normalised IMU spectrum → IMU window in m/s² and rad/s.
    pub fn imu_time(&self, spectrum: Tensor<5>) -> Result<Tensor<3>> {
        self.stft
            .inverse(self.standardization.denormalize_imu(spectrum)?)
    }

    /// Normalised target spectrum (e.g. the UNet's x0) → velocity and angular velocity in m/s and rad/s.
    pub fn target_time(&self, spectrum: Tensor<5>) -> Result<Tensor<3>> {
        self.stft
            .inverse(self.standardization.denormalize_target(spectrum)?)
    }
}
