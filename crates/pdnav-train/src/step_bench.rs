//! Training throughput of a PD configuration or a baseline preset, for `pdnav bench --train`:
//! the trainer's own step ([`time_training_steps`]) on one synthetic batch of standardised-scale
//! windows (normal draws, so no data loading, windowing or augmentation is timed), with the
//! shipped runs' settings (AdamW, global-norm clipping, EMA 0.999) and, for PD, a fresh VAE
//! encoder and the unknown prompt encoded by CLIP every step as in training.

use pdnav_baselines::BaselineConfig;
use pdnav_core::random::SplitMix64;
use pdnav_core::signal::WINDOW_SAMPLES;
use pdnav_data::prompt::PromptTemplate;
use pdnav_data::windows::{WindowFrame, CHANNELS};
use pdnav_model::model_folder::TrainingInfo;
use pdnav_model::pedestrian_diffusion::{median, PdConfig};
use serde::Serialize;

use crate::baseline_task::{BaselineTask, WINDOW_RATE_HZ};
use crate::batches::{unknown_prompt, SampleBatch};
use crate::config::TrainConfig;
use crate::pd_task::PdTask;
use crate::trainer::time_training_steps;
use crate::Result;

/// The EMA decay of the shipped runs, part of every timed step.
const EMA_DECAY: f64 = 0.999;

/// The timed steps of one (configuration, batch) case.
#[derive(Clone, Debug, Serialize)]
pub struct TrainTimings {
    pub config: String,
    pub batch: usize,
    pub warmup: usize,
    /// Seconds of each timed step.
    pub seconds_per_step: Vec<f64>,
}

impl TrainTimings {
    /// Windows per second at the median step time.
    pub fn windows_per_second(&self) -> f64 {
        self.batch as f64 / median(&self.seconds_per_step)
    }
}

/// Training steps of PD configuration `cfg` at `batch` windows.
pub fn time_pd_training(
    cfg: &PdConfig,
    batch: usize,
    warmup: usize,
    iterations: usize,
) -> Result<TrainTimings> {
    let mut task = PdTask::new(cfg.clone(), None, info())?;
    let samples = synthetic_batch(batch, WINDOW_SAMPLES);
    let seconds = time_training_steps(&mut task, &samples, &settings(), warmup, iterations)?;
    Ok(TrainTimings {
        config: cfg.name.clone(),
        batch,
        warmup,
        seconds_per_step: seconds,
    })
}

/// Training steps of baseline `cfg` (named `name`) at `batch` windows of its own length.
pub fn time_baseline_training(
    name: &str,
    cfg: &BaselineConfig,
    batch: usize,
    warmup: usize,
    iterations: usize,
) -> Result<TrainTimings> {
    let view = pdnav_baselines::InputView::new(&cfg.input, WINDOW_RATE_HZ)?;
    let mut task = BaselineTask::new(cfg.clone(), info())?;
    let samples = synthetic_batch(batch, view.source_window());
    let seconds = time_training_steps(&mut task, &samples, &settings(), warmup, iterations)?;
    Ok(TrainTimings {
        config: name.to_string(),
        batch,
        warmup,
        seconds_per_step: seconds,
    })
}

fn settings() -> TrainConfig {
    TrainConfig {
        ema: Some(EMA_DECAY),
        ..TrainConfig::default()
    }
}

fn info() -> TrainingInfo {
    TrainingInfo {
        datasets: Vec::new(),
        orientation: None,
        prompt_template: PromptTemplate::default(),
        training_prompts: Vec::new(),
        frame: WindowFrame::World,
    }
}

/// `size` windows of `length` samples, IMU and labels drawn from N(0, 1), the unknown prompt.
fn synthetic_batch(size: usize, length: usize) -> SampleBatch {
    let mut rng = SplitMix64::new(0);
    let mut draw = |n: usize| (0..n).map(|_| rng.normal() as f32).collect::<Vec<f32>>();
    let values = size * CHANNELS * length;
    SampleBatch {
        size,
        length,
        imu: draw(values),
        target: draw(values),
        prompts: vec![unknown_prompt(PromptTemplate::default()); size],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pdnav_baselines::BaselinePreset;

    #[test]
    fn times_the_steps_of_a_baseline() {
        let t = time_baseline_training(
            "ronin-tcn-pd",
            &BaselinePreset::RoninTcnPd.config(),
            2,
            1,
            2,
        )
        .unwrap();
        assert_eq!(t.seconds_per_step.len(), 2);
        assert!(t.seconds_per_step.iter().all(|s| *s > 0.0));
        let median = {
            let mut v = t.seconds_per_step.clone();
            v.sort_by(f64::total_cmp);
            0.5 * (v[0] + v[1])
        };
        assert!((t.windows_per_second() - 2.0 / median).abs() < 1e-9);
    }

    #[test]
    fn times_the_steps_of_a_tiny_pd() {
        let t = time_pd_training(&PdConfig::by_name("tiny").unwrap(), 2, 1, 1).unwrap();
        assert_eq!((t.config.as_str(), t.seconds_per_step.len()), ("tiny", 1));
        assert!(t.windows_per_second() > 0.0);
    }
}
