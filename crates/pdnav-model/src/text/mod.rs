//! Text conditioning: the CLIP ViT-B/32 text transformer, an embedded default encoder, and the "unknown" condition.

mod clip;
mod context;
mod embedded;
mod encoder;
mod tokenizer;
mod unknown;

pub use clip::{ClipActivation, ClipTextConfig, ClipTextTransformer, CLIP_TEXT_PREFIX};
pub use context::conditioning_context;
pub use embedded::{EmbeddedTextConfig, EmbeddedTextEncoder, CONTEXT_DIM};
pub use encoder::{NoText, TextEncoder, TextEncoderConfig};
pub use tokenizer::{
    clean_prompt, ClipTokenizer, TokenizedPrompts, BOS_TOKEN, CONTEXT_LENGTH, EOS_TOKEN, PAD_TOKEN,
    VOCAB_SIZE,
};
pub use unknown::UnknownCondition;
