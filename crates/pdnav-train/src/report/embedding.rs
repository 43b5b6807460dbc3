//! A labelled 2-D embedding of feature vectors (the paper's t-SNE of spectra by profile).

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

use super::pca::Pca;
use super::tsne::{Tsne, TsneConfig};

/// How the points were embedded, with what the reader needs to judge the picture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum EmbeddingMethod {
    Pca {
        /// Share of the total variance along each axis.
        explained_variance_ratio: [f64; 2],
    },
    Tsne {
        perplexity: f64,
        iterations: usize,
        seed: u64,
        kl_divergence: f64,
    },
}

impl EmbeddingMethod {
    pub fn describe(&self) -> String {
        match self {
            EmbeddingMethod::Pca {
                explained_variance_ratio: [a, b],
            } => format!(
                "PCA; the axes explain {:.1} % and {:.1} % of the variance",
                100.0 * a,
                100.0 * b
            ),
            EmbeddingMethod::Tsne {
                perplexity,
                iterations,
                seed,
                kl_divergence,
            } => format!(
                "exact t-SNE, perplexity {perplexity}, {iterations} iterations, seed {seed}, \
                 KL {kl_divergence:.3}"
            ),
        }
    }
}

/// Points in the plane, one label (e.g. a profile) per point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Embedding {
    pub title: String,
    pub method: EmbeddingMethod,
    pub points: Vec<[f64; 2]>,
    pub labels: Vec<String>,
}

impl Embedding {
    /// The first two principal components of `features` (one row per point).
    pub fn pca(
        title: impl Into<String>,
        features: &[Vec<f64>],
        labels: Vec<String>,
    ) -> Result<Embedding> {
        check_labels(features, &labels)?;
        let pca = Pca::fit(features, 2)?;
        let points = pca
            .transform(features)?
            .into_iter()
            .map(|c| [c[0], c[1]])
            .collect();
        Ok(Embedding {
            title: title.into(),
            method: EmbeddingMethod::Pca {
                explained_variance_ratio: [
                    pca.explained_variance_ratio[0],
                    pca.explained_variance_ratio[1],
                ],
            },
            points,
            labels,
        })
    }

    /// An exact t-SNE layout of `features` (one row per point).
    pub fn tsne(
        title: impl Into<String>,
        features: &[Vec<f64>],
        labels: Vec<String>,
        config: &TsneConfig,
    ) -> Result<Embedding> {
        check_labels(features, &labels)?;
        let tsne = Tsne::fit(features, config)?;
        Ok(Embedding {
            title: title.into(),
            method: EmbeddingMethod::Tsne {
                perplexity: config.perplexity,
                iterations: config.iterations,
                seed: config.seed,
                kl_divergence: tsne.kl_divergence,
            },
            points: tsne.points,
            labels,
        })
    }

    /// The distinct labels, sorted (the legend order and colour assignment).
    pub fn classes(&self) -> Vec<&str> {
        let mut classes: Vec<&str> = self.labels.iter().map(String::as_str).collect();
        classes.sort_unstable();
        classes.dedup();
        classes
    }

    /// Fails on mismatched labels or non-finite coordinates.
    pub fn validate(&self) -> Result<()> {
        if self.points.len() != self.labels.len() {
            return Err(Error::invalid(format!(
                "embedding '{}': {} points but {} labels",
                self.title,
                self.points.len(),
                self.labels.len()
            )));
        }
        if let Some(i) = self
            .points
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            return Err(Error::invalid(format!(
                "embedding '{}': point {i} is not finite",
                self.title
            )));
        }
        Ok(())
    }
}

fn check_labels(features: &[Vec<f64>], labels: &[String]) -> Result<()> {
    if features.len() != labels.len() {
        return Err(Error::invalid(format!(
            "embedding: {} feature vectors but {} labels",
            features.len(),
            labels.len()
        )));
    }
    Ok(())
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
