//! `pdnav`: learned inertial navigation with PedestrianDiffusion, from the command line.

use clap::{Parser, Subcommand};

mod cmd;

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
        Command::Eval(a) => cmd::eval::run(a),
        Command::Demo(a) => cmd::demo::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {}", error_message(&e));
        std::process::exit(1);
    }
}

/// The error and its causes on one line, skipping a cause whose text the message already holds
/// (our I/O errors print the OS error themselves and also expose it as their source).
fn error_message(e: &anyhow::Error) -> String {
    let mut message = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !message.contains(&text) {
            if !message.is_empty() {
                message.push_str(": ");
            }
            message.push_str(&text);
        }
    }
    message
}
