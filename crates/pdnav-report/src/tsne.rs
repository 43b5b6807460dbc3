//! Exact t-SNE (van der Maaten & Hinton 2008), for the paper's embedding of spectra by profile.
//!
//! O(n²) memory and time per iteration, meant for up to about a thousand points. The schedule is
//! the reference one (also scikit-learn's `method="exact"`): perplexity-calibrated Gaussian
//! affinities, symmetrised; 250 iterations of early exaggeration ×12 with momentum 0.5, then
//! momentum 0.8; delta-bar-delta gains; learning rate max(n / 12 / 4, 50); start from a seeded
//! N(0, 10⁻⁴) layout. Everything is sequential, so a seed gives the same layout every run.

use pdnav_core::random::SplitMix64;
use pdnav_core::{Error, Result};

const EARLY_EXAGGERATION: f64 = 12.0;
const EXAGGERATION_ITERATIONS: usize = 250;
const MOMENTUM_EARLY: f64 = 0.5;
const MOMENTUM_LATE: f64 = 0.8;
const MIN_GAIN: f64 = 0.01;
const INIT_STD: f64 = 1e-4;
/// Floor of the joint affinities and of Q (scikit-learn's MACHINE_EPSILON role).
const P_FLOOR: f64 = 1e-12;
/// The per-point bandwidth search stops when the entropy is this close to ln(perplexity).
const ENTROPY_TOLERANCE: f64 = 1e-5;
const BANDWIDTH_STEPS: usize = 200;

/// t-SNE settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TsneConfig {
    /// Effective number of neighbours per point; must be in (1, n − 1).
    pub perplexity: f64,
    /// Total gradient steps, including the early-exaggeration phase.
    pub iterations: usize,
    pub seed: u64,
}

impl Default for TsneConfig {
    /// The reference settings: perplexity 30, 1000 iterations.
    fn default() -> Self {
        TsneConfig {
            perplexity: 30.0,
            iterations: 1000,
            seed: 0,
        }
    }
}

/// A 2-D t-SNE layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Tsne {
    pub points: Vec<[f64; 2]>,
    /// KL(P ‖ Q) of the final layout (without exaggeration).
    pub kl_divergence: f64,
}

impl Tsne {
    /// Embeds `data` (one row per point) in two dimensions.
    pub fn fit(data: &[Vec<f64>], config: &TsneConfig) -> Result<Tsne> {
        check_features(data)?;
        let n = data.len();
        if !(config.perplexity > 1.0 && config.perplexity < (n as f64 - 1.0)) {
            return Err(Error::invalid(format!(
                "t-SNE: perplexity {} must lie in (1, n − 1) = (1, {}) for {n} points",
                config.perplexity,
                n as f64 - 1.0
            )));
        }
        if config.iterations == 0 {
            return Err(Error::invalid("t-SNE: iterations must be positive"));
        }
        let p = joint_affinities(&squared_distances(data), config.perplexity)?;

        let mut rng = SplitMix64::new(config.seed);
        let mut y: Vec<[f64; 2]> = (0..n)
            .map(|_| [INIT_STD * rng.normal(), INIT_STD * rng.normal()])
            .collect();
        let mut update = vec![[0.0; 2]; n];
        let mut gains = vec![[1.0_f64; 2]; n];
        let learning_rate = (n as f64 / EARLY_EXAGGERATION / 4.0).max(50.0);
        for it in 0..config.iterations {
            let (exaggeration, momentum) = if it < EXAGGERATION_ITERATIONS {
                (EARLY_EXAGGERATION, MOMENTUM_EARLY)
            } else {
                (1.0, MOMENTUM_LATE)
            };
            let grad = gradient(&p, &y, exaggeration);
            for i in 0..n {
                for k in 0..2 {
                    let g = &mut gains[i][k];
                    *g = if update[i][k] * grad[i][k] < 0.0 {
                        *g + 0.2
                    } else {
                        (*g * 0.8).max(MIN_GAIN)
                    };
                    update[i][k] = momentum * update[i][k] - learning_rate * *g * grad[i][k];
                    y[i][k] += update[i][k];
                }
            }
        }
        if y.iter().flatten().any(|v| !v.is_finite()) {
            return Err(Error::invalid("t-SNE diverged (non-finite layout)"));
        }
        Ok(Tsne {
            kl_divergence: kl_divergence(&p, &y),
            points: y,
        })
    }
}

fn squared_distances(data: &[Vec<f64>]) -> Vec<Vec<f64>> {
    data.iter()
        .map(|a| {
            data.iter()
                .map(|b| a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum())
                .collect()
        })
        .collect()
}

/// Row i: p_{j|i} ∝ exp(−β_i d²_ij), with β_i chosen by bisection so that the row's entropy is
/// ln(perplexity) (nats). Distances are shifted by the row minimum before exponentiating, which
/// leaves p unchanged and avoids underflow for far-apart data.
pub(crate) fn conditional_affinities(d2: &[Vec<f64>], perplexity: f64) -> Result<Vec<Vec<f64>>> {
    let target = perplexity.ln();
    d2.iter()
        .enumerate()
        .map(|(i, row)| {
            let d_min = row
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, &d)| d)
                .fold(f64::INFINITY, f64::min);
            let shifted: Vec<f64> = row.iter().map(|d| d - d_min).collect();
            let (mut beta, mut lo, mut hi) = (1.0, 0.0, f64::INFINITY);
            for _ in 0..BANDWIDTH_STEPS {
                let (p, entropy) = row_affinities(&shifted, i, beta);
                let diff = entropy - target;
                if diff.abs() <= ENTROPY_TOLERANCE {
                    return Ok(p);
                }
                if diff > 0.0 {
                    lo = beta;
                    beta = if hi.is_finite() {
                        (beta + hi) / 2.0
                    } else {
                        beta * 2.0
                    };
                } else {
                    hi = beta;
                    beta = (beta + lo) / 2.0;
                }
            }
            Err(Error::invalid(format!(
                "t-SNE: could not reach perplexity {perplexity} for point {i} (duplicate points?)"
            )))
        })
        .collect()
}

/// Normalised affinities of row `i` at precision `beta`, and their entropy in nats.
fn row_affinities(shifted: &[f64], i: usize, beta: f64) -> (Vec<f64>, f64) {
    let mut p: Vec<f64> = shifted
        .iter()
        .enumerate()
        .map(|(j, d)| if j == i { 0.0 } else { (-beta * d).exp() })
        .collect();
    let sum: f64 = p.iter().sum();
    let mean_d: f64 = p.iter().zip(shifted).map(|(p, d)| p * d).sum::<f64>() / sum;
    p.iter_mut().for_each(|v| *v /= sum);
    (p, sum.ln() + beta * mean_d)
}

/// P = (P_cond + P_condᵀ) / 2n, floored.
fn joint_affinities(d2: &[Vec<f64>], perplexity: f64) -> Result<Vec<Vec<f64>>> {
    let cond = conditional_affinities(d2, perplexity)?;
    let n = cond.len();
    Ok((0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    if i == j {
                        0.0
                    } else {
                        ((cond[i][j] + cond[j][i]) / (2.0 * n as f64)).max(P_FLOOR)
                    }
                })
                .collect()
        })
        .collect())
}

/// Student-t kernels 1 / (1 + ‖y_i − y_j‖²) and their sum over i ≠ j.
fn kernels(y: &[[f64; 2]]) -> (Vec<Vec<f64>>, f64) {
    let w: Vec<Vec<f64>> = y
        .iter()
        .enumerate()
        .map(|(i, a)| {
            y.iter()
                .enumerate()
                .map(|(j, b)| {
                    if i == j {
                        0.0
                    } else {
                        1.0 / (1.0 + (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2))
                    }
                })
                .collect()
        })
        .collect();
    let sum = w.iter().flatten().sum();
    (w, sum)
}

/// ∂KL/∂y_i = 4 Σ_j (α p_ij − q_ij) w_ij (y_i − y_j), α the exaggeration.
fn gradient(p: &[Vec<f64>], y: &[[f64; 2]], exaggeration: f64) -> Vec<[f64; 2]> {
    let (w, sum) = kernels(y);
    (0..y.len())
        .map(|i| {
            let mut g = [0.0; 2];
            for j in 0..y.len() {
                let f = 4.0 * (exaggeration * p[i][j] - w[i][j] / sum) * w[i][j];
                g[0] += f * (y[i][0] - y[j][0]);
                g[1] += f * (y[i][1] - y[j][1]);
            }
            g
        })
        .collect()
}

fn kl_divergence(p: &[Vec<f64>], y: &[[f64; 2]]) -> f64 {
    let (w, sum) = kernels(y);
    let mut kl = 0.0;
    for (i, row) in p.iter().enumerate() {
        for (j, &pij) in row.iter().enumerate() {
            if i != j {
                kl += pij * (pij / (w[i][j] / sum).max(P_FLOOR)).ln();
            }
        }
    }
    kl
}

/// The common dimension of `features`; fails on no rows, ragged rows, or non-finite values.
pub(crate) fn check_features(features: &[Vec<f64>]) -> Result<usize> {
    let first = features
        .first()
        .ok_or_else(|| Error::invalid("embedding: no feature vectors"))?;
    let d = first.len();
    if d == 0 {
        return Err(Error::invalid("embedding: feature vectors are empty"));
    }
    for (i, row) in features.iter().enumerate() {
        if row.len() != d {
            return Err(Error::invalid(format!(
                "embedding: feature vector {i} has {} values, vector 0 has {d}",
                row.len()
            )));
        }
        if let Some(j) = row.iter().position(|v| !v.is_finite()) {
            return Err(Error::invalid(format!(
                "embedding: feature vector {i}, value {j} is not finite"
            )));
        }
    }
    Ok(d)
}

#[cfg(test)]
mod tests {
    use super::{conditional_affinities, squared_distances};

    /// Each calibrated row has perplexity exp(H) equal to the target, sums to 1 and is 0 on the
    /// diagonal.
    #[test]
    fn rows_reach_the_target_perplexity() {
        let data: Vec<Vec<f64>> = (0..40)
            .map(|i| {
                let t = i as f64;
                vec![
                    (t * 0.37).sin() * 3.0,
                    (t * 0.11).cos() * 50.0,
                    t * t * 0.01,
                ]
            })
            .collect();
        for perplexity in [2.5, 10.0, 30.0] {
            let p = conditional_affinities(&squared_distances(&data), perplexity).unwrap();
            for (i, row) in p.iter().enumerate() {
                assert_eq!(row[i], 0.0);
                assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-12);
                let h: f64 = row.iter().filter(|&&v| v > 0.0).map(|v| -v * v.ln()).sum();
                assert!(
                    (h.exp() / perplexity - 1.0).abs() < 1e-4,
                    "row {i}: perplexity {} vs {perplexity}",
                    h.exp()
                );
            }
        }
    }
}
