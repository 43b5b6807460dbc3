//! The text encoder behind one interface: frozen CLIP (weights from a file the user gives), the
//! embedded trainable default, or no text at all. Each gives the context (B, 77, context_dim).

use std::path::PathBuf;

use burn::prelude::*;
use serde::{Deserialize, Serialize};

use super::clip::{ClipTextConfig, ClipTextTransformer};
use super::embedded::{EmbeddedTextConfig, EmbeddedTextEncoder, CONTEXT_DIM};
use super::tokenizer::{TokenizedPrompts, CONTEXT_LENGTH};
use crate::{Error, Result};

/// Which text encoder to build.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum TextEncoderConfig {
    /// A CLIP text tower read from a Hugging Face safetensors file; frozen, as in the paper.
    Clip {
        weights: PathBuf,
        config: ClipTextConfig,
    },
    /// The embedded transformer, trained with the model.
    Embedded(EmbeddedTextConfig),
    /// No text: a zero context of the same shape (see [`NoText`]).
    None { context_dim: usize },
}

impl Default for TextEncoderConfig {
    /// The embedded encoder: it needs no download.
    fn default() -> Self {
        Self::Embedded(EmbeddedTextConfig::default())
    }
}

impl TextEncoderConfig {
    /// `openai/clip-vit-base-patch32`'s text tower from `weights` (its `model.safetensors`).
    pub fn clip_vit_b_32(weights: impl Into<PathBuf>) -> Self {
        Self::Clip {
            weights: weights.into(),
            config: ClipTextConfig::vit_b_32(),
        }
    }

    /// No text, at the paper's context width.
    pub fn none() -> Self {
        Self::None {
            context_dim: CONTEXT_DIM,
        }
    }

    pub fn init(&self, device: &Device) -> Result<TextEncoder> {
        match self {
            Self::Clip { weights, config } => {
                if config.max_position_embeddings < CONTEXT_LENGTH {
                    return Err(Error::invalid_config(format!(
                        "CLIP text config: max_position_embeddings {} < the tokenizer's {CONTEXT_LENGTH} tokens",
                        config.max_position_embeddings
                    )));
                }
                Ok(TextEncoder::Clip(config.load(weights, device)?.freeze()))
            }
            Self::Embedded(config) => Ok(TextEncoder::Embedded(config.init(device)?)),
            Self::None { context_dim } => {
                if *context_dim == 0 {
                    return Err(Error::invalid_config(
                        "no-text encoder: context_dim must be > 0",
                    ));
                }
                Ok(TextEncoder::None(NoText {
                    context_dim: *context_dim,
                }))
            }
        }
    }
}

/// "No text": zeros (B, 77, context_dim). Keeping the shape keeps the UNet's 78 context tokens; with
/// the UNet's bias-free key/value projections a zero token has key 0 and value 0, so it carries no
/// information (it only takes a constant share of the attention weight).
#[derive(Module, Debug)]
pub struct NoText {
    context_dim: usize,
}

#[derive(Module, Debug)]
pub enum TextEncoder {
    Clip(ClipTextTransformer),
    Embedded(EmbeddedTextEncoder),
    None(NoText),
}

impl TextEncoder {
    pub fn context_dim(&self) -> usize {
        match self {
            Self::Clip(clip) => clip.width(),
            Self::Embedded(embedded) => embedded.context_dim(),
            Self::None(none) => none.context_dim,
        }
    }

    /// Context (B, L, context_dim) for token ids and attention mask (B, L), 1 = real token.
    /// CLIP's output is detached: CLIP stays frozen, as in the paper.
    pub fn encode(&self, ids: Tensor<2, Int>, attention_mask: Tensor<2, Int>) -> Tensor<3> {
        match self {
            Self::Clip(clip) => clip.forward(ids, Some(attention_mask)).detach(),
            Self::Embedded(embedded) => embedded.forward(ids, attention_mask),
            Self::None(none) => {
                let [b, l] = ids.dims();
                Tensor::zeros([b, l, none.context_dim], &ids.device())
            }
        }
    }

    /// Context (B, 77, context_dim) of tokenised prompts.
    pub fn encode_prompts(&self, tokens: &TokenizedPrompts, device: &Device) -> Tensor<3> {
        self.encode(tokens.ids_tensor(device), tokens.mask_tensor(device))
    }
}
