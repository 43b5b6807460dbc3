//! PedestrianDiffusion (and its deterministic-regression ablation, the same network) as an
//! estimator: the harness's test windows in the model's frame, one text context per recording,
//! DPM-Solver++ from seeded noise (one seed per batch), dense output stitched back.
//!
//! The prompt is the recording's profile sentence by default, a given sentence, or the
//! "unknown" condition (the average over the training profiles' contexts, or the literal unknown
//! sentence for a model that did not record them).

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::prelude::*;
use pdnav_data::prompt::{Profile, PromptTemplate};
use pdnav_data::windows::{
    Tiling, Window, WindowConfig, WindowFrame, CHANNELS, TEST_STRIDE, WINDOW_LENGTH,
};
use pdnav_data::Recording;
use pdnav_model::model_folder::{resolve_model_dir, TrainingInfo};
use pdnav_model::pedestrian_diffusion::{load_pd, Objective, PdConfig, PedestrianDiffusion};

use crate::estimator::{
    EstimatorInfo, Motion, MotionEstimator, PredictRequest, Prediction, PromptChoice,
};
use crate::windowing::dense_from_windows;
use crate::{Error, Result};

/// A trained PD model ready to predict.
#[derive(Debug)]
pub struct PdEstimator {
    pub dir: PathBuf,
    pub config: PdConfig,
    pub model: PedestrianDiffusion,
    pub training: Option<TrainingInfo>,
    info: EstimatorInfo,
    device: Device,
}

impl PdEstimator {
    /// Loads a model folder, or the best (else last) checkpoint of a training run folder.
    pub fn load(path: &Path) -> Result<PdEstimator> {
        let dir = resolve_model_dir(path)?;
        let device = Device::flex();
        let (config, model) = load_pd(&dir, &device)?;
        let training = TrainingInfo::read(&dir)?;
        Ok(PdEstimator::new(dir, config, model, training, device))
    }

    /// Wraps a model in memory (`dir` is only reported).
    pub fn new(
        dir: PathBuf,
        config: PdConfig,
        model: PedestrianDiffusion,
        training: Option<TrainingInfo>,
        device: Device,
    ) -> PdEstimator {
        let counts = model.parameter_counts();
        let frame = training.as_ref().map_or(WindowFrame::World, |i| i.frame);
        let regression = config.objective == Objective::Regression;
        let info = EstimatorInfo {
            name: config.name.clone(),
            reference: false,
            parameters: vec![
                ("UNet".into(), counts.unet as u64),
                ("VAE encoder".into(), counts.vae_encoder as u64),
                ("text encoder".into(), counts.text_encoder as u64),
                ("loss weights".into(), counts.loss_weights as u64),
            ],
            frame,
            orientation: training.as_ref().and_then(|i| i.orientation),
            default_steps: (!regression).then_some(config.default_steps),
            conditioned: true,
            trained_on: training
                .as_ref()
                .map(|i| i.datasets.clone())
                .unwrap_or_default(),
            settings: vec![
                ("checkpoint".into(), dir.display().to_string()),
                ("preset".into(), config.name.clone()),
                (
                    "objective".into(),
                    if regression {
                        "regression"
                    } else {
                        "diffusion"
                    }
                    .into(),
                ),
                ("default steps".into(), config.default_steps.to_string()),
                (
                    "window".into(),
                    format!("{WINDOW_LENGTH} samples, test stride {TEST_STRIDE}"),
                ),
                ("window frame".into(), frame.name().to_string()),
            ],
        };
        PdEstimator {
            dir,
            config,
            model,
            training,
            info,
            device,
        }
    }

    fn template(&self) -> PromptTemplate {
        self.training
            .as_ref()
            .map_or(PromptTemplate::default(), |i| i.prompt_template)
    }

    /// The sentence of `choice` for `recording` (the unknown condition is named, not encoded).
    pub fn prompt_text(&self, recording: &Recording, choice: &PromptChoice) -> String {
        match choice {
            PromptChoice::Recording => {
                Profile::from_metadata(&recording.metadata).sentence(self.template())
            }
            PromptChoice::Text(s) => s.clone(),
            PromptChoice::Unknown => Profile::unknown().sentence(self.template()),
        }
    }

    fn context(&self, prompt: &str, choice: &PromptChoice) -> Result<Tensor<3>> {
        let prompts = self
            .training
            .as_ref()
            .map(|i| i.training_prompts.clone())
            .unwrap_or_default();
        Ok(match choice {
            PromptChoice::Unknown if !prompts.is_empty() => {
                self.model.unknown_context(&prompts, &self.device)?
            }
            _ => self
                .model
                .text_context(&[prompt.to_string()], &self.device)?,
        })
    }

    fn windows_tensor(&self, windows: &[&Window]) -> Tensor<3> {
        let mut imu = Vec::with_capacity(windows.len() * CHANNELS * WINDOW_LENGTH);
        for w in windows {
            imu.extend_from_slice(&w.x);
        }
        Tensor::<3>::from_data(
            TensorData::new(imu, [windows.len(), CHANNELS, WINDOW_LENGTH]),
            &self.device,
        )
    }
}

impl MotionEstimator for PdEstimator {
    fn info(&self) -> &EstimatorInfo {
        &self.info
    }

    fn predict(&self, recording: &Recording, request: &PredictRequest) -> Result<Prediction> {
        let steps = request.steps.unwrap_or(self.config.default_steps);
        let prompt = self.prompt_text(recording, &request.prompt);
        let context = self.context(&prompt, &request.prompt)?;
        let (dense, windows) = dense_from_windows(
            recording,
            self.info.frame,
            request.batch,
            &mut |chunk, k| {
                let refs: Vec<&Window> = chunk.iter().collect();
                let imu = self.windows_tensor(&refs);
                let seed = request.seed.wrapping_add(k as u64);
                let out = self
                    .model
                    .predict_with_context(imu, context.clone(), steps, seed)?;
                out.into_data()
                    .try_to_vec::<f32>()
                    .map_err(|e| Error::invalid(format!("reading a prediction: {e:?}")))
            },
        )?;
        Ok(Prediction {
            motion: Motion::Dense(dense),
            prompt: Some(prompt),
            steps: Some(steps),
            windows,
        })
    }

    fn flops_per_window(&self, steps: Option<usize>) -> Option<f64> {
        let steps = steps.unwrap_or(self.config.default_steps) as u64;
        let flops = self.config.window_flops();
        Some((flops.unet * steps + flops.vae_encoder) as f64)
    }

    /// One untimed pass warms caches and allocators; batch 1 is timed over five passes.
    fn milliseconds_per_window(
        &self,
        batch: usize,
        request: &PredictRequest,
    ) -> Result<Option<f64>> {
        let steps = request.steps.unwrap_or(self.config.default_steps);
        let prompt = Profile::unknown().sentence(PromptTemplate::default());
        let context = self.model.text_context(&[prompt], &self.device)?;
        let imu = Tensor::<3>::random(
            [batch, CHANNELS, WINDOW_LENGTH],
            burn::tensor::Distribution::Normal(0.0, 1.0),
            &self.device,
        );
        self.model
            .predict_with_context(imu.clone(), context.clone(), steps, request.seed)?
            .into_data();
        let repeats = if batch == 1 { 5 } else { 1 };
        let started = Instant::now();
        for _ in 0..repeats {
            self.model
                .predict_with_context(imu.clone(), context.clone(), steps, request.seed)?
                .into_data();
        }
        Ok(Some(
            started.elapsed().as_secs_f64() * 1e3 / (repeats * batch) as f64,
        ))
    }

    /// The VAE encoder's mean latent of each test window (the authors' tiling).
    fn window_latents(&self, recording: &Recording) -> Result<Option<Vec<Vec<f64>>>> {
        let config = WindowConfig {
            length: WINDOW_LENGTH,
            stride: TEST_STRIDE,
            tiling: Tiling::Authors,
        };
        let mut windows = Window::from_recording(recording, 0, &config)?;
        if windows.is_empty() {
            return Ok(Some(Vec::new()));
        }
        self.info.frame.apply(&mut windows, recording);
        let refs: Vec<&Window> = windows.iter().collect();
        let imu = self.windows_tensor(&refs);
        let (mu, _) = self
            .model
            .vae_encoder
            .forward(self.model.codec.imu_spectrum(imu)?)?;
        let [_, latent] = mu.dims();
        let values: Vec<f32> = mu
            .into_data()
            .try_to_vec::<f32>()
            .map_err(|e| Error::invalid(format!("reading VAE latents: {e:?}")))?;
        Ok(Some(
            values
                .chunks_exact(latent)
                .map(|row| row.iter().map(|&v| f64::from(v)).collect())
                .collect(),
        ))
    }
}
