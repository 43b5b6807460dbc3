//! `pdnav convert PATH --to tum OUT`: a recording's ground-truth trajectory (on its 100 Hz grid,
//! device -> world orientations, calibration applied) as a TUM file.

use std::path::PathBuf;

use anyhow::Context;
use clap::ValueEnum;
use pdnav_core::io::tum::write_tum;
use pdnav_data::{Format, LoadOptions};

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Target {
    /// `t x y z qx qy qz qw`, as evo and `pdnav metrics` read it.
    Tum,
}

#[derive(clap::Args)]
pub struct Args {
    /// A sequence folder, or an OxIOD `imuN.csv` with its `viN.csv` beside it.
    pub path: PathBuf,
    /// The output format.
    #[arg(long, value_enum)]
    pub to: Target,
    /// The file to write.
    pub out: PathBuf,
    /// The recording format (default: detected from the layout).
    #[arg(long, value_parser = super::parsers::named::<Format>())]
    pub format: Option<Format>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let recording = pdnav_data::load(&args.path, args.format, &LoadOptions::default())
        .with_context(|| format!("loading {}", args.path.display()))?;
    let trajectory = recording
        .ground_truth_trajectory()
        .with_context(|| format!("{} has no ground truth to convert", args.path.display()))?;
    match args.to {
        Target::Tum => write_tum(&args.out, &trajectory)?,
    }
    eprintln!(
        "wrote {} poses ({:.2} s, {:.2} m) to {}",
        trajectory.len(),
        recording.duration_s(),
        recording.path_length_m().unwrap_or(0.0),
        args.out.display()
    );
    Ok(())
}
