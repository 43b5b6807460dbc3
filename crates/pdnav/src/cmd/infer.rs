//! `pdnav infer --model DIR --input PATH --out OUT.tum [--dense-out OUT.csv]`: a recording (any
//! supported format, a phone CSV included) through a trained model; writes the integrated
//! trajectory (TUM) and the dense velocity / angular velocity (CSV). With `--ekf` the model's
//! window displacements and covariances update TLIO's EKF, whose track is written instead.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use pdnav_data::rest::RestDetector;
use pdnav_data::{Format, OrientationSource};
use pdnav_eval::estimator::{
    MotionEstimator, PredictRequest, PromptChoice, DEFAULT_BATCH, DEFAULT_SEED,
};
use pdnav_eval::estimators::ekf::EkfConfig;
use pdnav_eval::estimators::{load, EkfEstimator, DEFAULT_SAMPLES};
use pdnav_eval::inference::{infer_file, InferOptions, InferPaths};
use pdnav_eval::stitching::Stitching;

#[derive(clap::Args)]
pub struct Args {
    /// A model folder, or a training run folder (its best checkpoint).
    #[arg(long)]
    pub model: PathBuf,
    /// The recording: a dataset sequence (file or folder) or a phone CSV.
    #[arg(long)]
    pub input: PathBuf,
    /// Output trajectory (TUM).
    #[arg(long)]
    pub out: PathBuf,
    /// Output of the dense velocity and angular velocity (CSV; default: OUT with `.dense.csv`
    /// in place of its extension). Neither output may be the input.
    #[arg(long)]
    pub dense_out: Option<PathBuf>,
    /// DPM-Solver++ steps (default: the model's, 1).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Prompt sentence; `unknown` for the unknown-profile condition (default: the recording's
    /// profile).
    #[arg(long)]
    pub prompt: Option<String>,
    /// Input format (default: detected; a plain .csv is read as a phone log).
    #[arg(long, value_parser = super::parsers::named::<Format>())]
    pub format: Option<Format>,
    /// Orientation that rotates the IMU into the world frame: device or ground-truth (default:
    /// the one the model was trained with; `device` for a model trained on both).
    #[arg(long, value_parser = super::parsers::named::<OrientationSource>())]
    pub orientation: Option<OrientationSource>,
    /// Seed of the sampling noise.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Windows per forward pass.
    #[arg(long, default_value_t = DEFAULT_BATCH)]
    pub batch: usize,
    /// How window displacements become per-sample velocities (dense or impulse).
    #[arg(long, default_value = "dense", value_parser = super::parsers::named::<Stitching>())]
    pub stitching: Stitching,
    /// Zero velocity and angular velocity where the IMU shows the phone at rest (1 s with the
    /// specific force's std below 0.1 m/s² and the mean angular rate below 0.05 rad/s).
    #[arg(long)]
    pub zero_velocity: bool,
    /// Run the model under TLIO's EKF, its window displacements and covariances the filter's
    /// measurements (TLIO, LLIO, or a diffusion PD model with --samples draws per window).
    #[arg(long)]
    pub ekf: bool,
    /// Diffusion samples per window whose mean and covariance PD gives the EKF (at least 2).
    #[arg(long, default_value_t = DEFAULT_SAMPLES, requires = "ekf",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(2..))]
    pub samples: usize,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let options = InferOptions {
        request: PredictRequest {
            steps: args.steps,
            prompt: PromptChoice::from_arg(args.prompt.as_deref()),
            seed: args.seed,
            batch: args.batch,
        },
        stitching: args.stitching,
        zero_velocity: args.zero_velocity.then(RestDetector::default),
    };
    let paths = InferPaths {
        dense: args.dense_out.clone().unwrap_or_else(|| {
            let mut name = args.out.file_stem().unwrap_or_default().to_os_string();
            name.push(".dense.csv");
            args.out.with_file_name(name)
        }),
        tum: args.out.clone(),
        input: args.input.clone(),
    };
    let estimator =
        load(&args.model).with_context(|| format!("loading the model {}", args.model.display()))?;
    let estimator: Box<dyn MotionEstimator> = if args.ekf {
        let filtered = EkfEstimator::new(Arc::from(estimator), EkfConfig::default(), args.samples)
            .context("--ekf")?;
        Box::new(filtered)
    } else {
        estimator
    };
    let r = infer_file(
        estimator.as_ref(),
        &paths,
        args.format,
        args.orientation,
        &options,
    )
    .with_context(|| format!("inferring {}", args.input.display()))?;
    println!(
        "{} samples in {} windows{}, {:.1} s ({}, {} orientation) with {}",
        r.samples,
        r.windows,
        r.steps.map_or(String::new(), |t| format!(", {t} step(s)")),
        r.seconds,
        if r.started_from_ground_truth {
            "from the first ground-truth pose"
        } else {
            "from the origin"
        },
        r.orientation.name(),
        r.estimator
    );
    if let Some(prompt) = &r.prompt {
        println!("prompt: {prompt}");
    }
    for (name, value) in &r.diagnostics {
        println!("{name}: {value}");
    }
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
    println!("dense velocity / angular velocity: {}", r.dense.display());
    Ok(())
}
