//! The gait cycle: how the body (pelvis frame: x forward, y left, z up) moves about the walker's
//! ground point.
//!
//! With the gait phase `φ` (2π per step, 0 at heel strike) and the gait amplitude `g` (0 when
//! standing, 1 at the preferred pace):
//! * vertical bounce `−b g (cos φ + h cos 2φ)`: lowest at heel strike, once per step;
//! * forward surge `u g sin φ`: slowest at mid-stance, when the body is highest;
//! * lateral sway `w g sin(φ/2)`: once per stride, over the stance foot;
//! * trunk pitch (per step) and roll, pelvis yaw (per stride), plus a forward lean with speed.

use nalgebra::Vector3;

use super::kinematics::{Jet, Kinematics, Vector3Jet};
use super::path::PathState;
use super::people::Person;

/// Second-harmonic share of the vertical bounce (the double-hump of the ground reaction force).
pub const BOUNCE_SECOND_HARMONIC: f64 = 0.1;

/// The body's motion for one person.
#[derive(Debug, Clone, PartialEq)]
pub struct Gait {
    pelvis_height_m: f64,
    bounce_m: f64,
    surge_m: f64,
    sway_m: f64,
    trunk_pitch_rad: f64,
    trunk_roll_rad: f64,
    pelvis_yaw_rad: f64,
    lean_rad_per_m_s: f64,
}

impl Gait {
    pub fn new(person: &Person) -> Gait {
        Gait {
            pelvis_height_m: person.pelvis_height_m(),
            bounce_m: person.bounce_m,
            surge_m: person.surge_m,
            sway_m: person.sway_m,
            trunk_pitch_rad: person.trunk_pitch_rad,
            trunk_roll_rad: person.trunk_roll_rad,
            pelvis_yaw_rad: person.pelvis_yaw_rad,
            lean_rad_per_m_s: person.lean_rad_per_m_s,
        }
    }

    /// The pelvis frame relative to the walker's heading frame at ground level.
    pub fn body(&self, state: &PathState) -> Kinematics {
        let g = state.gait;
        let step = state.phase;
        let stride = step * 0.5;
        let bounce = (step.cos() + (step * 2.0).cos() * BOUNCE_SECOND_HARMONIC) * -self.bounce_m;
        let offset = Vector3Jet::new(
            g * step.sin() * self.surge_m,
            g * stride.sin() * self.sway_m,
            g * bounce + Jet::constant(self.pelvis_height_m),
        );
        let yaw = g * stride.cos() * self.pelvis_yaw_rad;
        let pitch = state.speed * self.lean_rad_per_m_s + g * step.sin() * self.trunk_pitch_rad;
        let roll = g * stride.sin() * -self.trunk_roll_rad;
        Kinematics::translation(offset)
            .then(&Kinematics::rotation(&Vector3::z_axis(), yaw))
            .then(&Kinematics::rotation(&Vector3::y_axis(), pitch))
            .then(&Kinematics::rotation(&Vector3::x_axis(), roll))
    }
}
