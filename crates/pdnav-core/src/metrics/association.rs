//! Matching the poses of two trajectories by timestamp.
//!
//! Rule: every estimated pose is paired with the ground-truth pose nearest in time, if that is at
//! most `max_dt` away; a ground-truth pose claimed by several estimated poses keeps only the
//! closest (the earlier one on a tie). Pairs therefore stay one-to-one and in time order. This is
//! evo's nearest-timestamp association (`sync.associate_trajectories`) made strictly one-to-one;
//! the two agree whenever `max_dt` is below half the sample interval.

use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// Default matching tolerance (s): 1 ms, far below the 5–10 ms sample interval of 100–200 Hz
/// data, so a match is the same instant, not a neighbouring sample.
pub const DEFAULT_MAX_DT: f64 = 1e-3;

/// The matched poses: `gt.select(gt_indices)` and `est.select(est_indices)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Association {
    pub gt: Trajectory,
    pub est: Trajectory,
    pub gt_indices: Vec<usize>,
    pub est_indices: Vec<usize>,
    /// Largest |t_est − t_gt| among the pairs (s).
    pub max_abs_dt: f64,
}

/// Pairs the poses of `gt` and `est` (see the module rule). Errors when `max_dt` is negative or
/// not finite, or when no pose matches (the message gives both time ranges).
pub fn associate(gt: &Trajectory, est: &Trajectory, max_dt: f64) -> Result<Association> {
    if !(max_dt.is_finite() && max_dt >= 0.0) {
        return Err(Error::invalid(format!(
            "the matching tolerance must be a finite, non-negative number of seconds, got {max_dt}"
        )));
    }
    let mut pairs: Vec<(usize, usize, f64)> = Vec::new();
    for (i, &te) in est.t.iter().enumerate() {
        let k = gt.t.partition_point(|&tg| tg < te);
        let nearest = [k.checked_sub(1), Some(k)]
            .into_iter()
            .flatten()
            .filter(|&j| j < gt.t.len())
            .map(|j| (j, (gt.t[j] - te).abs()))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((j, dt)) = nearest.filter(|&(_, dt)| dt <= max_dt) else {
            continue;
        };
        match pairs.last_mut() {
            Some(last) if last.1 == j => {
                if dt < last.2 {
                    *last = (i, j, dt);
                }
            }
            _ => pairs.push((i, j, dt)),
        }
    }
    if pairs.is_empty() {
        return Err(Error::invalid(format!(
            "no estimated pose is within {max_dt} s of a ground-truth pose: ground truth spans {}, \
             the estimate {}",
            span(gt),
            span(est)
        )));
    }
    let est_indices: Vec<usize> = pairs.iter().map(|p| p.0).collect();
    let gt_indices: Vec<usize> = pairs.iter().map(|p| p.1).collect();
    Ok(Association {
        gt: gt.select(&gt_indices),
        est: est.select(&est_indices),
        gt_indices,
        est_indices,
        max_abs_dt: pairs.iter().map(|p| p.2).fold(0.0, f64::max),
    })
}

fn span(tr: &Trajectory) -> String {
    match (tr.t.first(), tr.t.last()) {
        (Some(a), Some(b)) => format!("[{a:.6}, {b:.6}] s ({} poses)", tr.len()),
        _ => "nothing (0 poses)".to_string(),
    }
}
