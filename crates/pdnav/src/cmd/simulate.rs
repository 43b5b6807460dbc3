//! `pdnav simulate --out DIR --minutes N --seed S`: the simulated pedestrian data set, in RIDI's
//! layout (`DIR/datasets/data_publish_v2/<seq>/processed/data.csv`, `DIR/{train,val,test}_list.txt`)
//! with every sequence's parameters in `DIR/simulation.json`.
//!
//! Running again into the same folder with the same settings resumes: sequences already finished
//! (listed as such in `simulation.json`, with a `data.csv` of the recorded size) are skipped.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use pdnav_data::loaders::split::Split;
use pdnav_data::simulator::{plan, simulate_dataset, SimulationConfig, SIMULATION_RATE_HZ};

#[derive(clap::Args)]
pub struct Args {
    /// Output folder (created if needed; an unfinished run there is resumed).
    #[arg(long)]
    pub out: PathBuf,
    /// Total duration of the data set (minutes).
    #[arg(long, default_value_t = SimulationConfig::default().minutes)]
    pub minutes: f64,
    /// Seed: the same seed and settings give byte-identical files.
    #[arg(long, default_value_t = SimulationConfig::default().seed)]
    pub seed: u64,
    /// Number of simulated people.
    #[arg(long, default_value_t = SimulationConfig::default().people)]
    pub people: usize,
    /// Longest sequence (minutes).
    #[arg(long, default_value_t = SimulationConfig::default().sequence_minutes)]
    pub sequence_minutes: f64,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let config = SimulationConfig {
        minutes: args.minutes,
        seed: args.seed,
        people: args.people,
        sequence_minutes: args.sequence_minutes,
    };
    let total: usize = plan(&config)?
        .sequences
        .iter()
        .map(|s| s.spec.samples)
        .sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}% {elapsed_precise} eta {eta} {msg}")
            .context("progress bar template")?,
    );
    let report = simulate_dataset(&config, &args.out, &mut |p| {
        bar.inc(p.samples as u64);
        let what = if p.skipped {
            "already done"
        } else {
            "simulated"
        };
        bar.set_message(format!("{}/{} {} ({what})", p.index + 1, p.total, p.name));
    })
    .with_context(|| format!("simulating into {}", args.out.display()))?;
    bar.finish_and_clear();

    let m = &report.manifest;
    let count = |split| m.sequences.iter().filter(|s| s.split == split).count();
    println!(
        "{}: {} sequences ({} simulated, {} already there), {:.1} minutes at {SIMULATION_RATE_HZ} Hz, \
         {} people, seed {}",
        report.root.display(),
        m.sequences.len(),
        report.simulated,
        report.skipped,
        total as f64 / SIMULATION_RATE_HZ / 60.0,
        m.people.len(),
        m.config.seed,
    );
    println!(
        "splits: train {}, val {}, test {} (RIDI layout; parameters in simulation.json)",
        count(Split::Train),
        count(Split::Val),
        count(Split::Test)
    );
    Ok(())
}
