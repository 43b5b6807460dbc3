//! Evaluation (`pdnav eval`): trained models on test recordings, scored as the paper's tables
//! and collected into an [`EvalReport`].
//!
//! Each model gives a headline run (its default steps, the recordings' own prompts); the first
//! diffusion model also gives the steps sweep and the known-versus-unknown prompt ablation; every
//! model gets a computation row. Trajectories are integrated as inference does, except under the
//! `pd-code` protocol, which rebuilds the authors' construction to compare with their numbers:
//! positions by the rectangle rule (`cumsum(v)/fs`) and, for both ground truth and estimate,
//! pseudo-orientations from integrating the world-frame angular velocities with the body-frame
//! rule from the identity (official code §0.7).

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::prelude::*;
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::UnitQuaternion;
use pdnav_core::geometry::align::Alignment;
use pdnav_core::geometry::{
    integrate_angular_velocity, integrate_velocity, AngularVelocityFrame, Integrator,
};
use pdnav_core::metrics::{
    evaluate, Dims, MetricsConfig, Protocol, ProtocolName, RpeDelta, SequenceMetrics,
};
use pdnav_core::trajectory::Trajectory;
use pdnav_data::prompt::Profile;
use pdnav_data::rest::RestDetector;
use pdnav_data::windows::{Tiling, Window, WindowConfig, CHANNELS, TEST_STRIDE, WINDOW_LENGTH};
use pdnav_data::{OrientationSource, Recording, RECORDING_RATE_HZ};
use pdnav_model::pedestrian_diffusion::Objective;

use crate::config::RunConfig;
use crate::inference::{integrate, DensePrediction, InferOptions, Predictor, PromptChoice};
use crate::report::{
    write_report, Aggregation, ComputationRow, Embedding, EvalReport, Latency, ModelInfo, ModelRun,
    ParameterCount, PoseMetrics, Prompt, PromptAblation, ReportFiles, SequenceResult, StepsSweep,
    TrajectoryOverlay, TsneConfig,
};
use crate::sources::{load_split, RunSplit, SourcedRecording};
use crate::{Error, Result};

/// The paper's steps sweep.
pub const PAPER_SWEEP: [usize; 5] = [1, 2, 5, 10, 25];
/// Poses per track in the overlay plots.
const OVERLAY_POINTS: usize = 400;
/// Windows embedded in the latent-space plot (evenly spread over the test windows).
const EMBEDDED_WINDOWS: usize = 300;
/// Batch sizes of the latency measurement.
const LATENCY_BATCHES: [usize; 2] = [1, 32];
/// Label of the reference run that stays at the first ground-truth pose.
pub const STANDING_STILL: &str = "Standing still";
/// Label of the reference run that integrates the ground-truth labels in the input frame.
pub const GROUND_TRUTH_LABELS: &str = "Ground-truth velocity through the orientation source";
/// Output frames of one window (PD's dense output).
const FRAMES_PER_WINDOW: usize = WINDOW_LENGTH;

/// A model to evaluate and its label in the tables (empty: the model's configuration name).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EvalModel {
    pub label: String,
    pub path: PathBuf,
}

#[derive(Debug, Clone, PartialEq)]
pub struct EvalOptions {
    pub title: String,
    pub protocol: ProtocolName,
    pub alignment: Alignment,
    /// Headline steps; each model's default when `None`.
    pub steps: Option<usize>,
    /// The steps sweep (empty: none).
    pub sweep: Vec<usize>,
    /// Sequences the sweep and the ablation run on (all when `None`), to bound their cost.
    pub extra_max_sequences: Option<usize>,
    pub prompt_ablation: bool,
    /// Adds the standing-still reference run (zero velocity from the first pose).
    pub standing_still: bool,
    /// Adds the ground-truth labels as a prediction ([`DensePrediction::ground_truth_labels`]):
    /// the error floor the orientation source leaves to any model.
    pub labels_reference: bool,
    pub computation: bool,
    pub embedding: bool,
    pub seed: u64,
    pub batch: usize,
    pub progress: bool,
    /// A zero-velocity update at rest before integration (`InferOptions::zero_velocity`).
    pub zero_velocity: Option<RestDetector>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            title: "PedestrianDiffusion evaluation".into(),
            protocol: ProtocolName::Euclidean,
            alignment: Alignment::None,
            steps: None,
            sweep: PAPER_SWEEP.to_vec(),
            extra_max_sequences: None,
            prompt_ablation: true,
            standing_still: true,
            labels_reference: true,
            computation: true,
            embedding: true,
            seed: crate::inference::DEFAULT_SEED,
            batch: crate::inference::DEFAULT_BATCH,
            progress: false,
            zero_velocity: None,
        }
    }
}

/// Test recordings from `specs`: each a run configuration (`.toml`, its `split` of every
/// source) or one recording (file or folder, format detected). Recordings without ground truth
/// cannot be scored and are an error.
pub fn load_eval_data(
    specs: &[PathBuf],
    split: RunSplit,
    orientation: Option<OrientationSource>,
) -> Result<Vec<SourcedRecording>> {
    let mut out = Vec::new();
    for spec in specs {
        if spec.extension().is_some_and(|e| e == "toml") {
            let config = RunConfig::load(spec)?;
            let mut sources = config.data.sources.clone();
            for s in &mut sources {
                s.orientation = s.orientation.or(orientation);
                crate::sources::prepare(s, &mut |_, _| {})?;
            }
            let base = out.len();
            out.extend(
                load_split(&sources, split, &mut |_, _, _| {})?
                    .into_iter()
                    .map(|mut r| {
                        r.source += base;
                        r
                    }),
            );
        } else {
            let recording = crate::inference::load_recording(spec, None, orientation)?;
            out.push(SourcedRecording {
                source: out.len(),
                dataset: recording.metadata.dataset.clone(),
                path: spec.clone(),
                recording,
            });
        }
    }
    if out.is_empty() {
        return Err(Error::invalid("no test recordings to evaluate"));
    }
    if let Some(r) = out.iter().find(|r| r.recording.ground_truth.is_none()) {
        return Err(Error::invalid(format!(
            "{}: no ground truth, so nothing to score it against",
            r.path.display()
        )));
    }
    Ok(out)
}

/// Evaluates every model on `data` and collects the report.
pub fn evaluate_models(
    models: &[EvalModel],
    data: &[SourcedRecording],
    options: &EvalOptions,
) -> Result<EvalReport> {
    if models.is_empty() {
        return Err(Error::invalid("no model to evaluate"));
    }
    let protocol = Protocol::by_name(options.protocol);
    let aggregation = Aggregation::for_protocol(&protocol);
    let predictors: Vec<Predictor> = models
        .iter()
        .map(|m| Predictor::load(&m.path))
        .collect::<Result<_>>()?;
    let models: Vec<EvalModel> = models
        .iter()
        .zip(&predictors)
        .map(|(m, p)| EvalModel {
            label: if m.label.is_empty() {
                p.config.name.clone()
            } else {
                m.label.clone()
            },
            path: m.path.clone(),
        })
        .collect();
    let extra = &data[..options
        .extra_max_sequences
        .unwrap_or(data.len())
        .min(data.len())];
    let sweep_model = predictors
        .iter()
        .position(|p| p.config.objective != Objective::Regression);
    let units = data.len() * models.len()
        + sweep_model.map_or(0, |_| {
            extra.len() * (options.sweep.len() + usize::from(options.prompt_ablation))
        });
    let bar = progress(options.progress, units);
    let scorer = Scorer {
        protocol,
        alignment: options.alignment,
    };

    let mut runs = Vec::new();
    let mut steps_sweep = None;
    let mut prompt_ablation = None;
    for (i, (model, predictor)) in models.iter().zip(&predictors).enumerate() {
        let regression = predictor.config.objective == Objective::Regression;
        let steps = options.steps.unwrap_or(predictor.config.default_steps);
        let run_options = |steps: usize, prompt: PromptChoice| InferOptions {
            steps: Some(steps),
            prompt,
            seed: options.seed,
            batch: options.batch,
            zero_velocity: options.zero_velocity,
        };
        let headline = score_run(
            &scorer,
            predictor,
            data,
            &run_options(steps, PromptChoice::Recording),
            true,
            &bar,
            &format!("{} T={steps}", model.label),
        )?;
        let run_steps = (!regression).then_some(steps);
        let headline_run = ModelRun::new(
            &model.label,
            run_steps,
            Prompt::Known,
            headline.clone(),
            &aggregation,
        )?;
        runs.push(headline_run);
        if sweep_model != Some(i) {
            continue;
        }
        let extra_known: Vec<SequenceResult> = headline[..extra.len()].to_vec();
        if !options.sweep.is_empty() {
            let mut sweep_runs = Vec::new();
            for &t in &options.sweep {
                let sequences = if t == steps {
                    bar.inc(extra.len() as u64);
                    extra_known.clone()
                } else {
                    score_run(
                        &scorer,
                        predictor,
                        extra,
                        &run_options(t, PromptChoice::Recording),
                        false,
                        &bar,
                        &format!("{} sweep T={t}", model.label),
                    )?
                };
                sweep_runs.push(ModelRun::new(
                    format!("{} T={t}", model.label),
                    Some(t),
                    Prompt::Known,
                    sequences,
                    &aggregation,
                )?);
            }
            steps_sweep = Some(StepsSweep::new(sweep_runs)?);
        }
        if options.prompt_ablation {
            let unknown = score_run(
                &scorer,
                predictor,
                extra,
                &run_options(steps, PromptChoice::Unknown),
                false,
                &bar,
                &format!("{} unknown prompt", model.label),
            )?;
            prompt_ablation = Some(PromptAblation::new(
                ModelRun::new(
                    &model.label,
                    Some(steps),
                    Prompt::Known,
                    extra_known,
                    &aggregation,
                )?,
                ModelRun::new(
                    &model.label,
                    Some(steps),
                    Prompt::Unknown,
                    unknown,
                    &aggregation,
                )?,
            )?);
        }
    }
    bar.finish_and_clear();
    type Reference = fn(&Recording) -> Option<DensePrediction>;
    let references: [(bool, &str, Reference); 2] = [
        (
            options.labels_reference,
            GROUND_TRUTH_LABELS,
            DensePrediction::ground_truth_labels,
        ),
        (options.standing_still, STANDING_STILL, |r| {
            Some(DensePrediction::standing_still(r))
        }),
    ];
    for (_, label, predict) in references.into_iter().filter(|(wanted, ..)| *wanted) {
        let sequences = data
            .iter()
            .map(|r| {
                let prediction = predict(&r.recording).ok_or_else(|| {
                    Error::invalid(format!("{}: no ground truth", r.path.display()))
                })?;
                scorer.score(r, &prediction, false)
            })
            .collect::<Result<_>>()?;
        runs.push(ModelRun::new(
            label,
            None,
            Prompt::None,
            sequences,
            &aggregation,
        )?);
    }

    let computation = if options.computation {
        models
            .iter()
            .zip(&predictors)
            .map(|(m, p)| computation_row(&m.label, p, options))
            .collect::<Result<_>>()?
    } else {
        Vec::new()
    };
    let embeddings = if options.embedding {
        latent_embedding(&predictors[0], data, options.seed)?
            .into_iter()
            .collect()
    } else {
        Vec::new()
    };
    let first = &predictors[0];
    let counts = first.model.parameter_counts();
    let mut notes = vec![
        format!(
            "{} test sequences from {}.",
            data.len(),
            dataset_names(data).join(", ")
        ),
        "Positions are integrated from the first ground-truth position; velocities and angular \
         velocities are the network's dense outputs, windows stitched in order."
            .to_string(),
    ];
    if options.sweep.len() + usize::from(options.prompt_ablation) > 0 && extra.len() < data.len() {
        notes.push(format!(
            "The steps sweep and the prompt ablation use the first {} of the {} sequences.",
            extra.len(),
            data.len()
        ));
    }
    if options.labels_reference {
        notes.push(format!(
            "'{GROUND_TRUTH_LABELS}' integrates the training labels (the ground truth's velocity \
             and angular velocity in the input frame) like a prediction: the error a perfect \
             network would keep with this orientation source."
        ));
    }
    if let Some(info) = &first.info {
        notes.push(format!(
            "Model '{}' was trained on {}.",
            models[0].label,
            info.datasets.join(", ")
        ));
    }
    let report = EvalReport {
        title: options.title.clone(),
        created: utc_now(),
        model: ModelInfo {
            name: first.config.name.clone(),
            config: [
                ("checkpoint", first.dir.display().to_string()),
                ("preset", first.config.name.clone()),
                ("default steps", first.config.default_steps.to_string()),
                (
                    "window",
                    format!("{WINDOW_LENGTH} samples, test stride {TEST_STRIDE}"),
                ),
                ("window frame", first.frame().name().to_string()),
                (
                    "zero-velocity update",
                    options.zero_velocity.map_or("off".to_string(), |z| {
                        format!(
                            "at rest ({} samples, specific-force std below {} m/s², angular rate below {} rad/s)",
                            z.window, z.max_specific_force_std, z.max_angular_rate
                        )
                    }),
                ),
                ("protocol", options.protocol.name().to_string()),
                ("alignment", options.alignment.name().to_string()),
                ("seed", options.seed.to_string()),
            ]
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect(),
            parameters: vec![
                ParameterCount {
                    part: "UNet".into(),
                    count: counts.unet as u64,
                },
                ParameterCount {
                    part: "VAE encoder".into(),
                    count: counts.vae_encoder as u64,
                },
                ParameterCount {
                    part: "text encoder".into(),
                    count: counts.text_encoder as u64,
                },
                ParameterCount {
                    part: "loss weights".into(),
                    count: counts.loss_weights as u64,
                },
            ],
            flops_per_window: Some(first.config.window_flops().total as f64),
        },
        protocol: options.protocol.name().to_string(),
        protocol_source: protocol.source.to_string(),
        alignment: options.alignment.name().to_string(),
        orientation_source: match options.protocol {
            ProtocolName::PdCode => "pseudo-orientations: predicted and ground-truth world-frame \
                                     angular velocities both integrated with the body-frame rule \
                                     from the identity (the authors' construction)"
                .into(),
            _ => "predicted world-frame angular velocity integrated from the first ground-truth \
                  orientation, against the ground-truth orientation"
                .into(),
        },
        aggregation,
        runs,
        steps_sweep,
        prompt_ablation,
        computation,
        embeddings,
        notes,
    };
    report.validate()?;
    Ok(report)
}

/// [`evaluate_models`] and [`write_report`] into `out_dir`.
pub fn run_eval(
    models: &[EvalModel],
    data: &[SourcedRecording],
    options: &EvalOptions,
    out_dir: &Path,
) -> Result<(EvalReport, ReportFiles)> {
    let report = evaluate_models(models, data, options)?;
    let files = write_report(out_dir, &report)?;
    Ok((report, files))
}

/// The metrics of one prediction of `recording` under `protocol` (as the report computes them).
pub fn score_sequence(
    recording: &SourcedRecording,
    prediction: &DensePrediction,
    protocol: ProtocolName,
    alignment: Alignment,
) -> Result<SequenceResult> {
    Scorer {
        protocol: Protocol::by_name(protocol),
        alignment,
    }
    .score(recording, prediction, false)
}

/// How predictions become metrics.
struct Scorer {
    protocol: Protocol,
    alignment: Alignment,
}

impl Scorer {
    /// The ground truth and estimated trajectories the protocol compares.
    fn trajectories(
        &self,
        r: &SourcedRecording,
        pred: &DensePrediction,
    ) -> Result<(Trajectory, Trajectory)> {
        let gt_data = r
            .recording
            .ground_truth
            .as_ref()
            .ok_or_else(|| Error::invalid(format!("{}: no ground truth", r.path.display())))?;
        if self.protocol.name != ProtocolName::PdCode {
            let gt = r
                .recording
                .ground_truth_trajectory()
                .ok_or_else(|| Error::invalid("no ground truth"))?;
            return Ok((gt, integrate(pred, &r.recording)?));
        }
        let dt = 1.0 / RECORDING_RATE_HZ;
        let pseudo = |w: &[nalgebra::Vector3<f64>]| {
            integrate_angular_velocity(
                w,
                dt,
                UnitQuaternion::identity(),
                AngularVelocityFrame::Body,
            )
        };
        let gt = Trajectory::new(
            pred.t.clone(),
            gt_data.position.clone(),
            Some(pseudo(&gt_data.angular_velocity)),
        )?;
        let est = Trajectory::new(
            pred.t.clone(),
            integrate_velocity(
                &pred.velocity,
                dt,
                gt_data.position[0],
                Integrator::Rectangle,
            ),
            Some(pseudo(&pred.angular_velocity)),
        )?;
        Ok((gt, est))
    }

    fn score(
        &self,
        r: &SourcedRecording,
        pred: &DensePrediction,
        overlay: bool,
    ) -> Result<SequenceResult> {
        let (gt, est) = self.trajectories(r, pred)?;
        let config = |dims| MetricsConfig {
            protocol: self.protocol,
            alignment: self.alignment,
            dims,
            rpe_deltas: vec![RpeDelta::Frames(1)],
            rpe_all_pairs: false,
        };
        let name = &r.recording.metadata.sequence;
        let in_sequence =
            |e: pdnav_core::Error| Error::invalid(format!("{} ({}): {e}", name, r.path.display()));
        let m3: SequenceMetrics = evaluate(&gt, &est, &config(Dims::Xyz)).map_err(in_sequence)?;
        let m2 = evaluate(&gt, &est, &config(Dims::Xy)).map_err(in_sequence)?;
        let overlay = if overlay {
            Some(TrajectoryOverlay::from_trajectories(
                &gt,
                &m3.alignment.apply(&est),
                OVERLAY_POINTS,
            )?)
        } else {
            None
        };
        Ok(SequenceResult {
            dataset: r.dataset.clone(),
            sequence: if name.is_empty() {
                r.path.display().to_string()
            } else {
                name.clone()
            },
            samples: m3.poses,
            metrics_3d: PoseMetrics::from_core(&m3),
            metrics_2d: Some(PoseMetrics::from_core(&m2)),
            overlay,
        })
    }
}

fn score_run(
    scorer: &Scorer,
    predictor: &Predictor,
    data: &[SourcedRecording],
    options: &InferOptions,
    overlay: bool,
    bar: &ProgressBar,
    what: &str,
) -> Result<Vec<SequenceResult>> {
    data.iter()
        .map(|r| {
            bar.set_message(format!("{what}: {}", r.recording.metadata.sequence));
            let pred = predictor.predict(&r.recording, options)?;
            let result = scorer.score(r, &pred, overlay);
            bar.inc(1);
            result
        })
        .collect()
}

/// Parameters, FLOPs, latency per window and per frame, and the process's peak memory.
fn computation_row(label: &str, p: &Predictor, options: &EvalOptions) -> Result<ComputationRow> {
    let steps = options.steps.unwrap_or(p.config.default_steps);
    let device = Device::flex();
    let prompt = vec![crate::samples::unknown_prompt(Default::default())];
    let context = p.model.text_context(&prompt, &device)?;
    let mut latency = Vec::new();
    for batch in LATENCY_BATCHES {
        let imu = Tensor::<3>::random(
            [batch, CHANNELS, WINDOW_LENGTH],
            burn::tensor::Distribution::Normal(0.0, 1.0),
            &device,
        );
        // One untimed pass warms caches and allocators.
        p.model
            .predict_with_context(imu.clone(), context.clone(), steps, options.seed)?;
        let repeats = if batch == 1 { 5 } else { 1 };
        let started = Instant::now();
        for _ in 0..repeats {
            p.model
                .predict_with_context(imu.clone(), context.clone(), steps, options.seed)?
                .into_data();
        }
        let ms = started.elapsed().as_secs_f64() * 1e3 / (repeats * batch) as f64;
        latency.push(Latency {
            batch,
            ms_per_window: ms,
        });
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    Ok(ComputationRow {
        model: format!("{label} (T={steps})"),
        device: format!("CPU, {threads} threads (burn Flex, f32)"),
        params: p.model.parameter_counts().total as u64,
        flops_per_window: Some(
            (p.config.window_flops().unet * steps as u64 + p.config.window_flops().vae_encoder)
                as f64,
        ),
        frames_per_window: FRAMES_PER_WINDOW,
        latency,
        peak_memory_mb: peak_memory_mb(),
    })
}

/// The process's peak resident memory (Linux `VmHWM`), in MB.
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// t-SNE of the VAE latents of test windows, labelled by placement (the paper's embedding of
/// the spectra by profile). `None` with too few windows for a meaningful layout.
fn latent_embedding(
    p: &Predictor,
    data: &[SourcedRecording],
    seed: u64,
) -> Result<Option<Embedding>> {
    let config = WindowConfig {
        length: WINDOW_LENGTH,
        stride: TEST_STRIDE,
        tiling: Tiling::Authors,
    };
    let mut windows = Vec::new();
    for (i, r) in data.iter().enumerate() {
        let mut cut = Window::from_recording(&r.recording, i, &config)?;
        p.frame().apply(&mut cut, &r.recording);
        windows.extend(cut);
    }
    let keep = EMBEDDED_WINDOWS.min(windows.len());
    if keep < 10 {
        return Ok(None);
    }
    let chosen: Vec<&Window> = (0..keep)
        .map(|k| &windows[k * windows.len() / keep])
        .collect();
    let device = Device::flex();
    let mut imu = Vec::with_capacity(keep * CHANNELS * WINDOW_LENGTH);
    for w in &chosen {
        imu.extend_from_slice(&w.x);
    }
    let imu = Tensor::<3>::from_data(
        TensorData::new(imu, [keep, CHANNELS, WINDOW_LENGTH]),
        &device,
    );
    let (mu, _) = p
        .model
        .vae_encoder
        .forward(p.model.codec.imu_spectrum(imu)?)?;
    let [_, latent] = mu.dims();
    let values: Vec<f32> = mu
        .into_data()
        .try_to_vec::<f32>()
        .map_err(|e| Error::invalid(format!("reading VAE latents: {e:?}")))?;
    let features: Vec<Vec<f64>> = values
        .chunks_exact(latent)
        .map(|row| row.iter().map(|&v| f64::from(v)).collect())
        .collect();
    let labels: Vec<String> = chosen
        .iter()
        .map(|w| {
            let profile = Profile::from_metadata(&w.metadata);
            format!("{} / {}", data[w.sequence].dataset, profile.mounted)
        })
        .collect();
    let tsne = TsneConfig {
        perplexity: (((keep - 1) / 3) as f64).min(30.0),
        seed,
        ..TsneConfig::default()
    };
    Ok(Some(Embedding::tsne(
        "VAE latents of test windows by data set and placement",
        &features,
        labels,
        &tsne,
    )?))
}

fn dataset_names(data: &[SourcedRecording]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for r in data {
        if !names.contains(&r.dataset) {
            names.push(r.dataset.clone());
        }
    }
    names
}

fn progress(show: bool, units: usize) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(units as u64);
    if let Ok(style) = ProgressStyle::with_template(
        "eval [{elapsed_precise}] {wide_bar} {pos}/{len} {msg} ETA {eta}",
    ) {
        bar.set_style(style);
    }
    bar
}

/// The current UTC time as RFC 3339 (seconds).
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_format_is_rfc3339() {
        let s = utc_now();
        assert_eq!(s.len(), 20, "{s}");
        assert!(s.starts_with("20") && s.ends_with('Z'), "{s}");
    }
}
