//! Turning a phone's own fused orientation (Android game rotation vector) about the vertical so
//! that its heading matches the ground truth's at one instant.
//!
//! Both world frames are gravity-aligned (z up), so only the heading is free between them. The
//! datasets' own convention (RoNIN's `init_rotor`, RIDI's `ori[0] · rv[0]*`) applies the full
//! offset rotation; its tilt is the two sources' disagreement at that one instant (or a
//! calibration error), not a frame difference, and applying it would tilt every world-frame
//! vector of the recording. Only its rotation about z is kept here.

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::trajectory::yaw;

/// `heading(offset) · q` for every `q`, where `heading` keeps only the rotation about z of
/// `offset` (the device -> ground-truth-world alignment at one instant).
pub(crate) fn align_heading(
    device: &[UnitQuaternion<f64>],
    offset: &UnitQuaternion<f64>,
) -> Vec<UnitQuaternion<f64>> {
    let heading = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw(offset));
    device.iter().map(|q| heading * q).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_heading_and_drops_the_tilt() {
        let yaw_only = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.7);
        let tilt = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.05);
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, -0.2, 1.0));
        let out = align_heading(&[q], &(yaw_only * tilt));
        // The tilt of the device orientation is untouched: gravity stays where the phone put it.
        assert!(((out[0] * q.inverse()) * Vector3::z() - Vector3::z()).norm() < 1e-12);
        assert!((yaw(&(out[0] * q.inverse())) - 0.7).abs() < 1e-12);
    }
}
