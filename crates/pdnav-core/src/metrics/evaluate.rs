//! One sequence: align, project, then every metric of the protocol.

use serde::Serialize;

use super::ate::{orientation_ate, position_ate};
use super::mcs::{displacement_cosines, mean_cosine, rotation_step_cosines};
use super::protocol::{Dims, Protocol};
use super::rpe::{relative_pose_errors, rpe_pairs, RpeDelta};
use super::rte::{orientation_rte, position_rte};
use super::tlr::{orientation_tlr, position_tlr};
use crate::geometry::align::{align_trajectory, Alignment, Similarity};
use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// What to compute and how.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricsConfig {
    pub protocol: Protocol,
    /// Applied to the estimate in 3D before any projection (as evo does).
    pub alignment: Alignment,
    pub dims: Dims,
    /// One RPE per entry, in this order.
    pub rpe_deltas: Vec<RpeDelta>,
    /// RPE over every start index instead of consecutive, non-overlapping pairs.
    pub rpe_all_pairs: bool,
}

impl Default for MetricsConfig {
    /// evo's defaults: Euclidean protocol, no alignment, 3D, RPE over 1 frame.
    fn default() -> Self {
        MetricsConfig {
            protocol: Protocol::euclidean(),
            alignment: Alignment::None,
            dims: Dims::Xyz,
            rpe_deltas: vec![RpeDelta::Frames(1)],
            rpe_all_pairs: false,
        }
    }
}

/// One RPE result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RpeValue {
    pub delta: RpeDelta,
    pub pairs: usize,
    pub value: f64,
}

/// The metrics of one quantity (position in m, or orientation in rad).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricSet {
    pub ate: f64,
    pub rte: f64,
    pub rpe: Vec<RpeValue>,
    /// `None` when the ground truth does not move (or turn).
    pub tlr: Option<f64>,
    pub mcs: f64,
    /// The per-step cosines behind `mcs`, kept for protocols that pool timesteps.
    #[serde(skip)]
    pub cosines: Vec<f64>,
}

/// All metrics of one matched pair of trajectories.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceMetrics {
    /// Matched poses evaluated.
    pub poses: usize,
    /// The transform the alignment applied to the estimate.
    pub alignment: Similarity,
    pub position: MetricSet,
    /// Present when both trajectories have orientations.
    pub orientation: Option<MetricSet>,
}

/// Scores `est` against `gt`, which must already be matched pose by pose (see
/// [`super::associate`]); windows and RPE pairs use the ground-truth timestamps.
///
/// Order: align in 3D, then (for [`Dims::Xy`]) project both onto the xy plane, then compute.
pub fn evaluate(
    gt: &Trajectory,
    est: &Trajectory,
    config: &MetricsConfig,
) -> Result<SequenceMetrics> {
    gt.validate()?;
    est.validate()?;
    if gt.len() != est.len() {
        return Err(Error::invalid(format!(
            "metrics need matched trajectories: ground truth has {} poses, estimate {} \
             (associate them by timestamp first)",
            gt.len(),
            est.len()
        )));
    }
    if gt.len() < 2 {
        return Err(Error::invalid(format!(
            "metrics need at least 2 matched poses, got {}",
            gt.len()
        )));
    }
    let (aligned, similarity) = align_trajectory(gt, est, config.alignment)?;
    let (g, e) = match config.dims {
        Dims::Xy => (gt.projected_xy(), aligned.projected_xy()),
        Dims::Xyz => (gt.clone(), aligned),
    };
    let protocol = &config.protocol;
    let axes = protocol.component_axes.count(config.dims);

    let mut rpe_pos = Vec::with_capacity(config.rpe_deltas.len());
    let mut rpe_rot = Vec::with_capacity(config.rpe_deltas.len());
    for &delta in &config.rpe_deltas {
        let pairs = rpe_pairs(&g.t, delta, config.rpe_all_pairs)?;
        let errors = relative_pose_errors(&g, &e, &pairs);
        rpe_pos.push(RpeValue {
            delta,
            pairs: pairs.len(),
            value: protocol.rpe.reduce(&errors.translation, axes),
        });
        if let Some(angles) = errors.rotation {
            rpe_rot.push(RpeValue {
                delta,
                pairs: pairs.len(),
                value: protocol.rpe.reduce_angles(&angles),
            });
        }
    }

    let cosines = displacement_cosines(&g.p, &e.p);
    let position = MetricSet {
        ate: position_ate(&g.p, &e.p, protocol.ate, axes)?,
        rte: position_rte(&g.p, &e.p, &g.t, protocol, axes)?,
        rpe: rpe_pos,
        tlr: position_tlr(&g.p, &e.p),
        mcs: mean_cosine(&cosines),
        cosines,
    };
    let orientation = match (&g.q, &e.q) {
        (Some(qg), Some(qe)) => {
            let cosines = rotation_step_cosines(qg, qe);
            Some(MetricSet {
                ate: orientation_ate(qg, qe)?,
                rte: orientation_rte(qg, qe, &g.t, protocol)?,
                rpe: rpe_rot,
                tlr: orientation_tlr(qg, qe),
                mcs: mean_cosine(&cosines),
                cosines,
            })
        }
        _ => None,
    };
    let metrics = SequenceMetrics {
        poses: gt.len(),
        alignment: similarity,
        position,
        orientation,
    };
    check_finite(&metrics, gt, est)?;
    Ok(metrics)
}

/// Errors at the first metric that is not finite, naming it and the coordinates behind it:
/// finite but absurd positions (1e300 m) overflow f64 in squared distances, and an infinite
/// ATE must not be printed as a result.
fn check_finite(m: &SequenceMetrics, gt: &Trajectory, est: &Trajectory) -> Result<()> {
    let sets = [
        ("position", Some(&m.position)),
        ("orientation", m.orientation.as_ref()),
    ];
    for (quantity, set) in sets {
        let Some(set) = set else { continue };
        let mut values = vec![
            ("ATE".to_string(), set.ate),
            ("RTE".to_string(), set.rte),
            ("MCS".to_string(), set.mcs),
        ];
        values.extend(set.tlr.map(|v| ("TLR".to_string(), v)));
        values.extend(
            set.rpe
                .iter()
                .map(|r| (format!("RPE ({})", r.delta), r.value)),
        );
        if let Some((name, value)) = values.into_iter().find(|(_, v)| !v.is_finite()) {
            let largest = |t: &Trajectory| t.p.iter().fold(0.0f64, |a, p| a.max(p.amax()));
            return Err(Error::invalid(format!(
                "the {quantity} {name} is {value}: the computation overflowed f64 (the largest \
                 |coordinate| is {:e} m in the ground truth and {:e} m in the estimate); check \
                 the trajectories' values and units",
                largest(gt),
                largest(est)
            )));
        }
    }
    Ok(())
}
