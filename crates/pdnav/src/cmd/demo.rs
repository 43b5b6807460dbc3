//! `pdnav demo`: simulate a data set, train the VAE, a `small` PD and its regression ablation,
//! evaluate both and write the report, within 15 minutes on a 2-core machine (release build).
//! Running it again into the same folder resumes an interrupted demo.

use std::path::PathBuf;

use crate::demo::{run_demo, DemoOptions, FULL_BUDGET_MINUTES};
use anyhow::Context;

#[derive(clap::Args)]
pub struct Args {
    /// Output folder (simulated data, runs, report).
    #[arg(long, default_value = "demo")]
    pub out: PathBuf,
    /// Real OxIOD data to add (default: ../shared/data/oxiod when present).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// The tiny model and a few steps: a quick check that everything runs.
    #[arg(long)]
    pub quick: bool,
    /// Time budget in minutes (the training steps are sized from it).
    #[arg(long, default_value_t = FULL_BUDGET_MINUTES)]
    pub minutes: f64,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let options = DemoOptions {
        out: args.out.clone(),
        quick: args.quick,
        oxiod: args.data,
        budget_minutes: args.minutes,
        progress: !args.quiet,
        executable: std::env::current_exe().ok(),
    };
    let r = run_demo(&options).with_context(|| format!("demo in {}", args.out.display()))?;
    println!(
        "demo finished in {:.1} min: PD run {}, regression run {}",
        r.minutes,
        r.pd_run.display(),
        r.regression_run.display()
    );
    println!("report: {}", r.files.html.display());
    Ok(())
}
