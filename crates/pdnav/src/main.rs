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
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
