//! The 2D ResNet block with additive timestep conditioning (diffusers `ResnetBlock2D`,
//! `time_embedding_norm = "default"`, output scale 1), applied to every frame separately.

use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, Linear, LinearConfig, PaddingConfig2d};
use burn::prelude::*;
use burn::tensor::activation::silu;

/// `GroupNorm → SiLU → Conv3×3 → (+ Linear(SiLU(temb))) → GroupNorm → SiLU → Conv3×3`, plus a
/// 1×1 shortcut convolution where the channel count changes.
#[derive(Module, Debug)]
pub struct ResnetBlock2d {
    pub(crate) norm1: GroupNorm,
    pub(crate) conv1: Conv2d,
    pub(crate) time_emb_proj: Linear,
    pub(crate) norm2: GroupNorm,
    pub(crate) conv2: Conv2d,
    pub(crate) conv_shortcut: Option<Conv2d>,
}

/// A 3×3 convolution with "same" padding and a bias.
pub(crate) fn conv3x3(c_in: usize, c_out: usize, device: &Device) -> Conv2d {
    Conv2dConfig::new([c_in, c_out], [3, 3])
        .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
        .init(device)
}

impl ResnetBlock2d {
    pub fn new(
        c_in: usize,
        c_out: usize,
        temb_dim: usize,
        groups: usize,
        eps: f64,
        device: &Device,
    ) -> Self {
        Self {
            norm1: GroupNormConfig::new(groups, c_in)
                .with_epsilon(eps)
                .init(device),
            conv1: conv3x3(c_in, c_out, device),
            time_emb_proj: LinearConfig::new(temb_dim, c_out).init(device),
            norm2: GroupNormConfig::new(groups, c_out)
                .with_epsilon(eps)
                .init(device),
            conv2: conv3x3(c_out, c_out, device),
            conv_shortcut: (c_in != c_out)
                .then(|| Conv2dConfig::new([c_in, c_out], [1, 1]).init(device)),
        }
    }

    /// `x` (B·F, C_in, H, W), `temb` (B·F, T) → (B·F, C_out, H, W).
    pub fn forward(&self, x: Tensor<4>, temb: Tensor<2>) -> Tensor<4> {
        let h = self.conv1.forward(silu(self.norm1.forward(x.clone())));
        let t = self.time_emb_proj.forward(silu(temb));
        let h = h + t.unsqueeze_dims::<4>(&[2, 3]);
        let h = self.conv2.forward(silu(self.norm2.forward(h)));
        let skip = match &self.conv_shortcut {
            Some(conv) => conv.forward(x),
            None => x,
        };
        skip + h
    }
}
