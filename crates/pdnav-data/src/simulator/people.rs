//! The simulated people: body size and gait parameters that set step frequency, step length,
//! speed and the amplitudes of the gait oscillations.
//!
//! A person walks at a preferred pace (`cadence_hz` steps per second of `step_length_m`); faster
//! or slower walking by a speed factor `k` raises both, cadence as `k^0.45` and step length as
//! `k^0.55` (so speed scales as `k`), the split seen in human walking studies where cadence and
//! step length contribute about equally to speed changes.

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// Share of a speed change carried by the cadence (the rest is step length).
pub const CADENCE_SPEED_EXPONENT: f64 = 0.45;
/// The height the body offsets of the placements are given for (m).
pub const REFERENCE_HEIGHT_M: f64 = 1.75;
/// Pelvis (centre of mass) height as a fraction of body height.
pub const PELVIS_HEIGHT_FRACTION: f64 = 0.53;

/// One simulated walker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Person {
    /// RIDI-style user name (`sim03`): the prefix of the person's sequence names.
    pub name: String,
    pub height_m: f64,
    /// Step length at the preferred pace (m).
    pub step_length_m: f64,
    /// Steps per second at the preferred pace (Hz).
    pub cadence_hz: f64,
    /// Preferred walking speed, `step_length_m × cadence_hz` (m/s).
    pub speed_m_s: f64,
    /// Vertical centre-of-mass amplitude at the preferred pace (m), at step frequency.
    pub bounce_m: f64,
    /// Lateral sway amplitude (m), at half the step frequency (one sway per stride).
    pub sway_m: f64,
    /// Forward surge amplitude (m), at step frequency.
    pub surge_m: f64,
    /// Trunk pitch oscillation amplitude (rad), at step frequency.
    pub trunk_pitch_rad: f64,
    /// Trunk roll oscillation amplitude (rad), at half the step frequency.
    pub trunk_roll_rad: f64,
    /// Pelvis yaw oscillation amplitude (rad), at half the step frequency.
    pub pelvis_yaw_rad: f64,
    /// Forward lean per unit speed (rad per m/s).
    pub lean_rad_per_m_s: f64,
    /// Arm swing amplitude (rad), at half the step frequency.
    pub arm_swing_rad: f64,
    /// Hip flexion amplitude (rad), at half the step frequency.
    pub hip_swing_rad: f64,
}

impl Person {
    /// A person drawn from ranges typical of adult walkers.
    pub fn random<R: Rng>(name: String, rng: &mut R) -> Person {
        let height_m = rng.random_range(1.55..1.95);
        let step_length_m = height_m * rng.random_range(0.38..0.45);
        let cadence_hz = rng.random_range(1.65..2.0);
        Person {
            name,
            height_m,
            step_length_m,
            cadence_hz,
            speed_m_s: step_length_m * cadence_hz,
            bounce_m: rng.random_range(0.018..0.028),
            sway_m: rng.random_range(0.015..0.03),
            surge_m: rng.random_range(0.008..0.016),
            trunk_pitch_rad: rng.random_range(1.0f64..3.0).to_radians(),
            trunk_roll_rad: rng.random_range(1.5f64..3.0).to_radians(),
            pelvis_yaw_rad: rng.random_range(3.0f64..6.0).to_radians(),
            lean_rad_per_m_s: rng.random_range(1.0f64..3.0).to_radians(),
            arm_swing_rad: rng.random_range(20.0f64..35.0).to_radians(),
            hip_swing_rad: rng.random_range(18.0f64..25.0).to_radians(),
        }
    }

    /// Cadence (Hz) and step length (m) when walking `speed_factor` times the preferred speed.
    pub fn pace(&self, speed_factor: f64) -> (f64, f64) {
        (
            self.cadence_hz * speed_factor.powf(CADENCE_SPEED_EXPONENT),
            self.step_length_m * speed_factor.powf(1.0 - CADENCE_SPEED_EXPONENT),
        )
    }

    /// Body size relative to [`REFERENCE_HEIGHT_M`]: scales the placements' body offsets.
    pub fn size(&self) -> f64 {
        self.height_m / REFERENCE_HEIGHT_M
    }

    pub fn pelvis_height_m(&self) -> f64 {
        self.height_m * PELVIS_HEIGHT_FRACTION
    }
}

/// `count` people named `sim01`, `sim02`, …
pub fn simulated_people<R: Rng>(count: usize, rng: &mut R) -> Vec<Person> {
    (1..=count)
        .map(|i| Person::random(format!("sim{i:02}"), rng))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn pace_scales_speed_linearly() {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
        let p = Person::random("sim01".into(), &mut rng);
        let (c, l) = p.pace(1.3);
        assert!((c * l - 1.3 * p.speed_m_s).abs() < 1e-12);
        assert!(c > p.cadence_hz && l > p.step_length_m);
        assert!((0.9..2.0).contains(&p.speed_m_s), "{}", p.speed_m_s);
    }
}
