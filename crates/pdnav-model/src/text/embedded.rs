//! The embedded default text encoder: a small CLIP-layout transformer over the same BPE tokens with a
//! linear projection to the context width. It ships no weights (none can be downloaded here): it is
//! randomly initialised and trained together with the diffusion model.

use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use super::clip::{ClipTextConfig, ClipTextTransformer};
use crate::{Error, Result};

/// Width of the text context the UNet cross-attends to (CLIP ViT-B/32's width).
pub const CONTEXT_DIM: usize = 512;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EmbeddedTextConfig {
    /// The transformer over the BPE tokens (causal, padding-masked, as CLIP's).
    pub transformer: ClipTextConfig,
    /// Output width after the projection.
    pub context_dim: usize,
}

impl Default for EmbeddedTextConfig {
    /// Width 64, 2 layers, 4 heads, MLP 256, projected to 512: 3,300,416 parameters, 96 % of them
    /// in the token table (only the rows of tokens that occur in prompts are trained).
    fn default() -> Self {
        Self {
            transformer: ClipTextConfig {
                hidden_size: 64,
                intermediate_size: 256,
                num_hidden_layers: 2,
                num_attention_heads: 4,
                ..ClipTextConfig::vit_b_32()
            },
            context_dim: CONTEXT_DIM,
        }
    }
}

impl EmbeddedTextConfig {
    pub fn init(&self, device: &Device) -> Result<EmbeddedTextEncoder> {
        if self.context_dim == 0 {
            return Err(Error::invalid_config(
                "embedded text encoder: context_dim must be > 0",
            ));
        }
        Ok(EmbeddedTextEncoder {
            transformer: self.transformer.init(device)?,
            projection: LinearConfig::new(self.transformer.hidden_size, self.context_dim)
                .init(device),
        })
    }
}

#[derive(Module, Debug)]
pub struct EmbeddedTextEncoder {
    transformer: ClipTextTransformer,
    projection: Linear,
}

impl EmbeddedTextEncoder {
    pub fn context_dim(&self) -> usize {
        self.projection.weight.dims()[1]
    }

    /// Context (B, L, context_dim) for token ids and attention mask (B, L).
    pub fn forward(&self, ids: Tensor<2, Int>, attention_mask: Tensor<2, Int>) -> Tensor<3> {
        self.projection
            .forward(self.transformer.forward(ids, Some(attention_mask)))
    }
}
