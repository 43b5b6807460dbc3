//! Summaries over several sequences: mean ± std per sequence, or pooled where a protocol pools.

use serde::Serialize;

use super::evaluate::{MetricSet, SequenceMetrics};
use super::moments::{Stat, StdConvention};
use super::protocol::{McsPooling, Protocol};
use crate::{Error, Result};

/// Summaries of one quantity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AggregateSet {
    pub ate: Stat,
    pub rte: Stat,
    /// One per RPE delta, in the configured order.
    pub rpe: Vec<Stat>,
    /// Over the sequences whose TLR is defined; `None` if none is.
    pub tlr: Option<Stat>,
    pub mcs: Stat,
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
    let of = |f: &dyn Fn(&MetricSet) -> f64| -> Stat {
        let values: Vec<f64> = sets.iter().map(|s| f(s)).collect();
        Stat::of(&values, StdConvention::Population).expect("at least one sequence")
    };
    let tlr: Vec<f64> = sets.iter().filter_map(|s| s.tlr).collect();
    let mcs = match protocol.mcs_pooling {
        McsPooling::PerSequence => of(&|s| s.mcs),
        McsPooling::Timesteps => {
            let pooled: Vec<f64> = sets
                .iter()
                .flat_map(|s| s.cosines.iter().copied())
                .collect();
            Stat::of(&pooled, StdConvention::Sample)
                .ok_or_else(|| Error::invalid("MCS: no steps to pool"))?
        }
    };
    Ok(Some(AggregateSet {
        ate: of(&|s| s.ate),
        rte: of(&|s| s.rte),
        rpe: (0..first.rpe.len())
            .map(|k| of(&|s| s.rpe[k].value))
            .collect(),
        tlr: Stat::of(&tlr, StdConvention::Population),
        mcs,
    }))
}
