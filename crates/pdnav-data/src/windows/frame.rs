//! The frame a window's xyz triplets are expressed in.
//!
//! The paper (like RoNIN's heading-agnostic frame) feeds the network the gravity-aligned world
//! frame and trains it with random yaw, so it must infer the direction of motion from the
//! signal alone. For a phone whose heading is tied to the walking direction (on a trolley,
//! held in front) that is hard: a trolley rolling straight gives a world-frame window of
//! gravity and wheel vibration, the same for every direction. The heading frame turns each
//! window about world z by the device's heading at its middle sample: still gravity-aligned,
//! but facing where the device faces, so the velocity keeps its direction within the window
//! (TLIO's local gravity-aligned frame, with the device's own yaw). Predictions are turned
//! back before stitching. Random yaw would undo the frame, so the two are not combined.

use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};

use super::window::{Window, AXES};
use super::yaw_augmentation::rotate_yaw;
use crate::Recording;

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WindowFrame {
    /// The world frame of the input (the paper's).
    #[default]
    World,
    /// The world frame turned by the device's heading at the window's middle sample.
    Heading,
}

impl WindowFrame {
    /// The name a configuration file gives it.
    pub fn name(self) -> &'static str {
        match self {
            WindowFrame::World => "world",
            WindowFrame::Heading => "heading",
        }
    }

    /// The rotation about world z (rad) that takes the world frame into this frame for the
    /// window of `length` samples starting at `start`.
    pub fn yaw(self, recording: &Recording, start: usize, length: usize) -> f64 {
        match self {
            WindowFrame::World => 0.0,
            WindowFrame::Heading => -device_heading(&recording.orientation[start + length / 2]),
        }
    }

    /// Turns windows just cut from `recording` (inputs and labels) into this frame.
    pub fn apply(self, windows: &mut [Window], recording: &Recording) {
        if self == WindowFrame::World {
            return;
        }
        for w in windows {
            let yaw = self.yaw(recording, w.start, w.length);
            rotate_yaw(w, yaw);
        }
    }
}

/// The heading (rad, about world z) of a device -> world orientation: the direction of the
/// horizontal projection of the device's x axis.
pub fn device_heading(orientation: &UnitQuaternion<f64>) -> f64 {
    let x = orientation * nalgebra::Vector3::x();
    x.y.atan2(x.x)
}

/// Rotates every xyz triplet of `(3k, length)` row-major channels by `yaw` about z:
/// `(x, y, z) -> (x cos ψ − y sin ψ, x sin ψ + y cos ψ, z)`.
pub fn rotate_triplets(data: &mut [f32], length: usize, yaw: f64) {
    let (sin, cos) = yaw.sin_cos();
    for triplet in data.chunks_exact_mut(AXES * length) {
        let (xs, rest) = triplet.split_at_mut(length);
        for (x, y) in xs.iter_mut().zip(&mut rest[..length]) {
            let (x0, y0) = (f64::from(*x), f64::from(*y));
            *x = (x0 * cos - y0 * sin) as f32;
            *y = (x0 * sin + y0 * cos) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn heading_is_the_yaw_of_the_device_x_axis() {
        // A device yawed by 0.8 rad then tilted about its own x axis keeps its heading.
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.8)
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.5);
        assert!((device_heading(&q) - 0.8).abs() < 1e-12);
        // Pitched by 0.3 rad about its y axis: x still points at 0.8 rad in the horizontal plane.
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.8)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3);
        assert!((device_heading(&q) - 0.8).abs() < 1e-12);
    }

    #[test]
    fn triplets_turn_by_the_rotation_matrix() {
        // Two triplets of length 2: (1, 0, 5) and (0, 2, -1) at both samples.
        let mut data = vec![1.0, 1.0, 0.0, 0.0, 5.0, 5.0, 0.0, 0.0, 2.0, 2.0, -1.0, -1.0];
        rotate_triplets(&mut data, 2, std::f64::consts::FRAC_PI_2);
        let expected = [
            0.0, 0.0, 1.0, 1.0, 5.0, 5.0, -2.0, -2.0, 0.0, 0.0, -1.0, -1.0,
        ];
        for (a, b) in data.iter().zip(expected) {
            assert!((a - b).abs() < 1e-6, "{data:?}");
        }
    }
}
