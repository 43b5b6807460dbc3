//! The VAE spectral encoder: `Conv3d(kernel = stride = extent) → GroupNorm → SiLU → (μ, log σ²)`.

use burn::nn::conv::{Conv3d, Conv3dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::silu;
use burn::tensor::Distribution;
use serde::{Deserialize, Serialize};

use super::VaeConfig;
use crate::spectra::shape;
use crate::Result;

/// How [`VaeEncoder::encode`] turns `(μ, log σ²)` into a latent; `"mean"` or `"sample"` in a
/// model's `config.json`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LatentMode {
    /// `z = μ`: deterministic, what a user expects at inference.
    #[default]
    Mean,
    /// `z = μ + ε·exp(½ log σ²)`, `ε ~ N(0, I)` from the device's RNG (seed it with
    /// `Device::seed` for reproducible draws). The authors sample at training *and* test time.
    Sample,
}

#[derive(Module, Debug)]
pub struct VaeEncoder {
    /// One "dense" layer over the whole spectrum: output `(B, hidden, 1, 1, 1)`.
    pub conv: Conv3d,
    pub norm: GroupNorm,
    pub fc_mu: Linear,
    pub fc_logvar: Linear,
    #[module(skip)]
    config: VaeConfig,
}

impl VaeConfig {
    pub fn init_encoder(&self, device: &Device) -> Result<VaeEncoder> {
        VaeEncoder::new(*self, device)
    }
}

impl VaeEncoder {
    pub fn new(config: VaeConfig, device: &Device) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            conv: Conv3dConfig::new([config.channels, config.hidden], config.extent)
                .with_stride(config.extent)
                .init(device),
            norm: GroupNormConfig::new(config.groups, config.hidden)
                .with_epsilon(config.norm_eps)
                .init(device),
            fc_mu: LinearConfig::new(config.hidden, config.latent).init(device),
            fc_logvar: LinearConfig::new(config.hidden, config.latent).init(device),
            config,
        })
    }

    pub fn config(&self) -> VaeConfig {
        self.config
    }

    /// Normalised IMU spectrum `(B, 6, 16, 8, 2)` → `(μ, log σ²)`, each `(B, latent)`.
    pub fn forward(&self, x: Tensor<5>) -> Result<(Tensor<2>, Tensor<2>)> {
        let [c, f, t, p] = self.config.input_shape();
        shape::check(
            "VAE encoder input (batch, channels, bins, frames, 2)",
            x.dims(),
            [None, Some(c), Some(f), Some(t), Some(p)],
        )?;
        let [batch, ..] = x.dims();
        let h = silu(self.norm.forward(self.conv.forward(x))).reshape([batch, self.config.hidden]);
        Ok((self.fc_mu.forward(h.clone()), self.fc_logvar.forward(h)))
    }

    /// The latent `(B, latent)` in the given mode.
    pub fn encode(&self, x: Tensor<5>, mode: LatentMode) -> Result<Tensor<2>> {
        let (mu, logvar) = self.forward(x)?;
        Ok(latent(mu, logvar, mode))
    }
}

/// `z` from `(μ, log σ²)` (see [`LatentMode`]).
pub(crate) fn latent(mu: Tensor<2>, logvar: Tensor<2>, mode: LatentMode) -> Tensor<2> {
    match mode {
        LatentMode::Mean => mu,
        LatentMode::Sample => {
            let eps = Tensor::random(mu.shape(), Distribution::Normal(0.0, 1.0), &mu.device());
            mu.add(eps.mul(logvar.mul_scalar(0.5).exp()))
        }
    }
}
