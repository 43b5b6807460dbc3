//! The conditional 3D UNet (diffusers `UNet3DConditionModel`): per-frame 2D convolutions and
//! spatial attention, temporal convolutions and attention across the frames, timestep
//! conditioning in every ResNet and cross-attention to the conditioning tokens.

use burn::nn::conv::Conv2d;
use burn::nn::{GroupNorm, GroupNormConfig};
use burn::prelude::*;
use burn::tensor::activation::silu;

use super::blocks::{Conditioning, CrossAttnDownBlock3d, CrossAttnUpBlock3d, MidBlock3dCrossAttn};
use super::config::{Unet3dConfig, TRANSFORMER_IN_HEADS};
use super::embeddings::{timestep_embedding, TimestepEmbedding};
use super::layout::{frames_to_volume, repeat_per_frame, volume_to_frames};
use super::resnet::conv3x3;
use super::transformer_temporal::TransformerTemporal;
use crate::{Error, Result};

/// The network. Build it with [`Unet3dConfig::init`] or read a diffusers checkpoint with
/// [`Unet3d::load_diffusers`].
#[derive(Module, Debug)]
pub struct Unet3d {
    pub(crate) time_embedding: TimestepEmbedding,
    pub(crate) conv_in: Conv2d,
    pub(crate) transformer_in: TransformerTemporal,
    pub(crate) down_blocks: Vec<CrossAttnDownBlock3d>,
    pub(crate) mid_block: MidBlock3dCrossAttn,
    pub(crate) up_blocks: Vec<CrossAttnUpBlock3d>,
    pub(crate) conv_norm_out: GroupNorm,
    pub(crate) conv_out: Conv2d,
    pub(crate) in_channels: usize,
    pub(crate) cross_attention_dim: usize,
    /// Width of the sinusoidal timestep projection (the first block's channels).
    pub(crate) time_proj_dim: usize,
}

impl Unet3dConfig {
    /// Builds the network with freshly initialised weights (diffusers' initialisation: torch
    /// default uniform fan-in bounds, zeros on the last temporal convolution).
    pub fn init(&self, device: &Device) -> crate::Result<Unet3d> {
        self.validate()?;
        Ok(Unet3d::new(self, device))
    }
}

impl Unet3d {
    /// Assumes a validated `config` (see [`Unet3dConfig::init`]).
    pub(crate) fn new(config: &Unet3dConfig, device: &Device) -> Self {
        let channels = &config.block_out_channels;
        let first = config.first_channels();
        let last = channels.len() - 1;
        let groups = config.norm_num_groups;

        let down_blocks = channels
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                let c_in = if i == 0 { first } else { channels[i - 1] };
                CrossAttnDownBlock3d::new(c_in, c, i != last, config, device)
            })
            .collect();
        let up_blocks = (0..channels.len())
            .map(|i| {
                let level = last - i;
                let c_prev = channels[(level + 1).min(last)];
                let c_skip_last = channels[level.saturating_sub(1)];
                CrossAttnUpBlock3d::new(
                    c_prev,
                    channels[level],
                    c_skip_last,
                    i != last,
                    config,
                    device,
                )
            })
            .collect();

        Self {
            time_embedding: TimestepEmbedding::new(first, config.time_embed_dim(), device),
            conv_in: conv3x3(config.in_channels, first, device),
            transformer_in: TransformerTemporal::new(
                first,
                TRANSFORMER_IN_HEADS,
                config.attention_head_dim,
                groups,
                device,
            ),
            down_blocks,
            mid_block: MidBlock3dCrossAttn::new(channels[last], config, device),
            up_blocks,
            conv_norm_out: GroupNormConfig::new(groups, first)
                .with_epsilon(config.norm_eps)
                .init(device),
            conv_out: conv3x3(first, config.out_channels, device),
            in_channels: config.in_channels,
            cross_attention_dim: config.cross_attention_dim,
            time_proj_dim: first,
        }
    }

    /// Parameters per top-level component, under diffusers' names (`time_embedding`, `conv_in`,
    /// `transformer_in`, `down_blocks.i`, `mid_block`, `up_blocks.i`, `conv_norm_out`,
    /// `conv_out`), in forward order; they sum to `num_params()`.
    pub fn parameter_breakdown(&self) -> Vec<(String, usize)> {
        let mut parts = vec![
            (
                "time_embedding".to_string(),
                self.time_embedding.num_params(),
            ),
            ("conv_in".to_string(), self.conv_in.num_params()),
            (
                "transformer_in".to_string(),
                self.transformer_in.num_params(),
            ),
        ];
        for (i, block) in self.down_blocks.iter().enumerate() {
            parts.push((format!("down_blocks.{i}"), block.num_params()));
        }
        parts.push(("mid_block".to_string(), self.mid_block.num_params()));
        for (i, block) in self.up_blocks.iter().enumerate() {
            parts.push((format!("up_blocks.{i}"), block.num_params()));
        }
        parts.push(("conv_norm_out".to_string(), self.conv_norm_out.num_params()));
        parts.push(("conv_out".to_string(), self.conv_out.num_params()));
        parts
    }

    /// Checks the shapes [`forward`](Self::forward) needs: `sample` (B, C_in, F, H, W) with B, F,
    /// H, W ≥ 1; `timesteps` of length B or 1; `context` (B, S ≥ 1, D).
    pub fn check_inputs(
        &self,
        sample: &Tensor<5>,
        timesteps: &Tensor<1>,
        context: &Tensor<3>,
    ) -> Result<()> {
        let [b, c, f, h, w] = sample.dims();
        let [nt] = timesteps.dims();
        let [bc, s, d] = context.dims();
        let fail = |msg: String| Err(Error::invalid_input(format!("Unet3d: {msg}")));
        if b == 0 || f == 0 || h == 0 || w == 0 {
            return fail(format!("sample has an empty axis: {:?}", sample.dims()));
        }
        if c != self.in_channels {
            return fail(format!(
                "sample has {c} channels, the model takes {}",
                self.in_channels
            ));
        }
        if nt != b && nt != 1 {
            return fail(format!("{nt} timesteps for a batch of {b} (give B or 1)"));
        }
        if bc != b || s == 0 || d != self.cross_attention_dim {
            return fail(format!(
                "context has shape {:?}, expected ({b}, S >= 1, {})",
                context.dims(),
                self.cross_attention_dim
            ));
        }
        Ok(())
    }

    /// [`forward`](Self::forward) after [`check_inputs`](Self::check_inputs).
    pub fn try_forward(
        &self,
        sample: Tensor<5>,
        timesteps: Tensor<1>,
        context: Tensor<3>,
    ) -> Result<Tensor<5>> {
        self.check_inputs(&sample, &timesteps, &context)?;
        Ok(self.run(sample, timesteps, context))
    }

    /// `sample` (B, C_in, F, H, W), `timesteps` (B) or (1) for all, `context` (B, S, D) →
    /// (B, C_out, F, H, W).
    ///
    /// # Panics
    /// With the message of [`check_inputs`](Self::check_inputs) if the shapes do not fit; use
    /// [`try_forward`](Self::try_forward) on shapes that are not known to be right.
    pub fn forward(
        &self,
        sample: Tensor<5>,
        timesteps: Tensor<1>,
        context: Tensor<3>,
    ) -> Tensor<5> {
        if let Err(e) = self.check_inputs(&sample, &timesteps, &context) {
            panic!("{e}");
        }
        self.run(sample, timesteps, context)
    }

    fn run(&self, sample: Tensor<5>, timesteps: Tensor<1>, context: Tensor<3>) -> Tensor<5> {
        let [b, _, frames, _, _] = sample.dims();
        let timesteps = timesteps.expand([b]);
        let temb = self
            .time_embedding
            .forward(timestep_embedding(timesteps, self.time_proj_dim));
        let cond = Conditioning {
            temb: repeat_per_frame::<2, 3>(temb, frames),
            context,
            frames,
        };

        let x = self.conv_in.forward(volume_to_frames(sample));
        let x = self.transformer_in.forward(x, frames);
        let mut skips = vec![x.clone()];
        let mut x = x;
        for block in &self.down_blocks {
            x = block.forward(x, &cond, &mut skips);
        }
        x = self.mid_block.forward(x, &cond);
        for block in &self.up_blocks {
            x = block.forward(x, &cond, &mut skips);
        }
        let x = self.conv_out.forward(silu(self.conv_norm_out.forward(x)));
        frames_to_volume(x, frames)
    }
}
