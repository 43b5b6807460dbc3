//! [`Recording`]: the one shape every source (dataset loader or simulator) is brought into.
//!
//! A recording is sampled on a uniform [`RECORDING_RATE_HZ`] grid and expressed in a
//! gravity-aligned world frame (z up, heading free). It keeps the IMU both in the device frame (as
//! measured) and in the world frame (what the paper's network sees), the orientation that rotated
//! one into the other and where that orientation came from, optional ground truth with the
//! velocity and angular-velocity labels derived from it, metadata for the text prompt, and the
//! provenance of every number: files, calibration, and each repair made to the input.

use std::path::PathBuf;

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::rotate_series;
use pdnav_core::trajectory::{yaw, Trajectory};
use serde::{Deserialize, Serialize};

use crate::labels::{angular_velocity_labels, velocity_labels};
use crate::{Error, Result};

/// The paper's sample rate: every recording is resampled to it.
pub const RECORDING_RATE_HZ: f64 = pdnav_core::signal::SAMPLE_RATE_HZ;

/// Largest deviation of a sample interval from `1 / RECORDING_RATE_HZ` that still counts as
/// uniform (absolute times of about 1e9 s carry ~1e-7 s of rounding).
pub const GRID_TOLERANCE_S: f64 = 1e-5;

/// Where the orientation that rotates the IMU into the world frame comes from.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::Display,
    strum::EnumString,
    strum::VariantArray,
)]
#[serde(rename_all = "kebab-case")]
#[strum(
    serialize_all = "kebab-case",
    parse_err_ty = Error,
    parse_err_fn = unknown_orientation_source
)]
pub enum OrientationSource {
    /// The phone's own sensor fusion (Android game rotation vector, iOS CoreMotion attitude),
    /// turned about z at the first ground-truth sample so that its heading matches the
    /// ground-truth frame (RoNIN's convention). What a deployed system would have.
    Device,
    /// The ground-truth orientation (motion capture, VIO), as the authors' code uses for OxIOD,
    /// TLIO and EuRoC-like data.
    GroundTruth,
}

impl OrientationSource {
    /// The command-line / JSON name.
    pub fn name(self) -> &'static str {
        self.into()
    }
}

fn unknown_orientation_source(s: &str) -> Error {
    Error::invalid(format!(
        "unknown orientation source {s:?} (expected {})",
        pdnav_core::names::alternatives::<OrientationSource>()
    ))
}

/// Ground truth on the recording's grid, with the labels the network is trained on.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// Positions (m) in the world frame.
    pub position: Vec<Vector3<f64>>,
    /// Orientations device -> world (the IMU's frame, calibration applied).
    pub orientation: Vec<UnitQuaternion<f64>>,
    /// World-frame velocity label (m/s), from the positions ([`velocity_labels`]).
    pub velocity: Vec<Vector3<f64>>,
    /// World-frame angular-velocity label (rad/s), from the orientations
    /// ([`angular_velocity_labels`]).
    pub angular_velocity: Vec<Vector3<f64>>,
}

impl GroundTruth {
    /// Ground truth from poses at times `t`, with both labels derived from them.
    pub fn from_poses(
        t: &[f64],
        position: Vec<Vector3<f64>>,
        orientation: Vec<UnitQuaternion<f64>>,
    ) -> Result<GroundTruth> {
        let velocity = velocity_labels(t, &position)?;
        let angular_velocity = angular_velocity_labels(t, &orientation)?;
        Ok(GroundTruth {
            position,
            orientation,
            velocity,
            angular_velocity,
        })
    }

    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Sum of the distances between consecutive positions (m).
    pub fn path_length_m(&self) -> f64 {
        self.position.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }
}

/// What the text prompt says about a recording; `None` is "unknown".
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Metadata {
    /// Dataset name as the paper writes it (OxIOD, EuRoC, RoNIN, ...).
    pub dataset: String,
    /// The sequence's name within its dataset (e.g. `handheld/data1/imu2`).
    pub sequence: String,
    pub person: Option<String>,
    pub action: Option<String>,
    pub device: Option<String>,
    pub placement: Option<String>,
    pub environment: Option<String>,
    pub annotation: Option<String>,
}

/// How the IMU frame and clock were related to the ground truth's.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Rotation taking IMU-frame vectors into the ground-truth body frame.
    pub imu_to_body: UnitQuaternion<f64>,
    /// IMU delay: the IMU sample taken at ground-truth time `t` carries the stamp
    /// `t + imu_lag_s` in the input files; the recording has been re-paired accordingly.
    pub imu_lag_s: f64,
    pub method: CalibrationMethod,
}

impl Calibration {
    /// No rotation and no lag, as stated by the dataset.
    pub fn from_dataset() -> Calibration {
        Calibration {
            imu_to_body: UnitQuaternion::identity(),
            imu_lag_s: 0.0,
            method: CalibrationMethod::Dataset,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum CalibrationMethod {
    /// Given by the dataset (e.g. EuRoC's ground truth is the IMU's own pose).
    Dataset,
    /// Estimated from the data (see [`CalibrationFit`]).
    Estimated(CalibrationFit),
}

/// Quality of an estimated calibration: gyro against the angular rate of the ground-truth
/// orientations.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationFit {
    /// The lag in samples at the native rate (IMU row `i + lag` pairs with ground-truth row `i`).
    pub lag_samples: i64,
    /// The lags searched, inclusive.
    pub lags_searched: (i64, i64),
    /// Gyro bias seen in the fit, in the body frame (rad/s); reported, not removed.
    pub gyro_bias_body: Vector3<f64>,
    /// Median of |ω_gt − (R ω_gyro + b)| over the samples used (rad/s).
    pub median_residual_rad_s: f64,
    /// Samples used in the fit, and those excluded as suspected ground-truth glitches.
    pub samples_used: usize,
    pub samples_excluded: usize,
}

/// Kinds of repair a loader may make instead of failing; each is documented in docs/DATA.md.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RepairKind {
    /// Empty or NaN values (a short run) interpolated from the neighbouring samples.
    MissingValues,
    /// Rows that repeat the previous row exactly (a dropped sample filled by holding the last
    /// value while synchronising), interpolated instead.
    HeldSamples,
    /// Ground-truth samples inconsistent with the gyro (motion-capture marker swaps), replaced by
    /// interpolation between the consistent neighbours.
    GroundTruthGlitch,
    /// Timestamp gaps longer than 1.5 sample periods, bridged by the resampling.
    TimestampGap,
    /// Rows dropped from the end of the longer of two paired files of unequal length.
    LengthMismatch,
    /// Rows at one end that lost their partner when the calibrated lag re-paired the streams.
    UnpairedByLag,
    /// Ground-truth dropouts too long for plain interpolation (TUM-VI's motion capture losing
    /// the rig for more than 0.05 s), bridged with the IMU: orientations along the gyro, positions
    /// along the world-frame accelerometer, meeting the ground truth at both ends.
    GroundTruthDropout,
    /// Not a repair but a flag: ground-truth spans faster than a pedestrian walks (a vehicle
    /// carrying the rig, whose motion the IMU does not see, or a jump in the ground truth).
    /// Nothing is changed; `samples` counts the flagged ones.
    NonPedestrianSpeed,
}

/// One repair made to the input.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Repair {
    pub kind: RepairKind,
    /// The file whose samples were changed.
    pub file: PathBuf,
    /// Samples affected (at the file's own rate).
    pub samples: usize,
    /// The longest run of consecutive affected samples.
    pub longest_run: usize,
}

/// Where a recording's numbers came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Provenance {
    /// The input files that were read.
    pub files: Vec<PathBuf>,
    /// The IMU's rate in the files (Hz), before resampling to [`RECORDING_RATE_HZ`].
    pub native_rate_hz: f64,
    pub calibration: Calibration,
    pub repairs: Vec<Repair>,
    /// What the input lacked and what was done instead (no orientation recorded: pdnav's
    /// attitude filter; a magnetometer used or not, and why), in words for `pdnav inspect`.
    pub notes: Vec<String>,
}

/// The training labels of a recording, in the world frame of its input
/// ([`Recording::labels_in_input_frame`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Labels {
    /// Velocity (m/s), one per sample.
    pub velocity: Vec<Vector3<f64>>,
    /// Angular velocity (rad/s), one per sample.
    pub angular_velocity: Vec<Vector3<f64>>,
}

/// One recording: 100 Hz, gravity-aligned world frame (z up, heading free).
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Sample times (s), uniform at [`RECORDING_RATE_HZ`].
    pub t: Vec<f64>,
    /// Specific force (m/s², gravity kept: about +9.81 on z at rest) in the world frame.
    pub specific_force_world: Vec<Vector3<f64>>,
    /// Angular rate (rad/s) in the world frame.
    pub angular_rate_world: Vec<Vector3<f64>>,
    /// Specific force (m/s²) in the device (IMU) frame, sign convention of Android (+g up at rest).
    pub specific_force_device: Vec<Vector3<f64>>,
    /// Angular rate (rad/s) in the device frame: the gyroscope.
    pub angular_rate_device: Vec<Vector3<f64>>,
    /// Device -> world orientation that rotated the device-frame series into the world frame.
    pub orientation: Vec<UnitQuaternion<f64>>,
    pub orientation_source: OrientationSource,
    pub ground_truth: Option<GroundTruth>,
    pub metadata: Metadata,
    pub provenance: Provenance,
}

impl Recording {
    /// A checked recording from device-frame IMU samples and the orientation that takes them to
    /// the world frame (the world-frame series are computed here).
    #[allow(clippy::too_many_arguments)]
    pub fn from_device_frame(
        t: Vec<f64>,
        specific_force_device: Vec<Vector3<f64>>,
        angular_rate_device: Vec<Vector3<f64>>,
        orientation: Vec<UnitQuaternion<f64>>,
        orientation_source: OrientationSource,
        ground_truth: Option<GroundTruth>,
        metadata: Metadata,
        provenance: Provenance,
    ) -> Result<Recording> {
        let specific_force_world = rotate_series(&orientation, &specific_force_device)?;
        let angular_rate_world = rotate_series(&orientation, &angular_rate_device)?;
        let recording = Recording {
            t,
            specific_force_world,
            angular_rate_world,
            specific_force_device,
            angular_rate_device,
            orientation,
            orientation_source,
            ground_truth,
            metadata,
            provenance,
        };
        recording.validate()?;
        Ok(recording)
    }

    /// Checks the invariants: equal lengths, finite values, a uniform 100 Hz grid.
    pub fn validate(&self) -> Result<()> {
        let n = self.t.len();
        if n < 2 {
            return Err(Error::invalid(format!(
                "recording {} has {n} samples; at least 2 are needed",
                self.metadata.sequence
            )));
        }
        let vectors = [
            ("specific_force_device", &self.specific_force_device),
            ("angular_rate_device", &self.angular_rate_device),
            ("specific_force_world", &self.specific_force_world),
            ("angular_rate_world", &self.angular_rate_world),
        ];
        let mut series: Vec<(&str, &Vec<Vector3<f64>>)> = vectors.to_vec();
        if let Some(gt) = &self.ground_truth {
            series.extend([
                ("ground_truth.position", &gt.position),
                ("ground_truth.velocity", &gt.velocity),
                ("ground_truth.angular_velocity", &gt.angular_velocity),
            ]);
            if gt.orientation.len() != n {
                return Err(self.length_error("ground_truth.orientation", gt.orientation.len()));
            }
        }
        for (name, s) in series {
            if s.len() != n {
                return Err(self.length_error(name, s.len()));
            }
            if let Some(i) = s.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
                return Err(Error::invalid(format!(
                    "recording {}: {name}[{i}] is not finite",
                    self.metadata.sequence
                )));
            }
        }
        if self.orientation.len() != n {
            return Err(self.length_error("orientation", self.orientation.len()));
        }
        let period = 1.0 / RECORDING_RATE_HZ;
        if let Some(i) = self
            .t
            .windows(2)
            .position(|w| !is_period(w[1] - w[0], period))
        {
            return Err(Error::invalid(format!(
                "recording {}: t[{}] - t[{i}] = {} s is not the {RECORDING_RATE_HZ} Hz period",
                self.metadata.sequence,
                i + 1,
                self.t[i + 1] - self.t[i]
            )));
        }
        Ok(())
    }

    fn length_error(&self, name: &str, len: usize) -> Error {
        Error::invalid(format!(
            "recording {}: {name} has {len} samples, t has {}",
            self.metadata.sequence,
            self.t.len()
        ))
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Time from the first to the last sample (s).
    pub fn duration_s(&self) -> f64 {
        match (self.t.first(), self.t.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// Mean world-frame specific force (m/s²): about (0, 0, 9.81) for a well-aligned recording
    /// that starts and ends at rest.
    pub fn mean_world_specific_force(&self) -> Vector3<f64> {
        let sum: Vector3<f64> = self.specific_force_world.iter().sum();
        sum / self.specific_force_world.len().max(1) as f64
    }

    /// The ground-truth trajectory (positions and device -> world orientations), if any.
    pub fn ground_truth_trajectory(&self) -> Option<Trajectory> {
        self.ground_truth.as_ref().map(|gt| Trajectory {
            t: self.t.clone(),
            p: gt.position.clone(),
            q: Some(gt.orientation.clone()),
        })
    }

    /// The ground-truth velocity and angular velocity expressed in the world frame the IMU series
    /// were rotated into: turned about z by the heading of `R(t) · R_gt(t)⁻¹`, with `R` =
    /// [`Recording::orientation`]. These are the training labels. With the ground-truth
    /// orientation source the two frames are one and the labels are the ground truth's own; with
    /// the device's fused orientation its heading drifts away from the ground truth's, and labels
    /// left in the ground-truth frame would contradict the input they are paired with.
    ///
    /// Only the heading is turned: both world frames are gravity-aligned, so they differ by a
    /// rotation about z. The tilt left in `R · R_gt⁻¹` is the offset between the ground truth's
    /// body (OxIOD: the Vicon markers) and the IMU axes plus attitude error; turning by it too
    /// would leak horizontal motion into the vertical labels, which a model learns as vertical
    /// drift.
    pub fn labels_in_input_frame(&self) -> Option<Labels> {
        let gt = self.ground_truth.as_ref()?;
        if self.orientation_source == OrientationSource::GroundTruth {
            return Some(Labels {
                velocity: gt.velocity.clone(),
                angular_velocity: gt.angular_velocity.clone(),
            });
        }
        let turns: Vec<UnitQuaternion<f64>> = (0..gt.len())
            .map(|k| {
                let heading = yaw(&(self.orientation[k] * gt.orientation[k].inverse()));
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading)
            })
            .collect();
        let turned = |series: &[Vector3<f64>]| -> Vec<Vector3<f64>> {
            turns.iter().zip(series).map(|(q, v)| q * v).collect()
        };
        Some(Labels {
            velocity: turned(&gt.velocity),
            angular_velocity: turned(&gt.angular_velocity),
        })
    }

    /// Ground-truth path length (m), if there is ground truth.
    pub fn path_length_m(&self) -> Option<f64> {
        self.ground_truth.as_ref().map(GroundTruth::path_length_m)
    }
}

/// True when `dt` is finite and within [`GRID_TOLERANCE_S`] of `period` (NaN is never on the grid).
fn is_period(dt: f64, period: f64) -> bool {
    (dt - period).abs() <= GRID_TOLERANCE_S
}
