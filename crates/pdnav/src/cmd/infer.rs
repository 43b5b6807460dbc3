//! `pdnav infer --model DIR --input PATH [--steps T] [--prompt TEXT] --out OUT.tum`: a recording
//! (any supported format, a phone CSV included) through a trained model; writes the integrated
//! trajectory (TUM) and the dense velocity / angular velocity (`OUT.csv`).

use std::path::PathBuf;

use anyhow::Context;
use clap::builder::{PossibleValuesParser, TypedValueParser};
use pdnav_data::rest::RestDetector;
use pdnav_data::{Format, OrientationSource};
use pdnav_train::inference::{infer_file, InferOptions, PromptChoice, DEFAULT_BATCH, DEFAULT_SEED};

#[derive(clap::Args)]
pub struct Args {
    /// A model folder, or a training run folder (its best checkpoint).
    #[arg(long)]
    pub model: PathBuf,
    /// The recording: a dataset sequence (file or folder) or a phone CSV.
    #[arg(long)]
    pub input: PathBuf,
    /// Output trajectory (TUM); the dense prediction goes beside it as .csv.
    #[arg(long)]
    pub out: PathBuf,
    /// DPM-Solver++ steps (default: the model's, 1).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Prompt sentence; `unknown` for the unknown-profile condition (default: the recording's
    /// profile).
    #[arg(long)]
    pub prompt: Option<String>,
    /// Input format (default: detected; a plain .csv is read as a phone log).
    #[arg(long, value_parser = super::inspect::format_parser())]
    pub format: Option<Format>,
    /// Orientation that rotates the IMU into the world frame: device or ground-truth (default:
    /// the one the model was trained with, else the dataset's).
    #[arg(long, value_parser = orientation_parser())]
    pub orientation: Option<OrientationSource>,
    /// Seed of the sampling noise.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Windows per forward pass.
    #[arg(long, default_value_t = DEFAULT_BATCH)]
    pub batch: usize,
    /// Zero velocity and angular velocity where the IMU shows the phone at rest (1 s with the
    /// specific force's std below 0.1 m/s² and the mean angular rate below 0.05 rad/s).
    #[arg(long)]
    pub zero_velocity: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let options = InferOptions {
        steps: args.steps,
        prompt: PromptChoice::from_arg(args.prompt.as_deref()),
        seed: args.seed,
        batch: args.batch,
        zero_velocity: args.zero_velocity.then(RestDetector::default),
    };
    let r = infer_file(
        &args.model,
        &args.input,
        args.format,
        args.orientation,
        &options,
        &args.out,
    )
    .with_context(|| format!("inferring {}", args.input.display()))?;
    println!(
        "{} samples in {} windows, {} step(s), {:.1} s ({}) with {}",
        r.samples,
        r.windows,
        r.steps,
        r.seconds,
        if r.started_from_ground_truth {
            "from the first ground-truth pose"
        } else {
            "from the origin"
        },
        r.model_dir.display()
    );
    println!("prompt: {}", r.prompt);
    if let Some(score) = &r.score {
        let tlr = score
            .position_tlr
            .map_or("n/a".to_string(), |t| format!("{t:.3}"));
        println!(
            "against the ground truth (euclidean, no alignment): position ATE {:.3} m, TLR {tlr} \
             (standing still: ATE {:.3} m)",
            score.position_ate_m, score.standing_still_ate_m
        );
    }
    println!("trajectory: {}", r.tum.display());
    println!("dense velocity / angular velocity: {}", r.csv.display());
    Ok(())
}

pub fn orientation_parser() -> impl TypedValueParser<Value = OrientationSource> {
    PossibleValuesParser::new(OrientationSource::ALL.map(OrientationSource::name))
        .try_map(|s| s.parse::<OrientationSource>())
}
