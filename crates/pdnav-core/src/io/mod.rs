//! Trajectory files (TUM, CSV) and the location of the shared real data sets.

pub mod csv_export;
pub mod shared_data;
pub mod tum;

pub use csv_export::{write_metrics_csv, write_trajectory_csv, MetricsRow};
pub use tum::{parse_tum, read_tum, write_tum};
