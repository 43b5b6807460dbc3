//! Principal component analysis of feature vectors (e.g. flattened spectra).
//!
//! Only the leading few components are needed, of data with up to a few thousand dimensions, so
//! we use block subspace iteration on the implicit covariance Xᵀ X / (n − 1) (never formed) with a
//! few extra vectors for fast convergence, and Rayleigh–Ritz with a small Jacobi eigensolver to
//! separate the components inside the subspace. Convergence is declared on the residual
//! ‖C u − λ u‖, not on the eigenvalues, so the components themselves are accurate.

use crate::{Error, Result};

use super::embedding::check_features;
use super::random::SplitMix64;

/// Extra subspace vectors beyond the requested components (speeds up convergence when the
/// k-th and (k+1)-th variances are close).
const OVERSAMPLING: usize = 8;
/// Converged when every residual is below this fraction of the largest variance.
const RESIDUAL_TOLERANCE: f64 = 1e-10;
const MAX_ITERATIONS: usize = 5000;
/// Fixed seed of the starting subspace: PCA is deterministic.
const START_SEED: u64 = 0x5043_4131;

/// The leading principal components of a data set.
#[derive(Debug, Clone, PartialEq)]
pub struct Pca {
    /// Mean of the data, subtracted before projecting.
    pub mean: Vec<f64>,
    /// Unit directions, by decreasing variance; each has its largest-magnitude entry positive
    /// (a fixed sign, as PCA's sign is otherwise arbitrary).
    pub components: Vec<Vec<f64>>,
    /// Variance along each component (sample variance, n − 1, as numpy/sklearn).
    pub explained_variance: Vec<f64>,
    /// Fraction of the total variance each component explains.
    pub explained_variance_ratio: Vec<f64>,
}

impl Pca {
    /// The first `k` principal components of `data` (one row per point, at least two points).
    pub fn fit(data: &[Vec<f64>], k: usize) -> Result<Pca> {
        let d = check_features(data)?;
        let n = data.len();
        if n < 2 {
            return Err(Error::invalid(format!(
                "PCA needs at least 2 points, got {n}"
            )));
        }
        if k == 0 || k > d {
            return Err(Error::invalid(format!(
                "PCA: cannot take {k} components of {d}-dimensional data"
            )));
        }
        let mean: Vec<f64> = (0..d)
            .map(|j| data.iter().map(|r| r[j]).sum::<f64>() / n as f64)
            .collect();
        let x: Vec<Vec<f64>> = data
            .iter()
            .map(|r| r.iter().zip(&mean).map(|(a, m)| a - m).collect())
            .collect();
        let total = x.iter().flatten().map(|v| v * v).sum::<f64>() / (n - 1) as f64;
        if total == 0.0 {
            return Err(Error::invalid("PCA: all points are identical"));
        }
        let cov = |v: &[f64]| -> Vec<f64> {
            let mut out = vec![0.0; d];
            for row in &x {
                let s = dot(row, v) / (n - 1) as f64;
                out.iter_mut().zip(row).for_each(|(o, r)| *o += s * r);
            }
            out
        };

        let m = (k + OVERSAMPLING).min(d);
        let mut rng = SplitMix64::new(START_SEED);
        let mut basis: Vec<Vec<f64>> = (0..m)
            .map(|_| (0..d).map(|_| rng.normal()).collect())
            .collect();
        orthonormalize(&mut basis, &mut rng);
        for _ in 0..MAX_ITERATIONS {
            let images: Vec<Vec<f64>> = basis.iter().map(|v| cov(v)).collect();
            let h: Vec<Vec<f64>> = basis
                .iter()
                .map(|vi| images.iter().map(|wj| dot(vi, wj)).collect())
                .collect();
            let (values, vectors) = symmetric_eigen(h);
            let ritz = combine(&basis, &vectors);
            let ritz_images = combine(&images, &vectors);
            let scale = values[0].max(f64::MIN_POSITIVE);
            let converged = (0..k).all(|j| {
                let r: f64 = ritz_images[j]
                    .iter()
                    .zip(&ritz[j])
                    .map(|(cu, u)| (cu - values[j] * u).powi(2))
                    .sum();
                r.sqrt() <= RESIDUAL_TOLERANCE * scale
            });
            if converged {
                let components: Vec<Vec<f64>> = ritz.into_iter().take(k).map(fix_sign).collect();
                let explained_variance: Vec<f64> = values[..k].iter().map(|v| v.max(0.0)).collect();
                return Ok(Pca {
                    mean,
                    explained_variance_ratio: explained_variance
                        .iter()
                        .map(|v| v / total)
                        .collect(),
                    explained_variance,
                    components,
                });
            }
            basis = ritz_images;
            orthonormalize(&mut basis, &mut rng);
        }
        Err(Error::invalid(format!(
            "PCA did not converge in {MAX_ITERATIONS} iterations (near-equal variances beyond \
             component {k}?)"
        )))
    }

    /// Coordinates of `data` along the components.
    pub fn transform(&self, data: &[Vec<f64>]) -> Result<Vec<Vec<f64>>> {
        let d = check_features(data)?;
        if d != self.mean.len() {
            return Err(Error::invalid(format!(
                "PCA was fitted on {}-dimensional data, got {d} dimensions",
                self.mean.len()
            )));
        }
        Ok(data
            .iter()
            .map(|row| {
                let centred: Vec<f64> = row.iter().zip(&self.mean).map(|(a, m)| a - m).collect();
                self.components.iter().map(|c| dot(&centred, c)).collect()
            })
            .collect())
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Column j of the result = Σ_i vectors[i][j] · rows[i] (the basis rotated by the eigenvectors).
fn combine(rows: &[Vec<f64>], vectors: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let d = rows[0].len();
    (0..vectors.len())
        .map(|j| {
            let mut out = vec![0.0; d];
            for (row, coeffs) in rows.iter().zip(vectors) {
                out.iter_mut()
                    .zip(row)
                    .for_each(|(o, r)| *o += coeffs[j] * r);
            }
            out
        })
        .collect()
}

/// Gram–Schmidt, twice per vector for stability; a vector that collapses (the data has lower
/// rank than the subspace) is replaced by a fresh random direction, keeping the basis complete.
fn orthonormalize(basis: &mut [Vec<f64>], rng: &mut SplitMix64) {
    for i in 0..basis.len() {
        loop {
            let before = dot(&basis[i], &basis[i]).sqrt();
            for _ in 0..2 {
                for j in 0..i {
                    let p = dot(&basis[i], &basis[j]);
                    let (head, tail) = basis.split_at_mut(i);
                    tail[0]
                        .iter_mut()
                        .zip(&head[j])
                        .for_each(|(a, b)| *a -= p * b);
                }
            }
            let after = dot(&basis[i], &basis[i]).sqrt();
            if after > 1e-10 * before && after > 0.0 {
                basis[i].iter_mut().for_each(|a| *a /= after);
                break;
            }
            basis[i].iter_mut().for_each(|a| *a = rng.normal());
        }
    }
}

/// Eigenvalues (descending) and eigenvectors (`vectors[i][j]` = entry i of eigenvector j) of a
/// small symmetric matrix, by cyclic Jacobi rotations.
fn symmetric_eigen(mut a: Vec<Vec<f64>>) -> (Vec<f64>, Vec<Vec<f64>>) {
    let m = a.len();
    let mut v: Vec<Vec<f64>> = (0..m)
        .map(|i| (0..m).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    let norm: f64 = a.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
    for _sweep in 0..100 {
        let off: f64 = (0..m)
            .flat_map(|i| (0..m).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum::<f64>()
            .sqrt();
        if off <= 1e-15 * norm {
            break;
        }
        for p in 0..m {
            for q in p + 1..m {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in a.iter_mut() {
                    let (arp, arq) = (row[p], row[q]);
                    row[p] = c * arp - s * arq;
                    row[q] = s * arp + c * arq;
                }
                let (head, tail) = a.split_at_mut(q);
                for (x, y) in head[p].iter_mut().zip(tail[0].iter_mut()) {
                    let (apr, aqr) = (*x, *y);
                    *x = c * apr - s * aqr;
                    *y = s * apr + c * aqr;
                }
                for row in v.iter_mut() {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
    }
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]));
    let values = order.iter().map(|&i| a[i][i]).collect();
    let vectors = v
        .iter()
        .map(|row| order.iter().map(|&j| row[j]).collect())
        .collect();
    (values, vectors)
}

fn fix_sign(mut c: Vec<f64>) -> Vec<f64> {
    let largest = c.iter().copied().fold(
        0.0_f64,
        |best, x| if x.abs() > best.abs() { x } else { best },
    );
    if largest < 0.0 {
        c.iter_mut().for_each(|x| *x = -*x);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::symmetric_eigen;

    #[test]
    fn jacobi_matches_closed_form_2x2() {
        // [[2, 1], [1, 2]]: eigenvalues 3 and 1, eigenvectors (1, 1)/√2 and (1, −1)/√2.
        let (values, vectors) = symmetric_eigen(vec![vec![2.0, 1.0], vec![1.0, 2.0]]);
        assert!((values[0] - 3.0).abs() < 1e-14 && (values[1] - 1.0).abs() < 1e-14);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((vectors[0][0].abs() - h).abs() < 1e-14);
        assert!((vectors[0][0] - vectors[1][0]).abs() < 1e-14);
        assert!((vectors[0][1] + vectors[1][1]).abs() < 1e-14);
    }
}
