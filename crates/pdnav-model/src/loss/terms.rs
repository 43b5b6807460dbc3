//! Elementary loss terms shared by the dual-domain loss and the VAE objective.

use burn::prelude::*;

/// torch's `cosine_similarity` guard: the product of the norms is clamped to at least this.
pub const COSINE_EPS: f64 = 1e-8;

/// Mean Huber loss `H_δ(a, b)`, torch's `huber_loss` with mean reduction:
/// `½ r²` for `r = |a − b| ≤ δ`, else `δ (r − ½ δ)`.
///
/// Written as `½ m² + δ (r − m)` with `m = min(r, δ)`, which is the same function without a branch and
/// has the right gradient on both sides of δ.
pub fn huber<const D: usize>(a: Tensor<D>, b: Tensor<D>, delta: f64) -> Tensor<1> {
    let r = a.sub(b).abs();
    let m = r.clone().clamp_max(delta);
    let quadratic = m.clone().square().mul_scalar(0.5);
    quadratic.add(r.sub(m).mul_scalar(delta)).mean()
}

/// Mean squared error.
pub fn mse<const D: usize>(a: Tensor<D>, b: Tensor<D>) -> Tensor<1> {
    a.sub(b).square().mean()
}

/// Mean of `1 − cos` between `a` and `b` along the last axis, over all leading indices: the
/// authors' similarity loss `S` (per axis along time for `(B, 3, 100)`, per axis along the flattened
/// spectrum for `(B, 3, 256)`).
///
/// `cos = a·b / (max(‖a‖, ε) · max(‖b‖, ε))` as torch's `cosine_similarity` defines it, so a zero
/// vector has cosine 0. The clamp is taken on the squared norm, before the square root, which keeps
/// the gradient finite (zero) for a zero vector such as a zero-initialised output.
pub fn cosine_dissimilarity(a: Tensor<3>, b: Tensor<3>) -> Tensor<1> {
    let dot = a.clone().mul(b.clone()).sum_dim(2);
    let norm = |x: Tensor<3>| {
        x.square()
            .sum_dim(2)
            .clamp_min(COSINE_EPS * COSINE_EPS)
            .sqrt()
    };
    dot.div(norm(a).mul(norm(b))).neg().add_scalar(1.0).mean()
}
