//! Multi-head attention, the GEGLU feed-forward and the pre-norm transformer block that combines
//! them (diffusers `Attention`, `FeedForward(activation_fn = "geglu")`, `BasicTransformerBlock`).

use burn::nn::{LayerNorm, LayerNormConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::gelu;
use burn::tensor::module::attention;
use burn::tensor::ops::AttentionModuleOptions;

use super::config::{FEED_FORWARD_MULT, LAYER_NORM_EPS};
use super::layout::repeat_per_frame;

/// Scaled dot-product attention with `heads` heads of `head_dim` channels (scale
/// `1/sqrt(head_dim)`), bias-free q/k/v projections and a biased output projection.
#[derive(Module, Debug)]
pub struct Attention {
    pub(crate) to_q: Linear,
    pub(crate) to_k: Linear,
    pub(crate) to_v: Linear,
    pub(crate) to_out: Linear,
    pub(crate) heads: usize,
    pub(crate) head_dim: usize,
}

impl Attention {
    /// Queries from `query_dim` channels, keys and values from `kv_dim` channels (`query_dim` for
    /// self-attention, the context width for cross-attention).
    pub fn new(
        query_dim: usize,
        kv_dim: usize,
        heads: usize,
        head_dim: usize,
        device: &Device,
    ) -> Self {
        let inner = heads * head_dim;
        let bias_free = |d_in| LinearConfig::new(d_in, inner).with_bias(false).init(device);
        Self {
            to_q: bias_free(query_dim),
            to_k: bias_free(kv_dim),
            to_v: bias_free(kv_dim),
            to_out: LinearConfig::new(inner, query_dim).init(device),
            heads,
            head_dim,
        }
    }

    /// `(N, L, inner)` → `(N, heads, L, head_dim)`.
    fn split_heads(&self, x: Tensor<3>) -> Tensor<4> {
        let [n, l, _] = x.dims();
        x.reshape([n, l, self.heads, self.head_dim]).swap_dims(1, 2)
    }

    fn attend(&self, q: Tensor<3>, k: Tensor<4>, v: Tensor<4>) -> Tensor<3> {
        let [n, l, _] = q.dims();
        let q = self.split_heads(q);
        let out = attention(q, k, v, None, None, AttentionModuleOptions::default());
        let out = out
            .swap_dims(1, 2)
            .reshape([n, l, self.heads * self.head_dim]);
        self.to_out.forward(out)
    }

    /// Self-attention over the L tokens of each of the N sequences: `(N, L, C)` → `(N, L, C)`.
    pub fn forward_self(&self, x: Tensor<3>) -> Tensor<3> {
        let k = self.split_heads(self.to_k.forward(x.clone()));
        let v = self.split_heads(self.to_v.forward(x.clone()));
        self.attend(self.to_q.forward(x), k, v)
    }

    /// Cross-attention of the per-frame sequences `x` (B·F, L, C) to `context` (B, S, D).
    ///
    /// Every frame of a sample attends to the same tokens, so keys and values are projected once
    /// per sample and then repeated over the frames. That equals diffusers' projection of the
    /// frame-repeated context (the same rows go through the same linear map) at 1/F of the cost.
    pub fn forward_cross(&self, x: Tensor<3>, context: Tensor<3>, frames: usize) -> Tensor<3> {
        let k = self.split_heads(self.to_k.forward(context.clone()));
        let v = self.split_heads(self.to_v.forward(context));
        let k = repeat_per_frame::<4, 5>(k, frames);
        let v = repeat_per_frame::<4, 5>(v, frames);
        self.attend(self.to_q.forward(x), k, v)
    }
}

/// `Linear(C → 2·4C)`, split into value and gate halves, `value · GELU(gate)`, `Linear(4C → C)`.
#[derive(Module, Debug)]
pub struct GegluFeedForward {
    pub(crate) proj: Linear,
    pub(crate) out: Linear,
}

impl GegluFeedForward {
    pub fn new(dim: usize, device: &Device) -> Self {
        let inner = FEED_FORWARD_MULT * dim;
        Self {
            proj: LinearConfig::new(dim, 2 * inner).init(device),
            out: LinearConfig::new(inner, dim).init(device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let h = self.proj.forward(x);
        let inner = h.dims()[2] / 2;
        let value = h.clone().narrow(2, 0, inner);
        let gate = h.narrow(2, inner, inner);
        self.out.forward(value * gelu(gate))
    }
}

/// What the second attention of a [`BasicTransformerBlock`] looks at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SecondAttention {
    /// Cross-attention to the conditioning tokens (spatial transformers).
    Cross { context_dim: usize },
    /// A second self-attention (temporal transformers: diffusers' `double_self_attention`).
    SelfAttention,
}

/// Pre-norm block: `x += attn1(LN(x))`, `x += attn2(LN(x)[, context])`, `x += FF(LN(x))`.
#[derive(Module, Debug)]
pub struct BasicTransformerBlock {
    pub(crate) norm1: LayerNorm,
    pub(crate) attn1: Attention,
    pub(crate) norm2: LayerNorm,
    pub(crate) attn2: Attention,
    pub(crate) norm3: LayerNorm,
    pub(crate) ff: GegluFeedForward,
}

impl BasicTransformerBlock {
    pub fn new(heads: usize, head_dim: usize, second: SecondAttention, device: &Device) -> Self {
        let dim = heads * head_dim;
        let kv_dim = match second {
            SecondAttention::Cross { context_dim } => context_dim,
            SecondAttention::SelfAttention => dim,
        };
        let norm = || {
            LayerNormConfig::new(dim)
                .with_epsilon(LAYER_NORM_EPS)
                .init(device)
        };
        Self {
            norm1: norm(),
            attn1: Attention::new(dim, dim, heads, head_dim, device),
            norm2: norm(),
            attn2: Attention::new(dim, kv_dim, heads, head_dim, device),
            norm3: norm(),
            ff: GegluFeedForward::new(dim, device),
        }
    }

    /// `x` (N, L, C); with `context` = (B, S, D) and N = B·`frames`, the second attention is
    /// cross-attention, without it a second self-attention.
    pub fn forward(&self, x: Tensor<3>, context: Option<Tensor<3>>, frames: usize) -> Tensor<3> {
        let x = x.clone() + self.attn1.forward_self(self.norm1.forward(x));
        let h = self.norm2.forward(x.clone());
        let x = x + match context {
            Some(context) => self.attn2.forward_cross(h, context, frames),
            None => self.attn2.forward_self(h),
        };
        x.clone() + self.ff.forward(self.norm3.forward(x))
    }
}
