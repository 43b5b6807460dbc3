//! `pdnav train vae|pd|baseline --config FILE.toml [--run DIR] [--resume]`: the VAE
//! pre-training, PD training and baseline training of a run configuration (see
//! `pdnav_train::config`). The run folder holds the
//! checkpoints (`checkpoints/last`, `checkpoints/best`), `metrics.jsonl` and the configuration
//! (`run.toml`, `run.json`); Ctrl-C saves a checkpoint and ends with status 130 (so that
//! `train vae && train pd` does not go on), and `--resume` continues from it.

use std::path::{Path, PathBuf};

use anyhow::Context;
use pdnav_train::config::RunConfig;
use pdnav_train::pipeline::{train_baseline, train_pd, train_vae, TrainReport};
use pdnav_train::trainer::TrainOptions;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(clap::Subcommand)]
pub enum What {
    /// Pre-train the spectral VAE of the configured model (into RUN/vae).
    Vae(RunArgs),
    /// Train PedestrianDiffusion (or, with `[model] objective = "regression"`, its regression
    /// ablation); uses RUN/vae's encoder when it is there.
    Pd(RunArgs),
    /// Train a baseline (`[model] preset` = ionet-pd, ronin-resnet(-pd), ronin-lstm(-pd),
    /// ronin-tcn(-pd), tlio(-pd) or llio) on the same data, engine and validation metric.
    Baseline(RunArgs),
}

/// Which training a command runs.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Stage {
    Vae,
    Pd,
    Baseline,
}

#[derive(clap::Args)]
pub struct RunArgs {
    /// Run configuration (TOML: [data], [model], [train], [vae]).
    #[arg(long)]
    pub config: PathBuf,
    /// Run folder (default: runs/<config file name>).
    #[arg(long, alias = "out")]
    pub run: Option<PathBuf>,
    /// Continue the run from its last checkpoint.
    #[arg(long)]
    pub resume: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Stop after this many steps, saving a checkpoint (for tests).
    #[arg(long, hide = true)]
    pub stop_after: Option<usize>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (run_args, stage) = match args.what {
        What::Vae(a) => (a, Stage::Vae),
        What::Pd(a) => (a, Stage::Pd),
        What::Baseline(a) => (a, Stage::Baseline),
    };
    let config = RunConfig::load(&run_args.config)?;
    let run_dir = run_args
        .run
        .clone()
        .unwrap_or_else(|| default_run_dir(&run_args.config));
    let options = TrainOptions {
        resume: run_args.resume,
        progress: !run_args.quiet,
        stop_after: run_args.stop_after,
        cancel: Some(crate::cancel::flag()),
    };
    let report = match stage {
        Stage::Vae => train_vae(&config, &run_dir, &options),
        Stage::Pd => train_pd(&config, &run_dir, &options),
        Stage::Baseline => train_baseline(&config, &run_dir, &options),
    }
    .with_context(|| format!("training into {}", run_dir.display()))?;
    print_report(&report, stage == Stage::Vae);
    Ok(())
}

fn default_run_dir(config: &Path) -> PathBuf {
    let stem = config
        .file_stem()
        .map(|s| s.to_os_string())
        .unwrap_or_else(|| "run".into());
    Path::new("runs").join(stem)
}

fn print_report(r: &TrainReport, vae: bool) {
    let o = &r.outcome;
    let what = if vae { "VAE" } else { "model" };
    let state = if o.interrupted {
        "stopped (continue with --resume)"
    } else if o.stopped_early {
        "stopped early"
    } else {
        "finished"
    };
    println!(
        "{what} {} {state}: {}/{} steps, {:.2} steps/s, {} training windows, {} validation windows",
        r.model_name, o.steps, o.total_steps, o.steps_per_s, r.train_windows, r.val_windows
    );
    match &o.best {
        Some(b) => println!(
            "best validation {:.5} at step {} -> {}",
            b.metric,
            b.step,
            r.run_dir.join("checkpoints/best").display()
        ),
        None => println!("no validation yet"),
    }
    println!("metrics: {}", r.run_dir.join("metrics.jsonl").display());
}
