//! The pedestrian IMU simulator: the embedded default data set, so that pdnav trains and
//! evaluates with nothing but the repository (`pdnav simulate --out DIR --minutes N --seed S`).
//!
//! Physics first: each sequence's true motion is built analytically, with exact derivatives
//! ([`kinematics`]), as a chain of moving frames: the walked [`path`] (smooth speed and heading
//! profiles with turns, stops, speed changes and stairs), the [`gait`] cycle of the body (bounce
//! at step frequency, sway at half of it, surge, trunk oscillations), and the device's
//! [`placement`] on the body. The ideal accelerometer and gyroscope are the exact specific force
//! `Rᵀ(a + g ẑ)` and body rate of the device frame; each device's [`sensor`] error model (white
//! noise, bias instability, bias random walk, scale, misalignment, constant bias) gives the
//! measurements, and pdnav's attitude filter ([`crate::attitude`], in the configuration of a
//! phone's own fusion) running on them gives the phone's drifting orientation estimate (the game
//! rotation vector). Several [`people`] with their own gait walk the sequences.
//!
//! The [`dataset`] is written in RIDI's layout ([`writer`]), so the RIDI loader reads it like the
//! real data set, plus `simulation.json` with every sequence's full parameters. Everything is
//! deterministic for a seed.

pub mod dataset;
pub mod gait;
pub mod kinematics;
pub mod path;
pub mod people;
pub mod placement;
pub mod profile;
pub mod sensor;
pub mod sequence;
pub mod writer;

pub use dataset::{
    plan, simulate_dataset, DatasetReport, Manifest, SequenceEntry, SequenceProgress,
    SimulationConfig, MANIFEST_FILE,
};
pub use path::{Activity, Scenario, ScenarioStyle, Segment, Turn};
pub use people::Person;
pub use placement::Placement;
pub use sensor::{DeviceModel, ImuErrors, SensorErrors, DEVICE_MODELS};
pub use sequence::{
    simulate_sequence, SequenceSpec, SimulatedSequence, GRAVITY_M_S2, SIMULATION_RATE_HZ,
};
pub use writer::{sequence_csv, write_ridi_csv};
