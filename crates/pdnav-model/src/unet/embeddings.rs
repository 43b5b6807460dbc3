//! Timestep conditioning: the sinusoidal projection (diffusers `Timesteps`) and the MLP that
//! widens it (`TimestepEmbedding`).

use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::silu;

/// Period of the slowest sinusoid (the DDPM/transformer convention).
const MAX_PERIOD: f64 = 10_000.0;

/// Sinusoidal embedding of `timesteps` (N) into `dim` channels, `[cos | sin]` order.
///
/// This is diffusers' `get_timestep_embedding` with `flip_sin_to_cos = true` and
/// `downscale_freq_shift = 0`: frequency `k` is `exp(-ln(10000)·k / (dim/2))`. The exponent is
/// formed in f32 step by step as torch forms it, and the products `t·f` in f32, because at
/// t ≈ 1000 one ulp of a frequency already moves the phase by ~6e-5.
pub fn timestep_embedding(timesteps: Tensor<1>, dim: usize) -> Tensor<2> {
    let half = dim / 2;
    let log_period = -(MAX_PERIOD.ln() as f32);
    let freqs: Vec<f32> = (0..half)
        .map(|k| (f64::from(log_period * k as f32 / half as f32)).exp() as f32)
        .collect();
    let device = timesteps.device();
    let freqs = Tensor::<1>::from_data(TensorData::new(freqs, [half]), &device);
    let phase = timesteps.unsqueeze_dim::<2>(1) * freqs.unsqueeze_dim::<2>(0);
    Tensor::cat(vec![phase.clone().cos(), phase.sin()], 1)
}

/// `Linear → SiLU → Linear` from the sinusoidal width to the time-embedding width.
#[derive(Module, Debug)]
pub struct TimestepEmbedding {
    pub(crate) linear_1: Linear,
    pub(crate) linear_2: Linear,
}

impl TimestepEmbedding {
    pub fn new(in_dim: usize, embed_dim: usize, device: &Device) -> Self {
        Self {
            linear_1: LinearConfig::new(in_dim, embed_dim).init(device),
            linear_2: LinearConfig::new(embed_dim, embed_dim).init(device),
        }
    }

    /// `(N, in_dim)` → `(N, embed_dim)`.
    pub fn forward(&self, t_emb: Tensor<2>) -> Tensor<2> {
        self.linear_2.forward(silu(self.linear_1.forward(t_emb)))
    }
}
