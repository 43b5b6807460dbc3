//! Baseline training (`pdnav train baseline`): any `pdnav_baselines` preset on the same windows,
//! engine, checkpoints and validation metric as PD.
//!
//! pdnav's windows are 100 Hz world-frame specific force and angular rate with dense velocity
//! labels; [`InputView`] resamples them to the preset's rate and channel order and the preset
//! builds its own target (a window displacement, a mean velocity, dense velocities, IONet's polar
//! chord) from the labels. The validation metric is PD's: the mean per-window horizontal
//! displacement error (m), from whatever the network predicts (IONet: the chord length's error,
//! its heading change having no displacement of its own).

use std::path::Path;

use burn::prelude::*;
use pdnav_baselines::{
    load_baseline, save_baseline, Baseline, BaselineConfig, BaselineOutput, InputView, TargetKind,
};
use pdnav_model::model_folder::{ModelKind, TrainingInfo};

use crate::batches::SampleBatch;
use crate::trainer::{StepLoss, Task, Validation};
use crate::{Error, Result};

/// The rate of pdnav's windows (Hz).
pub const WINDOW_RATE_HZ: f64 = 100.0;

/// The baseline training task.
#[derive(Debug)]
pub struct BaselineTask {
    config: BaselineConfig,
    view: InputView,
    info: TrainingInfo,
}

impl BaselineTask {
    pub fn new(config: BaselineConfig, info: TrainingInfo) -> Result<BaselineTask> {
        config.validate()?;
        let view = InputView::new(&config.input, WINDOW_RATE_HZ)?;
        Ok(BaselineTask { config, view, info })
    }

    /// The network's input and target of a batch.
    fn tensors(
        &self,
        batch: &SampleBatch,
        device: &Device,
    ) -> Result<(Tensor<3>, pdnav_baselines::Target)> {
        let window = self.view.window;
        let x = self
            .view
            .imu(&batch.imu, batch.size, batch.length, window, device)?;
        let (velocity, angular_velocity) =
            self.view
                .labels(&batch.target, batch.size, batch.length, window, device)?;
        let target = self.config.build_target(velocity, Some(angular_velocity))?;
        Ok((x, target))
    }
}

impl Task for BaselineTask {
    type Model = Baseline;

    fn kind(&self) -> &'static str {
        ModelKind::Baseline.name()
    }

    fn init(&self, device: &Device) -> Result<Baseline> {
        Ok(Baseline::new(&self.config, device)?)
    }

    fn loss(
        &mut self,
        model: &Baseline,
        batch: &SampleBatch,
        epoch: usize,
        _seed: u64,
        device: &Device,
    ) -> Result<StepLoss> {
        let (x, target) = self.tensors(batch, device)?;
        let output = model.forward(x)?;
        let out = model.loss(&output, &target, epoch)?;
        let mut parts = Vec::with_capacity(out.parts.len());
        for (name, value) in out.parts {
            parts.push((name.to_string(), scalar(value)?));
        }
        Ok(StepLoss {
            total: out.total,
            parts,
        })
    }

    fn validate(
        &mut self,
        model: &Baseline,
        batches: &[SampleBatch],
        _steps: usize,
        _seed: u64,
        device: &Device,
    ) -> Result<Validation> {
        let mut errors = 0.0;
        let mut windows = 0usize;
        for batch in batches {
            let window = self.view.window;
            let x = self
                .view
                .imu(&batch.imu, batch.size, batch.length, window, device)?;
            let predicted = window_xy(&self.config, &model.forward(x)?)?;
            let truth = label_xy(&self.config, batch)?;
            for (p, t) in predicted.iter().zip(&truth) {
                errors += (p[0] - t[0]).hypot(p[1] - t[1]);
            }
            windows += predicted.len();
        }
        if windows == 0 {
            return Err(Error::invalid("baseline validation: no validation windows"));
        }
        let metric = errors / windows as f64;
        Ok(Validation {
            metric,
            parts: vec![("xy_displacement_error_m".into(), metric)],
        })
    }

    fn save(&self, model: &Baseline, dir: &Path) -> Result<()> {
        save_baseline(dir, model, &self.config)?;
        Ok(self.info.write(dir)?)
    }

    fn load(&self, dir: &Path, device: &Device) -> Result<Baseline> {
        let (config, model) = load_baseline(dir, device)?;
        if config != self.config {
            return Err(Error::checkpoint(
                dir,
                format!(
                    "holds baseline '{}' with another configuration than the run's '{}' \
                     (compare its config.json with the run's [model])",
                    config.name, self.config.name
                ),
            ));
        }
        Ok(model)
    }
}

/// One number of a one-element tensor.
fn scalar(t: Tensor<1>) -> Result<f64> {
    let v: Vec<f32> = t
        .into_data()
        .try_to_vec::<f32>()
        .map_err(|e| Error::invalid(format!("reading a loss part: {e:?}")))?;
    v.first()
        .map(|&x| f64::from(x))
        .ok_or_else(|| Error::invalid("an empty loss part"))
}

/// Rows of a `(B, D)` or `(B, D, T)` output as f64.
fn rows(t: Tensor<2>) -> Result<Vec<Vec<f64>>> {
    let [b, d] = t.dims();
    let v: Vec<f32> = t
        .into_data()
        .try_to_vec::<f32>()
        .map_err(|e| Error::invalid(format!("reading a prediction: {e:?}")))?;
    Ok((0..b)
        .map(|i| {
            v[i * d..(i + 1) * d]
                .iter()
                .map(|&x| f64::from(x))
                .collect()
        })
        .collect())
}

/// The horizontal displacement over each network window that a prediction stands for (for the
/// polar target: the chord length, with the heading change left out).
fn window_xy(config: &BaselineConfig, output: &BaselineOutput) -> Result<Vec<[f64; 2]>> {
    let seconds = config.input.window as f64 / config.input.rate_hz;
    let dt = 1.0 / config.input.rate_hz;
    Ok(match output {
        BaselineOutput::Window { value, .. } => {
            let values = rows(value.clone())?;
            match config.target {
                TargetKind::MeanHorizontalVelocity => values
                    .iter()
                    .map(|v| [v[0] * seconds, v[1] * seconds])
                    .collect(),
                TargetKind::Polar { .. } => values.iter().map(|v| [v[0], 0.0]).collect(),
                _ => values.iter().map(|v| [v[0], v[1]]).collect(),
            }
        }
        BaselineOutput::Pose { displacement, .. } => rows(displacement.clone())?
            .iter()
            .map(|v| [v[0], v[1]])
            .collect(),
        BaselineOutput::Dense(velocity) => rows(velocity.clone().sum_dim(2).squeeze_dim(2))?
            .iter()
            .map(|v| [v[0] * dt, v[1] * dt])
            .collect(),
    })
}

/// The same quantity from the batch's labels, at the network's rate.
fn label_xy(config: &BaselineConfig, batch: &SampleBatch) -> Result<Vec<[f64; 2]>> {
    let view = InputView::new(&config.input, WINDOW_RATE_HZ)?;
    let device = Device::flex();
    let (velocity, _) = view.labels(
        &batch.target,
        batch.size,
        batch.length,
        view.window,
        &device,
    )?;
    let dt = 1.0 / config.input.rate_hz;
    Ok(match config.target {
        TargetKind::Polar { .. } => match config.build_target(velocity, None)? {
            pdnav_baselines::Target::Window(chords) => {
                rows(chords)?.iter().map(|v| [v[0], 0.0]).collect()
            }
            _ => return Err(Error::invalid("the polar target is one row per window")),
        },
        _ => rows(velocity.narrow(1, 0, 2).sum_dim(2).squeeze_dim(2))?
            .iter()
            .map(|v| [v[0] * dt, v[1] * dt])
            .collect(),
    })
}
