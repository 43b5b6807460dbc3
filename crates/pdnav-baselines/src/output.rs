//! What a baseline emits ([`BaselineOutput`]) and what it is trained against ([`Target`]),
//! batch first. Units per preset: RoNIN ResNet's window value is the mean horizontal velocity
//! (m/s); TLIO's, LLIO's and the PD ports' is the 3-D window displacement (m) with, for TLIO
//! and LLIO, its per-axis log σ (ln m); IONet's is (Δl m, Δψ rad); dense outputs are per-sample
//! velocities (m/s); the 6-DoF IoNet's rotation is a quaternion w, x, y, z that the network does
//! not normalise.

use burn::prelude::*;

/// A network's prediction for a batch of windows.
#[derive(Clone, Debug)]
pub enum BaselineOutput {
    /// One value per window (B, D), and the log σ of each component (B, D) where the network
    /// predicts one.
    Window {
        value: Tensor<2>,
        log_std: Option<Tensor<2>>,
    },
    /// Displacement (B, 3) and rotation quaternion (B, 4).
    Pose {
        displacement: Tensor<2>,
        rotation: Tensor<2>,
    },
    /// One value per sample (B, D, T).
    Dense(Tensor<3>),
}

/// The training target of a batch of windows, shaped as the matching [`BaselineOutput`].
// Tensor handles, one target per batch: not worth boxing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Target {
    Window(Tensor<2>),
    Pose {
        displacement: Tensor<2>,
        rotation: Tensor<2>,
    },
    Dense(Tensor<3>),
}

impl BaselineOutput {
    /// The variant's name, for errors.
    pub(crate) fn kind(&self) -> &'static str {
        match self {
            BaselineOutput::Window { log_std: None, .. } => "a window value",
            BaselineOutput::Window { .. } => "a window value with log σ",
            BaselineOutput::Pose { .. } => "a pose",
            BaselineOutput::Dense(_) => "a dense series",
        }
    }
}

impl Target {
    /// The variant's name, for errors.
    pub(crate) fn kind(&self) -> &'static str {
        match self {
            Target::Window(_) => "a window value",
            Target::Pose { .. } => "a pose",
            Target::Dense(_) => "a dense series",
        }
    }
}
