//! `pdnav eval --model DIR [--model DIR2] --data PATH...`: the paper's tables for any data:
//! per data set, position and orientation ATE/RTE/TLR/MCS as mean ± std over sequences, the 2D
//! table, the steps sweep, the known versus unknown prompt ablation and the computation table,
//! written as one HTML report plus Markdown and JSON. With `--ekf` every model that measures
//! windows with a covariance also runs under TLIO's EKF, as a second entry.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use pdnav_core::geometry::align::Alignment;
use pdnav_core::metrics::ProtocolName;
use pdnav_data::rest::RestDetector;
use pdnav_data::sources::RunSplit;
use pdnav_data::OrientationSource;
use pdnav_eval::estimator::{MotionEstimator, DEFAULT_SEED};
use pdnav_eval::estimators::ekf::EkfConfig;
use pdnav_eval::estimators::{load, EkfEstimator, DEFAULT_SAMPLES, EKF_SUFFIX};
use pdnav_eval::evaluation::{load_eval_data, run_eval, Entry, EvalOptions, PAPER_SWEEP};
use pdnav_eval::stitching::Stitching;

#[derive(clap::Args)]
pub struct Args {
    /// A model folder or training run folder (its `config.json` names the estimator); repeat to
    /// compare models (e.g. PD and its regression ablation). The first diffusion model gets the
    /// sweep, the first prompt-conditioned one the ablation.
    #[arg(long, required = true)]
    pub model: Vec<PathBuf>,
    /// Labels of the models in the tables, in --model order (default: their preset names).
    #[arg(long)]
    pub label: Vec<String>,
    /// Test data: run configurations (.toml: the split of each source) or recordings.
    #[arg(long, required = true, num_args = 1..)]
    pub data: Vec<PathBuf>,
    /// Which split of a configuration's sources.
    #[arg(long, default_value = "test", value_parser = super::parsers::named::<RunSplit>())]
    pub split: RunSplit,
    /// Metric protocol: euclidean (evo), ronin, pd-code (the authors' code, to compare with the
    /// paper's numbers) or paper (its printed equations).
    #[arg(long, default_value = "euclidean", value_parser = super::parsers::named::<ProtocolName>())]
    pub protocol: ProtocolName,
    /// Alignment of the estimate before the metrics (the paper: none).
    #[arg(long, default_value = "none", value_parser = super::parsers::named::<Alignment>())]
    pub align: Alignment,
    /// How window displacements become per-sample velocities: dense (spread over the window)
    /// or impulse (the PD authors' one-impulse-per-window staircase).
    #[arg(long, default_value = "dense", value_parser = super::parsers::named::<Stitching>())]
    pub stitching: Stitching,
    /// Headline DPM-Solver++ steps (default: each model's, 1).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Steps of the sweep, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = PAPER_SWEEP)]
    pub sweep: Vec<usize>,
    /// Skip the steps sweep.
    #[arg(long)]
    pub no_sweep: bool,
    /// Skip the known/unknown prompt ablation.
    #[arg(long)]
    pub no_ablation: bool,
    /// Skip the standing-still reference (zero velocity from the first ground-truth pose).
    #[arg(long)]
    pub no_standing_still: bool,
    /// Skip the ground-truth-labels reference (the ground truth's velocity in the input frame,
    /// integrated like a prediction: the error the orientation source alone leaves).
    #[arg(long)]
    pub no_labels_reference: bool,
    /// Add ADVIO's ARKit track as a reference run (ADVIO recordings only; compare with
    /// `--align posyaw`, ARKit's world has its own heading and origin).
    #[arg(long)]
    pub arkit: bool,
    /// Zero velocity and angular velocity where the IMU shows the phone at rest, before
    /// integration (as `pdnav infer --zero-velocity`).
    #[arg(long)]
    pub zero_velocity: bool,
    /// Also run every model that measures windows with a covariance (TLIO, LLIO, a diffusion PD
    /// model) under TLIO's EKF, as the entry "LABEL + EKF" after its own.
    #[arg(long)]
    pub ekf: bool,
    /// Diffusion samples per window whose mean and covariance PD gives the EKF (at least 2).
    #[arg(long, default_value_t = DEFAULT_SAMPLES, requires = "ekf",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(2..))]
    pub samples: usize,
    /// Skip the latency measurement.
    #[arg(long)]
    pub no_computation: bool,
    /// Run the sweep and the ablation on at most this many sequences.
    #[arg(long)]
    pub extra_max_sequences: Option<usize>,
    /// Orientation source for recordings given directly (default: the dataset's).
    #[arg(long, value_parser = super::parsers::named::<OrientationSource>())]
    pub orientation: Option<OrientationSource>,
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Report folder.
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if !args.label.is_empty() && args.label.len() != args.model.len() {
        anyhow::bail!(
            "{} --label for {} --model: give one label per model or none",
            args.label.len(),
            args.model.len()
        );
    }
    let data =
        load_eval_data(&args.data, args.split, args.orientation).context("loading test data")?;
    let mut entries = Vec::new();
    let mut filtered = 0;
    for (i, path) in args.model.iter().enumerate() {
        let estimator: Arc<dyn MotionEstimator> =
            Arc::from(load(path).with_context(|| format!("loading the model {}", path.display()))?);
        let label = args.label.get(i).map_or("", String::as_str);
        entries.push(Entry::labelled(label, Box::new(Arc::clone(&estimator))));
        if !args.ekf {
            continue;
        }
        if estimator.measurer().is_none() {
            eprintln!(
                "--ekf: '{}' gives no window displacement with a covariance, so it gets no EKF \
                 entry",
                entries[entries.len() - 1].label
            );
            continue;
        }
        let ekf_label = if label.is_empty() {
            String::new()
        } else {
            format!("{label}{EKF_SUFFIX}")
        };
        let ekf = EkfEstimator::new(estimator, EkfConfig::default(), args.samples)
            .with_context(|| format!("--ekf on {}", path.display()))?;
        entries.push(Entry::labelled(&ekf_label, Box::new(ekf)));
        filtered += 1;
    }
    if args.ekf && filtered == 0 {
        anyhow::bail!(
            "--ekf: none of the models gives a window displacement with a covariance; the \
             filter needs tlio, tlio-pd, llio or a diffusion PD model"
        );
    }
    let options = EvalOptions {
        protocol: args.protocol,
        alignment: args.align,
        stitching: args.stitching,
        steps: args.steps,
        sweep: if args.no_sweep {
            Vec::new()
        } else {
            args.sweep
        },
        extra_max_sequences: args.extra_max_sequences,
        prompt_ablation: !args.no_ablation,
        standing_still: !args.no_standing_still,
        labels_reference: !args.no_labels_reference,
        arkit_reference: args.arkit,
        zero_velocity: args.zero_velocity.then(RestDetector::default),
        computation: !args.no_computation,
        seed: args.seed,
        progress: !args.quiet,
        cancel: Some(crate::cancel::flag()),
        ..EvalOptions::default()
    };
    let (report, files) = run_eval(entries, &data, &options, &args.out).context("evaluating")?;
    for run in &report.runs {
        let p = &run.total.summary_3d.position;
        let tlr = p.tlr.as_ref().map_or("n/a".to_string(), |t| {
            format!("{:.3} ± {:.3}", t.mean, t.std)
        });
        println!(
            "{}: position ATE {:.3} ± {:.3} m, RTE {:.3} ± {:.3} m, TLR {tlr} over {} sequences \
             ({} protocol)",
            run.label,
            p.ate.mean,
            p.ate.std,
            p.rte.mean,
            p.rte.std,
            run.sequences.len(),
            report.protocol
        );
    }
    println!("report: {}", files.html.display());
    println!(
        "tables: {} and {}",
        files.markdown.display(),
        files.json.display()
    );
    Ok(())
}
