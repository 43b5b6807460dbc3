//! The result of one test sequence: its position and orientation metrics and its overlay track,
//! the unit every table and summary is built from.

use pdnav_core::metrics::SequenceMetrics;
use pdnav_core::trajectory::Trajectory;
use pdnav_core::{Error, Result};
use serde::{Deserialize, Serialize};

use pdnav_core::metrics::Moments;

/// Metrics of one test sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceResult {
    pub dataset: String,
    pub sequence: String,
    /// Matched poses evaluated.
    pub samples: usize,
    pub metrics_3d: PoseMetrics,
    /// The same trajectories projected onto the horizontal plane (orientation = yaw).
    #[serde(default)]
    pub metrics_2d: Option<PoseMetrics>,
    /// Decimated horizontal tracks for the overlay plot.
    #[serde(default)]
    pub overlay: Option<TrajectoryOverlay>,
}

impl SequenceResult {
    /// `dataset/sequence`, as error messages and plot captions name it.
    pub fn name(&self) -> String {
        format!("{}/{}", self.dataset, self.sequence)
    }

    /// Fails on any non-finite metric or overlay coordinate, naming the sequence and the value.
    pub fn validate(&self) -> Result<()> {
        let at = |what: &str| format!("sequence {}: {what}", self.name());
        self.metrics_3d
            .validate()
            .map_err(|e| Error::invalid(at(&format!("3D {e}"))))?;
        if let Some(m) = &self.metrics_2d {
            m.validate()
                .map_err(|e| Error::invalid(at(&format!("2D {e}"))))?;
        }
        if let Some(o) = &self.overlay {
            for (name, track) in [("ground-truth", &o.gt_xy), ("estimated", &o.est_xy)] {
                if let Some(i) = track.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
                    return Err(Error::invalid(at(&format!(
                        "overlay {name} point {i} is not finite"
                    ))));
                }
            }
        }
        Ok(())
    }
}

/// Position (m) and, where both trajectories have it, orientation (rad) metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoseMetrics {
    pub position: MetricSet,
    #[serde(default)]
    pub orientation: Option<MetricSet>,
}

impl PoseMetrics {
    /// Takes over the core's per-sequence metrics (first RPE delta only; MCS step moments kept
    /// so that protocols which pool timesteps can be summarised exactly).
    pub fn from_core(metrics: &SequenceMetrics) -> PoseMetrics {
        PoseMetrics {
            position: MetricSet::from_core(&metrics.position),
            orientation: metrics.orientation.as_ref().map(MetricSet::from_core),
        }
    }

    fn validate(&self) -> std::result::Result<(), String> {
        self.position
            .validate()
            .map_err(|e| format!("position {e}"))?;
        if let Some(o) = &self.orientation {
            o.validate().map_err(|e| format!("orientation {e}"))?;
        }
        Ok(())
    }
}

/// The paper's four metrics (plus an optional RPE) of one quantity of one sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricSet {
    pub ate: f64,
    pub rte: f64,
    /// `None` when the ground truth does not move (or turn).
    pub tlr: Option<f64>,
    pub mcs: f64,
    #[serde(default)]
    pub rpe: Option<f64>,
    /// Count, mean and squared deviations of the per-step cosines behind `mcs`, for pooling.
    #[serde(default)]
    pub mcs_steps: Option<Moments>,
}

impl MetricSet {
    pub fn from_core(m: &pdnav_core::metrics::MetricSet) -> MetricSet {
        MetricSet {
            ate: m.ate,
            rte: m.rte,
            tlr: m.tlr,
            mcs: m.mcs,
            rpe: m.rpe.first().map(|r| r.value),
            mcs_steps: Moments::of(&m.cosines),
        }
    }

    fn validate(&self) -> std::result::Result<(), String> {
        let values = [
            ("ATE", Some(self.ate)),
            ("RTE", Some(self.rte)),
            ("TLR", self.tlr),
            ("MCS", Some(self.mcs)),
            ("RPE", self.rpe),
            ("MCS step mean", self.mcs_steps.map(|m| m.mean)),
            ("MCS step deviations", self.mcs_steps.map(|m| m.m2)),
        ];
        for (name, v) in values {
            if let Some(v) = v.filter(|v| !v.is_finite()) {
                return Err(format!("{name} is not finite ({v})"));
            }
        }
        if self.mcs_steps.is_some_and(|m| m.count == 0) {
            return Err("MCS step moments have a count of 0".to_string());
        }
        Ok(())
    }
}

/// Horizontal ground-truth and estimated tracks, decimated for plotting only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryOverlay {
    pub gt_xy: Vec<[f64; 2]>,
    /// The estimate after the report's alignment, so that the picture matches the numbers.
    pub est_xy: Vec<[f64; 2]>,
}

impl TrajectoryOverlay {
    /// The xy tracks of two trajectories, each thinned to at most `max_points` by keeping every
    /// k-th pose and the last one. Thinning without a low-pass is fine here: the result is only
    /// drawn, never measured.
    pub fn from_trajectories(
        gt: &Trajectory,
        est: &Trajectory,
        max_points: usize,
    ) -> Result<TrajectoryOverlay> {
        if max_points < 2 {
            return Err(Error::invalid(format!(
                "an overlay needs at least 2 points per track, got max_points = {max_points}"
            )));
        }
        let xy = |t: &Trajectory| -> Vec<[f64; 2]> {
            let n = t.p.len();
            let stride = n.div_ceil(max_points - 1).max(1);
            let mut keep: Vec<usize> = (0..n).step_by(stride).collect();
            if n > 0 && keep.last() != Some(&(n - 1)) {
                keep.push(n - 1);
            }
            keep.iter().map(|&i| [t.p[i].x, t.p[i].y]).collect()
        };
        Ok(TrajectoryOverlay {
            gt_xy: xy(gt),
            est_xy: xy(est),
        })
    }
}
