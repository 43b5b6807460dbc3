//! Relative pose error as evo defines it: E_i = (Q_i⁻¹Q_j)⁻¹(P_i⁻¹P_j) for pose pairs (i, j),
//! with Q the ground truth and P the estimate.
//!
//! Its translation part compares the displacements in each trajectory's own body frame, so it
//! differs from the world-frame RTE whenever the orientations differ. Without orientations the
//! pose is a pure translation and E_i reduces to the world-frame displacement error.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::trajectory::{median_interval, Trajectory};
use crate::{Error, Result};

/// The spacing of the compared pose pairs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RpeDelta {
    /// j = i + n (evo's `--delta n --delta_unit f`).
    Frames(usize),
    /// t_j ≈ t_i + s: the sample nearest to t_i + s, accepted within half the median sample
    /// interval (evo has no time unit).
    Seconds(f64),
}

impl std::fmt::Display for RpeDelta {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RpeDelta::Frames(1) => write!(f, "1 frame"),
            RpeDelta::Frames(n) => write!(f, "{n} frames"),
            RpeDelta::Seconds(s) => write!(f, "{s} s"),
        }
    }
}

/// Index pairs (i, j) for `delta` over timestamps `t`.
///
/// Consecutive pairs (the default, as evo): the next pair starts where the previous one ended, so
/// pairs do not overlap. `all_pairs`: one pair per start index (evo's `--all_pairs`).
/// Errors when no pair fits.
pub fn rpe_pairs(t: &[f64], delta: RpeDelta, all_pairs: bool) -> Result<Vec<(usize, usize)>> {
    let n = t.len();
    let pairs: Vec<(usize, usize)> = match delta {
        RpeDelta::Frames(0) => return Err(Error::invalid("RPE delta must be at least 1 frame")),
        RpeDelta::Frames(d) => {
            let step = if all_pairs { 1 } else { d };
            (0..n)
                .step_by(step)
                .filter(|i| i + d < n)
                .map(|i| (i, i + d))
                .collect()
        }
        RpeDelta::Seconds(s) => {
            if !(s.is_finite() && s > 0.0) {
                return Err(Error::invalid(format!(
                    "RPE delta must be a positive number of seconds, got {s}"
                )));
            }
            let tol = 0.5 * median_interval(t).unwrap_or(0.0);
            let partner = |i: usize| -> Option<usize> {
                let target = t[i] + s;
                let k = t.partition_point(|&x| x < target);
                [k.checked_sub(1), Some(k)]
                    .into_iter()
                    .flatten()
                    .filter(|&j| j < n && j > i)
                    .min_by(|&a, &b| (t[a] - target).abs().total_cmp(&(t[b] - target).abs()))
                    .filter(|&j| (t[j] - target).abs() <= tol)
            };
            if all_pairs {
                (0..n).filter_map(|i| partner(i).map(|j| (i, j))).collect()
            } else {
                let mut pairs = Vec::new();
                let mut i = 0;
                while i < n {
                    match partner(i) {
                        Some(j) => {
                            pairs.push((i, j));
                            i = j;
                        }
                        None => i = t.partition_point(|&x| x < t[i] + s).max(i + 1),
                    }
                }
                pairs
            }
        }
    };
    if pairs.is_empty() {
        return Err(Error::invalid(format!(
            "RPE with delta {delta} has no pose pair in a trajectory of {n} poses spanning {:.3} s",
            t.last().zip(t.first()).map(|(b, a)| b - a).unwrap_or(0.0)
        )));
    }
    Ok(pairs)
}

/// Per-pair relative pose errors.
#[derive(Debug, Clone, PartialEq)]
pub struct RpeErrors {
    /// Translation part of E_i (m).
    pub translation: Vec<Vector3<f64>>,
    /// Rotation angle of E_i (rad), when both trajectories have orientations.
    pub rotation: Option<Vec<f64>>,
}

/// E_i for each pair; full poses when both trajectories have orientations, positions otherwise.
pub fn relative_pose_errors(
    gt: &Trajectory,
    est: &Trajectory,
    pairs: &[(usize, usize)],
) -> RpeErrors {
    match (&gt.q, &est.q) {
        (Some(qg), Some(qe)) => {
            let pose = |p: &Vector3<f64>, q: &UnitQuaternion<f64>| {
                Isometry3::from_parts(Translation3::from(*p), *q)
            };
            let (translation, rotation) = pairs
                .iter()
                .map(|&(i, j)| {
                    let rel_gt = pose(&gt.p[i], &qg[i]).inverse() * pose(&gt.p[j], &qg[j]);
                    let rel_est = pose(&est.p[i], &qe[i]).inverse() * pose(&est.p[j], &qe[j]);
                    let e = rel_gt.inverse() * rel_est;
                    (e.translation.vector, e.rotation.angle())
                })
                .unzip();
            RpeErrors {
                translation,
                rotation: Some(rotation),
            }
        }
        _ => RpeErrors {
            translation: pairs
                .iter()
                .map(|&(i, j)| (est.p[j] - est.p[i]) - (gt.p[j] - gt.p[i]))
                .collect(),
            rotation: None,
        },
    }
}
