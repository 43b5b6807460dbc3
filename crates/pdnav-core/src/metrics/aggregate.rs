//! Summaries over several sequences: mean ± std per sequence, or pooled where a protocol pools.

use serde::Serialize;

use super::evaluate::{MetricSet, SequenceMetrics};
use super::protocol::{McsPooling, Protocol};
use crate::{Error, Result};

/// Mean ± standard deviation of `count` values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    pub mean: f64,
    pub std: f64,
    pub count: usize,
}

impl Summary {
    /// Mean and population std (ddof = 0, numpy's `np.std`, which the authors use over
    /// sequences). `None` for no values.
    pub fn population(values: &[f64]) -> Option<Summary> {
        Self::with_ddof(values, 0)
    }

    /// Mean and sample std (ddof = 1, torch's `.std()`, which the authors use for pooled
    /// cosines); std is 0 for a single value. `None` for no values.
    pub fn sample(values: &[f64]) -> Option<Summary> {
        Self::with_ddof(values, 1)
    }

    fn with_ddof(values: &[f64], ddof: usize) -> Option<Summary> {
        if values.is_empty() {
            return None;
        }
        let n = values.len();
        let mean = values.iter().sum::<f64>() / n as f64;
        let ss = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>();
        let std = if n > ddof {
            (ss / (n - ddof) as f64).sqrt()
        } else {
            0.0
        };
        Some(Summary {
            mean,
            std,
            count: n,
        })
    }
}

/// Summaries of one quantity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AggregateSet {
    pub ate: Summary,
    pub rte: Summary,
    /// One per RPE delta, in the configured order.
    pub rpe: Vec<Summary>,
    /// Over the sequences whose TLR is defined; `None` if none is.
    pub tlr: Option<Summary>,
    pub mcs: Summary,
}

/// Summaries over all sequences.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Aggregate {
    pub sequences: usize,
    pub position: AggregateSet,
    /// Over the sequences that have orientation metrics; `None` if none has.
    pub orientation: Option<AggregateSet>,
}

/// Aggregates per-sequence metrics (all computed with the same configuration) as `protocol`
/// prescribes: population mean ± std over sequences, except MCS under
/// [`McsPooling::Timesteps`], which pools every per-step cosine of every sequence.
pub fn aggregate(protocol: &Protocol, sequences: &[SequenceMetrics]) -> Result<Aggregate> {
    let position: Vec<&MetricSet> = sequences.iter().map(|s| &s.position).collect();
    let orientation: Vec<&MetricSet> = sequences
        .iter()
        .filter_map(|s| s.orientation.as_ref())
        .collect();
    Ok(Aggregate {
        sequences: sequences.len(),
        position: aggregate_set(protocol, &position)?
            .ok_or_else(|| Error::invalid("nothing to aggregate: no sequences"))?,
        orientation: aggregate_set(protocol, &orientation)?,
    })
}

fn aggregate_set(protocol: &Protocol, sets: &[&MetricSet]) -> Result<Option<AggregateSet>> {
    let Some(first) = sets.first() else {
        return Ok(None);
    };
    if let Some(other) = sets.iter().find(|s| {
        s.rpe.len() != first.rpe.len()
            || s.rpe
                .iter()
                .zip(&first.rpe)
                .any(|(a, b)| a.delta != b.delta)
    }) {
        return Err(Error::invalid(format!(
            "cannot aggregate sequences evaluated with different RPE deltas ({:?} vs {:?})",
            first.rpe.iter().map(|r| r.delta).collect::<Vec<_>>(),
            other.rpe.iter().map(|r| r.delta).collect::<Vec<_>>()
        )));
    }
    let of = |f: &dyn Fn(&MetricSet) -> f64| -> Summary {
        let values: Vec<f64> = sets.iter().map(|s| f(s)).collect();
        Summary::population(&values).expect("at least one sequence")
    };
    let tlr: Vec<f64> = sets.iter().filter_map(|s| s.tlr).collect();
    let mcs = match protocol.mcs_pooling {
        McsPooling::PerSequence => of(&|s| s.mcs),
        McsPooling::Timesteps => {
            let pooled: Vec<f64> = sets
                .iter()
                .flat_map(|s| s.cosines.iter().copied())
                .collect();
            Summary::sample(&pooled).ok_or_else(|| Error::invalid("MCS: no steps to pool"))?
        }
    };
    Ok(Some(AggregateSet {
        ate: of(&|s| s.ate),
        rte: of(&|s| s.rte),
        rpe: (0..first.rpe.len())
            .map(|k| of(&|s| s.rpe[k].value))
            .collect(),
        tlr: Summary::population(&tlr),
        mcs,
    }))
}
