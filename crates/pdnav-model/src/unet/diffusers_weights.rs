//! Loading a diffusers `UNet3DConditionModel` state dict (safetensors, diffusers' key names such
//! as `down_blocks.0.resnets.0.conv1.weight`) into [`Unet3d`].
//!
//! Layouts: torch Conv2d/Conv3d weights `(out, in, k…)` are burn's layout; torch Linear weights
//! `(out, in)` are transposed into burn's `(in, out)`; GroupNorm/LayerNorm `weight`/`bias` are
//! burn's `gamma`/`beta`. Every tensor the model needs must be present with exactly the expected
//! shape, and every tensor in the file must be used, so a checkpoint of another configuration
//! fails with the tensor's name and both shapes instead of loading silently wrong.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use burn::module::Param;
use burn::nn::conv::{Conv2d, Conv3d};
use burn::nn::{GroupNorm, LayerNorm, Linear};
use burn::prelude::*;
use burn::tensor::{bf16, f16};
use pdnav_core::{Error, Result};
use safetensors::{Dtype, SafeTensors};

use super::attention::{Attention, BasicTransformerBlock, GegluFeedForward};
use super::blocks::{
    CrossAttnDownBlock3d, CrossAttnLayer3d, CrossAttnUpBlock3d, MidBlock3dCrossAttn,
};
use super::config::Unet3dConfig;
use super::model::Unet3d;
use super::resnet::ResnetBlock2d;
use super::temporal_conv::{TemporalConvLayer, TemporalConvStage};
use super::transformer_2d::Transformer2d;
use super::transformer_temporal::TransformerTemporal;

impl Unet3d {
    /// Builds a network of `config` with the weights of the diffusers checkpoint at `path`.
    pub fn load_diffusers(config: &Unet3dConfig, path: &Path, device: &Device) -> Result<Self> {
        config.validate()?;
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let tensors = SafeTensors::deserialize(&bytes).map_err(|e| Error::File {
            path: path.to_path_buf(),
            msg: format!("not a safetensors file: {e}"),
        })?;
        let mut weights = StateDict {
            path: path.to_path_buf(),
            tensors,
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

struct StateDict<'a> {
    path: PathBuf,
    tensors: SafeTensors<'a>,
    used: BTreeSet<String>,
    device: Device,
}

impl StateDict<'_> {
    fn error(&self, msg: String) -> Error {
        Error::File {
            path: self.path.clone(),
            msg,
        }
    }

    /// The tensor `name`, which must have exactly the torch shape `shape`.
    fn tensor<const D: usize>(&mut self, name: &str, shape: [usize; D]) -> Result<Tensor<D>> {
        let view = self.tensors.tensor(name).map_err(|_| {
            self.error(format!(
                "tensor `{name}` is missing (the model expects shape {shape:?})"
            ))
        })?;
        if view.shape() != shape {
            return Err(self.error(format!(
                "tensor `{name}` has shape {:?} in the file, the model expects {shape:?}",
                view.shape()
            )));
        }
        let bytes = view.data();
        let values: Vec<f32> = match view.dtype() {
            Dtype::F32 => bytes
                .chunks_exact(4)
                .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
                .collect(),
            Dtype::F16 => bytes
                .chunks_exact(2)
                .map(|b| f16::from_le_bytes([b[0], b[1]]).to_f32())
                .collect(),
            Dtype::BF16 => bytes
                .chunks_exact(2)
                .map(|b| bf16::from_le_bytes([b[0], b[1]]).to_f32())
                .collect(),
            other => {
                return Err(self.error(format!(
                    "tensor `{name}` has dtype {other:?}; only F32, F16 and BF16 are supported"
                )))
            }
        };
        self.used.insert(name.to_string());
        Ok(Tensor::from_data(
            TensorData::new(values, shape),
            &self.device,
        ))
    }

    fn check_all_used(&self) -> Result<()> {
        let unused: Vec<&str> = self
            .tensors
            .names()
            .into_iter()
            .filter(|name| !self.used.contains(*name))
            .collect();
        match unused.as_slice() {
            [] => Ok(()),
            names => Err(self.error(format!(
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

    fn conv2d(&mut self, prefix: &str, layer: &mut Conv2d) -> Result<()> {
        layer.weight = Param::from_tensor(
            self.tensor(&key(prefix, "weight"), layer.weight.lazy_shape().dims())?,
        );
        self.bias(prefix, &mut layer.bias)
    }

    fn conv3d(&mut self, prefix: &str, layer: &mut Conv3d) -> Result<()> {
        layer.weight = Param::from_tensor(
            self.tensor(&key(prefix, "weight"), layer.weight.lazy_shape().dims())?,
        );
        self.bias(prefix, &mut layer.bias)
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

    fn transformer_2d(&mut self, prefix: &str, t: &mut Transformer2d) -> Result<()> {
        self.group_norm(&key(prefix, "norm"), &mut t.norm)?;
        self.linear(&key(prefix, "proj_in"), &mut t.proj_in)?;
        self.transformer_block(
            &key(prefix, "transformer_blocks.0"),
            &mut t.transformer_block,
        )?;
        self.linear(&key(prefix, "proj_out"), &mut t.proj_out)
    }

    fn transformer_temporal(&mut self, prefix: &str, t: &mut TransformerTemporal) -> Result<()> {
        self.group_norm(&key(prefix, "norm"), &mut t.norm)?;
        self.linear(&key(prefix, "proj_in"), &mut t.proj_in)?;
        self.transformer_block(
            &key(prefix, "transformer_blocks.0"),
            &mut t.transformer_block,
        )?;
        self.linear(&key(prefix, "proj_out"), &mut t.proj_out)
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
        self.conv3d(&key(prefix, conv_index), &mut stage.conv)
    }

    fn temporal_conv(&mut self, prefix: &str, t: &mut TemporalConvLayer) -> Result<()> {
        self.temporal_stage(&key(prefix, "conv1"), &mut t.conv1)?;
        self.temporal_stage(&key(prefix, "conv2"), &mut t.conv2)?;
        self.temporal_stage(&key(prefix, "conv3"), &mut t.conv3)?;
        self.temporal_stage(&key(prefix, "conv4"), &mut t.conv4)
    }

    /// Layer `j` of a block: entry `j` of its `resnets`, `temp_convs`, `attentions`,
    /// `temp_attentions` lists.
    fn layer(&mut self, prefix: &str, j: usize, layer: &mut CrossAttnLayer3d) -> Result<()> {
        self.resnet(&format!("{prefix}.resnets.{j}"), &mut layer.resnet)?;
        self.temporal_conv(&format!("{prefix}.temp_convs.{j}"), &mut layer.temp_conv)?;
        self.transformer_2d(&format!("{prefix}.attentions.{j}"), &mut layer.attention)?;
        self.transformer_temporal(
            &format!("{prefix}.temp_attentions.{j}"),
            &mut layer.temp_attention,
        )
    }

    fn down_block(&mut self, prefix: &str, block: &mut CrossAttnDownBlock3d) -> Result<()> {
        for (j, layer) in block.layers.iter_mut().enumerate() {
            self.layer(prefix, j, layer)?;
        }
        if let Some(down) = &mut block.downsampler {
            self.conv2d(&key(prefix, "downsamplers.0.conv"), &mut down.conv)?;
        }
        Ok(())
    }

    fn mid_block(&mut self, prefix: &str, block: &mut MidBlock3dCrossAttn) -> Result<()> {
        self.resnet(&key(prefix, "resnets.0"), &mut block.resnet_in)?;
        self.temporal_conv(&key(prefix, "temp_convs.0"), &mut block.temp_conv_in)?;
        self.transformer_2d(&key(prefix, "attentions.0"), &mut block.attention)?;
        self.transformer_temporal(&key(prefix, "temp_attentions.0"), &mut block.temp_attention)?;
        self.resnet(&key(prefix, "resnets.1"), &mut block.resnet_out)?;
        self.temporal_conv(&key(prefix, "temp_convs.1"), &mut block.temp_conv_out)
    }

    fn up_block(&mut self, prefix: &str, block: &mut CrossAttnUpBlock3d) -> Result<()> {
        for (j, layer) in block.layers.iter_mut().enumerate() {
            self.layer(prefix, j, layer)?;
        }
        if let Some(up) = &mut block.upsampler {
            self.conv2d(&key(prefix, "upsamplers.0.conv"), &mut up.conv)?;
        }
        Ok(())
    }

    fn unet(&mut self, m: &mut Unet3d) -> Result<()> {
        self.linear("time_embedding.linear_1", &mut m.time_embedding.linear_1)?;
        self.linear("time_embedding.linear_2", &mut m.time_embedding.linear_2)?;
        self.conv2d("conv_in", &mut m.conv_in)?;
        self.transformer_temporal("transformer_in", &mut m.transformer_in)?;
        for (i, block) in m.down_blocks.iter_mut().enumerate() {
            self.down_block(&format!("down_blocks.{i}"), block)?;
        }
        self.mid_block("mid_block", &mut m.mid_block)?;
        for (i, block) in m.up_blocks.iter_mut().enumerate() {
            self.up_block(&format!("up_blocks.{i}"), block)?;
        }
        self.group_norm("conv_norm_out", &mut m.conv_norm_out)?;
        self.conv2d("conv_out", &mut m.conv_out)
    }
}
