//! What a caller can choose when loading, shared by every loader.

use crate::recording::OrientationSource;

/// Choices a caller can make when loading.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// The orientation that rotates the IMU into the world frame; `None` takes the dataset's
    /// default, which is what the authors' code uses (ground truth for OxIOD, TLIO and EuRoC;
    /// the device's game rotation vector for RoNIN and RIDI).
    pub orientation: Option<OrientationSource>,
}
