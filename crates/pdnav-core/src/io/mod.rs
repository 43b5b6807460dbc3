//! Files: trajectories (TUM, CSV), JSON, atomic writes, the location of the shared real data sets,
//! and the checks every input file passes (regular UTF-8 text, unit quaternions).

pub mod atomic;
pub mod csv_export;
pub mod json;
pub mod quaternion;
pub mod shared_data;
pub mod text;
pub mod tum;

pub use csv_export::{write_metrics_csv, write_trajectory_csv, MetricsRow};
pub use json::{read_json, write_json};
pub use tum::{parse_tum, read_tum, write_tum};
