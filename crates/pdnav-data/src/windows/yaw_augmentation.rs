//! The paper's "North-East rotation" augmentation: a random rotation about the world z axis,
//! applied alike to every xyz triplet of a window's input and labels.
//!
//! Heading is arbitrary in a gravity-aligned world frame, so a yawed copy of a window is an
//! equally valid recording; rotating inputs and labels together keeps every physical relation
//! between them (speeds, vertical components, the yaw rate, a = dv/dt + g) while the network
//! learns to ignore heading (the heading-agnostic frame, HACF). As in the authors' code it is
//! applied to time-domain windows, before the STFT, with yaw ~ U[0, 2π).

use std::f64::consts::TAU;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use super::rotation::rotate_yaw;
use super::window::Window;

/// A seeded source of random yaw rotations: the same seed gives the same rotations in the same
/// order (for a given version of `rand`'s `StdRng`).
#[derive(Debug)]
pub struct YawAugmentation {
    rng: StdRng,
}

impl YawAugmentation {
    pub fn new(seed: u64) -> YawAugmentation {
        YawAugmentation {
            rng: StdRng::seed_from_u64(seed),
        }
    }

    /// Draws yaw ~ U[0, 2π), rotates `window` by it and returns it.
    pub fn apply(&mut self, window: &mut Window) -> f64 {
        let yaw = self.rng.random_range(0.0..TAU);
        rotate_yaw(window, yaw);
        yaw
    }
}
