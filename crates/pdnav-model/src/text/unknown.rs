//! The "unknown" condition used at test time when a recording's profile is not known.

use burn::prelude::*;
use pdnav_data::prompt::{Profile, PromptTemplate};
use serde::{Deserialize, Serialize};

use super::encoder::TextEncoder;
use super::tokenizer::{ClipTokenizer, CONTEXT_LENGTH};
use crate::{Error, Result};

/// Prompts encoded per forward pass when averaging (bounds memory with CLIP ViT-B/32).
const AVERAGE_CHUNK: usize = 32;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UnknownCondition {
    /// The paper: the average of the text contexts of all training profiles.
    AverageEmbedding,
    /// The authors' code: the test sentence with the literal word "unknown" in every slot.
    LiteralUnknown,
}

impl UnknownCondition {
    /// The context (1, 77, context_dim) for an unknown profile. `training_prompts` are the
    /// sentences of all training profiles (only `AverageEmbedding` reads them; duplicates count
    /// as often as they occur).
    pub fn context<S: AsRef<str>>(
        self,
        encoder: &TextEncoder,
        tokenizer: &ClipTokenizer,
        training_prompts: &[S],
        device: &Device,
    ) -> Result<Tensor<3>> {
        match self {
            Self::LiteralUnknown => {
                let prompt = Profile::unknown().sentence(PromptTemplate::AuthorsTest);
                Ok(encoder.encode_prompts(&tokenizer.tokenize(&[prompt]), device))
            }
            Self::AverageEmbedding => {
                if training_prompts.is_empty() {
                    return Err(Error::invalid_input(
                        "the average \"unknown\" embedding needs at least one training prompt",
                    ));
                }
                let zero = Tensor::zeros([1, CONTEXT_LENGTH, encoder.context_dim()], device);
                let sum = training_prompts
                    .chunks(AVERAGE_CHUNK)
                    .fold(zero, |sum, chunk| {
                        sum + encoder
                            .encode_prompts(&tokenizer.tokenize(chunk), device)
                            .sum_dim(0)
                    });
                Ok(sum / training_prompts.len() as f64)
            }
        }
    }
}
