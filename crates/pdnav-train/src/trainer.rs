//! The training loop shared by the VAE pre-training and PD: AdamW with gradient clipping, the
//! warm-up + cosine (+ plateau) schedule, optional EMA, periodic validation with best-checkpoint
//! selection and early stopping, atomic checkpoints, resume and Ctrl-C.
//!
//! A [`Task`] says what a model is, how its loss and its validation metric are computed and how
//! it is saved; the loop owns everything else. Every random draw of step `k` is seeded from the
//! run's seed and `k` (see [`crate::seed`]), and the optimiser state is restored exactly, so a
//! resumed run continues the uninterrupted one.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use burn::grad_clipping::GradientClippingConfig;
use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use indicatif::{ProgressBar, ProgressStyle};
use pdnav_model::model_folder::resolve_model_dir;
use pdnav_model::pedestrian_diffusion::{param_ids, restore_param_ids};

use crate::batches::{SampleBatch, TrainingSet};
use crate::checkpoint::{
    existing_last, read_best, write_best, BestRecord, RunFolder, TrainState, EMA_DIR,
    OPTIMIZER_FILE, STATE_FILE, STATE_FORMAT,
};
use crate::config::TrainConfig;
use crate::grad_clip::{clip_global_norm, ClipScope};
use crate::loss_value::scalar;
use crate::metrics_log::{MetricsLog, MetricsRecord};
use crate::schedule::LrSchedule;
use crate::seed::{derive_seed, Stream};
use crate::{ema, Error, Result};

/// A training loss: the scalar to minimise and named parts for the log.
pub struct StepLoss {
    pub total: Tensor<1>,
    pub parts: Vec<(String, f64)>,
}

/// A validation result: lower `metric` is better.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    pub metric: f64,
    pub parts: Vec<(String, f64)>,
}

/// What the loop trains.
pub trait Task {
    type Model: Module + Clone + std::fmt::Debug + 'static;

    /// `vae` or `pd`, recorded in checkpoints.
    fn kind(&self) -> &'static str;
    /// A freshly initialised model on `device` (the autodiff device).
    fn init(&self, device: &Device) -> Result<Self::Model>;
    /// The loss of a batch of `epoch` (0-based, for losses that change with it); all
    /// randomness must come from `seed`.
    fn loss(
        &mut self,
        model: &Self::Model,
        batch: &SampleBatch,
        epoch: usize,
        seed: u64,
        device: &Device,
    ) -> Result<StepLoss>;
    /// The validation metric of a model without autodiff on `device`, computed the way
    /// inference runs (`steps` sampling steps, noise from `seed`).
    fn validate(
        &mut self,
        model: &Self::Model,
        batches: &[SampleBatch],
        steps: usize,
        seed: u64,
        device: &Device,
    ) -> Result<Validation>;
    /// Writes `model.safetensors` and the model's `config.json` into `dir`.
    fn save(&self, model: &Self::Model, dir: &Path) -> Result<()>;
    /// Reads what [`Task::save`] wrote; clear errors for missing, corrupt or mismatched files.
    fn load(&self, dir: &Path, device: &Device) -> Result<Self::Model>;
    /// State the task keeps between steps (checkpointed).
    fn state(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
    fn restore(&mut self, _state: &serde_json::Value) -> Result<()> {
        Ok(())
    }
}

/// How to run the loop.
#[derive(Debug, Clone, Default)]
pub struct TrainOptions {
    /// Continue from `checkpoints/last` (an error if there is none).
    pub resume: bool,
    /// Show a progress bar.
    pub progress: bool,
    /// Stop (saving a checkpoint) once this many steps are done.
    pub stop_after: Option<usize>,
    /// Raised by the caller (e.g. on Ctrl-C): the loop saves a checkpoint at the end of the
    /// current step and returns [`Error::Interrupted`].
    pub cancel: Option<Arc<AtomicBool>>,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOutcome {
    /// Optimiser steps completed (in total, over every resume).
    pub steps: usize,
    pub total_steps: usize,
    pub best: Option<BestRecord>,
    /// Stopped by `stop_after` before the end: resume to continue.
    pub interrupted: bool,
    pub stopped_early: bool,
    /// Wall time of this invocation.
    pub elapsed_s: f64,
    /// Steps per second in this invocation.
    pub steps_per_s: f64,
}

/// The first-stage step count of `config` for `windows` training windows.
pub fn stage1_steps(config: &TrainConfig, set: &TrainingSet) -> usize {
    match (config.steps, config.epochs) {
        (Some(s), _) => s,
        (None, e) => e.unwrap_or(1) * set.batches_per_epoch(config.batch),
    }
}

/// Trains `task` on `train` (validating on `val`) into `run_dir`.
pub fn train<T: Task>(
    task: &mut T,
    train: &TrainingSet,
    val: &[SampleBatch],
    config: &TrainConfig,
    run_dir: &Path,
    options: &TrainOptions,
) -> Result<TrainOutcome> {
    let started = Instant::now();
    let run = RunFolder::new(run_dir);
    let device = Device::flex().autodiff();
    let inner = Device::flex();
    let mut optim = optimizer(config);
    let (mut model, mut state, mut average) = match (options.resume, existing_last(&run)?) {
        (true, Some(last)) => {
            let (model, state, average, restored) = resume(task, &last, config, &device, &inner)?;
            optim = optim.load_record(restored);
            (model, state, average)
        }
        (true, None) => {
            return Err(Error::checkpoint(
                &run.last(),
                "--resume: no checkpoint to resume from (state.json missing)",
            ))
        }
        (false, Some(last)) => {
            return Err(Error::checkpoint(
                &last,
                "the run folder already holds a checkpoint: pass --resume to continue it, or \
                 choose another folder",
            ))
        }
        (false, None) => {
            device.seed(derive_seed(config.seed, Stream::Init, 0));
            let model = match &config.init {
                Some(path) => task.load(&resolve_model_dir(path)?, &device)?,
                None => task.init(&device)?,
            };
            let state = TrainState {
                format: STATE_FORMAT,
                task: task.kind().to_string(),
                step: 0,
                seed: config.seed,
                batch: config.batch,
                schedule: LrSchedule::new(config, stage1_steps(config, train)),
                best: None,
                since_best: 0,
                finished: false,
                stopped_early: false,
                param_ids: param_ids(&model),
                task_state: serde_json::Value::Null,
            };
            let average = config.ema.map(|_| model.valid());
            (model, state, average)
        }
    };
    std::fs::create_dir_all(run_dir).map_err(Error::io(run_dir))?;
    let mut log = MetricsLog::open(run_dir, state.step)?;
    let total = state.schedule.total_steps();
    let per_epoch = train.batches_per_epoch(config.batch);
    let bar = progress_bar(options.progress, total, state.step, task.kind());
    let start_step = state.step;
    let mut interrupted = false;

    while state.step < total && !state.finished {
        let step = state.step;
        let lr = state.schedule.lr(step);
        let batch = train.batch(config.seed, step, config.batch)?;
        let loss_seed = derive_seed(config.seed, Stream::Model, step as u64);
        device.seed(loss_seed);
        let loss = task.loss(&model, &batch, step / per_epoch, loss_seed, &device)?;
        let value = scalar(&loss.total)?;
        if !value.is_finite() {
            return Err(Error::invalid(format!(
                "training loss is {value} at step {step} (lr {lr:.3e}): {}",
                after_divergence(&run, step, section(task.kind()))?
            )));
        }
        model = apply_gradients(model, loss.total, &mut optim, &mut average, lr, config)?;
        state.step += 1;
        let epoch = step / per_epoch;
        log.write(&MetricsRecord {
            kind: "train".into(),
            step: state.step,
            epoch,
            lr,
            value,
            parts: loss.parts,
            elapsed_s: started.elapsed().as_secs_f64(),
        })?;
        bar.set_position(state.step as u64);
        bar.set_message(format!("loss {value:.4} lr {lr:.2e} epoch {epoch}"));

        let stage_end = state.step == state.schedule.stage1_steps || state.step == total;
        let validated = state.step % config.validate_every == 0 || stage_end;
        if validated {
            let evaluated = average.clone().unwrap_or_else(|| model.valid());
            let v = task.validate(
                &evaluated,
                val,
                config.val_steps,
                derive_seed(config.seed, Stream::Sampling, 0),
                &inner,
            )?;
            log.write(&MetricsRecord {
                kind: "val".into(),
                step: state.step,
                epoch,
                lr,
                value: v.metric,
                parts: v.parts.clone(),
                elapsed_s: started.elapsed().as_secs_f64(),
            })?;
            say(
                &bar,
                options,
                format!(
                    "[{}] step {}/{total}: validation {:.5}{}",
                    task.kind(),
                    state.step,
                    v.metric,
                    if state.best.as_ref().is_none_or(|b| v.metric < b.metric) {
                        " (best)"
                    } else {
                        ""
                    }
                ),
            );
            state.schedule.on_validation(state.step - 1, v.metric);
            if state.best.as_ref().is_none_or(|b| v.metric < b.metric) {
                let best = BestRecord {
                    step: state.step,
                    metric: v.metric,
                    parts: v.parts,
                };
                pdnav_core::io::atomic::replace_dir(&run.best(), |dir| {
                    task.save(&evaluated, dir)?;
                    write_best(dir, &best)
                })?;
                state.best = Some(best);
                state.since_best = 0;
            } else {
                state.since_best += 1;
                if config.patience > 0 && state.since_best >= config.patience {
                    state.stopped_early = true;
                    state.finished = true;
                    say(
                        &bar,
                        options,
                        format!(
                            "[{}] early stop: {} validations without improvement",
                            task.kind(),
                            state.since_best
                        ),
                    );
                }
            }
        }
        if state.step == total {
            state.finished = true;
        }
        let cancelled = options
            .cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::SeqCst));
        let stop_requested = cancelled || options.stop_after.is_some_and(|s| state.step >= s);
        if validated
            || state.finished
            || stop_requested
            || state.step % config.checkpoint_every == 0
        {
            save_last(task, &run, &model, average.as_ref(), &optim, &mut state)?;
        }
        if cancelled && !state.finished {
            bar.finish_and_clear();
            return Err(Error::Interrupted {
                step: state.step,
                run: run_dir.to_path_buf(),
            });
        }
        if stop_requested && !state.finished {
            interrupted = true;
            say(
                &bar,
                options,
                format!(
                    "[{}] stopped at step {}; continue with --resume",
                    task.kind(),
                    state.step
                ),
            );
            break;
        }
    }
    bar.finish_and_clear();
    let elapsed_s = started.elapsed().as_secs_f64();
    Ok(TrainOutcome {
        steps: state.step,
        total_steps: total,
        best: state.best.clone(),
        interrupted,
        stopped_early: state.stopped_early,
        elapsed_s,
        steps_per_s: (state.step - start_step) as f64 / elapsed_s.max(1e-9),
    })
}

/// The table of the run configuration that configures the training of `kind`.
fn section(kind: &str) -> &'static str {
    if kind == "vae" {
        "[vae]"
    } else {
        "[train]"
    }
}

/// What a run whose loss at `step` stopped being finite leaves, and what to do: a `--resume`
/// would take the same steps again (a resumed run keeps its configuration, the learning rate
/// included), so the way on is a new run folder with a lower rate, from scratch or from saved
/// weights whose loss was finite (a checkpoint of an earlier step; the last one, when it was
/// saved at `step`, holds the very weights whose loss this is). `section` is the
/// configuration's table of this training (`[train]`, or `[vae]`).
fn after_divergence(run: &RunFolder, step: usize, section: &str) -> Result<String> {
    let Some(last) = existing_last(run)? else {
        return Ok(format!(
            "no checkpoint was saved yet; lower {section} lr and start again (the run folder {} \
             holds no checkpoint, so it can be used again)",
            run.root.display()
        ));
    };
    let saved = TrainState::read(&last.join(STATE_FILE))?.step;
    let what = format!("the last checkpoint {} (step {saved})", last.display());
    match pdnav_model::model_folder::check_finite_weights(&last) {
        Err(pdnav_model::Error::NonFiniteWeights { tensor, count, .. }) => {
            return Ok(format!(
                "{what} already holds {count} non-finite weight(s), the first in tensor \
                 `{tensor}`; lower {section} lr and start again in a new run folder"
            ))
        }
        Err(e) => return Err(e.into()),
        Ok(()) => {}
    }
    // Weights whose own loss was finite: the last checkpoint's if it is older than this step,
    // else the best one's if that is.
    let best = run.best();
    let earlier = if saved < step {
        Some((last.clone(), saved))
    } else {
        read_best(&best)
            .ok()
            .filter(|b| b.step < step)
            .map(|b| (best, b.step))
    };
    let resume = "--resume would take the same steps again (a resumed run keeps its \
                  configuration, the learning rate included)";
    let intact = if saved < step {
        "is intact"
    } else {
        "holds the weights whose loss this is"
    };
    Ok(match earlier {
        Some((dir, at)) => {
            // `init` is read relative to the configuration file: an absolute path works from
            // anywhere.
            let init = std::path::absolute(&dir).unwrap_or(dir);
            format!(
                "{what} {intact}, but {resume}; lower {section} lr and start a new run folder, \
                 from scratch or from the weights of step {at} with `init = \"{}\"` in {section}",
                init.display()
            )
        }
        None => format!(
            "{what} {intact}, and {resume}; lower {section} lr and start again in a new run folder"
        ),
    })
}

/// Backward of `loss`, the configured gradient clipping, one AdamW step at `lr` and the EMA
/// update: everything of a step after the loss.
fn apply_gradients<M: Module + Clone + std::fmt::Debug + 'static>(
    model: M,
    loss: Tensor<1>,
    optim: &mut ModuleOptimizer,
    average: &mut Option<M>,
    lr: f64,
    config: &TrainConfig,
) -> Result<M> {
    let mut grads = GradientsParams::from_grads(loss.backward(), &model);
    if config.clip > 0.0 && config.clip_scope == ClipScope::Global {
        clip_global_norm(&model, &mut grads, config.clip)?;
    }
    let model = optim.step(lr, model, grads);
    if let (Some(decay), Some(avg)) = (config.ema, average.take()) {
        *average = Some(ema::update(avg, &model.valid(), decay));
    }
    Ok(model)
}

/// Seconds of each of `iterations` training steps of a fresh `task` model on `batch`, after
/// `warmup` untimed ones: the loop's own step (loss, backward, clipping, AdamW at `config.lr`,
/// EMA), the same batch every step, no data loading, validation or checkpoints. For `pdnav
/// bench --train`.
pub fn time_training_steps<T: Task>(
    task: &mut T,
    batch: &SampleBatch,
    config: &TrainConfig,
    warmup: usize,
    iterations: usize,
) -> Result<Vec<f64>> {
    if iterations == 0 {
        return Err(Error::invalid("bench: iterations must be positive"));
    }
    let device = Device::flex().autodiff();
    device.seed(derive_seed(config.seed, Stream::Init, 0));
    let mut model = task.init(&device)?;
    let mut optim = optimizer(config);
    let mut average = config.ema.map(|_| model.valid());
    let mut seconds = Vec::with_capacity(iterations);
    for step in 0..warmup + iterations {
        let started = Instant::now();
        let seed = derive_seed(config.seed, Stream::Model, step as u64);
        device.seed(seed);
        let loss = task.loss(&model, batch, 0, seed, &device)?;
        let value = scalar(&loss.total)?;
        if !value.is_finite() {
            return Err(Error::invalid(format!(
                "bench: training loss is {value} at step {step}"
            )));
        }
        model = apply_gradients(
            model,
            loss.total,
            &mut optim,
            &mut average,
            config.lr,
            config,
        )?;
        if step >= warmup {
            seconds.push(started.elapsed().as_secs_f64());
        }
    }
    Ok(seconds)
}

fn optimizer(config: &TrainConfig) -> ModuleOptimizer {
    let clipping = (config.clip > 0.0 && config.clip_scope == ClipScope::Parameter)
        .then_some(GradientClippingConfig::Norm(config.clip as f32));
    AdamWConfig::new()
        .with_weight_decay(config.weight_decay as f32)
        .with_grad_clipping(clipping)
        .init()
}

type Resumed<M> = (M, TrainState, Option<M>, burn::optim::OptimizerRecord);

fn resume<T: Task>(
    task: &mut T,
    last: &Path,
    config: &TrainConfig,
    device: &Device,
    inner: &Device,
) -> Result<Resumed<T::Model>> {
    let state = TrainState::read(&last.join(STATE_FILE))?;
    if state.task != task.kind() {
        return Err(Error::checkpoint(
            last,
            format!("is a {} checkpoint, not a {} one", state.task, task.kind()),
        ));
    }
    if state.seed != config.seed || state.batch != config.batch {
        return Err(Error::checkpoint(
            last,
            format!(
                "was trained with seed {} and batch {}; the configuration now says seed {} and \
                 batch {} (a resumed run must keep them)",
                state.seed, state.batch, config.seed, config.batch
            ),
        ));
    }
    let model = task.load(last, device)?;
    let model = restore_param_ids(model, &state.param_ids)
        .map_err(|e| Error::checkpoint(last, e.to_string()))?;
    let average = match config.ema {
        Some(_) => {
            let dir = last.join(EMA_DIR);
            let avg = if dir.is_dir() {
                task.load(&dir, inner)?
            } else {
                model.valid()
            };
            Some(
                restore_param_ids(avg, &state.param_ids)
                    .map_err(|e| Error::checkpoint(&dir, e.to_string()))?,
            )
        }
        None => None,
    };
    let optimizer_path = last.join(OPTIMIZER_FILE);
    let record = burn::optim::OptimizerRecord::load(&optimizer_path).map_err(|e| {
        Error::checkpoint(
            &optimizer_path,
            format!("optimizer state does not load: {e}"),
        )
    })?;
    task.restore(&state.task_state)?;
    Ok((model, state, average, record))
}

fn save_last<T: Task>(
    task: &T,
    run: &RunFolder,
    model: &T::Model,
    average: Option<&T::Model>,
    optim: &ModuleOptimizer,
    state: &mut TrainState,
) -> Result<()> {
    state.task_state = task.state();
    pdnav_core::io::atomic::replace_dir(&run.last(), |dir| {
        task.save(model, dir)?;
        if let Some(avg) = average {
            task.save(avg, &dir.join(EMA_DIR))?;
        }
        let path = dir.join(OPTIMIZER_FILE);
        optim
            .save(&path)
            .map_err(|e| Error::checkpoint(&path, format!("cannot save the optimizer: {e}")))?;
        state.write(&dir.join(STATE_FILE))
    })
}

/// A line above the progress bar (also when the bar is hidden because stderr is no terminal).
fn say(bar: &ProgressBar, options: &TrainOptions, line: String) {
    if options.progress {
        bar.suspend(|| eprintln!("{line}"));
    }
}

fn progress_bar(show: bool, total: usize, done: usize, what: &str) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total as u64);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} {msg} ETA {eta}",
    ) {
        bar.set_style(style);
    }
    bar.set_prefix(format!("train {what}"));
    bar.set_position(done as u64);
    bar
}
