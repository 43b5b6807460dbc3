//! Settings of the dual-domain loss, with the paper's and the authors' effective values as presets.

use serde::{Deserialize, Serialize};

/// The authors' `scale` s: every Huber argument is divided by it (κ = 1/s).
const AUTHORS_SCALE: f64 = 1e-3;
/// The authors' Huber threshold δ, applied to the scaled arguments. With δ = s the Huber loss is
/// quadratic only for raw residuals below s² = 1e-6, so it acts as a mean absolute error.
const AUTHORS_DELTA: f64 = 1e-3;
/// The paper's "10κ" on the time reconstruction ℓ3.
const TIME_FACTOR: f64 = 10.0;
/// The authors' code also multiplies the similarity terms ℓ4 and ℓ5 by 10; the paper does not say so.
const AUTHORS_SIMILARITY_FACTOR: f64 = 10.0;
/// One sample at 100 Hz, for the window integral ℓ2.
const SAMPLE_PERIOD_S: f64 = 0.01;

/// Every term is a Huber loss on scaled arguments, `ℓ = H_δ(f·â / s, f·a / s)`, with the factor `f`
/// 1 for ℓ1 and ℓ2, `time_factor` for ℓ3 and `similarity_factor` for ℓ4 and ℓ5.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LossConfig {
    /// s: arguments are divided by it before the Huber loss (the paper's κ is 1/s).
    pub scale: f64,
    /// δ: the Huber threshold on the scaled arguments.
    pub delta: f64,
    /// Extra factor on the time reconstruction ℓ3.
    pub time_factor: f64,
    /// Extra factor on the time and spectrum similarity terms ℓ4, ℓ5.
    pub similarity_factor: f64,
    /// Sample period Δt of the window integral ℓ2, in s.
    pub dt: f64,
}

impl LossConfig {
    /// What the paper prints: Huber `H_δ` on all five terms and `10κ` on the time term ℓ3 only.
    ///
    /// The paper gives no values for δ and κ; this preset takes the authors' s = δ = 1e-3 (κ = 1000).
    /// It differs from [`LossConfig::authors`] only in leaving ℓ4 and ℓ5 unscaled (factor 1 instead
    /// of 10).
    pub fn paper() -> Self {
        Self {
            scale: AUTHORS_SCALE,
            delta: AUTHORS_DELTA,
            time_factor: TIME_FACTOR,
            similarity_factor: 1.0,
            dt: SAMPLE_PERIOD_S,
        }
    }

    /// The effective values of the authors' code: s = δ = 1e-3 (so every term is ≈ a mean absolute
    /// error), ×10 on ℓ3, and also ×10 on the similarity terms ℓ4 and ℓ5 (≈ 10·S).
    pub fn authors() -> Self {
        Self {
            similarity_factor: AUTHORS_SIMILARITY_FACTOR,
            ..Self::paper()
        }
    }
}
