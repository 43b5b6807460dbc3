//! Where the device is carried, and how it moves there: a chain of frames from the walker's body
//! (or, for the trolley, the walker's heading frame) to the device.
//!
//! Device axes are Android's: x to the right of the screen, y to its top, z out of the screen.
//! Body offsets are given for a [`super::people::REFERENCE_HEIGHT_M`] person and scaled by height.
//!
//! | placement | motion |
//! | --- | --- |
//! | handheld | held in front of the chest, screen up and tilted toward the face; slow drift of the hand's pose and a small tremor |
//! | handheld fast | walking fast with the phone in the swinging hand: arm pendulum at stride frequency about the shoulder |
//! | pocket | front trouser pocket: the thigh swings about the hip at stride frequency |
//! | bag | a bag hanging from the shoulder: pendulum (fore-aft at stride, sideways at step frequency), device lying any way inside |
//! | body | strapped to the chest, screen out; breathing |
//! | trolley | lying on a pushed trolley: no gait at all, wheel vibration growing with speed |
//! | head | head-mounted: head bob from the trunk, looking around in yaw and pitch about the neck |

use std::f64::consts::FRAC_PI_2;
use std::str::FromStr;

use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use strum::{EnumProperty, VariantArray};

use super::kinematics::{Jet, Kinematics, Vector3Jet};
use super::path::{PathState, ScenarioStyle};
use super::people::Person;
use super::profile::Oscillation;
use crate::{Error, Result};

/// RMS of the random per-sequence tilt of the device in its holder, about each axis (rad).
const MOUNT_SCATTER_RAD: f64 = 0.08;
/// Trolley handle height above the ground (m), the same for every person.
const TROLLEY_HEIGHT_M: f64 = 0.95;
/// The speed at which the trolley's wheel vibration has its nominal level (m/s).
const TROLLEY_REFERENCE_SPEED_M_S: f64 = 1.2;
/// Band of the trolley wheels' vibration (Hz): under the 40 Hz pass band of the 200 → 100 Hz
/// decimation, so that sampling the analytic motion needs no anti-alias filter, and low enough
/// that the 100 Hz angular-velocity labels still resolve it.
const VIBRATION_BAND_HZ: (f64, f64) = (8.0, 20.0);
/// Band of the hand tremor (Hz).
const TREMOR_BAND_HZ: (f64, f64) = (4.0, 10.0);
/// Band of slow changes of how the device is held or where the head looks (Hz).
const DRIFT_BAND_HZ: (f64, f64) = (0.03, 0.3);
const TERMS: usize = 4;

/// How the device is carried.
///
/// Three names each: the serde name (kebab case) in `simulation.json`, the prompt's name
/// ([`Placement::name`], also what [`str::parse`] reads) and the mount word of RIDI sequence
/// names ([`Placement::ridi_name`], also read).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::Display,
    strum::EnumProperty,
    strum::VariantArray,
)]
#[serde(rename_all = "kebab-case")]
#[strum(serialize_all = "lowercase")]
pub enum Placement {
    Handheld,
    // RIDI's `handheld_speed` variant naming.
    #[strum(serialize = "handheld fast", props(ridi = "handheld_fast"))]
    HandheldFast,
    // RIDI's word for the trouser pocket.
    #[strum(props(ridi = "leg"))]
    Pocket,
    Bag,
    Body,
    Trolley,
    Head,
}

impl Placement {
    /// The prompt's name of the placement.
    pub fn name(self) -> &'static str {
        self.into()
    }

    /// The mount word in a RIDI sequence name `<user>_<mount><n>`: RIDI's own words where RIDI
    /// has the placement (`leg` is its trouser pocket; `handheld_fast` follows its
    /// `handheld_speed` variant naming), no digits, so the trial number can be stripped.
    pub fn ridi_name(self) -> &'static str {
        self.get_str("ridi").unwrap_or(self.name())
    }

    /// How this placement shapes the random scenario: walking fast with the swinging hand, no
    /// stairs with a trolley.
    pub fn scenario_style(self) -> ScenarioStyle {
        match self {
            Placement::HandheldFast => ScenarioStyle {
                speed_factors: (1.2, 1.5),
                stairs: true,
            },
            Placement::Trolley => ScenarioStyle {
                speed_factors: (0.75, 1.1),
                stairs: false,
            },
            _ => ScenarioStyle {
                speed_factors: (0.7, 1.3),
                stairs: true,
            },
        }
    }
}

impl FromStr for Placement {
    type Err = Error;

    /// Reads the prompt's name or the RIDI mount word.
    fn from_str(s: &str) -> Result<Self> {
        Placement::VARIANTS
            .iter()
            .copied()
            .find(|p| p.name() == s || p.ridi_name() == s)
            .ok_or_else(|| {
                Error::invalid(format!(
                    "unknown placement {s:?} (expected one of {})",
                    pdnav_core::names::comma_separated::<Placement>()
                ))
            })
    }
}

/// The rotation whose columns are the device axes `x = y × z`, `y`, `z` in the holder's frame.
fn device_axes(y: Vector3<f64>, z: Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_basis_unchecked(&[y.cross(&z), y, z]))
}

/// A placement's motion for one sequence, with its random details drawn.
#[derive(Debug, Clone)]
pub struct DeviceMotion {
    placement: Placement,
    size: f64,
    arm_swing_rad: f64,
    hip_swing_rad: f64,
    /// Fore-aft and sideways pendulum amplitudes of the bag (rad).
    pendulum_rad: (f64, f64),
    /// Device orientation in its holder, random scatter included.
    mount: UnitQuaternion<f64>,
    /// Small rotations about the holder's x, y, z axes (rad).
    turn: [Oscillation; 3],
    /// Small displacements of the holder along its x, y, z axes (m).
    shift: [Oscillation; 3],
}

impl DeviceMotion {
    pub fn new<R: Rng>(placement: Placement, person: &Person, rng: &mut R) -> DeviceMotion {
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        let none = || {
            [
                Oscillation::none(),
                Oscillation::none(),
                Oscillation::none(),
            ]
        };
        let mut turn = none();
        let mut shift = none();
        let drift = |rng: &mut R, rms_deg: f64| {
            Oscillation::random(
                rng,
                rms_deg.to_radians(),
                DRIFT_BAND_HZ.0,
                DRIFT_BAND_HZ.1,
                TERMS,
            )
        };
        let mount = match placement {
            Placement::Handheld => {
                turn = [drift(rng, 3.0), drift(rng, 2.0), drift(rng, 4.0)];
                shift = [0.004, 0.004, 0.006].map(|rms| {
                    Oscillation::random(rng, rms, DRIFT_BAND_HZ.0, DRIFT_BAND_HZ.1, TERMS)
                });
                // Tremor rides on the slow drift of the pitch (about the body's lateral axis).
                let tremor = Oscillation::random(
                    rng,
                    0.3f64.to_radians(),
                    TREMOR_BAND_HZ.0,
                    TREMOR_BAND_HZ.1,
                    TERMS,
                );
                turn[1] = turn[1].clone().plus(tremor);
                let tilt = rng.random_range(25.0f64..50.0).to_radians();
                // Screen up, top forward, then the top raised toward the face.
                device_axes(x, z) * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt)
            }
            // In the right hand by the side, screen toward the thigh, top forward.
            Placement::HandheldFast => device_axes(x, y),
            Placement::Pocket => {
                // Upright or upside down, screen toward the thigh.
                let up = if rng.random_bool(0.5) { z } else { -z };
                device_axes(up, -x)
            }
            Placement::Bag => {
                let q: [f64; 4] = std::array::from_fn(|_| rng.sample(StandardNormal));
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
            }
            Placement::Body => {
                shift[0] = Oscillation::random(rng, 0.002, 0.2, 0.3, 1);
                device_axes(z, x)
            }
            Placement::Trolley => {
                let vibration = |rng: &mut R, rms: f64| {
                    Oscillation::random(rng, rms, VIBRATION_BAND_HZ.0, VIBRATION_BAND_HZ.1, TERMS)
                };
                // About 0.3 m/s² RMS of vertical vibration, a third of it sideways; a tilt
                // vibration of about 0.01° (0.02 rad/s).
                shift = [
                    vibration(rng, 1.2e-5),
                    vibration(rng, 1.2e-5),
                    vibration(rng, 4e-5),
                ];
                turn = [
                    vibration(rng, 2e-4),
                    vibration(rng, 2e-4),
                    Oscillation::none(),
                ];
                device_axes(x, z)
            }
            Placement::Head => {
                turn = [Oscillation::none(), drift(rng, 6.0), drift(rng, 15.0)];
                device_axes(z, -x)
            }
        };
        let scatter = Vector3::from_fn(|_, _| {
            let n: f64 = rng.sample(StandardNormal);
            n * MOUNT_SCATTER_RAD
        });
        DeviceMotion {
            placement,
            size: person.size(),
            arm_swing_rad: person.arm_swing_rad,
            hip_swing_rad: person.hip_swing_rad,
            pendulum_rad: (
                rng.random_range(5.0f64..12.0).to_radians(),
                rng.random_range(2.0f64..5.0).to_radians(),
            ),
            mount: mount * UnitQuaternion::from_scaled_axis(scatter),
            turn,
            shift,
        }
    }

    /// The highest frequency in the placement's own motion (Hz).
    pub fn max_frequency_hz(&self) -> f64 {
        self.turn
            .iter()
            .chain(&self.shift)
            .map(Oscillation::max_frequency_hz)
            .fold(0.0, f64::max)
    }

    /// The device's motion in the world frame at time `t`, from the walker's heading frame
    /// (`state.frame`) and body (`body`, in the world frame).
    pub fn device(&self, t: f64, state: &PathState, body: &Kinematics) -> Kinematics {
        let s = self.size;
        let at = |x: f64, y: f64, z: f64| {
            Kinematics::translation(Vector3Jet::constant(Vector3::new(x, y, z) * s))
        };
        let rot = |axis: usize, angle: Jet| {
            let axis = match axis {
                0 => Vector3::x_axis(),
                1 => Vector3::y_axis(),
                _ => Vector3::z_axis(),
            };
            Kinematics::rotation(&axis, angle)
        };
        let wobble = |k: &Kinematics, scale: Jet| {
            let shift = Vector3Jet::new(
                scale * self.shift[0].eval(t),
                scale * self.shift[1].eval(t),
                scale * self.shift[2].eval(t),
            );
            k.then(&Kinematics::translation(shift))
                .then(&rot(2, scale * self.turn[2].eval(t)))
                .then(&rot(1, scale * self.turn[1].eval(t)))
                .then(&rot(0, scale * self.turn[0].eval(t)))
        };
        let stride = state.phase * 0.5;
        let g = state.gait;
        let one = Jet::constant(1.0);
        let holder = match self.placement {
            Placement::Handheld => wobble(&body.then(&at(0.30, -0.12, 0.38)), one),
            Placement::HandheldFast => body
                .then(&at(0.0, -0.19, 0.45))
                .then(&rot(
                    1,
                    g * (stride + Jet::constant(FRAC_PI_2)).sin() * self.arm_swing_rad,
                ))
                .then(&at(0.0, 0.0, -0.62)),
            Placement::Pocket => body
                .then(&at(0.0, -0.09, -0.05))
                .then(&rot(1, g * stride.sin() * -self.hip_swing_rad))
                .then(&at(0.07, 0.0, -0.2)),
            Placement::Bag => body
                .then(&at(0.0, -0.2, 0.45))
                .then(&rot(1, g * stride.cos() * self.pendulum_rad.0))
                .then(&rot(0, g * state.phase.sin() * self.pendulum_rad.1))
                .then(&at(0.0, 0.0, -0.45)),
            Placement::Body => wobble(&body.then(&at(0.12, 0.0, 0.35)), one),
            Placement::Trolley => {
                let cart = state
                    .frame
                    .then(&Kinematics::translation(Vector3Jet::constant(
                        Vector3::new(0.55 * s, 0.0, TROLLEY_HEIGHT_M),
                    )));
                wobble(&cart, state.speed * (1.0 / TROLLEY_REFERENCE_SPEED_M_S))
            }
            Placement::Head => {
                wobble(&body.then(&at(0.0, 0.0, 0.6)), one).then(&at(0.08, 0.0, 0.1))
            }
        };
        holder.then(&Kinematics::fixed(self.mount))
    }
}
