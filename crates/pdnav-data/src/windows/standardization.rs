//! The paper's global standardisation: one divisor per modality (specific force, angular rate,
//! velocity, angular velocity), applied to the real and imaginary parts of its STFT.
//!
//! The paper calls its method "Global Max Std": "a dataset-wide scaling factor based on the
//! maximum empirical standard deviation observed across all training samples", "of STFT
//! magnitudes × 5". The authors' code only hard-codes the four numbers
//! ([`Standardization::paper`]); nothing in it computes them. [`Standardization::from_windows`]
//! reads the description element-wise: every real and imaginary value of the spectrum (channel,
//! bin, frame, part) is one feature; its standard deviation is taken across the training
//! windows, about that feature's own mean; a modality's divisor is the largest of its features'
//! standard deviations, times the scaling (5 in the paper).
//!
//! The element-wise reading is the one whose magnitudes fit the paper's numbers. Gravity, a
//! constant DC value on world z, is removed as that feature's mean, so the specific-force
//! divisor measures motion, not gravity. With the yaw augmentation the velocity's DC features
//! have standard deviation `15 × rms speed / √2` (the Hann window sums to 15): the paper's
//! 13.15 is a walk at about 1.24 m/s. Pooling all values of an axis instead lets gravity
//! dominate the specific-force divisor and makes the velocity divisor far smaller than the
//! paper's.
//!
//! Pass the windows as the network sees them (yaw-augmented): the horizontal statistics depend
//! on the heading distribution.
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
    /// largest standard deviation across `windows` of any real or imaginary STFT value of its
    /// channels, times `scaling`. All windows must have the same length.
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
        let mut stats: Option<(usize, FeatureMoments)> = None;
        for window in windows {
            let labels = window.y.as_ref().ok_or_else(|| {
                Error::invalid(format!(
                    "window at sample {} of sequence {} ({}) has no labels; standardisation \
                     needs a labelled training set",
                    window.start, window.sequence, window.metadata.sequence
                ))
            })?;
            let (length, moments) = stats.get_or_insert_with(|| {
                let features = CHANNELS * 2 * stft.bins() * stft.frames_for(window.length);
                (window.length, FeatureMoments::new(2 * features))
            });
            if window.length != *length {
                return Err(Error::invalid(format!(
                    "window at sample {} of sequence {} has {} samples, the first window \
                     {length}; standardisation needs windows of one length",
                    window.start, window.sequence, window.length
                )));
            }
            let mut features = Vec::with_capacity(moments.len());
            for data in [&window.x, labels] {
                let spectra = stft
                    .forward_batch(data, CHANNELS, window.length)
                    .map_err(|e| {
                        Error::invalid(format!(
                            "STFT of the window at sample {} of sequence {}: {e}",
                            window.start, window.sequence
                        ))
                    })?;
                features.extend(spectra.iter().flat_map(|s| {
                    s.as_slice()
                        .iter()
                        .flat_map(|c| [f64::from(c.re), f64::from(c.im)])
                }));
            }
            moments.add(&features);
        }
        let (_, moments) = stats
            .ok_or_else(|| Error::invalid("standardisation needs at least one training window"))?;
        // Features are grouped by channel: 3 channels per modality.
        let per_modality = moments.len() / (2 * CHANNELS / AXES);
        let std = moments.std();
        let divisor = |modality: usize| {
            let largest = std[modality * per_modality..(modality + 1) * per_modality]
                .iter()
                .copied()
                .fold(0.0, f64::max);
            (largest * f64::from(scaling)) as f32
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

    /// Writes the divisors as JSON (e.g. beside a checkpoint), atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        Ok(pdnav_core::io::write_json(path, self)?)
    }

    /// Reads divisors written by [`Standardization::save`], checking them.
    pub fn load(path: &Path) -> Result<Standardization> {
        let standardization: Standardization = pdnav_core::io::read_json(path)?;
        standardization.validate().map_err(|e| e.with_file(path))?;
        Ok(standardization)
    }
}

/// Running mean and sum of squared deviations of each feature (Welford's update, stable where
/// a feature's mean dwarfs its spread, as gravity's DC value does).
struct FeatureMoments {
    count: usize,
    mean: Vec<f64>,
    m2: Vec<f64>,
}

impl FeatureMoments {
    fn new(features: usize) -> FeatureMoments {
        FeatureMoments {
            count: 0,
            mean: vec![0.0; features],
            m2: vec![0.0; features],
        }
    }

    fn len(&self) -> usize {
        self.mean.len()
    }

    fn add(&mut self, sample: &[f64]) {
        self.count += 1;
        let n = self.count as f64;
        for ((mean, m2), &v) in self.mean.iter_mut().zip(&mut self.m2).zip(sample) {
            let delta = v - *mean;
            *mean += delta / n;
            *m2 += delta * (v - *mean);
        }
    }

    /// Population standard deviation of each feature.
    fn std(&self) -> Vec<f64> {
        let n = self.count.max(1) as f64;
        self.m2.iter().map(|m2| (m2 / n).sqrt()).collect()
    }
}
