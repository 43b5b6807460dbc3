//! `pdnav demo`: the whole pipeline with nothing but the repository, sized to finish within
//! [`FULL_BUDGET_MINUTES`] on a 2-core machine: simulate a data set, pre-train the VAE, train a
//! `small` PD and its deterministic-regression ablation on the same data, evaluate both and write
//! the report.
//!
//! The training steps are sized from the measured speed of this machine (a short calibration of
//! the `small` model's training step) and written to `OUT/demo.json`, so that an interrupted demo
//! run again into the same folder resumes with the same plan: finished stages are kept, an
//! unfinished one resumes from its checkpoint. Real OxIOD data, when given (or found in
//! `../shared/data/oxiod`), joins the simulated data in every split.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use pdnav_model::pedestrian_diffusion::PedestrianDiffusion;
use serde::{Deserialize, Serialize};

pub mod side_by_side;

use anyhow::{anyhow, Context, Result};
use pdnav_data::sources::{RunSplit, SourceConfig, SourceKind};
use pdnav_data::windows::{SensorAugmentation, WindowFrame};
use pdnav_eval::estimators::load;
use pdnav_eval::evaluation::{load_eval_data, run_eval, Entry, EvalOptions, PAPER_SWEEP};
use pdnav_report::ReportFiles;
use pdnav_train::checkpoint::{existing_last, RunFolder, TrainState, STATE_FILE};
use pdnav_train::config::{DataConfig, ModelConfig, ObjectiveChoice, RunConfig, TrainConfig};
use pdnav_train::pipeline::{prepare_data, run_model, train_pd, train_vae, VAE_RUN_DIR};
use pdnav_train::trainer::TrainOptions;

use self::side_by_side::{train_side_by_side, SideRun};
use crate::cancel::Interrupted;

/// The demo's promise on a 2-core machine (release build).
pub const FULL_BUDGET_MINUTES: f64 = 15.0;
/// Share of the budget the training stages may take (the rest: data, evaluation, margin).
const TRAINING_SHARE: f64 = 0.5;
/// Shares of the training time: VAE, PD, regression (the VAE steps are far cheaper).
const VAE_SHARE: f64 = 0.1;
const MODEL_SHARE: f64 = 0.45;
/// The demo's learning rate: its few hundred steps need a larger one than the authors' 1e-4
/// (the published OxIOD model was trained at the same rate; docs/RESULTS.md).
const DEMO_LR: f64 = 5e-4;
/// How often a training window at rest enters an epoch, and the largest attitude tilt error
/// added to a training window (degrees).
const DEMO_REST_REPEAT: usize = 8;
const DEMO_TILT_DEG: f64 = 2.0;
/// Validation passes per training run.
const VALIDATIONS: usize = 4;
/// Relative cost of one VAE step against one PD step (measured: about 1/40).
const VAE_STEP_COST: f64 = 0.025;
/// Simulated minutes of the full and the quick demo.
const FULL_SIMULATED_MINUTES: f64 = 20.0;
const QUICK_SIMULATED_MINUTES: f64 = 2.0;
const QUICK_STEPS: usize = 12;
/// Where the shared real data lives beside a checkout.
pub const SHARED_OXIOD: &str = "../shared/data/oxiod";

#[derive(Debug, Clone, PartialEq)]
pub struct DemoOptions {
    pub out: PathBuf,
    /// The tiny model and a few steps (tests, a first look).
    pub quick: bool,
    /// An OxIOD root to add (default: `../shared/data/oxiod` when present).
    pub oxiod: Option<PathBuf>,
    /// Overall time budget in minutes.
    pub budget_minutes: f64,
    pub progress: bool,
    /// The `pdnav` executable. With it, on two or more cores, PD and its regression ablation
    /// train at once in child processes ([`side_by_side`]), each for twice the steps.
    pub executable: Option<PathBuf>,
}

/// The demo's plan, fixed at its first run in a folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemoPlan {
    pub preset: String,
    pub oxiod: Option<PathBuf>,
    pub simulated_minutes: f64,
    pub batch: usize,
    pub vae_steps: usize,
    pub model_steps: usize,
    /// PD and the regression ablation train at once (`pdnav train pd` child processes).
    #[serde(default)]
    pub side_by_side: bool,
    /// Measured seconds per training step of the model (0 when not calibrated).
    pub seconds_per_step: f64,
}

/// What the demo produced.
#[derive(Debug, Clone)]
pub struct DemoReport {
    pub files: ReportFiles,
    pub pd_run: PathBuf,
    pub regression_run: PathBuf,
    pub minutes: f64,
}

/// Runs the demo into `options.out`.
pub fn run_demo(options: &DemoOptions) -> Result<DemoReport> {
    let started = Instant::now();
    std::fs::create_dir_all(&options.out).with_context(|| options.out.display().to_string())?;
    let plan_path = options.out.join("demo.json");
    let plan = match read_plan(&plan_path)? {
        Some(plan) => {
            say(
                options,
                &format!("resuming the demo planned in {}", plan_path.display()),
            );
            plan
        }
        None => {
            let plan = make_plan(options)?;
            pdnav_core::io::json::write_json(&plan_path, &plan)?;
            plan
        }
    };
    say(
        options,
        &format!(
            "plan: {} model, batch {}, VAE {} steps, PD and regression {} steps each{}{}",
            plan.preset,
            plan.batch,
            plan.vae_steps,
            plan.model_steps,
            if plan.side_by_side {
                ", side by side"
            } else {
                ""
            },
            if plan.seconds_per_step > 0.0 {
                format!(" (measured {:.2} s per step)", plan.seconds_per_step)
            } else {
                String::new()
            }
        ),
    );

    let pd_dir = options.out.join("pd");
    let regression_dir = options.out.join("regression");
    let pd = run_config(&plan, &options.out, ObjectiveChoice::Diffusion, None);
    stage(
        options,
        "VAE pre-training",
        &pd_dir.join(VAE_RUN_DIR),
        |o| Ok(train_vae(&pd, &pd_dir, o).map(|_| ())?),
    )?;
    let regression = run_config(
        &plan,
        &options.out,
        ObjectiveChoice::Regression,
        Some(
            std::path::absolute(pd_dir.join(VAE_RUN_DIR))
                .with_context(|| pd_dir.display().to_string())?,
        ),
    );
    match options.executable.as_deref().filter(|_| plan.side_by_side) {
        Some(exe) => train_both(
            options,
            &plan,
            exe,
            [(&pd, &pd_dir), (&regression, &regression_dir)],
        )?,
        None => {
            stage(options, "PD training", &pd_dir, |o| {
                Ok(train_pd(&pd, &pd_dir, o).map(|_| ())?)
            })?;
            stage(
                options,
                "regression ablation training",
                &regression_dir,
                |o| Ok(train_pd(&regression, &regression_dir, o).map(|_| ())?),
            )?;
        }
    }

    say(options, "evaluating both models on the test split");
    let config_path = options.out.join("data.toml");
    write_data_config(&pd, &config_path)?;
    let data = load_eval_data(&[config_path], RunSplit::Test, None)?;
    let eval = EvalOptions {
        title: "pdnav demo: PedestrianDiffusion and its regression ablation".into(),
        sweep: if options.quick {
            vec![1, 2]
        } else {
            PAPER_SWEEP.to_vec()
        },
        extra_max_sequences: Some(1),
        progress: options.progress,
        cancel: Some(crate::cancel::flag()),
        ..EvalOptions::default()
    };
    let entries = vec![
        Entry::labelled(&format!("PD ({})", plan.preset), load(&pd_dir)?),
        Entry::labelled(
            &format!("PD regression ablation ({})", plan.preset),
            load(&regression_dir)?,
        ),
    ];
    let (_, files) = run_eval(entries, &data, &eval, &options.out.join("report"))?;
    Ok(DemoReport {
        files,
        pd_run: pd_dir,
        regression_run: regression_dir,
        minutes: started.elapsed().as_secs_f64() / 60.0,
    })
}

fn say(options: &DemoOptions, line: &str) {
    if options.progress {
        eprintln!("[demo] {line}");
    }
}

/// PD and the regression ablation at once, each in a child process; finished runs are kept and
/// unfinished ones resume.
fn train_both(
    options: &DemoOptions,
    plan: &DemoPlan,
    executable: &Path,
    runs: [(&RunConfig, &PathBuf); 2],
) -> Result<()> {
    let mut todo = Vec::new();
    for ((config, dir), name) in runs.into_iter().zip(["PD", "regression"]) {
        let dir = std::path::absolute(dir).with_context(|| format!("{}", (dir).display()))?;
        match run_state(&dir)? {
            Some(s) if s.finished => {
                say(
                    options,
                    &format!("{name} training: already done in {}", dir.display()),
                );
            }
            state => {
                let mut config = config.clone();
                absolute_roots(&mut config)?;
                todo.push(SideRun {
                    name: name.into(),
                    config,
                    dir,
                    resume: state.is_some(),
                    steps: plan.model_steps,
                });
            }
        }
    }
    if todo.is_empty() {
        return Ok(());
    }
    say(
        options,
        &format!(
            "training {} side by side (logs: {})",
            todo.iter()
                .map(|r| r.name.as_str())
                .collect::<Vec<_>>()
                .join(" and "),
            todo.iter()
                .map(|r| r.dir.join("train.log").display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    );
    train_side_by_side(executable, &todo, options.progress)?;
    if crate::cancel::requested() {
        return Err(Interrupted.into());
    }
    Ok(())
}

/// The training state of a run folder's last checkpoint, if it has one.
fn run_state(dir: &Path) -> Result<Option<TrainState>> {
    match existing_last(&RunFolder::new(dir))? {
        Some(l) => Ok(Some(TrainState::read(&l.join(STATE_FILE))?)),
        None => Ok(None),
    }
}

/// Data roots as absolute paths (a configuration file's relative roots are read from its folder).
fn absolute_roots(config: &mut RunConfig) -> Result<()> {
    for s in &mut config.data.sources {
        s.root = std::path::absolute(&s.root).with_context(|| s.root.display().to_string())?;
    }
    Ok(())
}

/// Runs a training stage unless its run folder holds a finished run; resumes an unfinished one.
fn stage(
    options: &DemoOptions,
    name: &str,
    dir: &Path,
    run: impl FnOnce(&TrainOptions) -> Result<()>,
) -> Result<()> {
    let state = run_state(dir)?;
    if state.as_ref().is_some_and(|s| s.finished) {
        say(
            options,
            &format!("{name}: already done in {}", dir.display()),
        );
        return Ok(());
    }
    say(options, &format!("{name} -> {}", dir.display()));
    let train_options = TrainOptions {
        resume: state.is_some(),
        progress: options.progress,
        stop_after: None,
        cancel: Some(crate::cancel::flag()),
    };
    run(&train_options)
}

fn read_plan(path: &Path) -> Result<Option<DemoPlan>> {
    if !path.is_file() {
        return Ok(None);
    }
    Ok(Some(pdnav_core::io::json::read_json(path)?))
}

/// Chooses the model, the data and the step counts (measured on this machine).
fn make_plan(options: &DemoOptions) -> Result<DemoPlan> {
    // The quick demo only takes real data when asked to.
    let oxiod = options.oxiod.clone().or_else(|| {
        let shared = PathBuf::from(SHARED_OXIOD);
        (!options.quick && shared.is_dir()).then_some(shared)
    });
    let oxiod = match oxiod {
        Some(p) => Some(std::path::absolute(&p).with_context(|| p.display().to_string())?),
        None => None,
    };
    let mut plan = DemoPlan {
        preset: if options.quick { "tiny" } else { "small" }.into(),
        oxiod,
        simulated_minutes: if options.quick {
            QUICK_SIMULATED_MINUTES
        } else {
            FULL_SIMULATED_MINUTES
        },
        batch: if options.quick { 8 } else { 16 },
        vae_steps: QUICK_STEPS,
        model_steps: QUICK_STEPS,
        side_by_side: options.executable.is_some()
            && std::thread::available_parallelism().is_ok_and(|n| n.get() >= 2),
        seconds_per_step: 0.0,
    };
    if options.quick {
        return Ok(plan);
    }
    let config = run_config(&plan, &options.out, ObjectiveChoice::Diffusion, None);
    say(
        options,
        "preparing the data and measuring this machine's training speed",
    );
    let s = seconds_per_step(&config, plan.batch)?;
    let training_s = options.budget_minutes * 60.0 * TRAINING_SHARE;
    // Validation costs about one training step's worth per 3 validation windows.
    let validation_s =
        VALIDATIONS as f64 * config.data.max_val_windows as f64 / plan.batch as f64 * s / 3.0;
    // Side by side, each model has both models' share of the time.
    let share = if plan.side_by_side {
        2.0 * MODEL_SHARE
    } else {
        MODEL_SHARE
    };
    plan.model_steps = (((training_s * share) - validation_s) / s).max(10.0) as usize;
    plan.vae_steps = ((training_s * VAE_SHARE) / (s * VAE_STEP_COST)).max(10.0) as usize;
    plan.seconds_per_step = s;
    Ok(plan)
}

/// Seconds of one training step of the run's model at `batch` (the second of two steps).
fn seconds_per_step(config: &RunConfig, batch: usize) -> Result<f64> {
    let data = prepare_data(config, batch, false)?;
    let model_config = run_model(config, &data)?;
    let device = Device::flex().autodiff();
    let mut model = PedestrianDiffusion::new(&model_config, &device)?;
    let mut optim = AdamWConfig::new().init();
    let mut seconds = 0.0;
    for step in 0..2 {
        let batch = data.train_set.batch(0, step, batch)?;
        let (imu, target) = batch.tensors(&device);
        let started = Instant::now();
        let loss = model.training_loss(
            imu,
            target,
            &batch.prompts,
            &mut <rand::rngs::StdRng as rand::SeedableRng>::seed_from_u64(step as u64),
        )?;
        let grads = GradientsParams::from_grads(loss.total.backward(), &model);
        model = optim.step(1e-4, model, grads);
        seconds = started.elapsed().as_secs_f64();
    }
    Ok(seconds)
}

/// The run configuration of one demo model.
fn run_config(
    plan: &DemoPlan,
    out: &Path,
    objective: ObjectiveChoice,
    vae: Option<PathBuf>,
) -> RunConfig {
    let mut sim = SourceConfig::new(SourceKind::Simulator, out.join("sim"));
    sim.minutes = Some(plan.simulated_minutes);
    sim.seed = Some(0);
    let mut sources = vec![sim];
    if let Some(root) = &plan.oxiod {
        if let Ok(source) = oxiod_source(root) {
            sources.push(source);
        }
    }
    let mut data = DataConfig::with_sources(sources);
    data.max_val_windows = if plan.preset == "tiny" { 32 } else { 128 };
    // The recipe that tracks unseen OxIOD recordings (docs/RESULTS.md): windows in the device's
    // heading frame, the windows at rest repeated, and a few degrees of attitude tilt error.
    data.frame = WindowFrame::Heading;
    data.yaw_augmentation = false;
    data.rest_repeat = DEMO_REST_REPEAT;
    data.augmentation = SensorAugmentation {
        tilt_deg: DEMO_TILT_DEG,
        ..SensorAugmentation::default()
    };
    let steps = |n: usize| TrainConfig {
        steps: Some(n),
        batch: plan.batch,
        lr: DEMO_LR,
        validate_every: (n / VALIDATIONS).max(1),
        checkpoint_every: (n / VALIDATIONS).max(1),
        ..TrainConfig::default()
    };
    RunConfig {
        data,
        model: ModelConfig {
            preset: plan.preset.clone(),
            objective,
            vae,
            ..ModelConfig::default()
        },
        train: steps(plan.model_steps),
        vae: TrainConfig {
            lr: TrainConfig::vae().lr,
            ..steps(plan.vae_steps)
        },
    }
}

/// Every OxIOD pair under `root`, split by position: of each six in sorted order, four train,
/// one validation, one test. The IMU is rotated with the phone's own orientation (`device`),
/// as a deployed system would.
pub fn oxiod_source(root: &Path) -> Result<SourceConfig> {
    let all: Vec<PathBuf> = pdnav_data::sources::oxiod_pairs_below(root)?
        .into_iter()
        .filter_map(|p| p.strip_prefix(root).ok().map(Path::to_path_buf))
        .collect();
    if all.len() < 3 {
        return Err(anyhow!(
            "{}: {} OxIOD pairs; the demo needs at least 3",
            root.display(),
            all.len()
        ));
    }
    let pick = |r: usize| -> Vec<PathBuf> {
        all.iter()
            .enumerate()
            .filter(|(i, _)| match r {
                4 | 5 => i % 6 == r,
                _ => i % 6 < 4,
            })
            .map(|(_, p)| p.clone())
            .collect()
    };
    let mut source = SourceConfig::new(SourceKind::Oxiod, root);
    source.orientation = Some(pdnav_data::OrientationSource::Device);
    source.train = Some(pick(0));
    source.val = Some(pick(4));
    source.test = Some(pick(5));
    Ok(source)
}

/// The data sources as a configuration file, for the evaluation's test split.
fn write_data_config(config: &RunConfig, path: &Path) -> Result<()> {
    let mut data_only = config.clone();
    absolute_roots(&mut data_only)?;
    let text =
        toml::to_string_pretty(&data_only).context("writing the demo's data configuration")?;
    Ok(pdnav_core::io::atomic::write_file(path, text.as_bytes())?)
}
