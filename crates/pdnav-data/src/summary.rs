//! A plain, serialisable description of a recording: what `pdnav inspect` prints.

use std::path::PathBuf;

use serde::Serialize;

use crate::recording::{CalibrationMethod, Metadata, OrientationSource, Recording, Repair};

/// The numbers `pdnav inspect` reports for one recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingSummary {
    pub dataset: String,
    pub sequence: String,
    pub samples: usize,
    /// Measured from the timestamps (intervals per second).
    pub rate_hz: f64,
    pub duration_s: f64,
    /// Ground-truth path length; `None` without ground truth.
    pub path_length_m: Option<f64>,
    /// Mean world-frame specific force [x, y, z] (m/s²).
    pub mean_world_specific_force: [f64; 3],
    pub orientation_source: OrientationSource,
    pub native_rate_hz: f64,
    pub calibration: CalibrationSummary,
    pub metadata: Metadata,
    pub repairs: Vec<Repair>,
    /// What the input lacked and what was done instead.
    pub notes: Vec<String>,
    pub files: Vec<PathBuf>,
}

/// The calibration that was found or given.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationSummary {
    /// `dataset` (given) or `estimated` (fitted to the data).
    pub method: &'static str,
    /// IMU -> body rotation as [w, x, y, z].
    pub imu_to_body_wxyz: [f64; 4],
    /// Its rotation angle (degrees).
    pub imu_to_body_angle_deg: f64,
    pub imu_lag_s: f64,
    pub lag_samples: Option<i64>,
    pub median_residual_rad_s: Option<f64>,
    pub gyro_bias_body_rad_s: Option<[f64; 3]>,
    pub samples_used: Option<usize>,
    pub samples_excluded: Option<usize>,
}

impl Recording {
    pub fn summary(&self) -> RecordingSummary {
        let cal = &self.provenance.calibration;
        // q and -q are the same rotation; print the one with w >= 0.
        let q = cal.imu_to_body.into_inner();
        let q = if q.w < 0.0 { -q } else { q };
        let fit = match &cal.method {
            CalibrationMethod::Estimated(fit) => Some(fit),
            CalibrationMethod::Dataset => None,
        };
        let duration = self.duration_s();
        let rate_hz = if duration > 0.0 {
            (self.len() - 1) as f64 / duration
        } else {
            0.0
        };
        let f = self.mean_world_specific_force();
        RecordingSummary {
            dataset: self.metadata.dataset.clone(),
            sequence: self.metadata.sequence.clone(),
            samples: self.len(),
            rate_hz,
            duration_s: duration,
            path_length_m: self.path_length_m(),
            mean_world_specific_force: [f.x, f.y, f.z],
            orientation_source: self.orientation_source,
            native_rate_hz: self.provenance.native_rate_hz,
            calibration: CalibrationSummary {
                method: if fit.is_some() {
                    "estimated"
                } else {
                    "dataset"
                },
                imu_to_body_wxyz: [q.w, q.i, q.j, q.k],
                imu_to_body_angle_deg: cal.imu_to_body.angle().to_degrees(),
                imu_lag_s: cal.imu_lag_s,
                lag_samples: fit.map(|f| f.lag_samples),
                median_residual_rad_s: fit.map(|f| f.median_residual_rad_s),
                gyro_bias_body_rad_s: fit.map(|f| {
                    let b = f.gyro_bias_body;
                    [b.x, b.y, b.z]
                }),
                samples_used: fit.map(|f| f.samples_used),
                samples_excluded: fit.map(|f| f.samples_excluded),
            },
            metadata: self.metadata.clone(),
            repairs: self.provenance.repairs.clone(),
            notes: self.provenance.notes.clone(),
            files: self.provenance.files.clone(),
        }
    }
}
