//! The forward (noising) process q(x_t | x₀) and the choice of training timesteps.

use std::fmt;
use std::str::FromStr;

use burn::prelude::*;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use super::schedule::NoiseSchedule;
use crate::error::alternatives;
use crate::spectra::shape;
use crate::{Error, Result};

/// x_t = α_t·x₀ + σ_t·ε with one timestep per sample (`timesteps[b]` for batch row `b`, dim 0).
pub fn add_noise<const D: usize>(
    schedule: &NoiseSchedule,
    x0: Tensor<D>,
    noise: Tensor<D>,
    timesteps: &[usize],
) -> Result<Tensor<D>> {
    let dims = x0.dims();
    shape::check_same("add_noise: noise", noise.dims(), "x0", dims)?;
    if timesteps.len() != dims[0] {
        return Err(Error::invalid_input(format!(
            "add_noise: {} timesteps for a batch of {}",
            timesteps.len(),
            dims[0]
        )));
    }
    let alphas = timesteps
        .iter()
        .map(|&t| schedule.alpha(t).map(|v| v as f32))
        .collect::<Result<Vec<f32>>>()?;
    let sigmas = timesteps
        .iter()
        .map(|&t| schedule.sigma(t).map(|v| v as f32))
        .collect::<Result<Vec<f32>>>()?;
    let (device, dtype) = (x0.device(), x0.dtype());
    let mut per_sample = [1usize; D];
    per_sample[0] = dims[0];
    let column = |values: Vec<f32>| {
        Tensor::<1>::from_data(TensorData::new(values, [dims[0]]), (&device, dtype))
            .reshape(per_sample)
    };
    Ok(x0 * column(alphas) + noise * column(sigmas))
}

/// How training timesteps are drawn.
///
/// The paper (Algorithm 1) samples t uniformly; the authors' code only ever trains at t = 0
/// (docs/MODEL.md, authors' code §1). The variants keep both so they can be compared, and add one weighted
/// towards the timestep where inference starts.
///
/// Named in kebab case (`"uniform"`, `"zero"`, `"authors-quirk"`, `"terminal-mix"`) by serde and
/// by the text form ([`Display`](fmt::Display) / [`FromStr`]) alike; the text form of
/// `TerminalMix` is `terminal-mix:SHARE`.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, strum::EnumDiscriminants,
)]
#[serde(rename_all = "kebab-case")]
#[strum_discriminants(
    name(TimestepsKind),
    vis(pub(crate)),
    derive(strum::EnumString, strum::IntoStaticStr, strum::VariantNames),
    strum(serialize_all = "kebab-case")
)]
pub enum TrainingTimesteps {
    /// The paper: t ~ U{0, …, T−1} per sample (0-based; the paper's U{1..T}).
    #[default]
    Uniform,
    /// t = 0 for every sample, noised at t = 0: an almost clean target (ᾱ₀ ≈ 0.99996).
    Zero,
    /// What the authors' training really fed the network: the timestep embedding gets t = 0, but
    /// diffusers' `add_noise` called before `set_timesteps` looks the noise level up by position in
    /// the reversed list [T−1, …, 0], so t = 0 is noised at the *largest* level T−1 (≈ pure noise,
    /// 2.4e-4·x₀ + 1.0·ε). The net thus learns a regression from noise and conditioning to x₀.
    AuthorsQuirk,
    /// A share of the samples at t = T−1, the rest uniform as in the paper. DPM-Solver++ evaluates
    /// the network at T−1 first at any step count, and only there at the default T = 1, while
    /// uniform draws give the near-pure-noise timesteps a few percent of the training: with
    /// little compute the one-step path is the least trained one. `terminal_share` in [0, 1]
    /// (0 is `Uniform`; 1 trains only the one-step path, noised correctly unlike `AuthorsQuirk`).
    TerminalMix { terminal_share: f64 },
}

/// One batch of training timesteps.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TimestepDraw {
    /// Timestep given to the network's timestep embedding, per sample.
    pub model: Vec<usize>,
    /// Schedule index whose (α, σ) [`add_noise`] uses, per sample.
    pub noise_level: Vec<usize>,
}

impl TrainingTimesteps {
    /// Draw timesteps for `batch` samples; only `Uniform` and `TerminalMix` consume `rng`.
    pub fn draw<R: Rng + ?Sized>(
        self,
        schedule: &NoiseSchedule,
        batch: usize,
        rng: &mut R,
    ) -> TimestepDraw {
        let last = schedule.num_train_timesteps() - 1;
        // The model is told the timestep its input was noised at.
        let matched = |t: Vec<usize>| TimestepDraw {
            model: t.clone(),
            noise_level: t,
        };
        match self {
            TrainingTimesteps::Uniform => {
                matched((0..batch).map(|_| rng.random_range(0..=last)).collect())
            }
            TrainingTimesteps::Zero => matched(vec![0; batch]),
            TrainingTimesteps::AuthorsQuirk => TimestepDraw {
                model: vec![0; batch],
                noise_level: vec![last; batch],
            },
            TrainingTimesteps::TerminalMix { terminal_share } => matched(
                (0..batch)
                    .map(|_| {
                        if rng.random::<f64>() < terminal_share {
                            last
                        } else {
                            rng.random_range(0..=last)
                        }
                    })
                    .collect(),
            ),
        }
    }

    /// The variant's name, `"uniform"`, ..., `"terminal-mix"` (without the share).
    pub fn name(self) -> &'static str {
        TimestepsKind::from(self).into()
    }

    /// An error unless the variant's parameter is valid.
    pub fn validate(self) -> Result<()> {
        match self {
            TrainingTimesteps::TerminalMix { terminal_share }
                if !(0.0..=1.0).contains(&terminal_share) =>
            {
                Err(Error::invalid_config(format!(
                    "training timesteps {}: terminal_share must be in [0, 1], got \
                     {terminal_share}",
                    self.name()
                )))
            }
            _ => Ok(()),
        }
    }
}

/// `uniform`, `zero`, `authors-quirk` or `terminal-mix:SHARE`.
impl fmt::Display for TrainingTimesteps {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrainingTimesteps::TerminalMix { terminal_share } => {
                write!(f, "{}:{terminal_share}", self.name())
            }
            _ => f.write_str(self.name()),
        }
    }
}

/// The [`Display`](fmt::Display) form, checked with [`TrainingTimesteps::validate`].
impl FromStr for TrainingTimesteps {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        let (name, share) = match s.split_once(':') {
            Some((name, share)) => (name, Some(share)),
            None => (s, None),
        };
        let parsed = match (name.parse::<TimestepsKind>().ok(), share) {
            (Some(TimestepsKind::Uniform), None) => Some(TrainingTimesteps::Uniform),
            (Some(TimestepsKind::Zero), None) => Some(TrainingTimesteps::Zero),
            (Some(TimestepsKind::AuthorsQuirk), None) => Some(TrainingTimesteps::AuthorsQuirk),
            (Some(TimestepsKind::TerminalMix), Some(share)) => share
                .trim()
                .parse::<f64>()
                .ok()
                .map(|terminal_share| TrainingTimesteps::TerminalMix { terminal_share }),
            _ => None,
        };
        let value = parsed.ok_or_else(|| {
            let mix: &str = TimestepsKind::TerminalMix.into();
            let forms: Vec<String> = <TimestepsKind as strum::VariantNames>::VARIANTS
                .iter()
                .map(|&v| {
                    if v == mix {
                        format!("{v}:SHARE")
                    } else {
                        v.to_string()
                    }
                })
                .collect();
            Error::invalid_config(format!(
                "unknown training timesteps '{s}' (expected {})",
                alternatives(&forms)
            ))
        })?;
        value.validate()?;
        Ok(value)
    }
}
