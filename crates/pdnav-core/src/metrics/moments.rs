//! Mean ± standard deviation over sequences: the one implementation that the metrics' aggregate
//! and the report's tables share.
//!
//! The paper reports "mean ± standard deviation" without saying which standard deviation. The
//! sample std (n − 1) is the unbiased choice for a handful of sequences; the population std (n)
//! is what the authors' code computes over sequences (numpy's `np.std`), and torch's sample std
//! is what it uses for pooled cosines.

use serde::{Deserialize, Serialize};

/// Which standard deviation a summary shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StdConvention {
    /// √(Σ(x − x̄)² / (n − 1)); 0 for a single value.
    Sample,
    /// √(Σ(x − x̄)² / n), numpy's `np.std` (the authors').
    Population,
}

impl StdConvention {
    pub fn describe(self) -> &'static str {
        match self {
            StdConvention::Sample => "sample std (n − 1)",
            StdConvention::Population => "population std (n)",
        }
    }
}

/// Mean and standard deviation of `n` values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    pub mean: f64,
    pub std: f64,
    pub n: usize,
}

impl Stat {
    /// `None` for no values.
    pub fn of(values: &[f64], std: StdConvention) -> Option<Stat> {
        Moments::of(values).map(|m| m.stat(std))
    }
}

/// Count, mean and sum of squared deviations (M2) of a set of values: enough to pool sets
/// exactly without keeping every value.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Moments {
    pub count: usize,
    pub mean: f64,
    pub m2: f64,
}

impl Moments {
    /// Two-pass moments; `None` for no values.
    pub fn of(values: &[f64]) -> Option<Moments> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let m2 = values.iter().map(|v| (v - mean).powi(2)).sum();
        Some(Moments {
            count: values.len(),
            mean,
            m2,
        })
    }

    /// The moments of the union of two sets (Chan et al.'s parallel update).
    pub fn merge(self, other: Moments) -> Moments {
        let n = (self.count + other.count) as f64;
        let delta = other.mean - self.mean;
        Moments {
            count: self.count + other.count,
            mean: self.mean + delta * other.count as f64 / n,
            m2: self.m2 + other.m2 + delta * delta * self.count as f64 * other.count as f64 / n,
        }
    }

    pub fn stat(self, std: StdConvention) -> Stat {
        let dof = match std {
            StdConvention::Sample => self.count.saturating_sub(1),
            StdConvention::Population => self.count,
        };
        Stat {
            mean: self.mean,
            std: if dof == 0 {
                0.0
            } else {
                (self.m2 / dof as f64).sqrt()
            },
            n: self.count,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conventions_match_numpy_and_merging_is_exact() {
        let x = [1.0, 2.0, 4.0, 7.0];
        // Python: statistics.pstdev(x) = 2.29128784747792, statistics.stdev(x) = 2.6457513110645907
        let p = Stat::of(&x, StdConvention::Population).unwrap();
        let s = Stat::of(&x, StdConvention::Sample).unwrap();
        assert!((p.mean - 3.5).abs() < 1e-15);
        assert!((p.std - 2.291_287_847_477_92).abs() < 1e-12);
        assert!((s.std - 2.645_751_311_064_590_7).abs() < 1e-12);
        let merged = Moments::of(&x[..1])
            .unwrap()
            .merge(Moments::of(&x[1..]).unwrap());
        let whole = Moments::of(&x).unwrap();
        assert_eq!(merged.count, 4);
        assert!((merged.mean - whole.mean).abs() < 1e-15 && (merged.m2 - whole.m2).abs() < 1e-12);
        assert_eq!(Stat::of(&[5.0], StdConvention::Sample).unwrap().std, 0.0);
        assert!(Stat::of(&[], StdConvention::Sample).is_none());
    }
}
