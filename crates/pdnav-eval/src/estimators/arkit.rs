//! ADVIO's ARKit track as an estimator: Apple's own visual-inertial odometry, recorded by the
//! phone beside its IMU, a strong non-learned reference for the ADVIO sequences.
//!
//! Its positions (the z-up world of `pdnav_data::loaders::advio::arkit_trajectory`) are taken onto
//! the recording's clock (linear interpolation; held at the first and last tracked pose outside
//! ARKit's span) and differentiated into one velocity per sample; ARKit's orientations are left
//! out (no reading of them keeps "up" on one axis, docs/DATA.md), so the run has no orientation
//! metrics. ARKit's world has its own heading and origin: compare it after the 4-DoF (yaw and
//! translation) alignment, `--align posyaw`.

use nalgebra::Vector3;
use pdnav_core::signal::resample_linear;
use pdnav_data::loaders::advio::arkit_trajectory;
use pdnav_data::loaders::detect::advio_root;
use pdnav_data::{Recording, RECORDING_RATE_HZ};

use crate::estimator::{
    DenseMotion, EstimatorInfo, Motion, MotionEstimator, PredictRequest, Prediction,
};
use crate::{Error, Result};

/// Its label in tables.
pub const ARKIT: &str = "ARKit (the phone's own visual-inertial odometry)";

#[derive(Debug, Clone)]
pub struct ArkitTrack {
    info: EstimatorInfo,
}

impl Default for ArkitTrack {
    fn default() -> Self {
        ArkitTrack {
            info: EstimatorInfo::reference(ARKIT),
        }
    }
}

impl MotionEstimator for ArkitTrack {
    fn info(&self) -> &EstimatorInfo {
        &self.info
    }

    fn covers(&self, recording: &Recording) -> bool {
        advio_folder(recording).is_some()
    }

    /// Fails on a recording that is not an ADVIO sequence with an `arkit.csv`.
    fn predict(&self, recording: &Recording, _: &PredictRequest) -> Result<Prediction> {
        let folder = advio_folder(recording).ok_or_else(|| {
            Error::invalid(format!(
                "{}: ARKit's track exists only for ADVIO sequences",
                recording.metadata.sequence
            ))
        })?;
        let track = arkit_trajectory(&folder)?;
        let (first, last) = (track.t[0], track.t[track.len() - 1]);
        let t: Vec<f64> = recording.t.iter().map(|&t| t.clamp(first, last)).collect();
        let p = resample_linear(&track.t, &track.p, &t)?;
        Ok(Prediction::plain(Motion::Dense(DenseMotion {
            t: recording.t.clone(),
            velocity: central_differences(&p),
            angular_velocity: None,
        })))
    }
}

/// The ADVIO sequence folder a recording was read from.
fn advio_folder(recording: &Recording) -> Option<std::path::PathBuf> {
    recording
        .provenance
        .files
        .iter()
        .find_map(|f| f.ancestors().find_map(advio_root))
}

/// Velocities of positions sampled at the recording rate: central differences, one-sided at the
/// ends.
fn central_differences(p: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            if b == a {
                Vector3::zeros()
            } else {
                (p[b] - p[a]) * RECORDING_RATE_HZ / (b - a) as f64
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_recover_a_constant_velocity() {
        let p: Vec<Vector3<f64>> = (0..10)
            .map(|i| Vector3::new(0.01 * i as f64, -0.02 * i as f64, 0.0))
            .collect();
        for v in central_differences(&p) {
            assert!((v - Vector3::new(1.0, -2.0, 0.0)).norm() < 1e-9);
        }
        assert_eq!(central_differences(&p[..1]), vec![Vector3::zeros()]);
    }
}
