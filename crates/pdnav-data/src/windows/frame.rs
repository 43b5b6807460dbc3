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

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::rotation::rotate_yaw;
use super::window::{channels, Window};
use crate::Recording;

#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::Display,
    strum::VariantArray,
)]
#[serde(rename_all = "kebab-case")]
#[strum(serialize_all = "kebab-case")]
pub enum WindowFrame {
    /// The world frame of the input (the paper's).
    #[default]
    World,
    /// The world frame turned by the device's heading at the window's middle sample.
    Heading,
    /// The device frame: the IMU as measured, no orientation used (IONet's input); the labels
    /// stay in the world frame, so only targets that no yaw changes (IONet's chord length and
    /// heading change) can be learnt from it.
    Body,
}

impl WindowFrame {
    /// The name a configuration file gives it.
    pub fn name(self) -> &'static str {
        self.into()
    }

    /// The rotation about world z (rad) that takes the world frame into this frame for the
    /// window of `length` samples starting at `start`.
    pub fn yaw(self, recording: &Recording, start: usize, length: usize) -> f64 {
        self.yaw_at(recording, start + length / 2)
    }

    /// The rotation about world z (rad) into this frame for a window whose middle sample is
    /// `sample`.
    pub fn yaw_at(self, recording: &Recording, sample: usize) -> f64 {
        match self {
            WindowFrame::World | WindowFrame::Body => 0.0,
            WindowFrame::Heading => -device_heading(&recording.orientation[sample]),
        }
    }

    /// The input series a window of this frame is cut from: specific force and angular rate in
    /// the world frame, or in the device frame for [`WindowFrame::Body`].
    pub fn input_series(self, recording: &Recording) -> [&[Vector3<f64>]; 2] {
        match self {
            WindowFrame::Body => [
                &recording.specific_force_device,
                &recording.angular_rate_device,
            ],
            WindowFrame::World | WindowFrame::Heading => [
                &recording.specific_force_world,
                &recording.angular_rate_world,
            ],
        }
    }

    /// Turns windows just cut from `recording` (inputs and labels) into this frame.
    pub fn apply(self, windows: &mut [Window], recording: &Recording) {
        match self {
            WindowFrame::World => {}
            WindowFrame::Heading => {
                for w in windows {
                    let yaw = self.yaw(recording, w.start, w.length);
                    rotate_yaw(w, yaw);
                }
            }
            WindowFrame::Body => {
                let [force, rate] = self.input_series(recording);
                for w in windows {
                    let range = w.start..w.start + w.length;
                    w.x = channels(&force[range.clone()], &rate[range]);
                }
            }
        }
    }
}

/// The heading (rad, about world z) of a device -> world orientation: the direction of the
/// horizontal projection of the device's x axis.
pub fn device_heading(orientation: &UnitQuaternion<f64>) -> f64 {
    let x = orientation * nalgebra::Vector3::x();
    x.y.atan2(x.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use strum::VariantArray;

    #[test]
    fn names_are_the_configuration_names() {
        let names: Vec<_> = WindowFrame::VARIANTS.iter().map(|f| f.name()).collect();
        assert_eq!(names, ["world", "heading", "body"]);
        for &f in WindowFrame::VARIANTS {
            assert_eq!(f.to_string(), f.name());
            assert_eq!(serde_json::to_string(&f).unwrap(), format!("\"{f}\""));
        }
    }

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
}
