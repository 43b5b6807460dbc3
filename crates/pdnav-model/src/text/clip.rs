//! The CLIP text transformer, layer for layer Hugging Face's `CLIPTextModel`: token + position
//! embeddings, pre-norm blocks with causal (and padding-masked) self-attention and a quick-GELU MLP,
//! and a final layer norm. Its `last_hidden_state` (B, 77, width) is the text context; there is no
//! pooling and no text projection, as in the authors' code.

use std::path::Path;

use burn::module::Param;
use burn::nn::{Embedding, EmbeddingConfig, LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::{gelu, sigmoid, softmax};
use serde::{Deserialize, Serialize};

use super::tokenizer::{CONTEXT_LENGTH, VOCAB_SIZE};
use crate::safetensors_file::{SafetensorsBytes, SafetensorsFile};
use crate::{Error, Result};

/// Prefix of the text tower in `CLIPModel` checkpoints such as `openai/clip-vit-base-patch32`.
pub const CLIP_TEXT_PREFIX: &str = "text_model.";
/// The constant of quick-GELU, `x * sigmoid(1.702 x)` (OpenAI CLIP's activation).
const QUICK_GELU_SCALE: f64 = 1.702;

/// The MLP activation (`hidden_act` of `CLIPTextConfig`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClipActivation {
    /// `x * sigmoid(1.702 x)`: OpenAI's CLIP models.
    QuickGelu,
    /// Exact (erf) GELU: some later CLIP-layout checkpoints.
    Gelu,
}

impl ClipActivation {
    pub fn apply<const D: usize>(self, x: Tensor<D>) -> Tensor<D> {
        match self {
            Self::QuickGelu => x.clone() * sigmoid(x * QUICK_GELU_SCALE),
            Self::Gelu => gelu(x),
        }
    }
}

/// Hyper-parameters of the text transformer (Hugging Face `CLIPTextConfig` names).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClipTextConfig {
    pub vocab_size: usize,
    pub hidden_size: usize,
    pub intermediate_size: usize,
    pub num_hidden_layers: usize,
    pub num_attention_heads: usize,
    pub max_position_embeddings: usize,
    pub layer_norm_eps: f64,
    pub hidden_act: ClipActivation,
}

impl ClipTextConfig {
    /// `openai/clip-vit-base-patch32`'s text tower (63,165,952 parameters).
    pub fn vit_b_32() -> Self {
        Self {
            vocab_size: VOCAB_SIZE,
            hidden_size: 512,
            intermediate_size: 2048,
            num_hidden_layers: 12,
            num_attention_heads: 8,
            max_position_embeddings: CONTEXT_LENGTH,
            layer_norm_eps: 1e-5,
            hidden_act: ClipActivation::QuickGelu,
        }
    }

    /// The CLIP layout at width 8 (2 layers, 4 heads) over the full vocabulary: the size of the
    /// random-weight parity checkpoint in the tests.
    pub fn tiny() -> Self {
        Self {
            hidden_size: 8,
            intermediate_size: 32,
            num_hidden_layers: 2,
            num_attention_heads: 4,
            ..Self::vit_b_32()
        }
    }

    fn validate(&self) -> Result<()> {
        let sizes = [
            ("vocab_size", self.vocab_size),
            ("hidden_size", self.hidden_size),
            ("intermediate_size", self.intermediate_size),
            ("num_attention_heads", self.num_attention_heads),
            ("max_position_embeddings", self.max_position_embeddings),
        ];
        if let Some((name, _)) = sizes.iter().find(|(_, v)| *v == 0) {
            return Err(Error::invalid_config(format!(
                "CLIP text config: {name} must be > 0"
            )));
        }
        if !self.hidden_size.is_multiple_of(self.num_attention_heads) {
            return Err(Error::invalid_config(format!(
                "CLIP text config: hidden_size {} is not divisible by num_attention_heads {}",
                self.hidden_size, self.num_attention_heads
            )));
        }
        if !self.layer_norm_eps.is_finite() || self.layer_norm_eps <= 0.0 {
            return Err(Error::invalid_config(
                "CLIP text config: layer_norm_eps must be > 0",
            ));
        }
        Ok(())
    }

    /// A randomly initialised transformer (Burn's default initialisers).
    pub fn init(&self, device: &Device) -> Result<ClipTextTransformer> {
        self.validate()?;
        let d = self.hidden_size;
        let layers = (0..self.num_hidden_layers)
            .map(|_| ClipEncoderLayer {
                self_attn: ClipAttention {
                    q_proj: LinearConfig::new(d, d).init(device),
                    k_proj: LinearConfig::new(d, d).init(device),
                    v_proj: LinearConfig::new(d, d).init(device),
                    out_proj: LinearConfig::new(d, d).init(device),
                    num_heads: self.num_attention_heads,
                },
                layer_norm1: self.layer_norm(device),
                mlp: ClipMlp {
                    fc1: LinearConfig::new(d, self.intermediate_size).init(device),
                    fc2: LinearConfig::new(self.intermediate_size, d).init(device),
                    activation: self.hidden_act,
                },
                layer_norm2: self.layer_norm(device),
            })
            .collect();
        Ok(ClipTextTransformer {
            token_embedding: EmbeddingConfig::new(self.vocab_size, d).init(device),
            position_embedding: EmbeddingConfig::new(self.max_position_embeddings, d).init(device),
            layers,
            final_layer_norm: self.layer_norm(device),
        })
    }

    fn layer_norm(&self, device: &Device) -> LayerNorm {
        LayerNormConfig::new(self.hidden_size)
            .with_epsilon(self.layer_norm_eps)
            .init(device)
    }

    /// Loads the text tower from a Hugging Face safetensors file: a `CLIPModel` checkpoint
    /// (`text_model.*`, other tensors ignored) or a bare `CLIPTextModel` (no prefix). A missing file,
    /// a missing tensor, a shape that disagrees with this config, or extra layers are errors that
    /// name the file and the tensor.
    pub fn load(&self, path: &Path, device: &Device) -> Result<ClipTextTransformer> {
        self.validate()?;
        let bytes = SafetensorsBytes::read(path)?;
        let weights = bytes.parse()?;
        let token_name = "embeddings.token_embedding.weight";
        let prefix = if weights.contains(&format!("{CLIP_TEXT_PREFIX}{token_name}")) {
            CLIP_TEXT_PREFIX
        } else if weights.contains(token_name) {
            ""
        } else {
            return Err(Error::MissingTensor {
                path: path.to_path_buf(),
                tensors: vec![format!("{CLIP_TEXT_PREFIX}{token_name}")],
                context: "not a CLIP text checkpoint".into(),
            });
        };
        let extra = format!(
            "{prefix}encoder.layers.{}.layer_norm1.weight",
            self.num_hidden_layers
        );
        if weights.contains(&extra) {
            return Err(Error::bad_file(
                path,
                format!(
                    "tensor `{extra}` exists: the file has more than the config's {} layers",
                    self.num_hidden_layers
                ),
            ));
        }
        let loader = Loader {
            weights: &weights,
            prefix,
            device,
            config: self,
        };
        loader.transformer()
    }
}

/// Reads each module of the transformer under its Hugging Face name.
struct Loader<'a> {
    weights: &'a SafetensorsFile<'a>,
    prefix: &'a str,
    device: &'a Device,
    config: &'a ClipTextConfig,
}

impl Loader<'_> {
    fn tensor<const D: usize>(&self, name: &str, shape: [usize; D]) -> Result<Tensor<D>> {
        self.weights
            .tensor(&format!("{}{name}", self.prefix), shape, self.device)
    }

    fn embedding(&self, name: &str, rows: usize) -> Result<Embedding> {
        let weight = self.tensor(&format!("{name}.weight"), [rows, self.config.hidden_size])?;
        Ok(Embedding {
            weight: Param::from_tensor(weight),
        })
    }

    /// torch stores a Linear weight as (out, in); Burn's is (in, out).
    fn linear(&self, name: &str, d_in: usize, d_out: usize) -> Result<Linear> {
        let weight = self.tensor(&format!("{name}.weight"), [d_out, d_in])?;
        let bias = self.tensor(&format!("{name}.bias"), [d_out])?;
        Ok(Linear {
            weight: Param::from_tensor(weight.transpose()),
            bias: Some(Param::from_tensor(bias)),
        })
    }

    fn layer_norm(&self, name: &str) -> Result<LayerNorm> {
        let d = self.config.hidden_size;
        let mut norm = self.config.layer_norm(self.device);
        norm.gamma = Param::from_tensor(self.tensor(&format!("{name}.weight"), [d])?);
        norm.beta = Some(Param::from_tensor(
            self.tensor(&format!("{name}.bias"), [d])?,
        ));
        Ok(norm)
    }

    fn layer(&self, i: usize) -> Result<ClipEncoderLayer> {
        let c = self.config;
        let (d, ff) = (c.hidden_size, c.intermediate_size);
        let p = format!("encoder.layers.{i}");
        Ok(ClipEncoderLayer {
            self_attn: ClipAttention {
                q_proj: self.linear(&format!("{p}.self_attn.q_proj"), d, d)?,
                k_proj: self.linear(&format!("{p}.self_attn.k_proj"), d, d)?,
                v_proj: self.linear(&format!("{p}.self_attn.v_proj"), d, d)?,
                out_proj: self.linear(&format!("{p}.self_attn.out_proj"), d, d)?,
                num_heads: c.num_attention_heads,
            },
            layer_norm1: self.layer_norm(&format!("{p}.layer_norm1"))?,
            mlp: ClipMlp {
                fc1: self.linear(&format!("{p}.mlp.fc1"), d, ff)?,
                fc2: self.linear(&format!("{p}.mlp.fc2"), ff, d)?,
                activation: c.hidden_act,
            },
            layer_norm2: self.layer_norm(&format!("{p}.layer_norm2"))?,
        })
    }

    fn transformer(&self) -> Result<ClipTextTransformer> {
        let c = self.config;
        Ok(ClipTextTransformer {
            token_embedding: self.embedding("embeddings.token_embedding", c.vocab_size)?,
            position_embedding: self
                .embedding("embeddings.position_embedding", c.max_position_embeddings)?,
            layers: (0..c.num_hidden_layers)
                .map(|i| self.layer(i))
                .collect::<Result<_>>()?,
            final_layer_norm: self.layer_norm("final_layer_norm")?,
        })
    }
}

/// Multi-head self-attention with separate q/k/v/out projections (biases included).
#[derive(Module, Debug)]
pub struct ClipAttention {
    q_proj: Linear,
    k_proj: Linear,
    v_proj: Linear,
    out_proj: Linear,
    num_heads: usize,
}

impl ClipAttention {
    /// `masked` (B, 1, L, L) is true where a query may not see a key.
    fn forward(&self, x: Tensor<3>, masked: Tensor<4, Bool>) -> Tensor<3> {
        let [b, l, d] = x.dims();
        let h = self.num_heads;
        let head = d / h;
        let split = |t: Tensor<3>| t.reshape([b, l, h, head]).swap_dims(1, 2);
        let q = split(self.q_proj.forward(x.clone()));
        let k = split(self.k_proj.forward(x.clone()));
        let v = split(self.v_proj.forward(x));
        let scale = (head as f64).powf(-0.5);
        let scores = q.matmul(k.swap_dims(2, 3)) * scale;
        let scores = scores.mask_fill(masked.expand([b, h, l, l]), f32::MIN);
        let out = softmax(scores, 3)
            .matmul(v)
            .swap_dims(1, 2)
            .reshape([b, l, d]);
        self.out_proj.forward(out)
    }
}

/// The position-wise MLP: fc1, activation, fc2.
#[derive(Module, Debug)]
pub struct ClipMlp {
    fc1: Linear,
    fc2: Linear,
    #[module(skip)]
    activation: ClipActivation,
}

impl ClipMlp {
    fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        self.fc2.forward(self.activation.apply(self.fc1.forward(x)))
    }
}

/// One pre-norm block: `x + attn(ln1(x))`, then `x + mlp(ln2(x))`.
#[derive(Module, Debug)]
pub struct ClipEncoderLayer {
    self_attn: ClipAttention,
    layer_norm1: LayerNorm,
    mlp: ClipMlp,
    layer_norm2: LayerNorm,
}

impl ClipEncoderLayer {
    fn forward(&self, x: Tensor<3>, masked: Tensor<4, Bool>) -> Tensor<3> {
        let x = x.clone() + self.self_attn.forward(self.layer_norm1.forward(x), masked);
        x.clone() + self.mlp.forward(self.layer_norm2.forward(x))
    }
}

/// Hugging Face's `CLIPTextModel` (without the pooled output).
#[derive(Module, Debug)]
pub struct ClipTextTransformer {
    token_embedding: Embedding,
    position_embedding: Embedding,
    layers: Vec<ClipEncoderLayer>,
    final_layer_norm: LayerNorm,
}

impl ClipTextTransformer {
    /// Width of the hidden states.
    pub fn width(&self) -> usize {
        self.final_layer_norm.gamma.dims()[0]
    }

    /// `last_hidden_state` (B, L, width) for token ids (B, L), L ≤ `max_position_embeddings`.
    ///
    /// Attention is causal; with `attention_mask` (B, L), 1 = real token, padded keys are masked
    /// too, which is what `text_model(**tokenizer(...))` in the authors' code does.
    ///
    /// # Panics
    /// If L exceeds the number of position embeddings (the tokenizer always gives 77).
    pub fn forward(
        &self,
        ids: Tensor<2, Int>,
        attention_mask: Option<Tensor<2, Int>>,
    ) -> Tensor<3> {
        let [b, l] = ids.dims();
        let device = ids.device();
        let positions = self.position_embedding.weight.val().narrow(0, 0, l);
        let mut x = self.token_embedding.forward(ids) + positions.unsqueeze_dim::<3>(0);
        let causal = Tensor::<2, Bool>::tril_mask([l, l], 0, &device)
            .reshape([1, 1, l, l])
            .expand([b, 1, l, l]);
        let masked = match attention_mask {
            None => causal,
            Some(mask) => {
                let padded = mask
                    .equal_elem(0)
                    .reshape([b, 1, 1, l])
                    .expand([b, 1, l, l]);
                causal.bool_or(padded)
            }
        };
        for layer in &self.layers {
            x = layer.forward(x, masked.clone());
        }
        self.final_layer_norm.forward(x)
    }
}
