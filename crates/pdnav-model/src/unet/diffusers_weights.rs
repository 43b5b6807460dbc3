//! Loading a diffusers `UNet3DConditionModel` state dict (safetensors, diffusers' key names such
//! as `down_blocks.0.resnets.0.conv1.weight`) into [`Unet3d`].
//!
//! Layouts: torch Conv2d/Conv3d weights `(out, in, k…)` are burn's layout; torch Linear weights
//! `(out, in)` are transposed into burn's `(in, out)`; GroupNorm/LayerNorm `weight`/`bias` are
//! burn's `gamma`/`beta`. Every tensor the model needs must be present with exactly the expected
//! shape, and every tensor in the file must be used, so a checkpoint of another configuration
//! fails with the tensor's name and both shapes instead of loading silently wrong.

use std::collections::BTreeSet;
use std::path::Path;

use burn::module::Param;
use burn::nn::conv::Conv2d;
use burn::nn::{GroupNorm, LayerNorm, Linear};
use burn::prelude::*;

use super::attention::{Attention, BasicTransformerBlock, GegluFeedForward};
use super::blocks::{CrossAttnLayer3d, MidBlock3dCrossAttn};
use super::config::Unet3dConfig;
use super::model::Unet3d;
use super::resnet::ResnetBlock2d;
use super::temporal_conv::{TemporalConvLayer, TemporalConvStage};
use super::transformer_2d::Transformer2d;
use super::transformer_temporal::TransformerTemporal;
use crate::safetensors_file::{SafetensorsBytes, SafetensorsFile};
use crate::Result;

impl Unet3d {
    /// Builds a network of `config` with the weights of the diffusers checkpoint at `path`.
    pub fn load_diffusers(config: &Unet3dConfig, path: &Path, device: &Device) -> Result<Self> {
        config.validate()?;
        let bytes = SafetensorsBytes::read(path)?;
        let mut weights = StateDict {
            file: bytes.parse()?,
            used: BTreeSet::new(),
            device: device.clone(),
        };
        let mut model = Unet3d::new(config, device);
        weights.unet(&mut model)?;
        weights.check_all_used()?;
        Ok(model)
    }
}

/// `prefix.name`.
fn key(prefix: &str, name: impl std::fmt::Display) -> String {
    format!("{prefix}.{name}")
}

/// The checkpoint's tensors and which of them the model has taken so far.
struct StateDict<'a> {
    file: SafetensorsFile<'a>,
    used: BTreeSet<String>,
    device: Device,
}

impl StateDict<'_> {
    /// The tensor `name`, which must have exactly the torch shape `shape`.
    fn tensor<const D: usize>(&mut self, name: &str, shape: [usize; D]) -> Result<Tensor<D>> {
        let tensor = self.file.tensor(name, shape, &self.device)?;
        self.used.insert(name.to_string());
        Ok(tensor)
    }

    fn check_all_used(&self) -> Result<()> {
        let unused: Vec<&str> = self
            .file
            .names()
            .into_iter()
            .filter(|name| !self.used.contains(*name))
            .collect();
        match unused.as_slice() {
            [] => Ok(()),
            names => Err(self.file.error(format!(
                "{} tensor(s) that the model does not have (another configuration?), e.g. `{}`",
                names.len(),
                names.iter().min().copied().unwrap_or_default()
            ))),
        }
    }

    fn bias(&mut self, prefix: &str, bias: &mut Option<Param<Tensor<1>>>) -> Result<()> {
        if let Some(b) = bias {
            *b = Param::from_tensor(self.tensor(&key(prefix, "bias"), b.lazy_shape().dims())?);
        }
        Ok(())
    }

    fn linear(&mut self, prefix: &str, layer: &mut Linear) -> Result<()> {
        let [d_in, d_out] = layer.weight.lazy_shape().dims();
        let weight = self.tensor(&key(prefix, "weight"), [d_out, d_in])?;
        layer.weight = Param::from_tensor(weight.transpose());
        self.bias(prefix, &mut layer.bias)
    }

    /// A convolution of any rank: torch's `(out, in, k…)` weight is burn's layout.
    fn conv<const D: usize>(
        &mut self,
        prefix: &str,
        weight: &mut Param<Tensor<D>>,
        bias: &mut Option<Param<Tensor<1>>>,
    ) -> Result<()> {
        *weight =
            Param::from_tensor(self.tensor(&key(prefix, "weight"), weight.lazy_shape().dims())?);
        self.bias(prefix, bias)
    }

    fn conv2d(&mut self, prefix: &str, layer: &mut Conv2d) -> Result<()> {
        self.conv(prefix, &mut layer.weight, &mut layer.bias)
    }

    fn group_norm(&mut self, prefix: &str, norm: &mut GroupNorm) -> Result<()> {
        let shape = [norm.num_channels];
        norm.gamma = Some(Param::from_tensor(
            self.tensor(&key(prefix, "weight"), shape)?,
        ));
        norm.beta = Some(Param::from_tensor(
            self.tensor(&key(prefix, "bias"), shape)?,
        ));
        Ok(())
    }

    fn layer_norm(&mut self, prefix: &str, norm: &mut LayerNorm) -> Result<()> {
        let shape = norm.gamma.lazy_shape().dims();
        norm.gamma = Param::from_tensor(self.tensor(&key(prefix, "weight"), shape)?);
        self.bias(prefix, &mut norm.beta)
    }

    fn attention(&mut self, prefix: &str, attn: &mut Attention) -> Result<()> {
        self.linear(&key(prefix, "to_q"), &mut attn.to_q)?;
        self.linear(&key(prefix, "to_k"), &mut attn.to_k)?;
        self.linear(&key(prefix, "to_v"), &mut attn.to_v)?;
        self.linear(&key(prefix, "to_out.0"), &mut attn.to_out)
    }

    fn feed_forward(&mut self, prefix: &str, ff: &mut GegluFeedForward) -> Result<()> {
        self.linear(&key(prefix, "net.0.proj"), &mut ff.proj)?;
        self.linear(&key(prefix, "net.2"), &mut ff.out)
    }

    fn transformer_block(&mut self, prefix: &str, block: &mut BasicTransformerBlock) -> Result<()> {
        self.layer_norm(&key(prefix, "norm1"), &mut block.norm1)?;
        self.attention(&key(prefix, "attn1"), &mut block.attn1)?;
        self.layer_norm(&key(prefix, "norm2"), &mut block.norm2)?;
        self.attention(&key(prefix, "attn2"), &mut block.attn2)?;
        self.layer_norm(&key(prefix, "norm3"), &mut block.norm3)?;
        self.feed_forward(&key(prefix, "ff"), &mut block.ff)
    }

    /// The parts that diffusers' `Transformer2DModel` and `TransformerTemporalModel` share, under
    /// the same key names.
    fn transformer(
        &mut self,
        prefix: &str,
        norm: &mut GroupNorm,
        proj_in: &mut Linear,
        block: &mut BasicTransformerBlock,
        proj_out: &mut Linear,
    ) -> Result<()> {
        self.group_norm(&key(prefix, "norm"), norm)?;
        self.linear(&key(prefix, "proj_in"), proj_in)?;
        self.transformer_block(&key(prefix, "transformer_blocks.0"), block)?;
        self.linear(&key(prefix, "proj_out"), proj_out)
    }

    fn transformer_2d(&mut self, prefix: &str, t: &mut Transformer2d) -> Result<()> {
        let (norm, proj_in, proj_out) = (&mut t.norm, &mut t.proj_in, &mut t.proj_out);
        self.transformer(prefix, norm, proj_in, &mut t.transformer_block, proj_out)
    }

    fn transformer_temporal(&mut self, prefix: &str, t: &mut TransformerTemporal) -> Result<()> {
        let (norm, proj_in, proj_out) = (&mut t.norm, &mut t.proj_in, &mut t.proj_out);
        self.transformer(prefix, norm, proj_in, &mut t.transformer_block, proj_out)
    }

    fn resnet(&mut self, prefix: &str, r: &mut ResnetBlock2d) -> Result<()> {
        self.group_norm(&key(prefix, "norm1"), &mut r.norm1)?;
        self.conv2d(&key(prefix, "conv1"), &mut r.conv1)?;
        self.linear(&key(prefix, "time_emb_proj"), &mut r.time_emb_proj)?;
        self.group_norm(&key(prefix, "norm2"), &mut r.norm2)?;
        self.conv2d(&key(prefix, "conv2"), &mut r.conv2)?;
        if let Some(shortcut) = &mut r.conv_shortcut {
            self.conv2d(&key(prefix, "conv_shortcut"), shortcut)?;
        }
        Ok(())
    }

    /// A `Sequential(GroupNorm, SiLU, [Dropout,] Conv3d)`: the conv sits at index 2 or 3.
    fn temporal_stage(&mut self, prefix: &str, stage: &mut TemporalConvStage) -> Result<()> {
        self.group_norm(&key(prefix, 0), &mut stage.norm)?;
        let conv_index = if stage.dropout.is_some() { 3 } else { 2 };
        let conv = &mut stage.conv;
        self.conv(&key(prefix, conv_index), &mut conv.weight, &mut conv.bias)
    }

    fn temporal_conv(&mut self, prefix: &str, t: &mut TemporalConvLayer) -> Result<()> {
        self.temporal_stage(&key(prefix, "conv1"), &mut t.conv1)?;
        self.temporal_stage(&key(prefix, "conv2"), &mut t.conv2)?;
        self.temporal_stage(&key(prefix, "conv3"), &mut t.conv3)?;
        self.temporal_stage(&key(prefix, "conv4"), &mut t.conv4)
    }

    /// Layer `j` of a block: entry `j` of its `resnets`, `temp_convs`, `attentions`,
    /// `temp_attentions` lists (the middle block's first four parts are its layer 0).
    fn layer(
        &mut self,
        prefix: &str,
        j: usize,
        resnet: &mut ResnetBlock2d,
        temp_conv: &mut TemporalConvLayer,
        attention: &mut Transformer2d,
        temp_attention: &mut TransformerTemporal,
    ) -> Result<()> {
        self.resnet(&format!("{prefix}.resnets.{j}"), resnet)?;
        self.temporal_conv(&format!("{prefix}.temp_convs.{j}"), temp_conv)?;
        self.transformer_2d(&format!("{prefix}.attentions.{j}"), attention)?;
        self.transformer_temporal(&format!("{prefix}.temp_attentions.{j}"), temp_attention)
    }

    /// A down or up block: its layers, then the resampling conv `{resampler}.0.conv`
    /// (`downsamplers` or `upsamplers`) where the block has one.
    fn block(
        &mut self,
        prefix: &str,
        layers: &mut [CrossAttnLayer3d],
        resampler: Option<(&str, &mut Conv2d)>,
    ) -> Result<()> {
        for (j, layer) in layers.iter_mut().enumerate() {
            let CrossAttnLayer3d {
                resnet,
                temp_conv,
                attention,
                temp_attention,
            } = layer;
            self.layer(prefix, j, resnet, temp_conv, attention, temp_attention)?;
        }
        match resampler {
            Some((name, conv)) => self.conv2d(&format!("{prefix}.{name}.0.conv"), conv),
            None => Ok(()),
        }
    }

    fn mid_block(&mut self, prefix: &str, block: &mut MidBlock3dCrossAttn) -> Result<()> {
        let MidBlock3dCrossAttn {
            resnet_in,
            temp_conv_in,
            attention,
            temp_attention,
            resnet_out,
            temp_conv_out,
        } = block;
        self.layer(
            prefix,
            0,
            resnet_in,
            temp_conv_in,
            attention,
            temp_attention,
        )?;
        self.resnet(&key(prefix, "resnets.1"), resnet_out)?;
        self.temporal_conv(&key(prefix, "temp_convs.1"), temp_conv_out)
    }

    fn unet(&mut self, m: &mut Unet3d) -> Result<()> {
        self.linear("time_embedding.linear_1", &mut m.time_embedding.linear_1)?;
        self.linear("time_embedding.linear_2", &mut m.time_embedding.linear_2)?;
        self.conv2d("conv_in", &mut m.conv_in)?;
        self.transformer_temporal("transformer_in", &mut m.transformer_in)?;
        for (i, block) in m.down_blocks.iter_mut().enumerate() {
            let down = block
                .downsampler
                .as_mut()
                .map(|d| ("downsamplers", &mut d.conv));
            self.block(&format!("down_blocks.{i}"), &mut block.layers, down)?;
        }
        self.mid_block("mid_block", &mut m.mid_block)?;
        for (i, block) in m.up_blocks.iter_mut().enumerate() {
            let up = block
                .upsampler
                .as_mut()
                .map(|u| ("upsamplers", &mut u.conv));
            self.block(&format!("up_blocks.{i}"), &mut block.layers, up)?;
        }
        self.group_norm("conv_norm_out", &mut m.conv_norm_out)?;
        self.conv2d("conv_out", &mut m.conv_out)
    }
}
