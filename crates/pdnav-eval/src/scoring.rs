//! Scoring: a stitched prediction of one recording against its ground truth, as the report's
//! [`SequenceResult`]. Trajectories are integrated as inference does, except under the `pd-code`
//! protocol, which rebuilds the authors' construction to compare with their numbers: positions
//! by the rectangle rule (`cumsum(v)/fs`) and, for both ground truth and estimate,
//! pseudo-orientations from integrating the world-frame angular velocities with the body-frame
//! rule from the identity (docs/PROTOCOLS.md).

use nalgebra::UnitQuaternion;
use pdnav_core::geometry::align::Alignment;
use pdnav_core::geometry::{
    integrate_angular_velocity, integrate_velocity, AngularVelocityFrame, Integrator,
};
use pdnav_core::metrics::{evaluate, Dims, MetricsConfig, Protocol, ProtocolName, RpeDelta};
use pdnav_core::trajectory::Trajectory;
use pdnav_data::sources::SourcedRecording;
use pdnav_data::RECORDING_RATE_HZ;
use pdnav_report::{PoseMetrics, SequenceResult, TrajectoryOverlay};

use crate::estimator::DenseMotion;
use crate::integration::integrate;
use crate::{Error, Result};

/// Poses per track in the overlay plots.
const OVERLAY_POINTS: usize = 400;

/// How predictions become metrics.
#[derive(Debug, Clone, Copy)]
pub struct Scorer {
    pub protocol: Protocol,
    pub alignment: Alignment,
}

impl Scorer {
    pub fn new(protocol: ProtocolName, alignment: Alignment) -> Scorer {
        Scorer {
            protocol: Protocol::by_name(protocol),
            alignment,
        }
    }

    /// The ground truth and estimated trajectories the protocol compares.
    pub fn trajectories(
        &self,
        r: &SourcedRecording,
        motion: &DenseMotion,
    ) -> Result<(Trajectory, Trajectory)> {
        let no_ground_truth = || Error::invalid(format!("{}: no ground truth", r.path.display()));
        let gt_data = r
            .recording
            .ground_truth
            .as_ref()
            .ok_or_else(no_ground_truth)?;
        if self.protocol.name != ProtocolName::PdCode {
            let gt = r
                .recording
                .ground_truth_trajectory()
                .ok_or_else(no_ground_truth)?;
            return Ok((gt, integrate(motion, &r.recording)?));
        }
        let dt = 1.0 / RECORDING_RATE_HZ;
        let pseudo = |w: &[nalgebra::Vector3<f64>]| {
            integrate_angular_velocity(
                w,
                dt,
                UnitQuaternion::identity(),
                AngularVelocityFrame::Body,
            )
        };
        let gt = Trajectory::new(
            motion.t.clone(),
            gt_data.position.clone(),
            Some(pseudo(&gt_data.angular_velocity)),
        )?;
        let est = Trajectory::new(
            motion.t.clone(),
            integrate_velocity(
                &motion.velocity,
                dt,
                gt_data.position[0],
                Integrator::Rectangle,
            ),
            motion.angular_velocity.as_deref().map(pseudo),
        )?;
        Ok((gt, est))
    }

    /// 3D and 2D metrics of `motion` on `r`, with the overlay track when `overlay`.
    pub fn score(
        &self,
        r: &SourcedRecording,
        motion: &DenseMotion,
        overlay: bool,
    ) -> Result<SequenceResult> {
        let (gt, est) = self.trajectories(r, motion)?;
        let config = |dims| MetricsConfig {
            protocol: self.protocol,
            alignment: self.alignment,
            dims,
            rpe_deltas: vec![RpeDelta::Frames(1)],
            rpe_all_pairs: false,
        };
        let name = &r.recording.metadata.sequence;
        let in_sequence =
            |e: pdnav_core::Error| Error::invalid(format!("{} ({}): {e}", name, r.path.display()));
        let m3 = evaluate(&gt, &est, &config(Dims::Xyz)).map_err(in_sequence)?;
        let m2 = evaluate(&gt, &est, &config(Dims::Xy)).map_err(in_sequence)?;
        let overlay = if overlay {
            Some(TrajectoryOverlay::from_trajectories(
                &gt,
                &m3.alignment.apply(&est),
                OVERLAY_POINTS,
            )?)
        } else {
            None
        };
        Ok(SequenceResult {
            dataset: r.dataset.clone(),
            sequence: if name.is_empty() {
                r.path.display().to_string()
            } else {
                name.clone()
            },
            samples: m3.poses,
            metrics_3d: PoseMetrics::from_core(&m3),
            metrics_2d: Some(PoseMetrics::from_core(&m2)),
            overlay,
        })
    }
}
