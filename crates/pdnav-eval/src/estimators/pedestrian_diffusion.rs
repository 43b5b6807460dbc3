//! PedestrianDiffusion (and its deterministic-regression ablation, the same network) as an
//! estimator: the harness's test windows in the model's frame, one text context per recording,
//! DPM-Solver++ from seeded noise (one seed per batch), dense output stitched back.
//!
//! The prompt is the recording's profile sentence by default, a given sentence, or the
//! "unknown" condition (the average over the training profiles' contexts, or the literal unknown
//! sentence for a model that did not record them).
//!
//! A diffusion model also measures filter windows ([`WindowMeasurer`]): K samples of the
//! window's velocity, each summed to a displacement, give the mean and the sample covariance
//! that TLIO's EKF takes as its measurement.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::prelude::*;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pdnav_data::prompt::{Profile, PromptTemplate};
use pdnav_data::windows::{
    device_heading, rotate_triplets, Tiling, Window, WindowConfig, WindowFrame, CHANNELS,
    TEST_STRIDE, WINDOW_LENGTH,
};
use pdnav_data::{Recording, RECORDING_RATE_HZ};
use pdnav_filter::{LocalWindow, Measurement, MeasurementSource};
use pdnav_model::model_folder::{resolve_model_dir, TrainingInfo};
use pdnav_model::pedestrian_diffusion::{load_pd, Objective, PdConfig, PedestrianDiffusion};

use super::baseline::FILTER_MIN_LOG_STD;
use crate::estimator::{
    EstimatorInfo, MeasureRequest, Motion, MotionEstimator, PredictRequest, Prediction,
    PromptChoice, WindowMeasurer, WindowSource,
};
use crate::windowing::dense_from_windows;
use crate::{Error, Result};

/// The variance (m²) added on the diagonal of PD's sample covariance: K samples span at most
/// K − 1 directions, and the floor TLIO's filter puts under a network's σ (e^{−4} m ≈ 1.8 cm)
/// makes the covariance positive definite without claiming more than TLIO ever does.
pub fn sample_covariance_floor() -> f64 {
    (2.0 * FILTER_MIN_LOG_STD).exp()
}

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
            diagnostics: Vec::new(),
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

    /// The regression ablation gives one answer per window whatever the seed: no covariance.
    fn measurer(&self) -> Option<&dyn WindowMeasurer> {
        (self.config.objective != Objective::Regression).then_some(self as &dyn WindowMeasurer)
    }
}

impl WindowMeasurer for PdEstimator {
    fn measurement(&self, request: &MeasureRequest) -> String {
        format!(
            "mean and sample covariance of the displacements of {} diffusion samples per window \
             (one batch, each sample its own noise), plus {:.2e} m² on the diagonal",
            request.samples,
            sample_covariance_floor()
        )
    }

    /// The text context is encoded once; each window draws its K samples from the seed
    /// `request.seed + n` for the n-th window measured.
    fn source<'a>(
        &'a self,
        recording: &'a Recording,
        request: &MeasureRequest,
    ) -> Result<WindowSource<'a>> {
        if request.samples < 2 {
            return Err(Error::invalid(format!(
                "{}: a covariance from diffusion samples needs at least 2 samples per window, \
                 got {}",
                self.info.name, request.samples
            )));
        }
        let choice = &request.predict.prompt;
        let prompt = self.prompt_text(recording, choice);
        let steps = request.predict.steps.unwrap_or(self.config.default_steps);
        let source = PdWindows {
            estimator: self,
            recording,
            context: self.context(&prompt, choice)?,
            steps,
            samples: request.samples,
            seed: request.predict.seed,
            measured: 0,
        };
        Ok(WindowSource {
            source: Box::new(source),
            prompt: Some(prompt),
            steps: Some(steps),
        })
    }
}

/// PD measuring one recording's filter windows.
struct PdWindows<'a> {
    estimator: &'a PdEstimator,
    recording: &'a Recording,
    context: Tensor<3>,
    steps: usize,
    samples: usize,
    seed: u64,
    measured: u64,
}

impl PdWindows<'_> {
    /// The rotation about z from the window's frame into the model's: none for the world frame
    /// (the local frame is a world frame turned about z, which a random-yaw model does not tell
    /// apart); for the heading frame, minus the device's heading at the middle sample.
    ///
    /// The device's orientation in the local frame starts at clone i's without its heading (the
    /// yaw the filter removed is that of the device x axis, [`device_heading`]) and turns with
    /// the window's gyro, which the local frame holds as a world-frame rate. [`LocalWindow`]
    /// carries no orientations, so clone i's tilt is the recording's at t_i (gravity observes
    /// tilt, so the filter's differs little; the heading it changes is second order in it).
    fn frame_yaw(&self, window: &LocalWindow) -> f64 {
        if self.estimator.info.frame == WindowFrame::World {
            return 0.0;
        }
        let r = self.recording;
        let i = ((window.t_i - r.t[0]) * RECORDING_RATE_HZ).round().max(0.0) as usize;
        let q = r.orientation[i.min(r.len() - 1)];
        let mut device =
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -device_heading(&q)) * q;
        for w in &window.gyro[1..=WINDOW_LENGTH / 2] {
            device = UnitQuaternion::from_scaled_axis(w / RECORDING_RATE_HZ) * device;
        }
        -device_heading(&device)
    }

    fn measure_window(&mut self, window: &LocalWindow) -> Result<Measurement> {
        if window.len() != WINDOW_LENGTH {
            return Err(Error::invalid(format!(
                "PD measures windows of {WINDOW_LENGTH} samples, got {}",
                window.len()
            )));
        }
        let yaw = self.frame_yaw(window);
        let mut x = Vec::with_capacity(CHANNELS * WINDOW_LENGTH);
        for series in [&window.acc, &window.gyro] {
            for axis in 0..3 {
                x.extend(series.iter().map(|v| v[axis] as f32));
            }
        }
        rotate_triplets(&mut x, WINDOW_LENGTH, yaw);
        let k = self.samples;
        let imu = Tensor::<3>::from_data(
            TensorData::new(x.repeat(k), [k, CHANNELS, WINDOW_LENGTH]),
            &self.estimator.device,
        );
        let seed = self.seed.wrapping_add(self.measured);
        self.measured += 1;
        let out: Vec<f32> = self
            .estimator
            .model
            .predict_with_context(imu, self.context.clone(), self.steps, seed)?
            .into_data()
            .try_to_vec::<f32>()
            .map_err(|e| Error::invalid(format!("reading a prediction: {e:?}")))?;
        // Σ v·dt over the window, per sample.
        let displacements: Vec<Vector3<f64>> = out
            .chunks_exact(CHANNELS * WINDOW_LENGTH)
            .map(|o| {
                Vector3::from_fn(|c, _| {
                    let v = &o[c * WINDOW_LENGTH..(c + 1) * WINDOW_LENGTH];
                    v.iter().map(|&v| f64::from(v)).sum::<f64>() / RECORDING_RATE_HZ
                })
            })
            .collect();
        let (mean, covariance) = mean_and_covariance(&displacements);
        if !mean.iter().chain(covariance.iter()).all(|v| v.is_finite()) {
            return Err(Error::invalid(format!(
                "{}: the samples of the window at {} s are not finite",
                self.estimator.info.name, window.t_i
            )));
        }
        let back = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -yaw).to_rotation_matrix();
        let floor = Matrix3::identity() * sample_covariance_floor();
        Ok(Measurement {
            displacement: back * mean,
            covariance: back.matrix() * (covariance + floor) * back.matrix().transpose(),
        })
    }
}

impl MeasurementSource for PdWindows<'_> {
    fn window_seconds(&self) -> f64 {
        WINDOW_LENGTH as f64 / RECORDING_RATE_HZ
    }

    fn sample_rate_hz(&self) -> f64 {
        RECORDING_RATE_HZ
    }

    fn measure(&mut self, window: &LocalWindow) -> pdnav_filter::Result<Option<Measurement>> {
        self.measure_window(window)
            .map(Some)
            .map_err(pdnav_filter::Error::measurement_source)
    }
}

/// The mean of `samples` (at least 2) and their sample covariance (divided by K − 1).
fn mean_and_covariance(samples: &[Vector3<f64>]) -> (Vector3<f64>, Matrix3<f64>) {
    let k = samples.len() as f64;
    let mean = samples.iter().sum::<Vector3<f64>>() / k;
    let covariance = samples
        .iter()
        .map(|d| (d - mean) * (d - mean).transpose())
        .sum::<Matrix3<f64>>()
        / (k - 1.0);
    (mean, covariance)
}
