//! Trajectory metrics (ATE, RTE, RPE, TLR, MCS) under named protocols.
//!
//! Pipeline: [`associate`] the two trajectories by timestamp, [`evaluate()`] each pair (which
//! aligns, optionally projects to 2D, and computes every metric the [`Protocol`] defines), then
//! [`aggregate()`] over sequences. docs/PROTOCOLS.md states every formula with its source.

pub mod aggregate;
pub mod association;
pub mod ate;
pub mod evaluate;
pub mod mcs;
pub mod moments;
pub mod protocol;
mod reduction;
pub mod rpe;
pub mod rte;
pub mod tlr;

pub use aggregate::{aggregate, Aggregate, AggregateSet};
pub use association::{associate, Association, DEFAULT_MAX_DT};
pub use evaluate::{evaluate, MetricSet, MetricsConfig, RpeValue, SequenceMetrics};
pub use moments::{Moments, Stat, StdConvention};
pub use protocol::{
    ComponentAxes, Dims, McsPooling, OrientationRte, Protocol, ProtocolName, Reduction, RteWindow,
    ShortSequence, RTE_WINDOW_S,
};
pub use rpe::RpeDelta;
