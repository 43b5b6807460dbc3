//! pdnav-filter: TLIO's stochastic-cloning error-state EKF (`../shared/reference/baselines.md`
//! §6.5), propagated with the IMU and updated with window displacements and their covariance from
//! any [`MeasurementSource`]: TLIO's or LLIO's network, PedestrianDiffusion with the covariance of
//! K samples, or ground truth.
//!
//! The state is the IMU state (R world ← body, v, p, b_g, b_a) plus a stochastic clone (R_i, p_i)
//! every `1 / update_freq_hz`. At each new clone j, the source is shown the IMU since the clone i
//! one window earlier, in clone i's gravity-aligned frame with its yaw removed ([`LocalWindow`]),
//! and its displacement updates the clones; then every clone up to i is marginalised.
//!
//! ```
//! use nalgebra::{Matrix3, UnitQuaternion, Vector3};
//! use pdnav_filter::{
//!     run, EkfConfig, ImuSample, Initialization, LocalWindow, Measurement, MeasurementSource,
//!     NavState, Result,
//! };
//!
//! /// Walking at 1 m/s along the heading of clone i.
//! struct Forward;
//!
//! impl MeasurementSource for Forward {
//!     fn window_seconds(&self) -> f64 {
//!         1.0
//!     }
//!     fn sample_rate_hz(&self) -> f64 {
//!         100.0
//!     }
//!     fn measure(&mut self, _window: &LocalWindow) -> Result<Option<Measurement>> {
//!         Ok(Some(Measurement {
//!             displacement: Vector3::x(),
//!             covariance: Matrix3::identity() * 1e-4,
//!         }))
//!     }
//! }
//!
//! // A level IMU moving at a constant 1 m/s along x, at 100 Hz for 5 s.
//! let samples: Vec<ImuSample> = (0..=500)
//!     .map(|k| ImuSample {
//!         t: k as f64 / 100.0,
//!         gyro: Vector3::zeros(),
//!         acc: Vector3::new(0.0, 0.0, 9.81),
//!     })
//!     .collect();
//! let start = NavState {
//!     velocity: Vector3::x(),
//!     ..NavState::at_rest(UnitQuaternion::identity())
//! };
//! let init = Initialization::State(start);
//! let track = run(&samples, &init, &EkfConfig::default(), &mut Forward)?;
//! let end = track.points.last().unwrap();
//! assert!((end.position - Vector3::new(5.0, 0.0, 0.0)).norm() < 1e-9);
//! assert_eq!(track.counters().applied, 81); // one per clone from t = 1 s to 5 s
//! # Ok::<(), pdnav_filter::Error>(())
//! ```

pub mod config;
pub mod error;
mod imu;
mod init;
pub mod measurement;
mod propagation;
mod so3;
mod state;
pub mod tracker;
pub mod update;

pub use config::{EkfConfig, GateRecovery, ImuInterpolation, WindowRotation};
pub use error::{Error, Result};
pub use imu::ImuSample;
pub use init::{Initialization, ReferenceTrajectory};
pub use measurement::{LocalWindow, Measurement, MeasurementSource};
pub use state::NavState;
pub use tracker::{run, Block, Counters, Track, TrackPoint, UpdateRecord};
pub use update::UpdateOutcome;
