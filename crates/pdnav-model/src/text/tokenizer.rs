//! The CLIP BPE tokenizer, padded and truncated exactly as Hugging Face's `CLIPTokenizer` called with
//! `padding="max_length", max_length=77, truncation=True` (what the authors' code does).

use burn::prelude::*;
use instant_clip_tokenizer::{Token, Tokenizer};

/// Token positions of the CLIP text transformer.
pub const CONTEXT_LENGTH: usize = 77;
/// Size of the CLIP BPE vocabulary (256 bytes, 256 end-of-word bytes, 48,894 merges, 2 specials).
pub const VOCAB_SIZE: usize = 49408;
/// `<|startoftext|>`.
pub const BOS_TOKEN: u32 = 49406;
/// `<|endoftext|>`.
pub const EOS_TOKEN: u32 = 49407;
/// Hugging Face's `openai/clip-vit-base-patch32` tokenizer pads with `<|endoftext|>` (open_clip pads with 0).
pub const PAD_TOKEN: u32 = EOS_TOKEN;

/// The authors replace these characters by spaces before tokenising, so attribute values such as
/// `handheld_speed1` or `multi-devices/pocket` become separate words.
const SEPARATORS: [char; 3] = ['_', '-', '/'];

/// The authors' prompt cleaning: `_`, `-` and `/` become spaces.
pub fn clean_prompt(prompt: &str) -> String {
    prompt.replace(SEPARATORS, " ")
}

/// A batch of prompts as CLIP token ids, `CONTEXT_LENGTH` per prompt.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TokenizedPrompts {
    /// (batch, 77) row-major: BOS, the prompt's tokens, EOS, then `PAD_TOKEN`.
    pub ids: Vec<u32>,
    /// (batch, 77) row-major: 1 for BOS..=EOS, 0 for padding.
    pub attention_mask: Vec<u32>,
    /// Per prompt: whether its tokens were cut to fit (Hugging Face's `truncation=True` does this silently).
    pub truncated: Vec<bool>,
}

impl TokenizedPrompts {
    pub fn batch_size(&self) -> usize {
        self.truncated.len()
    }

    /// Token ids as an integer tensor (batch, 77).
    pub fn ids_tensor(&self, device: &Device) -> Tensor<2, Int> {
        int_tensor(&self.ids, self.batch_size(), device)
    }

    /// Attention mask as an integer tensor (batch, 77), 1 = real token.
    pub fn mask_tensor(&self, device: &Device) -> Tensor<2, Int> {
        int_tensor(&self.attention_mask, self.batch_size(), device)
    }
}

fn int_tensor(values: &[u32], batch: usize, device: &Device) -> Tensor<2, Int> {
    let data: Vec<i64> = values.iter().map(|&v| i64::from(v)).collect();
    Tensor::from_data(TensorData::new(data, [batch, CONTEXT_LENGTH]), device)
}

/// The CLIP tokenizer with the bundled OpenAI vocabulary (`bpe_simple_vocab_16e6.txt`).
///
/// Lower-cases and splits words like CLIP's reference tokenizer. Unlike Hugging Face's it applies no
/// NFC normalisation, which only matters for non-NFC Unicode input.
pub struct ClipTokenizer {
    inner: Tokenizer,
}

impl std::fmt::Debug for ClipTokenizer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ClipTokenizer")
    }
}

impl Default for ClipTokenizer {
    fn default() -> Self {
        Self::new()
    }
}

impl ClipTokenizer {
    /// Builds the BPE merge table (48,894 merges): create once and reuse.
    pub fn new() -> Self {
        Self {
            inner: Tokenizer::new(),
        }
    }

    /// BPE tokens of a prompt without BOS/EOS and without any cleaning.
    pub fn encode(&self, text: &str) -> Vec<u32> {
        let mut tokens = Vec::new();
        self.inner.encode(text, &mut tokens);
        tokens
            .into_iter()
            .map(|t| u32::from(Token::to_u16(t)))
            .collect()
    }

    /// Cleans (`clean_prompt`) and tokenises each prompt: BOS, at most 75 tokens, EOS, padding to 77.
    pub fn tokenize<S: AsRef<str>>(&self, prompts: &[S]) -> TokenizedPrompts {
        let mut ids = Vec::with_capacity(prompts.len() * CONTEXT_LENGTH);
        let mut attention_mask = Vec::with_capacity(prompts.len() * CONTEXT_LENGTH);
        let mut truncated = Vec::with_capacity(prompts.len());
        for prompt in prompts {
            let mut tokens = self.encode(&clean_prompt(prompt.as_ref()));
            let room = CONTEXT_LENGTH - 2;
            truncated.push(tokens.len() > room);
            tokens.truncate(room);
            let real = tokens.len() + 2;
            ids.push(BOS_TOKEN);
            ids.extend(tokens);
            ids.push(EOS_TOKEN);
            ids.extend(std::iter::repeat_n(PAD_TOKEN, CONTEXT_LENGTH - real));
            attention_mask.extend(std::iter::repeat_n(1, real));
            attention_mask.extend(std::iter::repeat_n(0, CONTEXT_LENGTH - real));
        }
        TokenizedPrompts {
            ids,
            attention_mask,
            truncated,
        }
    }
}
