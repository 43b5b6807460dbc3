//! The temporal transformer (diffusers `TransformerTemporalModel`): each pixel's F frames are a
//! token sequence with two self-attentions. It has no positional embedding (diffusers'
//! `positional_embeddings = None` default), so frame order reaches it only through the temporal
//! convolutions.

use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig};
use burn::prelude::*;

use super::attention::{BasicTransformerBlock, SecondAttention};
use super::config::TRANSFORMER_NORM_EPS;
use super::layout::frames_to_volume;

/// `GroupNorm (over the whole volume) → Linear → BasicTransformerBlock(self, self, GEGLU) →
/// Linear`, plus the input.
#[derive(Module, Debug)]
pub struct TransformerTemporal {
    pub(crate) norm: GroupNorm,
    pub(crate) proj_in: Linear,
    /// diffusers' `transformer_blocks.0`: the UNet3D builds exactly one layer.
    pub(crate) transformer_block: BasicTransformerBlock,
    pub(crate) proj_out: Linear,
}

impl TransformerTemporal {
    /// `channels` in and out, `heads · head_dim` inside (wider than `channels` in
    /// `transformer_in`, equal to it in the blocks).
    pub fn new(
        channels: usize,
        heads: usize,
        head_dim: usize,
        groups: usize,
        device: &Device,
    ) -> Self {
        let inner = heads * head_dim;
        Self {
            norm: GroupNormConfig::new(groups, channels)
                .with_epsilon(TRANSFORMER_NORM_EPS)
                .init(device),
            proj_in: LinearConfig::new(channels, inner).init(device),
            transformer_block: BasicTransformerBlock::new(
                heads,
                head_dim,
                SecondAttention::SelfAttention,
                device,
            ),
            proj_out: LinearConfig::new(inner, channels).init(device),
        }
    }

    /// `x` (B·F, C, H, W) with `frames` = F → same shape.
    pub fn forward(&self, x: Tensor<4>, frames: usize) -> Tensor<4> {
        let [bf, c, h, w] = x.dims();
        let b = bf / frames;
        // (B, C, F, H, W) → (B, H, W, F, C) → one sequence of F tokens per pixel.
        let tokens = self
            .norm
            .forward(frames_to_volume(x.clone(), frames))
            .permute([0, 3, 4, 2, 1])
            .reshape([b * h * w, frames, c]);
        let tokens = self.proj_in.forward(tokens);
        let tokens = self.transformer_block.forward(tokens, None, frames);
        let out = self
            .proj_out
            .forward(tokens)
            .reshape([b, h, w, frames, c])
            .permute([0, 3, 4, 1, 2])
            .reshape([bf, c, h, w]);
        out + x
    }
}
