//! `pdnav`: learned inertial navigation with PedestrianDiffusion, from the command line.

// The arguments' doc comments are clap's `--help` text, written for a terminal (`[data]`,
// `<config>`), not rustdoc markup.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

use clap::{Parser, Subcommand};

mod cancel;
mod cmd;
mod demo;

#[derive(Parser)]
#[command(name = "pdnav", version, about = "Learned inertial navigation (PedestrianDiffusion) in Rust", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Trajectory metrics (ATE, RTE, RPE, TLR, MCS) of an estimate against ground truth (TUM files).
    Metrics(cmd::metrics::Args),
    /// Describe a recording: format, rate, duration, path length, gravity, calibration.
    Inspect(cmd::inspect::Args),
    /// Convert a recording's ground-truth trajectory to another format (TUM).
    Convert(cmd::convert::Args),
    /// Simulate pedestrian IMU recordings (the embedded default data set).
    Simulate(cmd::simulate::Args),
    /// Model information: parameter counts and FLOPs per window.
    Model(cmd::model::Args),
    /// Benchmarks: milliseconds per window of one denoising pass.
    Bench(cmd::bench::Args),
    /// Train the VAE or PD from a run configuration (TOML).
    Train(cmd::train::Args),
    /// Run a trained model on a recording: trajectory (TUM) and dense velocity (CSV).
    Infer(cmd::infer::Args),
    /// Track a phone log as it is written (standard input or a growing file): TUM as it goes.
    Track(cmd::track::Args),
    /// Evaluate trained models on test data: the paper's tables as an HTML/Markdown/JSON report.
    Eval(cmd::eval::Args),
    /// The whole pipeline on simulated (and, if present, real OxIOD) data, ending in a report.
    Demo(cmd::demo::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Metrics(a) => cmd::metrics::run(a),
        Command::Inspect(a) => cmd::inspect::run(a),
        Command::Convert(a) => cmd::convert::run(a),
        Command::Simulate(a) => cmd::simulate::run(a),
        Command::Model(a) => cmd::model::run(a),
        Command::Bench(a) => cmd::bench::run(a),
        Command::Train(a) => cmd::train::run(a),
        Command::Infer(a) => cmd::infer::run(a),
        Command::Track(a) => cmd::track::run(a),
        Command::Eval(a) => cmd::eval::run(a),
        Command::Demo(a) => cmd::demo::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {}", error_message(&e));
        std::process::exit(if interrupted(&e) {
            cancel::INTERRUPTED_EXIT
        } else {
            1
        });
    }
}

/// The error and its causes on one line.
fn error_message(e: &anyhow::Error) -> String {
    e.chain()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(": ")
}

/// Whether `e` is a run that Ctrl-C stopped (its state saved).
fn interrupted(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.is::<cancel::Interrupted>()
            || c.is::<cmd::track::Stopped>()
            || matches!(
                c.downcast_ref::<pdnav_train::Error>(),
                Some(pdnav_train::Error::Interrupted { .. })
            )
            || matches!(
                c.downcast_ref::<pdnav_eval::Error>(),
                Some(pdnav_eval::Error::Interrupted)
            )
    })
}
