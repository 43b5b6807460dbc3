//! The UNet's levels: cross-attention down blocks, the middle block and cross-attention up blocks
//! (diffusers `CrossAttnDownBlock3D`, `UNetMidBlock3DCrossAttn`, `CrossAttnUpBlock3D`), and the
//! resampling between levels (`Downsample2D`, `Upsample2D`).

use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::PaddingConfig2d;
use burn::prelude::*;

use super::config::Unet3dConfig;
use super::resnet::{conv3x3, ResnetBlock2d};
use super::temporal_conv::TemporalConvLayer;
use super::transformer_2d::Transformer2d;
use super::transformer_temporal::TransformerTemporal;

/// What every layer of every block needs besides its own input.
pub(crate) struct Conditioning {
    /// Timestep embedding per frame, (B·F, T).
    pub temb: Tensor<2>,
    /// Conditioning tokens per sample, (B, S, D).
    pub context: Tensor<3>,
    pub frames: usize,
}

/// A block's ResNet from `c_in` to `c_out` channels, taking the timestep embedding.
fn resnet(c_in: usize, c_out: usize, config: &Unet3dConfig, device: &Device) -> ResnetBlock2d {
    ResnetBlock2d::new(
        c_in,
        c_out,
        config.time_embed_dim(),
        config.norm_num_groups,
        config.norm_eps,
        device,
    )
}

/// A block's spatial transformer at `channels`, heads of `attention_head_dim`, cross-attending to
/// the conditioning tokens.
fn spatial_transformer(channels: usize, config: &Unet3dConfig, device: &Device) -> Transformer2d {
    Transformer2d::new(
        channels,
        config.attention_head_dim,
        config.cross_attention_dim,
        config.norm_num_groups,
        device,
    )
}

/// A block's temporal transformer at `channels`, as many heads of `attention_head_dim` as fill
/// the width.
fn temporal_transformer(
    channels: usize,
    config: &Unet3dConfig,
    device: &Device,
) -> TransformerTemporal {
    let head_dim = config.attention_head_dim;
    TransformerTemporal::new(
        channels,
        channels / head_dim,
        head_dim,
        config.norm_num_groups,
        device,
    )
}

/// `ResNet → temporal conv → spatial transformer → temporal transformer`: one layer of a down or
/// up block (diffusers keeps the four in parallel lists `resnets`, `temp_convs`, `attentions`,
/// `temp_attentions`; entry j of each forms layer j).
#[derive(Module, Debug)]
pub struct CrossAttnLayer3d {
    pub(crate) resnet: ResnetBlock2d,
    pub(crate) temp_conv: TemporalConvLayer,
    pub(crate) attention: Transformer2d,
    pub(crate) temp_attention: TransformerTemporal,
}

impl CrossAttnLayer3d {
    fn new(c_in: usize, c_out: usize, config: &Unet3dConfig, device: &Device) -> Self {
        Self {
            resnet: resnet(c_in, c_out, config, device),
            temp_conv: TemporalConvLayer::new(c_out, config.norm_num_groups, device),
            attention: spatial_transformer(c_out, config, device),
            temp_attention: temporal_transformer(c_out, config, device),
        }
    }

    fn forward(&self, x: Tensor<4>, cond: &Conditioning) -> Tensor<4> {
        let x = self.resnet.forward(x, cond.temb.clone());
        let x = self.temp_conv.forward(x, cond.frames);
        let x = self.attention.forward(x, cond.context.clone(), cond.frames);
        self.temp_attention.forward(x, cond.frames)
    }
}

/// Stride-2 3×3 convolution (padding 1): H → ⌈H/2⌉.
#[derive(Module, Debug)]
pub struct Downsample2d {
    pub(crate) conv: Conv2d,
}

impl Downsample2d {
    fn new(channels: usize, device: &Device) -> Self {
        Self {
            conv: Conv2dConfig::new([channels, channels], [3, 3])
                .with_stride([2, 2])
                .with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1))
                .init(device),
        }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        self.conv.forward(x)
    }
}

/// Nearest-neighbour upsampling to the skip connection's size, then a 3×3 convolution.
#[derive(Module, Debug)]
pub struct Upsample2d {
    pub(crate) conv: Conv2d,
}

impl Upsample2d {
    fn new(channels: usize, device: &Device) -> Self {
        Self {
            conv: conv3x3(channels, channels, device),
        }
    }

    /// `x` (N, C, H, W) → (N, C, `size`). diffusers doubles H and W unless an odd size somewhere
    /// forces the skip's size; both are "resize to the next skip's size", which is what this does.
    fn forward(&self, x: Tensor<4>, size: [usize; 2]) -> Tensor<4> {
        self.conv.forward(nearest_resize(x, size))
    }
}

/// torch `interpolate(mode = "nearest")`: output index d reads input index ⌊d·in/out⌋.
fn nearest_resize(x: Tensor<4>, [h_out, w_out]: [usize; 2]) -> Tensor<4> {
    let [_, _, h_in, w_in] = x.dims();
    let device = x.device();
    let indices = |n_in: usize, n_out: usize| {
        let idx: Vec<i64> = (0..n_out).map(|d| (d * n_in / n_out) as i64).collect();
        Tensor::<1, Int>::from_data(TensorData::new(idx, [n_out]), &device)
    };
    let rows = indices(h_in, h_out);
    let cols = indices(w_in, w_out);
    x.select(2, rows).select(3, cols)
}

/// A down block: `layers_per_block` layers, then (except at the last level) a downsample.
/// Returns the output of every layer and of the downsample as skip connections.
#[derive(Module, Debug)]
pub struct CrossAttnDownBlock3d {
    pub(crate) layers: Vec<CrossAttnLayer3d>,
    pub(crate) downsampler: Option<Downsample2d>,
}

impl CrossAttnDownBlock3d {
    pub(crate) fn new(
        c_in: usize,
        c_out: usize,
        add_downsample: bool,
        config: &Unet3dConfig,
        device: &Device,
    ) -> Self {
        let layers = (0..config.layers_per_block)
            .map(|j| {
                CrossAttnLayer3d::new(if j == 0 { c_in } else { c_out }, c_out, config, device)
            })
            .collect();
        Self {
            layers,
            downsampler: add_downsample.then(|| Downsample2d::new(c_out, device)),
        }
    }

    pub(crate) fn forward(
        &self,
        mut x: Tensor<4>,
        cond: &Conditioning,
        skips: &mut Vec<Tensor<4>>,
    ) -> Tensor<4> {
        for layer in &self.layers {
            x = layer.forward(x, cond);
            skips.push(x.clone());
        }
        if let Some(down) = &self.downsampler {
            x = down.forward(x);
            skips.push(x.clone());
        }
        x
    }
}

/// The middle block: `ResNet → temporal conv → spatial transformer → temporal transformer →
/// ResNet → temporal conv`, all at the deepest width.
#[derive(Module, Debug)]
pub struct MidBlock3dCrossAttn {
    pub(crate) resnet_in: ResnetBlock2d,
    pub(crate) temp_conv_in: TemporalConvLayer,
    pub(crate) attention: Transformer2d,
    pub(crate) temp_attention: TransformerTemporal,
    pub(crate) resnet_out: ResnetBlock2d,
    pub(crate) temp_conv_out: TemporalConvLayer,
}

impl MidBlock3dCrossAttn {
    pub(crate) fn new(channels: usize, config: &Unet3dConfig, device: &Device) -> Self {
        let groups = config.norm_num_groups;
        Self {
            resnet_in: resnet(channels, channels, config, device),
            temp_conv_in: TemporalConvLayer::new(channels, groups, device),
            attention: spatial_transformer(channels, config, device),
            temp_attention: temporal_transformer(channels, config, device),
            resnet_out: resnet(channels, channels, config, device),
            temp_conv_out: TemporalConvLayer::new(channels, groups, device),
        }
    }

    pub(crate) fn forward(&self, x: Tensor<4>, cond: &Conditioning) -> Tensor<4> {
        let x = self.resnet_in.forward(x, cond.temb.clone());
        let x = self.temp_conv_in.forward(x, cond.frames);
        let x = self.attention.forward(x, cond.context.clone(), cond.frames);
        let x = self.temp_attention.forward(x, cond.frames);
        let x = self.resnet_out.forward(x, cond.temb.clone());
        self.temp_conv_out.forward(x, cond.frames)
    }
}

/// An up block: `layers_per_block + 1` layers, each fed the running features concatenated with
/// the most recent unused skip, then (except at the last level) an upsample.
#[derive(Module, Debug)]
pub struct CrossAttnUpBlock3d {
    pub(crate) layers: Vec<CrossAttnLayer3d>,
    pub(crate) upsampler: Option<Upsample2d>,
}

impl CrossAttnUpBlock3d {
    /// `c_prev`: width arriving from below; `c_skip_last`: width of the skip that the last layer
    /// takes (the level above's width, or the stem's at the top).
    pub(crate) fn new(
        c_prev: usize,
        c_out: usize,
        c_skip_last: usize,
        add_upsample: bool,
        config: &Unet3dConfig,
        device: &Device,
    ) -> Self {
        let n = config.layers_per_block + 1;
        let layers = (0..n)
            .map(|j| {
                let c_in = if j == 0 { c_prev } else { c_out };
                let c_skip = if j == n - 1 { c_skip_last } else { c_out };
                CrossAttnLayer3d::new(c_in + c_skip, c_out, config, device)
            })
            .collect();
        Self {
            layers,
            upsampler: add_upsample.then(|| Upsample2d::new(c_out, device)),
        }
    }

    pub(crate) fn forward(
        &self,
        mut x: Tensor<4>,
        cond: &Conditioning,
        skips: &mut Vec<Tensor<4>>,
    ) -> Tensor<4> {
        for layer in &self.layers {
            let skip = skips
                .pop()
                .expect("the down path leaves one skip per up layer");
            x = layer.forward(Tensor::cat(vec![x, skip], 1), cond);
        }
        if let Some(up) = &self.upsampler {
            let [_, _, h, w] = skips
                .last()
                .expect("an upsampling block has a higher level above it")
                .dims();
            x = up.forward(x, [h, w]);
        }
        x
    }
}
