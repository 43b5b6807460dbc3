//! The model's size: parameters per part and FLOPs per window, for `pdnav model summary`.

use burn::prelude::*;
use serde::Serialize;

use super::config::PdConfig;
use crate::text::{TextEncoderConfig, CONTEXT_LENGTH};
use crate::unet::{unet_flops, SampleGeometry};
use crate::Result;

/// Parameters per part of [`PedestrianDiffusion`](super::PedestrianDiffusion).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct ParameterCounts {
    pub unet: usize,
    pub vae_encoder: usize,
    pub text_encoder: usize,
    /// The loss's learned log-variances (2 × 5).
    pub loss_weights: usize,
    pub total: usize,
}

impl ParameterCounts {
    pub fn new(unet: usize, vae_encoder: usize, text_encoder: usize, loss_weights: usize) -> Self {
        Self {
            unet,
            vae_encoder,
            text_encoder,
            loss_weights,
            total: unet + vae_encoder + text_encoder + loss_weights,
        }
    }
}

/// FLOPs (2 · multiply-adds, torch `FlopCounterMode` conventions) of one window through one
/// denoising pass. Text encoding is not included: it runs once per distinct prompt and its
/// context is reused for every window and every step. T inference steps cost T UNet passes and
/// one VAE encoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct WindowFlops {
    pub unet: u64,
    pub vae_encoder: u64,
    /// UNet + VAE encoder: the quantity the paper reports as FLOPs per window.
    pub total: u64,
}

impl PdConfig {
    /// Parameters per part, counted from the configuration alone: the parts are built lazily
    /// (no weights are initialised), and a CLIP text tower is counted from its architecture
    /// without reading its weights file.
    pub fn parameter_counts(&self) -> Result<ParameterCounts> {
        self.validate()?;
        let device = Device::flex();
        let text = match &self.text {
            TextEncoderConfig::Clip { config, .. } => config.init(&device)?.num_params(),
            other => other.init(&device)?.num_params(),
        };
        Ok(ParameterCounts::new(
            self.unet.init(&device)?.num_params(),
            self.vae.init_encoder(&device)?.num_params(),
            text,
            self.loss.init(&device).num_params(),
        ))
    }

    /// FLOPs of one window through one denoising pass (batch 1, 1 + 77 context tokens).
    pub fn window_flops(&self) -> WindowFlops {
        let geometry = SampleGeometry {
            context_tokens: 1 + CONTEXT_LENGTH,
            ..SampleGeometry::PAPER
        };
        let unet = unet_flops(&self.unet, geometry).total();
        let v = &self.vae;
        let inputs: usize = v.input_shape().iter().product();
        // The full-extent Conv3d at its single position, then fc_mu and fc_logvar.
        let vae_encoder = 2 * (inputs * v.hidden) as u64 + 2 * 2 * (v.hidden * v.latent) as u64;
        WindowFlops {
            unet,
            vae_encoder,
            total: unet + vae_encoder,
        }
    }
}
