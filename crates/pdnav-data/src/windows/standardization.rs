//! The paper's global standardisation: one divisor per modality (specific force, angular rate,
//! velocity, angular velocity), applied to the real and imaginary parts of its STFT.
//!
//! The paper says the divisor is "a dataset-wide scaling factor based on the maximum empirical
//! standard deviation observed across all training samples ... of STFT magnitudes × 5"; the
//! authors' code only hard-codes the four numbers ([`Standardization::paper`]) and has no code
//! that computes them. [`Standardization::from_windows`] makes the description precise: for each
//! modality and each of its three axes, the standard deviation of all real and imaginary STFT
//! values of that axis over the training windows, taken about zero (the divisors are applied
//! with mean 0, so the spread that matters is the root mean square); then the largest of the
//! three axes, times the scaling (5 in the paper). Because the STFT is linear, dividing the
//! time-domain window by the same constants is equivalent.
//!
//! This is the data-side source of truth; it is plain serde data so that it can be saved next to
//! a checkpoint and read back by the model.

use std::path::Path;

use pdnav_core::signal::Stft;
use serde::{Deserialize, Serialize};

use super::window::{Window, AXES, CHANNELS};
use crate::{Error, Result};

/// The paper's factor on every standard deviation ("scaled 5× to maximise dynamic range").
pub const PAPER_STD_SCALING: f32 = 5.0;
/// The authors' standard deviations before scaling (specific force m/s², angular rate rad/s,
/// velocity m/s, angular velocity rad/s).
pub const PAPER_ACC_STD: f64 = 5.782_184_123_992_92;
pub const PAPER_GYRO_STD: f64 = 2.383_342_266_082_764;
pub const PAPER_VEL_STD: f64 = 13.152_312_278_747_56;
pub const PAPER_ANG_VEL_STD: f64 = 2.802_832_841_873_169;

/// Divisors: `normalised = physical / divisor`, per modality.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Standardization {
    /// Input channels 0-2, specific force (m/s²).
    pub acc: f32,
    /// Input channels 3-5, angular rate (rad/s).
    pub gyro: f32,
    /// Label channels 0-2, velocity (m/s).
    pub vel: f32,
    /// Label channels 3-5, angular velocity (rad/s).
    pub ang_vel: f32,
}

impl Standardization {
    /// The authors' constants: 28.911, 11.917, 65.762 and 14.014 (std × 5).
    pub fn paper() -> Standardization {
        let scaled = |std: f64| (std * f64::from(PAPER_STD_SCALING)) as f32;
        Standardization {
            acc: scaled(PAPER_ACC_STD),
            gyro: scaled(PAPER_GYRO_STD),
            vel: scaled(PAPER_VEL_STD),
            ang_vel: scaled(PAPER_ANG_VEL_STD),
        }
    }

    /// The divisors of a labelled training set (see the module notes): per modality, the
    /// largest over its axes of the zero-mean standard deviation of the real and imaginary
    /// STFT values, times `scaling`.
    pub fn from_windows<'a>(
        windows: impl IntoIterator<Item = &'a Window>,
        stft: &Stft,
        scaling: f32,
    ) -> Result<Standardization> {
        if !(scaling.is_finite() && scaling > 0.0) {
            return Err(Error::invalid(format!(
                "standardisation scaling must be finite and positive, got {scaling}"
            )));
        }
        // Sums of squares per channel: inputs 0..6, labels 6..12.
        let mut squares = [0.0f64; 2 * CHANNELS];
        let mut values_per_channel = 0usize;
        for window in windows {
            let labels = window.y.as_ref().ok_or_else(|| {
                Error::invalid(format!(
                    "window at sample {} of sequence {} ({}) has no labels; standardisation \
                     needs a labelled training set",
                    window.start, window.sequence, window.metadata.sequence
                ))
            })?;
            let spectra = [&window.x, labels]
                .into_iter()
                .map(|data| stft.forward_batch(data, CHANNELS, window.length))
                .collect::<pdnav_core::Result<Vec<_>>>()
                .map_err(|e| {
                    Error::invalid(format!(
                        "STFT of the window at sample {} of sequence {}: {e}",
                        window.start, window.sequence
                    ))
                })?;
            for (sum, spectrum) in squares.iter_mut().zip(spectra.iter().flatten()) {
                *sum += spectrum
                    .as_slice()
                    .iter()
                    .map(|c| f64::from(c.re).powi(2) + f64::from(c.im).powi(2))
                    .sum::<f64>();
            }
            values_per_channel += 2 * spectra[0][0].as_slice().len();
        }
        if values_per_channel == 0 {
            return Err(Error::invalid(
                "standardisation needs at least one training window",
            ));
        }
        let divisor = |modality: usize| {
            let channels = &squares[modality * AXES..(modality + 1) * AXES];
            let largest = channels.iter().copied().fold(0.0, f64::max);
            ((largest / values_per_channel as f64).sqrt() * f64::from(scaling)) as f32
        };
        let standardization = Standardization {
            acc: divisor(0),
            gyro: divisor(1),
            vel: divisor(2),
            ang_vel: divisor(3),
        };
        standardization.validate()?;
        Ok(standardization)
    }

    /// One divisor per input channel (specific force xyz, angular rate xyz).
    pub fn input_divisors(&self) -> [f32; CHANNELS] {
        [
            self.acc, self.acc, self.acc, self.gyro, self.gyro, self.gyro,
        ]
    }

    /// One divisor per label channel (velocity xyz, angular velocity xyz).
    pub fn label_divisors(&self) -> [f32; CHANNELS] {
        [
            self.vel,
            self.vel,
            self.vel,
            self.ang_vel,
            self.ang_vel,
            self.ang_vel,
        ]
    }

    /// Every divisor must be finite and positive (a modality that never moved gives 0).
    pub fn validate(&self) -> Result<()> {
        let fields = [
            ("acc", self.acc),
            ("gyro", self.gyro),
            ("vel", self.vel),
            ("ang_vel", self.ang_vel),
        ];
        match fields
            .into_iter()
            .find(|(_, v)| !(v.is_finite() && *v > 0.0))
        {
            Some((name, v)) => Err(Error::invalid(format!(
                "standardisation divisor {name} must be finite and positive, got {v}"
            ))),
            None => Ok(()),
        }
    }

    /// Writes the divisors as JSON (e.g. beside a checkpoint).
    pub fn save(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::file(path, format!("cannot serialise standardisation: {e}")))?;
        std::fs::write(path, text).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads divisors written by [`Standardization::save`], checking them.
    pub fn load(path: &Path) -> Result<Standardization> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let standardization: Standardization = serde_json::from_str(&text)
            .map_err(|e| Error::parse(path, e.line(), format!("standardisation JSON: {e}")))?;
        standardization.validate().map_err(|e| e.with_file(path))?;
        Ok(standardization)
    }
}
