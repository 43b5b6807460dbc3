//! Mean ± std over sequences, per data set and in total, as the report's tables show them.
//!
//! The tables default to the sample std (n − 1); the `pd-code` protocol takes the population
//! std (n) to reproduce the authors' numbers ([`StdConvention`]). MCS can instead be pooled over
//! every timestep of every sequence (the authors' choice, with torch's sample std); that needs
//! the per-step [`Moments`] of each sequence.

use pdnav_core::metrics::{McsPooling, Protocol, ProtocolName};
pub use pdnav_core::metrics::{Moments, Stat, StdConvention};
use pdnav_core::{Error, Result};
use serde::{Deserialize, Serialize};

use crate::sequence::{MetricSet, PoseMetrics, SequenceResult};

/// How per-sequence metrics become table entries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Aggregation {
    pub std: StdConvention,
    pub mcs: McsPooling,
}

impl Default for Aggregation {
    /// Sample std over sequences, one MCS per sequence.
    fn default() -> Self {
        Aggregation {
            std: StdConvention::Sample,
            mcs: McsPooling::PerSequence,
        }
    }
}

impl Aggregation {
    /// The aggregation a protocol implies: its own MCS pooling, and the population std for
    /// `pd-code` (to match the authors' numbers), the sample std otherwise.
    pub fn for_protocol(protocol: &Protocol) -> Aggregation {
        Aggregation {
            std: match protocol.name {
                ProtocolName::PdCode => StdConvention::Population,
                _ => StdConvention::Sample,
            },
            mcs: protocol.mcs_pooling,
        }
    }

    /// One line for table captions.
    pub fn describe(&self) -> String {
        let mcs = match self.mcs {
            McsPooling::PerSequence => "MCS per sequence",
            McsPooling::Timesteps => "MCS pooled over all timesteps (sample std)",
        };
        format!("mean ± {} over sequences; {mcs}", self.std.describe())
    }
}

/// Summaries of one quantity's metrics over sequences.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummarySet {
    pub ate: Stat,
    pub rte: Stat,
    /// Over the sequences whose TLR is defined.
    pub tlr: Option<Stat>,
    pub mcs: Stat,
    #[serde(default)]
    pub rpe: Option<Stat>,
}

/// Position and orientation summaries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseSummary {
    pub position: SummarySet,
    /// Over the sequences that have orientation metrics.
    pub orientation: Option<SummarySet>,
}

/// One row group of the paper's tables: a data set (or the total) over its sequences.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetSummary {
    pub dataset: String,
    pub n_sequences: usize,
    /// Matched poses over all its sequences.
    pub samples: usize,
    pub summary_3d: PoseSummary,
    /// Over the sequences that have 2D metrics.
    pub summary_2d: Option<PoseSummary>,
}

/// The name of the all-sequences summary.
pub const TOTAL: &str = "Total";

/// Per-data-set summaries (in order of first appearance) and the total over all sequences.
pub fn summarize_by_dataset(
    sequences: &[SequenceResult],
    aggregation: &Aggregation,
) -> Result<(Vec<DatasetSummary>, DatasetSummary)> {
    let mut names: Vec<&str> = Vec::new();
    for s in sequences {
        s.validate()?;
        if !names.contains(&s.dataset.as_str()) {
            names.push(&s.dataset);
        }
    }
    let per_dataset = names
        .iter()
        .map(|&name| {
            let members: Vec<&SequenceResult> =
                sequences.iter().filter(|s| s.dataset == name).collect();
            summarize(name, &members, aggregation)
        })
        .collect::<Result<Vec<_>>>()?;
    let all: Vec<&SequenceResult> = sequences.iter().collect();
    Ok((per_dataset, summarize(TOTAL, &all, aggregation)?))
}

/// The summary of `sequences` under the name `dataset`.
pub fn summarize(
    dataset: &str,
    sequences: &[&SequenceResult],
    aggregation: &Aggregation,
) -> Result<DatasetSummary> {
    let d3: Vec<&PoseMetrics> = sequences.iter().map(|s| &s.metrics_3d).collect();
    let d2: Vec<&PoseMetrics> = sequences
        .iter()
        .filter_map(|s| s.metrics_2d.as_ref())
        .collect();
    let at = |e: Error, what: &str| Error::invalid(format!("{dataset}, {what}: {e}"));
    let summary_3d = summarize_pose(&d3, aggregation)
        .map_err(|e| at(e, "3D"))?
        .ok_or_else(|| Error::invalid(format!("{dataset}: no sequences to summarise")))?;
    Ok(DatasetSummary {
        dataset: dataset.to_string(),
        n_sequences: sequences.len(),
        samples: sequences.iter().map(|s| s.samples).sum(),
        summary_3d,
        summary_2d: summarize_pose(&d2, aggregation).map_err(|e| at(e, "2D"))?,
    })
}

fn summarize_pose(
    poses: &[&PoseMetrics],
    aggregation: &Aggregation,
) -> Result<Option<PoseSummary>> {
    let position: Vec<&MetricSet> = poses.iter().map(|p| &p.position).collect();
    let orientation: Vec<&MetricSet> = poses
        .iter()
        .filter_map(|p| p.orientation.as_ref())
        .collect();
    let Some(position) = summarize_set(&position, aggregation)? else {
        return Ok(None);
    };
    Ok(Some(PoseSummary {
        position,
        orientation: summarize_set(&orientation, aggregation)?,
    }))
}

/// Mean ± std of each metric over `sets`; `None` for no sets.
pub fn summarize_set(sets: &[&MetricSet], aggregation: &Aggregation) -> Result<Option<SummarySet>> {
    let std = aggregation.std;
    let of = |f: fn(&MetricSet) -> Option<f64>| -> Option<Stat> {
        let values: Vec<f64> = sets.iter().filter_map(|s| f(s)).collect();
        Stat::of(&values, std)
    };
    let (Some(ate), Some(rte), Some(mcs_per_sequence)) = (
        of(|s| Some(s.ate)),
        of(|s| Some(s.rte)),
        of(|s| Some(s.mcs)),
    ) else {
        return Ok(None);
    };
    let mcs = match aggregation.mcs {
        McsPooling::PerSequence => mcs_per_sequence,
        McsPooling::Timesteps => {
            let pooled = sets.iter().try_fold(None::<Moments>, |acc, s| {
                let m = s.mcs_steps.ok_or_else(|| {
                    Error::invalid(
                        "MCS pooled over timesteps needs the per-step moments of every sequence \
                         (MetricSet::mcs_steps), but one has none",
                    )
                })?;
                Ok::<_, Error>(Some(acc.map_or(m, |a| a.merge(m))))
            })?;
            // `sets` is not empty here, so `pooled` is always `Some`.
            pooled.map_or(mcs_per_sequence, |m| m.stat(StdConvention::Sample))
        }
    };
    Ok(Some(SummarySet {
        ate,
        rte,
        tlr: of(|s| s.tlr),
        mcs,
        rpe: of(|s| s.rpe),
    }))
}

impl DatasetSummary {
    /// Fails on a non-finite statistic.
    pub fn validate(&self) -> Result<()> {
        let sets = [Some(&self.summary_3d), self.summary_2d.as_ref()]
            .into_iter()
            .flatten()
            .flat_map(|p| [Some(&p.position), p.orientation.as_ref()])
            .flatten();
        for set in sets {
            let stats = [
                Some(set.ate),
                Some(set.rte),
                set.tlr,
                Some(set.mcs),
                set.rpe,
            ];
            if let Some(s) = stats
                .iter()
                .flatten()
                .find(|s| !(s.mean.is_finite() && s.std.is_finite()))
            {
                return Err(Error::invalid(format!(
                    "non-finite summary {} ± {}",
                    s.mean, s.std
                )));
            }
        }
        Ok(())
    }
}
