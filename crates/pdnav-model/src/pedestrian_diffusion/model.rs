//! The composite network: the spectral codec, the frozen VAE encoder, the text encoder, the
//! conditional 3D UNet and the dual-domain loss, wired as in the paper (docs/MODEL.md, authors' code §5).

use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

use burn::prelude::*;
use pdnav_core::signal::WINDOW_SAMPLES;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

use super::config::{Objective, PdConfig, REGRESSION_TIMESTEP};
use super::counts::ParameterCounts;
use super::noise::standard_normal;
use crate::diffusion::{add_noise, DpmSolverPlusPlus, NoiseSchedule, MAX_INFERENCE_STEPS};
use crate::loss::{DualDomainLoss, Modality, TERMS};
use crate::spectra::{
    from_unet_output, to_unet_input, SpectralCodec, Standardization, Stft, StftConfig,
    COMPLEX_PARTS, SPECTRUM_CHANNELS,
};
use crate::text::{conditioning_context, ClipTokenizer, TextEncoder, UnknownCondition};
use crate::unet::Unet3d;
use crate::vae::{LatentMode, VaeEncoder};
use crate::{Error, Result};

/// The CLIP tokenizer every model shares: building its merge table costs more than building a
/// small model, which loading many model folders (or fuzzing one) would pay each time.
fn shared_tokenizer() -> Arc<ClipTokenizer> {
    static TOKENIZER: OnceLock<Arc<ClipTokenizer>> = OnceLock::new();
    TOKENIZER
        .get_or_init(|| Arc::new(ClipTokenizer::new()))
        .clone()
}

/// The settings a forward pass needs besides the weights.
#[derive(Clone, Debug)]
struct Settings {
    objective: Objective,
    latent_mode: LatentMode,
    unknown: UnknownCondition,
    solver: DpmSolverPlusPlus,
}

/// PedestrianDiffusion: IMU window (B, 6, 100) → dense velocity and angular velocity (B, 6, 100).
///
/// The VAE encoder is frozen (pre-trained separately, as the authors do); a CLIP text encoder is
/// frozen too, the embedded one trains with the UNet. The loss's log-variances are parameters
/// of the model, so one optimiser trains everything that is not frozen.
#[derive(Module, Debug)]
pub struct PedestrianDiffusion {
    pub vae_encoder: VaeEncoder,
    pub text: TextEncoder,
    pub unet: Unet3d,
    pub loss: DualDomainLoss,
    pub codec: SpectralCodec,
    #[module(skip)]
    settings: Settings,
    #[module(skip)]
    tokenizer: Arc<ClipTokenizer>,
}

/// The value to minimise and its parts for logging.
#[derive(Debug, Clone)]
pub struct PdLossOutput {
    /// The Kendall-weighted dual-domain loss (shape `[1]`); call `backward()` on it.
    pub total: Tensor<1>,
    /// The ten raw terms `"<modality>/<term>"` (e.g. `"velocity/time"`), then the ten learned
    /// log-variances `"log_var/<modality>/<term>"`.
    pub parts: Vec<(String, f64)>,
}

impl PedestrianDiffusion {
    /// A model with fresh weights (the VAE encoder frozen at its random initialisation until
    /// [`with_vae_encoder`](Self::with_vae_encoder) brings the pre-trained one). A CLIP text
    /// encoder is read from the weights file its configuration names.
    pub fn new(cfg: &PdConfig, device: &Device) -> Result<Self> {
        cfg.validate()?;
        Ok(Self {
            vae_encoder: cfg.vae.init_encoder(device)?.freeze(),
            text: cfg.text.init(device)?,
            unet: cfg.unet.init(device)?,
            loss: cfg.loss.init(device),
            codec: SpectralCodec::new(Stft::paper(device)?, cfg.standardization),
            settings: Settings {
                objective: cfg.objective,
                latent_mode: cfg.latent_mode,
                unknown: cfg.unknown,
                solver: DpmSolverPlusPlus::new(NoiseSchedule::paper(), cfg.solver),
            },
            tokenizer: shared_tokenizer(),
        })
    }

    /// Replaces the VAE encoder by a pre-trained one and freezes it. Its latent width must be the
    /// model's context width (a mismatch is reported by the first forward pass and by `save_pd`).
    pub fn with_vae_encoder(mut self, enc: VaeEncoder) -> Self {
        self.vae_encoder = enc.freeze();
        self
    }

    pub fn objective(&self) -> Objective {
        self.settings.objective
    }

    pub fn standardization(&self) -> Standardization {
        self.codec.standardization()
    }

    /// Parameters per part.
    pub fn parameter_counts(&self) -> ParameterCounts {
        ParameterCounts::new(
            self.unet.num_params(),
            self.vae_encoder.num_params(),
            self.text.num_params(),
            self.loss.num_params(),
        )
    }

    /// The training objective on one batch.
    ///
    /// `imu`, `target`: physical world-frame windows (B, 6, 100): acc xyz m/s², gyro xyz rad/s;
    /// velocity xyz m/s, angular velocity xyz rad/s. `prompts`: one per window, or one for all.
    /// `rng` draws the timesteps and the noise (and z in [`LatentMode::Sample`]).
    pub fn training_loss(
        &self,
        imu: Tensor<3>,
        target: Tensor<3>,
        prompts: &[String],
        rng: &mut impl Rng,
    ) -> Result<PdLossOutput> {
        let batch = check_window("IMU window", &imu)?;
        check_window("target window", &target)?;
        if target.dims() != imu.dims() {
            return Err(Error::invalid_input(format!(
                "target window shape {:?} differs from IMU window shape {:?}",
                target.dims(),
                imu.dims()
            )));
        }
        if prompts.len() != batch && prompts.len() != 1 {
            return Err(Error::invalid_input(format!(
                "{} prompts for a batch of {batch} windows (give one per window, or one)",
                prompts.len()
            )));
        }
        let device = imu.device();
        let x = self.codec.imu_spectrum(imu)?;
        let y0 = self.codec.target_spectrum(target.clone())?;
        let text = self.text_context(prompts, &device)?;
        let context = conditioning_context(self.latent(x.clone(), rng)?, text)?;

        let (noisy, timesteps) = match self.settings.objective {
            Objective::Diffusion { training_timesteps } => {
                let schedule = self.settings.solver.schedule();
                let draw = training_timesteps.draw(schedule, batch, rng);
                let noise = standard_normal(rng, y0.dims(), &device);
                let noisy = add_noise(schedule, y0.clone(), noise, &draw.noise_level)?;
                (noisy, draw.model)
            }
            Objective::Regression => (y0.zeros_like(), vec![REGRESSION_TIMESTEP; batch]),
        };
        let pred = self.x0(noisy, x, &timesteps, context)?;
        let pred_time = self.codec.target_time(pred.clone())?;
        // The physical target stands for iSTFT(STFT(target)): the STFT is exactly invertible
        // (round trip ≈ 5e-7 in f32), so the extra transform would change nothing.
        let out = self.loss.forward(pred, y0, pred_time, target)?;
        let mut names: Vec<String> = Vec::new();
        let mut values = Vec::new();
        for (name, value) in out.parts() {
            names.push(name);
            values.push(value.detach());
        }
        for m in Modality::ALL {
            for term in TERMS {
                names.push(format!("log_var/{}/{term}", m.name()));
            }
        }
        let log_vars = self
            .loss
            .log_vars
            .val()
            .detach()
            .reshape([Modality::ALL.len() * TERMS.len()]);
        values.push(log_vars);
        let numbers = Tensor::cat(values, 0)
            .into_data()
            .try_to_vec::<f32>()
            .map_err(|e| Error::ReadBack {
                what: "the loss parts".into(),
                cause: format!("{e:?}"),
            })?;
        Ok(PdLossOutput {
            total: out.total,
            parts: names
                .into_iter()
                .zip(numbers.into_iter().map(f64::from))
                .collect(),
        })
    }

    /// Dense velocity + angular velocity (B, 6, 100) in m/s and rad/s: DPM-Solver++ with `steps`
    /// (1 to 50) from x_T ~ N(0, I) drawn from `seed`. With one step the result is the UNet's x0
    /// prediction at t = 999. The regression objective makes one pass from a zero target slot
    /// whatever `steps` is (it has no sampling chain). Runs the model in evaluation mode (no
    /// dropout, no autodiff graph) whatever device it is on.
    pub fn predict(
        &self,
        imu: Tensor<3>,
        prompts: &[String],
        steps: usize,
        seed: u64,
    ) -> Result<Tensor<3>> {
        let imu = imu.without_autodiff();
        let text = self.valid().text_context(prompts, &imu.device())?;
        self.predict_with_context(imu, text, steps, seed)
    }

    /// [`predict`](Self::predict) with a text context computed beforehand, (B or 1, 77, D): e.g.
    /// the cached context of a recording's prompt, or [`unknown_context`](Self::unknown_context).
    pub fn predict_with_context(
        &self,
        imu: Tensor<3>,
        text: Tensor<3>,
        steps: usize,
        seed: u64,
    ) -> Result<Tensor<3>> {
        if !(1..=MAX_INFERENCE_STEPS).contains(&steps) {
            return Err(Error::invalid_input(format!(
                "inference needs 1 to {MAX_INFERENCE_STEPS} steps, got {steps}"
            )));
        }
        let model = self.valid();
        let imu = imu.without_autodiff();
        let batch = check_window("IMU window", &imu)?;
        let device = imu.device();
        let mut rng = StdRng::seed_from_u64(seed);
        let x_start = initial_noise(&mut rng, batch, &device);
        let x = model.codec.imu_spectrum(imu)?;
        let context =
            conditioning_context(model.latent(x.clone(), &mut rng)?, text.without_autodiff())?;
        let x0 = match model.settings.objective {
            Objective::Regression => {
                let zeros = x.zeros_like();
                model.x0(zeros, x, &[REGRESSION_TIMESTEP], context)?
            }
            Objective::Diffusion { .. } => {
                let mut run = model.settings.solver.start::<5>(steps)?;
                let mut y = x_start;
                while let Some(t) = run.timestep() {
                    let x0 = model.x0(y.clone(), x.clone(), &[t], context.clone())?;
                    y = run.step(x0, y)?;
                }
                y
            }
        };
        model.codec.target_time(x0)
    }

    /// The text context (B, 77, D) of one prompt per window (or one prompt for all, (1, 77, D)).
    /// Each distinct prompt is encoded once. A prompt longer than the 75 tokens CLIP can take is
    /// an error rather than silently cut.
    pub fn text_context(&self, prompts: &[String], device: &Device) -> Result<Tensor<3>> {
        if prompts.is_empty() {
            return Err(Error::invalid_input(
                "no prompts given (one per window, or one for all)",
            ));
        }
        let mut distinct: Vec<&str> = Vec::new();
        let mut index_of: HashMap<&str, usize> = HashMap::new();
        let rows: Vec<i64> = prompts
            .iter()
            .map(|p| {
                *index_of.entry(p.as_str()).or_insert_with(|| {
                    distinct.push(p.as_str());
                    distinct.len() - 1
                }) as i64
            })
            .collect();
        let tokens = self.tokenizer.tokenize(&distinct);
        if let Some(i) = tokens.truncated.iter().position(|&t| t) {
            return Err(Error::invalid_input(format!(
                "prompt \"{}\" has more than the 75 tokens the text encoder takes",
                distinct[i]
            )));
        }
        let encoded = self.text.encode_prompts(&tokens, device);
        if distinct.len() == prompts.len() {
            return Ok(encoded);
        }
        let rows = Tensor::<1, Int>::from_data(TensorData::new(rows, [prompts.len()]), device);
        Ok(encoded.select(0, rows))
    }

    /// The context (1, 77, D) for a recording whose profile is unknown, following the
    /// configuration's [`UnknownCondition`]; `training_prompts` are the sentences of all training
    /// profiles (the average embedding needs them).
    pub fn unknown_context<S: AsRef<str>>(
        &self,
        training_prompts: &[S],
        device: &Device,
    ) -> Result<Tensor<3>> {
        self.settings
            .unknown
            .context(&self.text, &self.tokenizer, training_prompts, device)
    }

    /// The x_T ~ N(0, I) that [`predict`](Self::predict) starts from for `seed`: (B, 6, 16, 8, 2),
    /// the first draw of a `StdRng` seeded with `seed` (a sampled latent's ε comes after it).
    pub fn initial_noise(batch: usize, seed: u64, device: &Device) -> Tensor<5> {
        initial_noise(&mut StdRng::seed_from_u64(seed), batch, device)
    }

    /// One UNet pass: the noisy target spectrum and the IMU spectrum (B, 6, 16, 8, 2) at
    /// `timesteps` (B, or 1 for all) → the x0 spectrum (B, 6, 16, 8, 2).
    fn x0(
        &self,
        noisy: Tensor<5>,
        imu: Tensor<5>,
        timesteps: &[usize],
        context: Tensor<3>,
    ) -> Result<Tensor<5>> {
        let device = imu.device();
        let t: Vec<f32> = timesteps.iter().map(|&t| t as f32).collect();
        let t = Tensor::<1>::from_data(TensorData::new(t, [timesteps.len()]), &device);
        let out = self
            .unet
            .try_forward(to_unet_input(noisy, imu)?, t, context)?;
        from_unet_output(out)
    }

    /// The VAE latent token (B, D) of the IMU spectrum in the configured mode, z drawn from `rng`.
    fn latent(&self, x: Tensor<5>, rng: &mut impl Rng) -> Result<Tensor<2>> {
        let (mu, logvar) = self.vae_encoder.forward(x)?;
        Ok(match self.settings.latent_mode {
            LatentMode::Mean => mu,
            LatentMode::Sample => {
                let eps = standard_normal(rng, mu.dims(), &mu.device());
                mu + eps * logvar.mul_scalar(0.5).exp()
            }
        })
    }
}

/// Checks a (B ≥ 1, 6, 100) window batch and returns B.
fn check_window(what: &str, x: &Tensor<3>) -> Result<usize> {
    let [b, c, n] = x.dims();
    if b == 0 || c != SPECTRUM_CHANNELS || n != WINDOW_SAMPLES {
        return Err(Error::ShapeMismatch {
            tensor: what.to_string(),
            expected: format!("(B >= 1, {SPECTRUM_CHANNELS}, {WINDOW_SAMPLES})"),
            actual: x.dims().to_vec(),
        });
    }
    Ok(b)
}

/// B target-shaped spectra of N(0, 1) noise.
fn initial_noise(rng: &mut StdRng, batch: usize, device: &Device) -> Tensor<5> {
    let stft = StftConfig::paper();
    let shape = [
        batch,
        SPECTRUM_CHANNELS,
        stft.bins(),
        stft.frames(),
        COMPLEX_PARTS,
    ];
    standard_normal(rng, shape, device)
}
