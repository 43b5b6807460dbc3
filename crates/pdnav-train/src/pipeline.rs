//! `pdnav train vae`, `pdnav train pd` and `pdnav train baseline`: from a [`RunConfig`] to a
//! trained run folder.
//!
//! Both load the configured sources (simulating a simulator source first), cut the windows,
//! resolve the model and hand a [`Task`](crate::trainer::Task) to the training loop. The VAE run
//! lives in `RUN/vae/`; a PD run in `RUN/` picks its encoder up from there (or from
//! `[model] vae`).

use std::path::{Path, PathBuf};

use burn::prelude::*;
use pdnav_baselines::{BaselineConfig, InputFrame, InputView};
use pdnav_data::prompt::{all_profiles, ProfileSet};
use pdnav_data::windows::{SensorAugmentation, WindowFrame};
use pdnav_data::OrientationSource;
use pdnav_model::pedestrian_diffusion::PdConfig;
use pdnav_model::vae::VaeEncoder;

use crate::baseline_task::{BaselineTask, WINDOW_RATE_HZ};
use crate::batches::{SampleBatch, TrainingSet, ValidationSet};
use crate::config::RunConfig;
use crate::trainer::{train, TrainOptions, TrainOutcome};
use crate::vae_task::{load_vae_encoder, VaeTask};
use crate::{model_config, Error, Result};
use pdnav_data::sources::{load_split, prepare, RunSplit, SourceKind, SourcedRecording};
use pdnav_model::model_folder::{resolve_model_dir, TrainingInfo};

/// Folder of the VAE pre-training inside a run folder.
pub const VAE_RUN_DIR: &str = "vae";

/// The data of a training run.
#[derive(Debug)]
pub struct PreparedData {
    pub train: Vec<SourcedRecording>,
    pub val: Vec<SourcedRecording>,
    pub train_set: TrainingSet,
    pub val_batches: Vec<SampleBatch>,
}

/// What a training command did.
#[derive(Debug, Clone)]
pub struct TrainReport {
    pub run_dir: PathBuf,
    pub outcome: TrainOutcome,
    pub train_windows: usize,
    pub val_windows: usize,
    pub model_name: String,
}

/// Loads the training and validation splits of every source and cuts their windows.
pub fn prepare_data(config: &RunConfig, batch: usize, verbose: bool) -> Result<PreparedData> {
    for source in &config.data.sources {
        prepare(source, &mut |done, total| {
            if verbose {
                eprint!("\rsimulating {} ({done}/{total})   ", source.root.display());
            }
        })?;
    }
    if verbose
        && config
            .data
            .sources
            .iter()
            .any(|s| s.kind == SourceKind::Simulator)
    {
        eprintln!();
    }
    let load = |split: RunSplit| {
        load_split(&config.data.sources, split, &mut |done, total, path| {
            if verbose {
                eprint!(
                    "\rloading {} {done}/{total}: {}   ",
                    split.name(),
                    path.display()
                );
                if done == total {
                    eprintln!();
                }
            }
        })
    };
    let train = load(RunSplit::Train)?;
    let val = load(RunSplit::Val)?;
    if train.is_empty() {
        return Err(Error::invalid("[data] the training split is empty"));
    }
    if val.is_empty() {
        return Err(Error::invalid(
            "[data] the validation split is empty: best-checkpoint selection needs validation \
             sequences (give `val = [...]` in a source)",
        ));
    }
    let train_set = TrainingSet::new(&train, &config.data)?;
    let val_set = ValidationSet::new(&val, &config.data)?;
    if val_set.is_empty() {
        return Err(Error::invalid(
            "[data] the validation recordings hold no complete window",
        ));
    }
    let val_batches = val_set.batches(batch)?;
    if verbose {
        eprintln!(
            "{} training windows from {} recordings, {} validation windows from {}",
            train_set.len(),
            train.len(),
            val_set.len(),
            val.len()
        );
    }
    Ok(PreparedData {
        train,
        val,
        train_set,
        val_batches,
    })
}

/// The model of the run (the preset, its overrides and the standardisation).
pub fn run_model(config: &RunConfig, data: &PreparedData) -> Result<PdConfig> {
    let standardization =
        model_config::standardization(config.data.standardization, &data.train_set)?;
    model_config::resolve(&config.model, standardization)
}

/// Pre-trains the VAE of the run's model into `RUN/vae`.
pub fn train_vae(
    config: &RunConfig,
    run_dir: &Path,
    options: &TrainOptions,
) -> Result<TrainReport> {
    let dir = run_dir.join(VAE_RUN_DIR);
    pd_frame(config)?;
    start_run(config, &dir, options.resume)?;
    let data = prepare_data(config, config.vae.batch, options.progress)?;
    let model = run_model(config, &data)?;
    let mut task = VaeTask::new(model.vae, model.standardization)?;
    let outcome = train(
        &mut task,
        &data.train_set,
        &data.val_batches,
        &config.vae,
        &dir,
        options,
    )?;
    Ok(report(dir, outcome, &data, model.name))
}

/// Trains PD (or its regression ablation) into `run_dir`.
pub fn train_pd(config: &RunConfig, run_dir: &Path, options: &TrainOptions) -> Result<TrainReport> {
    pd_frame(config)?;
    start_run(config, run_dir, options.resume)?;
    let data = prepare_data(config, config.train.batch, options.progress)?;
    let model = run_model(config, &data)?;
    let encoder = match &config.train.init {
        Some(init) => {
            if config.model.vae.is_some() {
                return Err(Error::invalid(format!(
                    "[train] init = {}: the model there brings its own VAE encoder; drop                      [model] vae",
                    init.display()
                )));
            }
            None
        }
        None => pretrained_encoder(config, run_dir, &model)?,
    };
    if options.progress {
        match (&config.train.init, &encoder) {
            (Some(init), _) => eprintln!("weights (VAE encoder included): {}", init.display()),
            (None, Some((path, _))) => eprintln!("VAE encoder: {}", path.display()),
            (None, None) => {
                eprintln!("VAE encoder: none pre-trained (frozen at its initialisation)")
            }
        }
    }
    let name = model.name.clone();
    let info = training_info(config, &data);
    let mut task = crate::pd_task::PdTask::new(model, encoder.map(|e| e.1), info)?;
    let outcome = train(
        &mut task,
        &data.train_set,
        &data.val_batches,
        &config.train,
        run_dir,
        options,
    )?;
    Ok(report(run_dir.to_path_buf(), outcome, &data, name))
}

/// PD's windows are gravity-aligned: its velocity has a direction only there.
fn pd_frame(config: &RunConfig) -> Result<()> {
    if config.data.frame == WindowFrame::Body {
        return Err(Error::invalid(
            "[data] frame = \"body\" is for the body-frame baselines (ionet); PD takes \"world\" \
             or \"heading\"",
        ));
    }
    Ok(())
}

/// Trains the baseline `[model] preset` names into `run_dir`, on windows cut for it: the
/// preset's window (at 100 Hz) and training stride, the world frame with the preset's random yaw,
/// its start jitter as random offsets, and TLIO's bias and gravity perturbations where its
/// recipe has them and `[data.augmentation]` sets none.
pub fn train_baseline(
    config: &RunConfig,
    run_dir: &Path,
    options: &TrainOptions,
) -> Result<TrainReport> {
    let baseline = model_config::resolve_baseline(&config.model)?;
    let data_config = baseline_data(config, &baseline)?;
    start_run(config, run_dir, options.resume)?;
    let data = prepare_data(&data_config, config.train.batch, options.progress)?;
    let info = training_info(&data_config, &data);
    let name = baseline.name.clone();
    let mut task = BaselineTask::new(baseline, info)?;
    let outcome = train(
        &mut task,
        &data.train_set,
        &data.val_batches,
        &config.train,
        run_dir,
        options,
    )?;
    Ok(report(run_dir.to_path_buf(), outcome, &data, name))
}

/// The run configuration whose `[data]` cuts the windows `baseline` takes.
fn baseline_data(config: &RunConfig, baseline: &BaselineConfig) -> Result<RunConfig> {
    let input = &baseline.input;
    if config.data.frame != WindowFrame::World {
        return Err(Error::invalid(format!(
            "[data] frame = \"{}\": baselines take the world frame (a body-frame preset reads \
             the device frame itself; the random yaw is the preset's)",
            config.data.frame
        )));
    }
    let view = InputView::new(input, WINDOW_RATE_HZ)?;
    let mut derived = config.clone();
    let data = &mut derived.data;
    data.window = view.source_window();
    data.stride =
        ((input.train_stride as f64 * WINDOW_RATE_HZ / input.rate_hz).round() as usize).max(1);
    data.yaw_augmentation = baseline.recipe.augmentation.random_yaw;
    if input.frame == InputFrame::Body {
        data.frame = WindowFrame::Body;
        data.yaw_augmentation = false;
        if data.time_stretch > 0.0 {
            return Err(Error::invalid(format!(
                "baseline '{}' reads the device frame: [data] time_stretch needs a \
                 gravity-aligned frame, set it to 0",
                baseline.name
            )));
        }
    }
    data.random_offsets |= baseline.recipe.augmentation.start_shift.is_some();
    if baseline.recipe.augmentation.imu_perturbation && !data.augmentation.is_active() {
        data.augmentation = TLIO_PERTURBATION;
    }
    Ok(derived)
}

/// TLIO's training perturbations (baselines.md §6.1): per-window biases of up to 0.05 rad/s and
/// 0.2 m/s², and a gravity tilt of up to 5° that leaves the target as it is.
const TLIO_PERTURBATION: SensorAugmentation = SensorAugmentation {
    tilt_deg: 5.0,
    accel_bias: 0.2,
    gyro_bias: 0.05,
    accel_scale: 0.0,
    gyro_scale: 0.0,
    accel_noise: 0.0,
    gyro_noise: 0.0,
};

/// What a PD checkpoint records of its training data.
pub fn training_info(config: &RunConfig, data: &PreparedData) -> TrainingInfo {
    let mut datasets: Vec<String> = Vec::new();
    for r in &data.train {
        if !datasets.contains(&r.dataset) {
            datasets.push(r.dataset.clone());
        }
    }
    let orientations: Vec<OrientationSource> = data
        .train
        .iter()
        .map(|r| r.recording.orientation_source)
        .collect();
    let orientation = orientations
        .first()
        .copied()
        .filter(|o| orientations.iter().all(|x| x == o));
    TrainingInfo {
        datasets,
        orientation,
        prompt_template: config.data.prompt_template,
        training_prompts: all_profiles(
            data.train_set.metadata(),
            config.data.prompt_template,
            ProfileSet::Recorded,
        ),
        frame: config.data.frame,
    }
}

/// The VAE encoder PD starts from: `[model] vae`, else `RUN/vae` when it holds a trained VAE.
fn pretrained_encoder(
    config: &RunConfig,
    run_dir: &Path,
    model: &PdConfig,
) -> Result<Option<(PathBuf, VaeEncoder)>> {
    let candidate = match &config.model.vae {
        Some(path) => path.clone(),
        None => {
            let dir = run_dir.join(VAE_RUN_DIR);
            if resolve_model_dir(&dir).is_err() {
                return Ok(None);
            }
            dir
        }
    };
    let dir = resolve_model_dir(&candidate)?;
    let (vae, encoder) = load_vae_encoder(&dir, &Device::flex())?;
    if vae.vae != model.vae {
        return Err(Error::checkpoint(
            &dir,
            format!(
                "this VAE ({:?}) does not fit model '{}' (its VAE is {:?})",
                vae.vae, model.name, model.vae
            ),
        ));
    }
    if vae.standardization != model.standardization {
        return Err(Error::checkpoint(
            &dir,
            format!(
                "this VAE was trained on spectra standardised by {:?}, the model uses {:?} \
                 (`[data] standardization` changed?)",
                vae.standardization, model.standardization
            ),
        ));
    }
    Ok(Some((dir, encoder)))
}

/// Writes the configuration into a fresh run folder, or checks it against a resumed one's.
fn start_run(config: &RunConfig, dir: &Path, resume: bool) -> Result<()> {
    let saved = dir.join(crate::config::RUN_JSON);
    if resume && saved.is_file() {
        let before: RunConfig = pdnav_core::io::json::read_json(&saved)?;
        if before != *config {
            return Err(Error::config(
                &saved,
                "the run was started with another configuration; resume it with the same file \
                 (see run.json / run.toml there)",
            ));
        }
        return Ok(());
    }
    if !resume {
        if let Some(last) =
            crate::checkpoint::existing_last(&pdnav_model::model_folder::RunFolder::new(dir))?
        {
            return Err(Error::checkpoint(
                &last,
                "the run folder already holds a checkpoint: pass --resume to continue it, or \
                 choose another folder",
            ));
        }
    }
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    config.write_beside(dir)
}

fn report(
    run_dir: PathBuf,
    outcome: TrainOutcome,
    data: &PreparedData,
    model_name: String,
) -> TrainReport {
    TrainReport {
        run_dir,
        outcome,
        train_windows: data.train_set.len(),
        val_windows: data.val_batches.iter().map(|b| b.size).sum(),
        model_name,
    }
}
