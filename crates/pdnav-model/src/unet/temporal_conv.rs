//! The temporal convolution stack (diffusers `TemporalConvLayer`): four residual-free
//! `GroupNorm → SiLU → (Dropout) → Conv3d(3×1×1)` stages along the frame axis, added back to the
//! input once at the end.

use burn::nn::conv::{Conv3d, Conv3dConfig};
use burn::nn::{Dropout, DropoutConfig, GroupNorm, GroupNormConfig, Initializer, PaddingConfig3d};
use burn::prelude::*;
use burn::tensor::activation::silu;

use super::config::{TEMPORAL_CONV_DROPOUT, TEMPORAL_CONV_NORM_EPS};
use super::layout::{frames_to_volume, volume_to_frames};

/// Temporal kernel: 3 frames, one pixel.
const KERNEL: [usize; 3] = [3, 1, 1];

/// One `GroupNorm → SiLU → (Dropout) → Conv3d` stage. The GroupNorm sees the whole
/// `(B, C, F, H, W)` volume, so its statistics span all frames.
#[derive(Module, Debug)]
pub struct TemporalConvStage {
    pub(crate) norm: GroupNorm,
    pub(crate) dropout: Option<Dropout>,
    pub(crate) conv: Conv3d,
}

impl TemporalConvStage {
    fn new(channels: usize, groups: usize, dropout: bool, zero: bool, device: &Device) -> Self {
        let mut conv = Conv3dConfig::new([channels, channels], KERNEL)
            .with_padding(PaddingConfig3d::Explicit(1, 0, 0));
        if zero {
            conv = conv.with_initializer(Initializer::Zeros);
        }
        Self {
            norm: GroupNormConfig::new(groups, channels)
                .with_epsilon(TEMPORAL_CONV_NORM_EPS)
                .init(device),
            dropout: dropout.then(|| DropoutConfig::new(TEMPORAL_CONV_DROPOUT).init()),
            conv: conv.init(device),
        }
    }

    fn forward(&self, x: Tensor<5>) -> Tensor<5> {
        let h = silu(self.norm.forward(x));
        let h = match &self.dropout {
            Some(dropout) => dropout.forward(h),
            None => h,
        };
        self.conv.forward(h)
    }
}

/// Four temporal stages with one residual around them; the last convolution starts at zero, so
/// an untrained layer is the identity (diffusers' initialisation).
#[derive(Module, Debug)]
pub struct TemporalConvLayer {
    pub(crate) conv1: TemporalConvStage,
    pub(crate) conv2: TemporalConvStage,
    pub(crate) conv3: TemporalConvStage,
    pub(crate) conv4: TemporalConvStage,
}

impl TemporalConvLayer {
    pub fn new(channels: usize, groups: usize, device: &Device) -> Self {
        Self {
            conv1: TemporalConvStage::new(channels, groups, false, false, device),
            conv2: TemporalConvStage::new(channels, groups, true, false, device),
            conv3: TemporalConvStage::new(channels, groups, true, false, device),
            conv4: TemporalConvStage::new(channels, groups, true, true, device),
        }
    }

    /// `x` (B·F, C, H, W) with `frames` = F → same shape.
    pub fn forward(&self, x: Tensor<4>, frames: usize) -> Tensor<4> {
        let identity = frames_to_volume(x, frames);
        let h = self.conv1.forward(identity.clone());
        let h = self.conv2.forward(h);
        let h = self.conv3.forward(h);
        let h = self.conv4.forward(h);
        volume_to_frames(identity + h)
    }
}
