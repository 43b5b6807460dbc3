//! The noise schedule: squared-cosine betas rescaled to zero terminal SNR, as the authors configure
//! diffusers (`beta_schedule = "squaredcos_cap_v2"`, `rescale_betas_zero_snr = True`).
//!
//! All scalar maths is f64. diffusers computes the same quantities in f32, so its tables differ from
//! these by f32 rounding (≤ 6e-7 on betas and ᾱ).

use crate::{Error, Result};

/// Training timesteps of the paper's diffusion process (T).
pub const NUM_TRAIN_TIMESTEPS: usize = 1000;
/// Offset `s` of the squared-cosine ᾱ(t) (Nichol & Dhariwal 2021), so that β₀ is not vanishingly small.
pub const COSINE_OFFSET: f64 = 0.008;
/// Cap on each beta of the squared-cosine schedule (diffusers' `max_beta`).
pub const MAX_BETA: f64 = 0.999;
/// ᾱ of the last timestep after the zero-SNR rescale: exactly 0 would make σ/α infinite, so diffusers
/// substitutes 2⁻²⁴ (the smallest positive f16 subnormal), i.e. σ/α ≈ 4096.
pub const TERMINAL_ALPHA_CUMPROD: f64 = 1.0 / 16_777_216.0;

/// Discrete variance-preserving schedule: x_t = α_t·x₀ + σ_t·ε with α_t² + σ_t² = 1, t = 0..T-1.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseSchedule {
    betas: Vec<f64>,
    alphas_cumprod: Vec<f64>,
}

impl NoiseSchedule {
    /// The paper's schedule: squared cosine over [`NUM_TRAIN_TIMESTEPS`] steps, zero terminal SNR.
    pub fn paper() -> Self {
        Self::squared_cosine_zero_snr(NUM_TRAIN_TIMESTEPS)
            .expect("NUM_TRAIN_TIMESTEPS is a valid schedule length")
    }

    /// Squared-cosine betas (capped at [`MAX_BETA`]), rescaled so that the last timestep carries no
    /// signal (Lin et al. 2024, Algorithm 1), with ᾱ of the last step set to
    /// [`TERMINAL_ALPHA_CUMPROD`]. Needs at least 2 timesteps (the rescale pins both ends).
    pub fn squared_cosine_zero_snr(num_train_timesteps: usize) -> Result<Self> {
        if num_train_timesteps < 2 {
            return Err(Error::invalid_config(format!(
                "noise schedule needs at least 2 training timesteps, got {num_train_timesteps}"
            )));
        }
        let betas = rescale_zero_terminal_snr(&squared_cosine_betas(num_train_timesteps));
        let mut alphas_cumprod: Vec<f64> = betas
            .iter()
            .scan(1.0, |acc, beta| {
                *acc *= 1.0 - beta;
                Some(*acc)
            })
            .collect();
        if let Some(last) = alphas_cumprod.last_mut() {
            *last = TERMINAL_ALPHA_CUMPROD;
        }
        Ok(Self {
            betas,
            alphas_cumprod,
        })
    }

    /// Number of training timesteps T.
    pub fn num_train_timesteps(&self) -> usize {
        self.betas.len()
    }

    /// β_t after the zero-SNR rescale (the last one is exactly 1).
    pub fn betas(&self) -> &[f64] {
        &self.betas
    }

    /// ᾱ_t = Π_{s≤t}(1 − β_s), with the last entry replaced by [`TERMINAL_ALPHA_CUMPROD`].
    pub fn alphas_cumprod(&self) -> &[f64] {
        &self.alphas_cumprod
    }

    /// Signal scale α_t = √ᾱ_t.
    pub fn alpha(&self, t: usize) -> Result<f64> {
        Ok(self.alpha_cumprod(t)?.sqrt())
    }

    /// Noise scale σ_t = √(1 − ᾱ_t).
    pub fn sigma(&self, t: usize) -> Result<f64> {
        Ok((1.0 - self.alpha_cumprod(t)?).sqrt())
    }

    /// Noise-to-signal ratio σ_t/α_t = √((1 − ᾱ_t)/ᾱ_t), what diffusers calls `sigmas`.
    pub fn noise_to_signal(&self, t: usize) -> Result<f64> {
        let a = self.alpha_cumprod(t)?;
        Ok(((1.0 - a) / a).sqrt())
    }

    /// Half log-SNR λ_t = ln(α_t/σ_t), the DPM-Solver time variable.
    pub fn lambda(&self, t: usize) -> Result<f64> {
        Ok(self.alpha(t)?.ln() - self.sigma(t)?.ln())
    }

    fn alpha_cumprod(&self, t: usize) -> Result<f64> {
        self.alphas_cumprod.get(t).copied().ok_or_else(|| {
            Error::invalid_input(format!(
                "timestep {t} out of range for a {}-step noise schedule",
                self.num_train_timesteps()
            ))
        })
    }
}

/// ᾱ(t) = cos²(((t + s)/(1 + s))·π/2) on t ∈ [0, 1].
fn squared_cosine_alpha_bar(t: f64) -> f64 {
    ((t + COSINE_OFFSET) / (1.0 + COSINE_OFFSET) * std::f64::consts::FRAC_PI_2)
        .cos()
        .powi(2)
}

/// β_i = min(1 − ᾱ((i+1)/T)/ᾱ(i/T), [`MAX_BETA`]).
fn squared_cosine_betas(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let t1 = i as f64 / n as f64;
            let t2 = (i + 1) as f64 / n as f64;
            (1.0 - squared_cosine_alpha_bar(t2) / squared_cosine_alpha_bar(t1)).min(MAX_BETA)
        })
        .collect()
}

/// Shift √ᾱ so the last step is 0 and scale it so the first step is unchanged, then convert back to
/// betas (Lin et al., "Common Diffusion Noise Schedules and Sample Steps are Flawed", Algorithm 1).
fn rescale_zero_terminal_snr(betas: &[f64]) -> Vec<f64> {
    let sqrt_alpha_bar: Vec<f64> = betas
        .iter()
        .scan(1.0, |acc, beta| {
            *acc *= 1.0 - beta;
            Some(acc.sqrt())
        })
        .collect();
    let first = sqrt_alpha_bar[0];
    let last = sqrt_alpha_bar[sqrt_alpha_bar.len() - 1];
    let alpha_bar: Vec<f64> = sqrt_alpha_bar
        .iter()
        .map(|v| ((v - last) * first / (first - last)).powi(2))
        .collect();
    std::iter::once(1.0 - alpha_bar[0])
        .chain(alpha_bar.windows(2).map(|w| 1.0 - w[1] / w[0]))
        .collect()
}
