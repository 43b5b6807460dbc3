//! The VAE spectral encoder, its decoder and its pre-training objective.
//!
//! The encoder maps a normalised IMU spectrum `(B, 6, 16, 8, 2)` to a 512-d latent with one "dense"
//! Conv3d whose kernel covers the whole spectrum, GroupNorm, SiLU and two linear heads for μ and
//! log σ². PD conditions its UNet on that latent (as one extra token in front of the CLIP tokens) and
//! keeps the VAE frozen; the decoder is only needed for pre-training, whose loss balances
//! reconstruction (time and spectrum, Kendall-weighted) against a KL term whose weight β a PI
//! controller steers to a target KL.
//!
//! Parameter names map to the authors' `VAE3D_1024` as `conv`/`enc_layer`, `norm`/`gn_enc`,
//! `fc_mu`, `fc_logvar` (encoder) and `fc`/`fc_dec`, `norm`/`gn_dec`, `deconv`/`dec_layer` (decoder).

mod config;
mod decoder;
mod encoder;
mod kl_controller;
mod loss;
mod model;

pub use config::VaeConfig;
pub use decoder::VaeDecoder;
pub use encoder::{LatentMode, VaeEncoder};
pub use kl_controller::{KlController, KlControllerConfig};
pub use loss::{
    kl_divergence, ControllerStep, VaeLoss, VaeLossConfig, VaeLossInput, VaeLossOutput,
};
pub use model::{Vae, VaeOutput};
