//! Trajectory files (TUM, CSV) and the location of the shared real data sets.

pub mod shared_data;
