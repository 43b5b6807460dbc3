//! The conditional 3D UNet (diffusers `UNet3DConditionModel` 0.36, the authors' configuration).
//!
//! Input `(B, 24, F = 8, 4, 4)`: the noisy target and the IMU spectrum, real and imaginary parts
//! as channels, STFT frames as video frames, the 16 frequency bins as a 4×4 image. Conditioning:
//! a timestep per sample and `(B, 78, 512)` tokens (the VAE latent, then 77 CLIP text states).
//! Output `(B, 12, F, 4, 4)`: the x0 prediction of the target spectrum.
//!
//! [`Unet3dConfig`] names the configurations ([`Unet3dConfig::paper`]: 34,634,252 parameters;
//! `small`, `tiny` for CPU work), [`Unet3d`] runs the network, [`Unet3d::load_diffusers`] reads a
//! diffusers checkpoint, and [`unet_flops`] counts the multiply-adds of one forward pass.

mod attention;
mod blocks;
mod config;
mod diffusers_weights;
mod embeddings;
mod flops;
mod layout;
mod model;
mod resnet;
mod temporal_conv;
mod transformer_2d;
mod transformer_temporal;

pub use attention::{Attention, BasicTransformerBlock, GegluFeedForward, SecondAttention};
pub use blocks::{
    CrossAttnDownBlock3d, CrossAttnLayer3d, CrossAttnUpBlock3d, Downsample2d, MidBlock3dCrossAttn,
    Upsample2d,
};
pub use config::{
    Unet3dConfig, FEED_FORWARD_MULT, LAYER_NORM_EPS, TEMPORAL_CONV_DROPOUT, TEMPORAL_CONV_NORM_EPS,
    TIME_EMBED_MULT, TRANSFORMER_IN_HEADS, TRANSFORMER_NORM_EPS,
};
pub use embeddings::{timestep_embedding, TimestepEmbedding};
pub use flops::{unet_flops, SampleGeometry, UnetFlops};
pub use model::Unet3d;
pub use resnet::ResnetBlock2d;
pub use temporal_conv::{TemporalConvLayer, TemporalConvStage};
pub use transformer_2d::Transformer2d;
pub use transformer_temporal::TransformerTemporal;
