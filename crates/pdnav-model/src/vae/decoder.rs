//! The VAE decoder, needed only for pre-training: `Linear → SiLU → GroupNorm → ConvTranspose3d` back to
//! the spectrum `(B, 6, 16, 8, 2)`, mirroring the authors' layer order (no activation after the norm).

use burn::nn::conv::{ConvTranspose3d, ConvTranspose3dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::silu;

use super::VaeConfig;
use crate::spectra::shape;
use crate::Result;

#[derive(Module, Debug)]
pub struct VaeDecoder {
    pub fc: Linear,
    pub norm: GroupNorm,
    /// Kernel = stride = the spectrum extent: one `(hidden, 1, 1, 1)` voxel becomes the spectrum.
    pub deconv: ConvTranspose3d,
    #[module(skip)]
    config: VaeConfig,
}

impl VaeConfig {
    pub fn init_decoder(&self, device: &Device) -> Result<VaeDecoder> {
        VaeDecoder::new(*self, device)
    }
}

impl VaeDecoder {
    pub fn new(config: VaeConfig, device: &Device) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            fc: LinearConfig::new(config.latent, config.hidden).init(device),
            norm: GroupNormConfig::new(config.groups, config.hidden)
                .with_epsilon(config.norm_eps)
                .init(device),
            deconv: ConvTranspose3dConfig::new([config.hidden, config.channels], config.extent)
                .with_stride(config.extent)
                .init(device),
            config,
        })
    }

    /// Latent `(B, latent)` → reconstructed normalised spectrum `(B, 6, 16, 8, 2)`.
    pub fn forward(&self, z: Tensor<2>) -> Result<Tensor<5>> {
        shape::check(
            "VAE decoder input (batch, latent)",
            z.dims(),
            [None, Some(self.config.latent)],
        )?;
        let [batch, _] = z.dims();
        let h = silu(self.fc.forward(z)).reshape([batch, self.config.hidden, 1, 1, 1]);
        Ok(self.deconv.forward(self.norm.forward(h)))
    }
}
