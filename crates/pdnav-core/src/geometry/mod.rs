//! Geometry on nalgebra: quaternion conventions, rotation of series, angular velocity,
//! integration and trajectory alignment. One concern per file.
