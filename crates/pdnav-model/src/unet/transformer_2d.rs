//! The spatial transformer (diffusers `Transformer2DModel` with a linear projection): each frame's
//! H·W pixels are a token sequence that attends to itself and to the conditioning tokens.

use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig};
use burn::prelude::*;

use super::attention::{BasicTransformerBlock, SecondAttention};
use super::config::TRANSFORMER_NORM_EPS;

/// `GroupNorm → Linear → BasicTransformerBlock(self, cross, GEGLU) → Linear`, plus the input.
#[derive(Module, Debug)]
pub struct Transformer2d {
    pub(crate) norm: GroupNorm,
    pub(crate) proj_in: Linear,
    /// diffusers' `transformer_blocks.0`: the UNet3D builds exactly one layer.
    pub(crate) transformer_block: BasicTransformerBlock,
    pub(crate) proj_out: Linear,
}

impl Transformer2d {
    /// `channels = heads · head_dim` wide, cross-attending to `context_dim`-wide tokens.
    pub fn new(
        channels: usize,
        head_dim: usize,
        context_dim: usize,
        groups: usize,
        device: &Device,
    ) -> Self {
        let heads = channels / head_dim;
        Self {
            norm: GroupNormConfig::new(groups, channels)
                .with_epsilon(TRANSFORMER_NORM_EPS)
                .init(device),
            proj_in: LinearConfig::new(channels, channels).init(device),
            transformer_block: BasicTransformerBlock::new(
                heads,
                head_dim,
                SecondAttention::Cross { context_dim },
                device,
            ),
            proj_out: LinearConfig::new(channels, channels).init(device),
        }
    }

    /// `x` (B·F, C, H, W), `context` (B, S, D) → (B·F, C, H, W).
    pub fn forward(&self, x: Tensor<4>, context: Tensor<3>, frames: usize) -> Tensor<4> {
        let [bf, c, h, w] = x.dims();
        let tokens = self
            .norm
            .forward(x.clone())
            .permute([0, 2, 3, 1])
            .reshape([bf, h * w, c]);
        let tokens = self.proj_in.forward(tokens);
        let tokens = self
            .transformer_block
            .forward(tokens, Some(context), frames);
        let out = self
            .proj_out
            .forward(tokens)
            .reshape([bf, h, w, c])
            .permute([0, 3, 1, 2]);
        out + x
    }
}
