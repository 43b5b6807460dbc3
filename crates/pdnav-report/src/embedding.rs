//! A labelled 2-D embedding of feature vectors (the paper's t-SNE of spectra by profile).

use pdnav_core::{Error, Result};
use serde::{Deserialize, Serialize};

use crate::tsne::{Tsne, TsneConfig};

/// How the points were embedded, with what the reader needs to judge the picture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum EmbeddingMethod {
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
