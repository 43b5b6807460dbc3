//! The whole model's settings: its parts' configurations, the training objective and the inference
//! choices, with the paper's configuration and two CPU-sized presets.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::diffusion::{
    DpmSolverConfig, TrainingTimesteps, MAX_INFERENCE_STEPS, NUM_TRAIN_TIMESTEPS,
};
use crate::error::alternatives;
use crate::loss::LossConfig;
use crate::spectra::{
    Standardization, StftConfig, COMPLEX_PARTS, SPECTRUM_CHANNELS, UNET_INPUT_CHANNELS,
    UNET_OUTPUT_CHANNELS,
};
use crate::text::{ClipTextConfig, EmbeddedTextConfig, TextEncoderConfig, UnknownCondition};
use crate::unet::Unet3dConfig;
use crate::vae::{LatentMode, VaeConfig};
use crate::{Error, Result};

/// The timestep the regression objective trains and predicts at. The last one, where the
/// inference schedule of one DPM-Solver++ step evaluates the network, so that a regression model
/// and a one-step diffusion model see the same timestep embedding at test time.
pub const REGRESSION_TIMESTEP: usize = NUM_TRAIN_TIMESTEPS - 1;

/// Suffix of the preset names of the regression ablation (`"paper-regression"`, ...).
const REGRESSION_SUFFIX: &str = "-regression";

/// The named configurations, by the name [`PdConfig::by_name`] takes and [`PdConfig::name`]
/// records.
#[derive(Clone, Copy, strum::EnumString, strum::IntoStaticStr, strum::VariantNames)]
#[strum(serialize_all = "lowercase")]
enum Preset {
    Paper,
    Small,
    Tiny,
}

impl Preset {
    fn name(self) -> String {
        <&str>::from(self).to_string()
    }

    fn config(self) -> PdConfig {
        match self {
            Preset::Paper => PdConfig::paper(),
            Preset::Small => PdConfig::small(),
            Preset::Tiny => PdConfig::tiny(),
        }
    }
}

/// What the network is trained to do.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Objective {
    /// Conditional diffusion with x0 prediction: the target slot holds the noised target
    /// `y_t = α_t·y0 + σ_t·ε`, and inference runs DPM-Solver++ from pure noise.
    /// [`TrainingTimesteps::Uniform`] is the paper's Algorithm 1; [`TrainingTimesteps::AuthorsQuirk`]
    /// is what the authors' code trains (timestep embedding 0, noise level 999: a regression from
    /// pure noise, docs/MODEL.md, authors' code §1).
    Diffusion {
        training_timesteps: TrainingTimesteps,
    },
    /// The deterministic counterpart of the same network ("PD Regression" as the paper describes
    /// it, not as the authors' code runs it): the target slot is all zeros, the timestep is
    /// [`REGRESSION_TIMESTEP`] in training and at inference, and inference is one pass.
    Regression,
}

impl Objective {
    /// The paper's objective: diffusion with t uniform over all 1000 timesteps.
    pub fn paper() -> Self {
        Self::Diffusion {
            training_timesteps: TrainingTimesteps::Uniform,
        }
    }
}

/// Everything needed to rebuild a [`PedestrianDiffusion`](super::PedestrianDiffusion); saved as
/// `config.json` next to the weights.
///
/// The conditioning width D is shared: `unet.cross_attention_dim` = `vae.latent` = the text
/// encoder's context width ([`PdConfig::validate`] checks it).
#[derive(Serialize, Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
pub struct PdConfig {
    /// `"paper"`, `"small"`, `"tiny"` (with `"-regression"` for the ablation) or a custom name.
    pub name: String,
    pub unet: Unet3dConfig,
    pub vae: VaeConfig,
    pub text: TextEncoderConfig,
    pub loss: LossConfig,
    /// Divisors that normalise IMU and target spectra.
    pub standardization: Standardization,
    pub objective: Objective,
    /// How the frozen VAE encoder's `(μ, log σ²)` becomes the latent token, in training and at
    /// inference alike. `Mean` by default (deterministic); `Sample` is the authors' choice
    /// (they sample at training and test time, so their outputs are stochastic in z too).
    pub latent_mode: LatentMode,
    /// The text condition for a recording whose profile is not known.
    pub unknown: UnknownCondition,
    /// DPM-Solver++ steps at inference when the caller does not choose (the paper's best: 1).
    pub default_steps: usize,
    /// Order of DPM-Solver++ (the paper: second; the authors' loop effectively ran first order).
    #[serde(default)]
    pub solver: DpmSolverConfig,
}

impl PdConfig {
    /// The paper's model: UNet 34,634,252 parameters, VAE encoder 2,625,536, context width 512.
    ///
    /// The paper conditions on frozen CLIP ViT-B/32, whose weights cannot be shipped: this preset
    /// takes the embedded, trainable text encoder (3,300,416 parameters) and
    /// [`with_clip`](Self::with_clip) switches to CLIP given its weights file.
    pub fn paper() -> Self {
        Self {
            name: Preset::Paper.name(),
            unet: Unet3dConfig::paper(),
            vae: VaeConfig::paper(),
            text: TextEncoderConfig::Embedded(EmbeddedTextConfig::default()),
            loss: LossConfig::paper(),
            standardization: Standardization::paper(),
            objective: Objective::paper(),
            latent_mode: LatentMode::Mean,
            unknown: UnknownCondition::AverageEmbedding,
            default_steps: 1,
            solver: DpmSolverConfig::default(),
        }
    }

    /// The CPU and repository size, 4,600,662 parameters (18.4 MB of f32): UNet [32, 64] with a
    /// 256-wide context (3,275,660), VAE encoder 1536 → 256 → 256 (525,568) and a one-layer
    /// embedded text encoder of width 16 projected to 256 (799,424, 99 % of it the token table).
    pub fn small() -> Self {
        let context = 256;
        Self {
            name: Preset::Small.name(),
            unet: Unet3dConfig::small(),
            vae: VaeConfig {
                hidden: 256,
                latent: context,
                groups: 32,
                ..VaeConfig::paper()
            },
            text: embedded_text(16, 2, 1, context),
            ..Self::paper()
        }
    }

    /// The test size, 795,590 parameters: UNet [16, 32] with a 32-wide context (545,868), VAE
    /// encoder 1536 → 32 → 32 (51,360) and an embedded text encoder of width 4 (198,352).
    pub fn tiny() -> Self {
        let context = 32;
        Self {
            name: Preset::Tiny.name(),
            unet: Unet3dConfig::tiny(),
            vae: VaeConfig {
                hidden: 32,
                latent: context,
                groups: 8,
                ..VaeConfig::paper()
            },
            text: embedded_text(4, 1, 1, context),
            ..Self::paper()
        }
    }

    /// A preset by name: `paper`, `small`, `tiny`, each optionally with `-regression`.
    pub fn by_name(name: &str) -> Result<Self> {
        let (base, regression) = match name.strip_suffix(REGRESSION_SUFFIX) {
            Some(base) => (base, true),
            None => (name, false),
        };
        let config = base.parse::<Preset>().map(Preset::config).map_err(|_| {
            Error::invalid_config(format!(
                "unknown model configuration '{name}' (expected {}, optionally with the suffix \
                 {REGRESSION_SUFFIX})",
                alternatives(<Preset as strum::VariantNames>::VARIANTS)
            ))
        })?;
        Ok(if regression {
            config.regression()
        } else {
            config
        })
    }

    /// The deterministic-regression ablation of the same network (see [`Objective::Regression`]).
    pub fn regression(mut self) -> Self {
        if self.objective != Objective::Regression && !self.name.ends_with(REGRESSION_SUFFIX) {
            self.name.push_str(REGRESSION_SUFFIX);
        }
        self.objective = Objective::Regression;
        self
    }

    /// Conditions on frozen CLIP ViT-B/32 read from `weights` (its `model.safetensors`), as the
    /// paper does. Needs a 512-wide context (the `paper` preset).
    pub fn with_clip(mut self, weights: impl Into<PathBuf>) -> Self {
        self.text = TextEncoderConfig::clip_vit_b_32(weights);
        self
    }

    /// Width of the text encoder's context.
    pub fn text_context_dim(&self) -> usize {
        text_context_dim(&self.text)
    }

    /// Checks that the parts fit together, naming the offending field.
    pub fn validate(&self) -> Result<()> {
        let fail = |msg: String| {
            Err(Error::invalid_config(format!(
                "model config '{}': {msg}",
                self.name
            )))
        };
        self.unet.validate()?;
        self.vae.validate()?;
        if self.unet.in_channels != UNET_INPUT_CHANNELS
            || self.unet.out_channels != UNET_OUTPUT_CHANNELS
        {
            return fail(format!(
                "unet.in_channels / out_channels must be {UNET_INPUT_CHANNELS} / \
                 {UNET_OUTPUT_CHANNELS} (noisy target + IMU spectrum in, target x0 out), got {} / {}",
                self.unet.in_channels, self.unet.out_channels
            ));
        }
        let stft = StftConfig::paper();
        let spectrum = [SPECTRUM_CHANNELS, stft.bins(), stft.frames(), COMPLEX_PARTS];
        if self.vae.input_shape() != spectrum {
            return fail(format!(
                "vae.channels / vae.extent must describe the spectrum {spectrum:?}, got {:?}",
                self.vae.input_shape()
            ));
        }
        let (d_unet, d_vae, d_text) = (
            self.unet.cross_attention_dim,
            self.vae.latent,
            self.text_context_dim(),
        );
        if d_unet != d_vae || d_unet != d_text {
            return fail(format!(
                "the context width must be shared: unet.cross_attention_dim {d_unet}, vae.latent \
                 {d_vae}, text context {d_text}"
            ));
        }
        if let Objective::Diffusion { training_timesteps } = self.objective {
            training_timesteps
                .validate()
                .or_else(|e| fail(e.to_string()))?;
        }
        if !(1..=MAX_INFERENCE_STEPS).contains(&self.default_steps) {
            return fail(format!(
                "default_steps must be 1 to {MAX_INFERENCE_STEPS}, got {}",
                self.default_steps
            ));
        }
        let s = &self.standardization;
        for (field, v) in [
            ("acc", s.acc),
            ("gyro", s.gyro),
            ("vel", s.vel),
            ("ang_vel", s.ang_vel),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return fail(format!("standardization.{field} must be positive, got {v}"));
            }
        }
        let l = &self.loss;
        for (field, v) in [
            ("scale", l.scale),
            ("delta", l.delta),
            ("time_factor", l.time_factor),
            ("similarity_factor", l.similarity_factor),
            ("dt", l.dt),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return fail(format!("loss.{field} must be positive, got {v}"));
            }
        }
        Ok(())
    }
}

/// A CLIP-layout embedded encoder of `width` (4 × `width` MLP) projected to `context`.
fn embedded_text(width: usize, heads: usize, layers: usize, context: usize) -> TextEncoderConfig {
    TextEncoderConfig::Embedded(EmbeddedTextConfig {
        transformer: ClipTextConfig {
            hidden_size: width,
            intermediate_size: 4 * width,
            num_hidden_layers: layers,
            num_attention_heads: heads,
            ..ClipTextConfig::vit_b_32()
        },
        context_dim: context,
    })
}

/// Context width a text encoder configuration produces.
pub(crate) fn text_context_dim(text: &TextEncoderConfig) -> usize {
    match text {
        TextEncoderConfig::Clip { config, .. } => config.hidden_size,
        TextEncoderConfig::Embedded(e) => e.context_dim,
        TextEncoderConfig::None { context_dim } => *context_dim,
    }
}
