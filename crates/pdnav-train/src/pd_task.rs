//! PD training (`pdnav train pd`): the composite model's training loss on the training windows,
//! validated the way inference runs it (DPM-Solver++ with `val_steps` steps from seeded noise).
//!
//! The validation metric is the mean per-window horizontal displacement error: the XY velocity
//! integrated over each 1 s window, predicted against ground truth (m). It is what a trajectory
//! accumulates, it does not depend on the loss's learned weights, and it is cheap.

use std::path::Path;

use burn::prelude::*;
use pdnav_data::windows::CHANNELS;
use pdnav_model::model_folder::{ModelKind, TrainingInfo};
use pdnav_model::pedestrian_diffusion::{load_pd, save_pd, PdConfig, PedestrianDiffusion};
use pdnav_model::vae::VaeEncoder;
use rand::rngs::StdRng;
use rand::SeedableRng;

use crate::batches::SampleBatch;
use crate::trainer::{StepLoss, Task, Validation};
use crate::{Error, Result};

/// Sample period of the windows (s).
const DT_S: f64 = 0.01;

/// The PD training task.
#[derive(Debug)]
pub struct PdTask {
    config: PdConfig,
    /// A pre-trained encoder given to a fresh model (frozen).
    vae_encoder: Option<VaeEncoder>,
    info: TrainingInfo,
}

impl PdTask {
    pub fn new(
        config: PdConfig,
        vae_encoder: Option<VaeEncoder>,
        info: TrainingInfo,
    ) -> Result<PdTask> {
        config.validate()?;
        if let Some(enc) = &vae_encoder {
            if enc.config() != config.vae {
                return Err(Error::invalid(format!(
                    "the pre-trained VAE ({:?}) does not fit model '{}' (its VAE is {:?})",
                    enc.config(),
                    config.name,
                    config.vae
                )));
            }
        }
        Ok(PdTask {
            config,
            vae_encoder,
            info,
        })
    }

    pub fn config(&self) -> &PdConfig {
        &self.config
    }
}

impl Task for PdTask {
    type Model = PedestrianDiffusion;

    fn kind(&self) -> &'static str {
        ModelKind::Pd.name()
    }

    fn init(&self, device: &Device) -> Result<PedestrianDiffusion> {
        let model = PedestrianDiffusion::new(&self.config, device)?;
        Ok(match &self.vae_encoder {
            Some(enc) => model.with_vae_encoder(enc.clone().to_device(device)),
            None => model,
        })
    }

    fn loss(
        &mut self,
        model: &PedestrianDiffusion,
        batch: &SampleBatch,
        _epoch: usize,
        seed: u64,
        device: &Device,
    ) -> Result<StepLoss> {
        let (imu, target) = batch.tensors(device);
        let out = model.training_loss(
            imu,
            target,
            &batch.prompts,
            &mut StdRng::seed_from_u64(seed),
        )?;
        Ok(StepLoss {
            total: out.total,
            parts: out.parts,
        })
    }

    fn validate(
        &mut self,
        model: &PedestrianDiffusion,
        batches: &[SampleBatch],
        steps: usize,
        seed: u64,
        device: &Device,
    ) -> Result<Validation> {
        let mut errors = WindowErrors::default();
        for (i, batch) in batches.iter().enumerate() {
            let (imu, _) = batch.tensors(device);
            let pred = model.predict(imu, &batch.prompts, steps, seed.wrapping_add(i as u64))?;
            let pred: Vec<f32> = pred
                .into_data()
                .try_to_vec::<f32>()
                .map_err(|e| Error::invalid(format!("reading a prediction: {e:?}")))?;
            errors.add(&pred, &batch.target, batch.length);
        }
        errors.validation()
    }

    fn save(&self, model: &PedestrianDiffusion, dir: &Path) -> Result<()> {
        save_pd(dir, model, &self.config)?;
        Ok(self.info.write(dir)?)
    }

    fn load(&self, dir: &Path, device: &Device) -> Result<PedestrianDiffusion> {
        let (config, model) = load_pd(dir, device)?;
        let saved = serde_json::to_value(&config).ok();
        if saved != serde_json::to_value(&self.config).ok() {
            return Err(Error::checkpoint(
                dir,
                format!(
                    "holds model '{}' with another configuration than the run's '{}' (compare \
                     its config.json with the run's [model])",
                    config.name, self.config.name
                ),
            ));
        }
        Ok(model)
    }
}

/// Running sums of the per-window errors.
#[derive(Debug, Default)]
struct WindowErrors {
    windows: usize,
    displacement: f64,
    velocity_sq: f64,
    angular_sq: f64,
    samples: usize,
}

impl WindowErrors {
    /// `pred` and `target` are `(B, 6, length)` row-major.
    fn add(&mut self, pred: &[f32], target: &[f32], length: usize) {
        let per_window = CHANNELS * length;
        for (p, t) in pred
            .chunks_exact(per_window)
            .zip(target.chunks_exact(per_window))
        {
            let channel = |x: &[f32], c: usize| x[c * length..(c + 1) * length].to_vec();
            let mut d = [0.0f64; 2];
            for (axis, slot) in d.iter_mut().enumerate() {
                let (pc, tc) = (channel(p, axis), channel(t, axis));
                *slot = pc
                    .iter()
                    .zip(&tc)
                    .map(|(a, b)| f64::from(a - b))
                    .sum::<f64>()
                    * DT_S;
            }
            self.displacement += d[0].hypot(d[1]);
            for c in 0..CHANNELS {
                let sq: f64 = channel(p, c)
                    .iter()
                    .zip(channel(t, c))
                    .map(|(a, b)| f64::from(a - b).powi(2))
                    .sum();
                if c < 3 {
                    self.velocity_sq += sq;
                } else {
                    self.angular_sq += sq;
                }
            }
            self.samples += length;
            self.windows += 1;
        }
    }

    fn validation(&self) -> Result<Validation> {
        if self.windows == 0 {
            return Err(Error::invalid("PD validation: no validation windows"));
        }
        let metric = self.displacement / self.windows as f64;
        let n = (3 * self.samples) as f64;
        Ok(Validation {
            metric,
            parts: vec![
                ("xy_displacement_error_m".into(), metric),
                ("velocity_rmse_m_s".into(), (self.velocity_sq / n).sqrt()),
                (
                    "angular_velocity_rmse_rad_s".into(),
                    (self.angular_sq / n).sqrt(),
                ),
            ],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_errors_integrate_the_horizontal_velocity() {
        let length = 100;
        let mut pred = vec![0.0f32; CHANNELS * length];
        let target = vec![0.0f32; CHANNELS * length];
        // 0.3 m/s east and 0.4 m/s north over 1 s: 0.5 m; 0.1 m/s up does not count.
        pred[..length].fill(0.3);
        pred[length..2 * length].fill(0.4);
        pred[2 * length..3 * length].fill(0.1);
        pred[3 * length..4 * length].fill(0.2);
        let mut e = WindowErrors::default();
        e.add(&pred, &target, length);
        let v = e.validation().unwrap();
        assert!((v.metric - 0.5).abs() < 1e-6, "{v:?}");
        let rmse = ((0.09f64 + 0.16 + 0.01) / 3.0).sqrt();
        assert!((v.parts[1].1 - rmse).abs() < 1e-6, "{v:?}");
        assert!(
            (v.parts[2].1 - (0.04f64 / 3.0).sqrt()).abs() < 1e-6,
            "{v:?}"
        );
    }
}
