//! Encoder and decoder together, as pre-training uses them.

use burn::prelude::*;

use super::encoder::latent;
use super::{LatentMode, VaeConfig, VaeDecoder, VaeEncoder};
use crate::Result;

#[derive(Module, Debug)]
pub struct Vae {
    pub encoder: VaeEncoder,
    pub decoder: VaeDecoder,
}

/// One pass through the VAE.
#[derive(Debug, Clone)]
pub struct VaeOutput {
    /// Reconstructed normalised spectrum `(B, 6, 16, 8, 2)`.
    pub reconstruction: Tensor<5>,
    pub mu: Tensor<2>,
    pub logvar: Tensor<2>,
    /// The latent the decoder saw.
    pub z: Tensor<2>,
}

impl VaeConfig {
    pub fn init(&self, device: &Device) -> Result<Vae> {
        Ok(Vae {
            encoder: self.init_encoder(device)?,
            decoder: self.init_decoder(device)?,
        })
    }
}

impl Vae {
    /// Encodes, draws `z` in `mode` (pre-training uses [`LatentMode::Sample`]) and decodes.
    pub fn forward(&self, x: Tensor<5>, mode: LatentMode) -> Result<VaeOutput> {
        let (mu, logvar) = self.encoder.forward(x)?;
        let z = latent(mu.clone(), logvar.clone(), mode);
        Ok(VaeOutput {
            reconstruction: self.decoder.forward(z.clone())?,
            mu,
            logvar,
            z,
        })
    }
}
