//! The run configuration: one TOML file with `[data]`, `[model]`, `[train]` (and `[vae]` for the
//! VAE pre-training), written into the run folder as [`RUN_TOML`] and [`RUN_JSON`].
//!
//! Every table refuses unknown keys, so that a typo (`lerning_rate`) is an error naming the key
//! and its line instead of a setting silently left at its default.

use std::path::{Path, PathBuf};

use pdnav_data::prompt::{PromptTemplate, VariantWeighting};
use pdnav_data::sources::SourceConfig;
use pdnav_data::windows::{
    SensorAugmentation, WindowFrame, MAX_TIME_STRETCH, TRAIN_STRIDE, WINDOW_LENGTH,
};
use serde::{Deserialize, Serialize};

use crate::grad_clip::ClipScope;
use crate::{Error, Result};

/// The run configuration as a run folder keeps it: TOML (usable as `--config` again) and JSON.
pub const RUN_TOML: &str = "run.toml";
pub const RUN_JSON: &str = "run.json";

/// The authors' learning rate.
pub const DEFAULT_LR: f64 = 1e-4;
/// AdamW's decoupled weight decay.
pub const DEFAULT_WEIGHT_DECAY: f64 = 0.01;
/// Gradient clipping: largest global L2 norm of the gradient.
pub const DEFAULT_CLIP_NORM: f64 = 1.0;
/// Share of the first stage spent warming the learning rate up linearly from 0.
pub const DEFAULT_WARMUP_FRACTION: f64 = 0.05;
/// Validation windows used for the validation metric (a bound on its cost).
pub const DEFAULT_MAX_VAL_WINDOWS: usize = 512;

/// The whole configuration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    pub data: DataConfig,
    #[serde(default)]
    pub model: ModelConfig,
    /// PD training (`pdnav train pd`).
    #[serde(default)]
    pub train: TrainConfig,
    /// VAE pre-training (`pdnav train vae`).
    #[serde(default = "TrainConfig::vae")]
    pub vae: TrainConfig,
}

impl RunConfig {
    /// Reads and checks a TOML configuration; errors name the file, the key and its line.
    pub fn load(path: &Path) -> Result<RunConfig> {
        let text = std::fs::read_to_string(path).map_err(Error::io(path))?;
        let mut config = RunConfig::parse(&text, path)?;
        // Absolute, so that `--resume` finds the same roots from any working directory and
        // the run folder's `config.toml` can itself serve as `--config`.
        let folder = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let base = std::path::absolute(folder).map_err(Error::io(folder))?;
        config.resolve_paths(&base);
        Ok(config)
    }

    /// Parses TOML text (`path` is named in errors only) and checks the values.
    pub fn parse(text: &str, path: &Path) -> Result<RunConfig> {
        let mut config: RunConfig =
            toml::from_str(text).map_err(|e| Error::config(path, e.to_string()))?;
        // A `[vae]` table fills its missing keys from `TrainConfig::default()`, whose learning
        // rate is PD's; the VAE's own default applies unless the table gives one.
        let table: toml::Table =
            toml::from_str(text).map_err(|e| Error::config(path, e.to_string()))?;
        let vae_lr_given = table
            .get("vae")
            .and_then(|v| v.as_table())
            .is_some_and(|t| t.contains_key("lr"));
        if !vae_lr_given {
            config.vae.lr = TrainConfig::vae().lr;
        }
        config
            .validate()
            .map_err(|e| Error::config(path, e.to_string()))?;
        Ok(config)
    }

    /// Relative data roots are relative to the configuration file's folder.
    pub fn resolve_paths(&mut self, base: &Path) {
        for source in &mut self.data.sources {
            if source.root.is_relative() {
                source.root = base.join(&source.root);
            }
        }
        for path in [
            self.model.vae.as_mut(),
            self.train.init.as_mut(),
            self.vae.init.as_mut(),
        ]
        .into_iter()
        .flatten()
        {
            if path.is_relative() {
                *path = base.join(&*path);
            }
        }
    }

    pub fn validate(&self) -> Result<()> {
        self.data.validate()?;
        self.train.validate("train")?;
        self.vae.validate("vae")
    }

    /// Writes [`RUN_TOML`] and [`RUN_JSON`] into `dir`.
    pub fn write_beside(&self, dir: &Path) -> Result<()> {
        let toml_text = toml::to_string_pretty(self)
            .map_err(|e| Error::invalid(format!("cannot write the configuration as TOML: {e}")))?;
        pdnav_core::io::atomic::write_file(&dir.join(RUN_TOML), toml_text.as_bytes())?;
        Ok(pdnav_core::io::json::write_json(&dir.join(RUN_JSON), self)?)
    }
}

/// `[data]`: where the recordings come from and how they are cut.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// One or more data sets (several = the paper's "hybrid" setting).
    pub sources: Vec<SourceConfig>,
    /// Samples per window.
    #[serde(default = "default_window")]
    pub window: usize,
    /// Training stride (validation and test windows do not overlap).
    #[serde(default = "default_stride")]
    pub stride: usize,
    /// The paper's random yaw ("North-East rotation") augmentation of training windows.
    #[serde(default = "yes")]
    pub yaw_augmentation: bool,
    /// Each training window starts at a random offset within its stride, drawn per step
    /// (`pdnav_data::windows::WindowSpan`), rather than always on the stride's grid.
    #[serde(default)]
    pub random_offsets: bool,
    /// Gait-speed time stretch: each training window plays its recording `1 ± time_stretch`
    /// times as fast (uniform, per step), its velocity and rates scaled alike (0: off; at most
    /// `pdnav_data::windows::MAX_TIME_STRETCH`).
    #[serde(default)]
    pub time_stretch: f64,
    /// The frame of the windows: the paper's world frame, or the device's heading frame
    /// (`pdnav_data::windows::WindowFrame`; needs `yaw_augmentation = false`).
    #[serde(default)]
    pub frame: WindowFrame,
    /// How many times each training window at rest (mean label speed below
    /// `pdnav_data::windows::REST_SPEED_M_S`) enters an epoch. Recordings hold few of them (the
    /// seconds before and after a walk) and a network that has seen too few keeps predicting
    /// walking speed while the phone lies still, which integration turns into metres.
    #[serde(default = "one")]
    pub rest_repeat: usize,
    /// The spectra's standardisation divisors: the paper's constants or this training set's.
    #[serde(default)]
    pub standardization: StandardizationChoice,
    /// Sentence of the prompt at training and at test time.
    #[serde(default)]
    pub prompt_template: PromptTemplate,
    /// How training draws its prompt variants.
    #[serde(default)]
    pub prompt_weighting: VariantWeighting,
    /// Validation windows scored by the validation metric (evenly spaced when there are more).
    #[serde(default = "default_max_val_windows")]
    pub max_val_windows: usize,
    /// `[data.augmentation]`: a real phone's sensor errors added to the training windows' input
    /// (`pdnav_data::windows::SensorAugmentation`; all off by default).
    #[serde(default, skip_serializing_if = "is_off")]
    pub augmentation: SensorAugmentation,
}

fn is_off(a: &SensorAugmentation) -> bool {
    !a.is_active()
}

fn default_window() -> usize {
    WINDOW_LENGTH
}
fn default_stride() -> usize {
    TRAIN_STRIDE
}
fn default_max_val_windows() -> usize {
    DEFAULT_MAX_VAL_WINDOWS
}
fn yes() -> bool {
    true
}
fn one() -> usize {
    1
}

impl DataConfig {
    /// One source, the paper's window settings.
    pub fn with_sources(sources: Vec<SourceConfig>) -> DataConfig {
        DataConfig {
            sources,
            window: default_window(),
            stride: default_stride(),
            yaw_augmentation: true,
            random_offsets: false,
            time_stretch: 0.0,
            frame: WindowFrame::World,
            rest_repeat: 1,
            standardization: StandardizationChoice::default(),
            prompt_template: PromptTemplate::default(),
            prompt_weighting: VariantWeighting::default(),
            max_val_windows: default_max_val_windows(),
            augmentation: SensorAugmentation::default(),
        }
    }

    /// Samples a training span holds beyond its window: room for an offset within the stride and
    /// for the fastest playback, which reads the most samples.
    pub fn span_margin(&self) -> usize {
        let offsets = if self.random_offsets {
            self.stride.saturating_sub(1)
        } else {
            0
        };
        let stretch = (self.time_stretch * self.window.saturating_sub(1) as f64).ceil() as usize;
        offsets + stretch
    }

    fn validate(&self) -> Result<()> {
        if self.sources.is_empty() {
            return Err(Error::invalid(
                "[data] needs at least one entry in `sources`",
            ));
        }
        if self.window != WINDOW_LENGTH {
            return Err(Error::invalid(format!(
                "[data] window = {}: the network's spectra are built for {WINDOW_LENGTH}-sample windows",
                self.window
            )));
        }
        if self.frame == WindowFrame::Heading && self.yaw_augmentation {
            return Err(Error::invalid(
                "[data] frame = \"heading\" with yaw_augmentation = true: the random yaw would undo \
                 the heading frame; set yaw_augmentation = false",
            ));
        }
        if !(self.time_stretch.is_finite() && (0.0..=MAX_TIME_STRETCH).contains(&self.time_stretch))
        {
            return Err(Error::invalid(format!(
                "[data] time_stretch = {}: must be between 0 and {MAX_TIME_STRETCH}",
                self.time_stretch
            )));
        }
        if self.frame == WindowFrame::Body && (self.time_stretch > 0.0 || self.yaw_augmentation) {
            return Err(Error::invalid(
                "[data] frame = \"body\": the time stretch and the random yaw need a \
                 gravity-aligned frame; set time_stretch = 0 and yaw_augmentation = false",
            ));
        }
        if self.stride == 0 || self.max_val_windows == 0 || self.rest_repeat == 0 {
            return Err(Error::invalid(
                "[data] stride, max_val_windows and rest_repeat must be at least 1",
            ));
        }
        for (i, s) in self.sources.iter().enumerate() {
            s.validate()
                .map_err(|e| Error::invalid(format!("[data] sources[{i}]: {e}")))?;
        }
        self.augmentation
            .validate()
            .map_err(|e| Error::invalid(e.to_string()))
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StandardizationChoice {
    /// The authors' four constants.
    #[default]
    Paper,
    /// Computed from the training windows (see `pdnav_data::windows::Standardization`).
    Dataset,
}

/// `[model]`: a named preset, its objective and overrides of any of its settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// `paper`, `small` or `tiny`.
    #[serde(default = "default_preset")]
    pub preset: String,
    /// `diffusion` (PD) or `regression` (the deterministic-regression ablation of the same net).
    #[serde(default)]
    pub objective: ObjectiveChoice,
    /// A pre-trained VAE (a `pdnav train vae` run folder or checkpoint); else `RUN/vae` if it
    /// exists, else the encoder stays frozen at its random initialisation (a warning says so).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vae: Option<PathBuf>,
    /// Values replacing the preset's (the keys of the model's `config.json`, nested tables
    /// allowed); unknown keys are errors.
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub overrides: toml::Table,
}

fn default_preset() -> String {
    "small".to_string()
}

impl Default for ModelConfig {
    fn default() -> Self {
        ModelConfig {
            preset: default_preset(),
            objective: ObjectiveChoice::default(),
            vae: None,
            overrides: toml::Table::new(),
        }
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectiveChoice {
    #[default]
    Diffusion,
    Regression,
}

/// `[train]` / `[vae]`: optimisation, schedule, validation and checkpoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Optimiser steps of the first stage; `epochs` instead counts passes over the windows
    /// (neither: one epoch).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub epochs: Option<usize>,
    pub batch: usize,
    pub lr: f64,
    /// Learning rate at the end of the cosine decay.
    pub min_lr: f64,
    /// Share of the first stage's steps used for the linear warm-up.
    pub warmup: f64,
    pub weight_decay: f64,
    /// Largest gradient norm (0 = no clipping), of all gradients together unless `clip_scope`
    /// says otherwise.
    pub clip: f64,
    pub clip_scope: ClipScope,
    pub seed: u64,
    /// Exponential moving average of the weights (decay per step), validated and saved as best.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ema: Option<f64>,
    /// Validate every this many steps (and at the end of every stage).
    pub validate_every: usize,
    /// Sampling steps of the validation predictions (as inference runs them).
    pub val_steps: usize,
    /// Save `checkpoints/last` every this many steps (and at every validation).
    pub checkpoint_every: usize,
    /// Stop after this many validations without improvement (0 = never).
    pub patience: usize,
    /// A second stage with reduce-on-plateau after the warm-up + cosine one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stage2: Option<Stage2Config>,
    /// Start from the weights of this model folder or checkpoint instead of a fresh
    /// initialisation (fine-tuning, or a run continued with a new schedule): its configuration
    /// must be the run's; the optimiser starts afresh.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init: Option<PathBuf>,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            steps: None,
            epochs: None,
            batch: 32,
            lr: DEFAULT_LR,
            min_lr: 0.0,
            warmup: DEFAULT_WARMUP_FRACTION,
            weight_decay: DEFAULT_WEIGHT_DECAY,
            clip: DEFAULT_CLIP_NORM,
            clip_scope: ClipScope::Global,
            seed: 42,
            ema: None,
            validate_every: 200,
            val_steps: 1,
            checkpoint_every: 100,
            patience: 0,
            stage2: None,
            init: None,
        }
    }
}

impl TrainConfig {
    /// The VAE pre-training defaults (the authors' learning rate 1e-3).
    pub fn vae() -> TrainConfig {
        TrainConfig {
            lr: 1e-3,
            ..TrainConfig::default()
        }
    }

    fn validate(&self, table: &str) -> Result<()> {
        let bad = |msg: String| Err(Error::invalid(format!("[{table}] {msg}")));
        match (self.steps, self.epochs) {
            (Some(_), Some(_)) => return bad("give `steps` or `epochs`, not both".into()),
            (Some(0), _) | (_, Some(0)) => return bad("steps / epochs must be at least 1".into()),
            _ => {}
        }
        if self.batch == 0 || self.validate_every == 0 || self.checkpoint_every == 0 {
            return bad("batch, validate_every and checkpoint_every must be at least 1".into());
        }
        let rates_valid =
            self.lr.is_finite() && self.lr > 0.0 && (0.0..=self.lr).contains(&self.min_lr);
        if !rates_valid {
            return bad(format!(
                "need lr > 0 and 0 <= min_lr <= lr, got lr {} and min_lr {}",
                self.lr, self.min_lr
            ));
        }
        if !(0.0..1.0).contains(&self.warmup) {
            return bad(format!(
                "warmup is a fraction in [0, 1), got {}",
                self.warmup
            ));
        }
        if !(self.weight_decay >= 0.0 && self.clip >= 0.0) {
            return bad("weight_decay and clip must be >= 0".into());
        }
        if let Some(d) = self.ema {
            if !(0.0..1.0).contains(&d) {
                return bad(format!("ema is a decay in [0, 1), got {d}"));
            }
        }
        if !(1..=pdnav_model::diffusion::MAX_INFERENCE_STEPS).contains(&self.val_steps) {
            return bad(format!(
                "val_steps must be in 1..={}, got {}",
                pdnav_model::diffusion::MAX_INFERENCE_STEPS,
                self.val_steps
            ));
        }
        if let Some(s) = &self.stage2 {
            s.validate().or_else(|e| bad(format!("stage2: {e}")))?;
        }
        Ok(())
    }
}

/// `[train.stage2]`: reduce-on-plateau after the first stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stage2Config {
    pub steps: usize,
    /// Learning rate at the start of the stage.
    pub lr: f64,
    /// Multiplier applied when the validation metric stalls.
    #[serde(default = "default_factor")]
    pub factor: f64,
    /// Validations without improvement before the learning rate is reduced.
    #[serde(default = "default_plateau_patience")]
    pub patience: usize,
    #[serde(default)]
    pub min_lr: f64,
}

fn default_factor() -> f64 {
    0.5
}
fn default_plateau_patience() -> usize {
    2
}

impl Stage2Config {
    fn validate(&self) -> Result<()> {
        let valid = self.steps > 0
            && self.lr.is_finite()
            && self.lr > 0.0
            && self.factor > 0.0
            && self.factor < 1.0
            && self.min_lr >= 0.0;
        if !valid {
            return Err(Error::invalid(format!(
                "need steps >= 1, lr > 0, 0 < factor < 1 and min_lr >= 0, got {self:?}"
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
[data]
sources = [{ kind = "simulator", root = "sim", minutes = 2.0 }]
[train]
steps = 10
"#;

    #[test]
    fn minimal_file_gets_the_paper_defaults() {
        let c = RunConfig::parse(MINIMAL, Path::new("run.toml")).unwrap();
        assert_eq!(c.data.window, 100);
        assert_eq!(c.data.stride, 33);
        assert_eq!(c.train.steps, Some(10));
        assert_eq!(c.train.lr, 1e-4);
        assert_eq!(c.train.weight_decay, 0.01);
        assert_eq!(c.train.clip, 1.0);
        assert_eq!(c.vae.lr, 1e-3);
        assert_eq!(c.model.preset, "small");
        assert_eq!(c.train.clip_scope, ClipScope::Global);
        // A `[vae]` table without `lr` keeps the VAE's default, not PD's.
        let vae = format!("{MINIMAL}[vae]\nsteps = 5\n");
        let c = RunConfig::parse(&vae, Path::new("run.toml")).unwrap();
        assert_eq!((c.vae.steps, c.vae.lr), (Some(5), 1e-3));
        let vae = format!("{MINIMAL}[vae]\nlr = 2e-4\nclip_scope = \"parameter\"\n");
        let c = RunConfig::parse(&vae, Path::new("run.toml")).unwrap();
        assert_eq!((c.vae.lr, c.vae.clip_scope), (2e-4, ClipScope::Parameter));
    }

    #[test]
    fn typos_name_the_key_and_line() {
        let text = MINIMAL.replace("steps = 10", "steps = 10\nlerning_rate = 1e-3");
        let e = RunConfig::parse(&text, Path::new("run.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("run.toml") && e.contains("lerning_rate"), "{e}");
        assert!(e.contains("line 6"), "{e}");
        let text = MINIMAL.replace("minutes", "minuts");
        let e = RunConfig::parse(&text, Path::new("run.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("minuts"), "{e}");
    }

    #[test]
    fn inconsistent_values_are_refused() {
        let both = MINIMAL.replace("steps = 10", "steps = 10\nepochs = 2");
        let e = RunConfig::parse(&both, Path::new("r.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not both"), "{e}");
        let oxiod = r#"
[data]
sources = [{ kind = "oxiod", root = "ox" }]
"#;
        let e = RunConfig::parse(oxiod, Path::new("r.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no split lists") && e.contains("sources[0]"),
            "{e}"
        );
        let warm = MINIMAL.replace("steps = 10", "steps = 10\nwarmup = 1.5");
        assert!(RunConfig::parse(&warm, Path::new("r.toml")).is_err());
        let heading = MINIMAL.replace("[data]", "[data]\nframe = \"heading\"");
        let e = RunConfig::parse(&heading, Path::new("r.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("yaw_augmentation = false"), "{e}");
        let heading = heading.replace("[data]", "[data]\nyaw_augmentation = false");
        let c = RunConfig::parse(&heading, Path::new("r.toml")).unwrap();
        assert_eq!(c.data.frame, WindowFrame::Heading);
        let stretch = MINIMAL.replace("[data]", "[data]\ntime_stretch = 0.7");
        let e = RunConfig::parse(&stretch, Path::new("r.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("time_stretch = 0.7"), "{e}");
    }

    #[test]
    fn spans_hold_room_for_offsets_and_the_fastest_playback() {
        let text = MINIMAL.replace(
            "[data]",
            "[data]\nrandom_offsets = true\ntime_stretch = 0.2",
        );
        let c = RunConfig::parse(&text, Path::new("r.toml")).unwrap();
        // An offset of up to 32 samples, then 99 gaps at up to 1.2 samples each: 119 samples.
        assert_eq!(c.data.span_margin(), 32 + 20);
        assert_eq!(
            RunConfig::parse(MINIMAL, Path::new("r.toml"))
                .unwrap()
                .data
                .span_margin(),
            0
        );
    }

    #[test]
    fn written_configuration_reads_back() {
        let c = RunConfig::parse(MINIMAL, Path::new("run.toml")).unwrap();
        let d = tempfile::tempdir().unwrap();
        c.write_beside(d.path()).unwrap();
        let back = RunConfig::parse(
            &std::fs::read_to_string(d.path().join(RUN_TOML)).unwrap(),
            Path::new(RUN_TOML),
        )
        .unwrap();
        assert_eq!(back, c);
        let json: RunConfig =
            serde_json::from_str(&std::fs::read_to_string(d.path().join(RUN_JSON)).unwrap())
                .unwrap();
        assert_eq!(json, c);
    }

    #[test]
    fn loaded_roots_are_absolute_and_the_saved_copy_loads_the_same() {
        let d = tempfile::tempdir().unwrap();
        let file = d.path().join("run.toml");
        std::fs::write(&file, MINIMAL).unwrap();
        let c = RunConfig::load(&file).unwrap();
        let root = &c.data.sources[0].root;
        assert!(root.is_absolute(), "{}", root.display());
        assert_eq!(root, &std::path::absolute(d.path().join("sim")).unwrap());
        let run = d.path().join("elsewhere/run");
        std::fs::create_dir_all(&run).unwrap();
        c.write_beside(&run).unwrap();
        assert_eq!(RunConfig::load(&run.join(RUN_TOML)).unwrap(), c);
    }
}
