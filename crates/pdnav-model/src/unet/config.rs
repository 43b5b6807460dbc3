//! The UNet's hyper-parameters, named as diffusers' `UNet3DConditionModel` names them.

use burn::prelude::*;

use crate::Error;

/// Heads of the input temporal transformer (`transformer_in`), fixed in diffusers whatever the
/// configuration; its head width is [`Unet3dConfig::attention_head_dim`].
pub const TRANSFORMER_IN_HEADS: usize = 8;
/// The time embedding is this many times wider than the first block (128 → 512 in the paper).
pub const TIME_EMBED_MULT: usize = 4;
/// Hidden width of the GEGLU feed-forward relative to the transformer width.
pub const FEED_FORWARD_MULT: usize = 4;
/// Dropout of the temporal convolutions (diffusers hard-codes 0.1; active only in training).
pub const TEMPORAL_CONV_DROPOUT: f64 = 0.1;
/// GroupNorm epsilon of the temporal convolutions (torch's `nn.GroupNorm` default, not `norm_eps`).
pub const TEMPORAL_CONV_NORM_EPS: f64 = 1e-5;
/// GroupNorm epsilon in front of the spatial and temporal transformers (diffusers hard-codes 1e-6).
pub const TRANSFORMER_NORM_EPS: f64 = 1e-6;
/// LayerNorm epsilon inside the transformer blocks.
pub const LAYER_NORM_EPS: f64 = 1e-5;

/// Configuration of the conditional 3D UNet.
///
/// The defaults are the paper's configuration ([`Unet3dConfig::paper`], 34,634,252 parameters).
/// Every down block is a `CrossAttnDownBlock3D` and every up block a `CrossAttnUpBlock3D`, as in
/// the authors' model; the smaller configurations keep that structure and only shrink widths.
///
/// `attention_head_dim` follows diffusers' UNet3D quirk: the value is passed on as
/// `num_attention_heads`, and each block then builds `channels / attention_head_dim` heads of
/// width `attention_head_dim`. The net effect is that it really is the head width (paper: 64, so
/// 2 heads at 128 channels and 4 at 256); `transformer_in` has [`TRANSFORMER_IN_HEADS`] heads of it.
#[derive(Config, Debug)]
pub struct Unet3dConfig {
    /// Input channels: noisy target and IMU spectrum, real and imaginary parts (2·6 + 2·6).
    #[config(default = 24)]
    pub in_channels: usize,
    /// Output channels: the x0 prediction of the 6-channel complex target spectrum.
    #[config(default = 12)]
    pub out_channels: usize,
    /// Channels of each resolution level; a stride-2 downsample sits between consecutive levels.
    #[config(default = "vec![128, 256]")]
    pub block_out_channels: Vec<usize>,
    /// ResNet + attention layers per down block (up blocks get one more, for the extra skip).
    #[config(default = 1)]
    pub layers_per_block: usize,
    /// GroupNorm groups everywhere (ResNets, temporal convs, transformers, output head).
    #[config(default = 32)]
    pub norm_num_groups: usize,
    /// GroupNorm epsilon of the ResNets and of the output head.
    #[config(default = 1e-5)]
    pub norm_eps: f64,
    /// Width of the conditioning tokens (VAE latent + CLIP text states: 512).
    #[config(default = 512)]
    pub cross_attention_dim: usize,
    /// Width of one attention head (see the type-level note on diffusers' naming).
    #[config(default = 64)]
    pub attention_head_dim: usize,
}

impl Unet3dConfig {
    /// The authors' configuration: channels [128, 256], 32 groups, head width 64, context 512.
    pub fn paper() -> Self {
        Self::new()
    }

    /// The CPU / repository-model size (3,275,660 parameters): channels [32, 64], 8 groups, head
    /// width 32 and a 256-wide context, so that PD's `small` (UNet + VAE encoder + text encoder)
    /// stays under 20 MB of f32 weights.
    pub fn small() -> Self {
        Self::new()
            .with_block_out_channels(vec![32, 64])
            .with_norm_num_groups(8)
            .with_attention_head_dim(32)
            .with_cross_attention_dim(256)
    }

    /// A test-size model (545,868 parameters): channels [16, 32], 8 groups, head width 8 (2 and 4
    /// heads, as in the paper) and a 32-wide context.
    pub fn tiny() -> Self {
        Self::new()
            .with_block_out_channels(vec![16, 32])
            .with_norm_num_groups(8)
            .with_attention_head_dim(8)
            .with_cross_attention_dim(32)
    }

    /// Width of the timestep embedding that every ResNet receives (4 × the first block).
    pub fn time_embed_dim(&self) -> usize {
        TIME_EMBED_MULT * self.first_channels()
    }

    /// Channels of the first level (the stem, `transformer_in` and the output head).
    pub fn first_channels(&self) -> usize {
        self.block_out_channels.first().copied().unwrap_or(0)
    }

    /// Checks that every layer this configuration implies can be built.
    pub fn validate(&self) -> crate::Result<()> {
        let fail = |msg: String| Err(Error::invalid_config(format!("Unet3dConfig: {msg}")));
        if self.block_out_channels.is_empty() {
            return fail("block_out_channels is empty".into());
        }
        for (name, value) in [
            ("in_channels", self.in_channels),
            ("out_channels", self.out_channels),
            ("layers_per_block", self.layers_per_block),
            ("norm_num_groups", self.norm_num_groups),
            ("cross_attention_dim", self.cross_attention_dim),
            ("attention_head_dim", self.attention_head_dim),
        ] {
            if value == 0 {
                return fail(format!("{name} must be positive"));
            }
        }
        if !(self.norm_eps > 0.0 && self.norm_eps.is_finite()) {
            return fail(format!("norm_eps must be positive, got {}", self.norm_eps));
        }
        for &c in &self.block_out_channels {
            if c == 0 || !c.is_multiple_of(self.norm_num_groups) {
                return fail(format!(
                    "block channels {c} must be a positive multiple of norm_num_groups {}",
                    self.norm_num_groups
                ));
            }
            if !c.is_multiple_of(self.attention_head_dim) {
                return fail(format!(
                    "block channels {c} must be a multiple of attention_head_dim {}",
                    self.attention_head_dim
                ));
            }
        }
        if !self.first_channels().is_multiple_of(2) {
            return fail(format!(
                "the sinusoidal timestep embedding needs an even width, got {}",
                self.first_channels()
            ));
        }
        Ok(())
    }
}
