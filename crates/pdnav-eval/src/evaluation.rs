//! Evaluation (`pdnav eval`): any estimators on test recordings, scored as the paper's tables
//! and collected into an [`EvalReport`].
//!
//! Each estimator gives a headline run (its default steps, the recordings' own prompts); the
//! first with an adjustable sampler also gives the steps sweep, the first conditioned one the
//! known-versus-unknown prompt ablation; every estimator that runs a network gets a computation
//! row, and the first with a latent space the embedding plot. The two reference runs (the
//! ground-truth labels, standing still) are estimators like the others.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use indicatif::{ProgressBar, ProgressStyle};
use pdnav_core::geometry::align::Alignment;
use pdnav_core::metrics::{Protocol, ProtocolName};
use pdnav_data::prompt::Profile;
use pdnav_data::rest::RestDetector;
use pdnav_data::sources::{load_split, prepare, run_config_sources, RunSplit, SourcedRecording};
use pdnav_data::OrientationSource;
use pdnav_report::{
    write_report, Aggregation, ComputationRow, Embedding, EvalReport, Latency, ModelInfo, ModelRun,
    ParameterCount, Prompt, PromptAblation, ReportFiles, SequenceResult, StepsSweep, TsneConfig,
};

use crate::estimator::{
    MotionEstimator, PredictRequest, PromptChoice, DEFAULT_BATCH, DEFAULT_SEED,
};
use crate::estimators::{ArkitTrack, GroundTruthLabels, StandingStill, GROUND_TRUTH_LABELS};
use crate::inference::{infer, load_recording, InferOptions};
use crate::scoring::Scorer;
use crate::stitching::Stitching;
use crate::{Error, Result};

/// The paper's steps sweep.
pub const PAPER_SWEEP: [usize; 5] = [1, 2, 5, 10, 25];
/// Windows embedded in the latent-space plot (evenly spread over the test windows).
const EMBEDDED_WINDOWS: usize = 300;
/// Batch sizes of the latency measurement.
const LATENCY_BATCHES: [usize; 2] = [1, 32];

/// An estimator to evaluate and its label in the tables.
pub struct Entry {
    pub label: String,
    pub estimator: Box<dyn MotionEstimator>,
}

impl Entry {
    /// `estimator` under its own name.
    pub fn new(estimator: Box<dyn MotionEstimator>) -> Entry {
        Entry {
            label: estimator.info().name.clone(),
            estimator,
        }
    }

    /// `estimator` under `label` (its own name when empty).
    pub fn labelled(label: &str, estimator: Box<dyn MotionEstimator>) -> Entry {
        let mut entry = Entry::new(estimator);
        if !label.is_empty() {
            entry.label = label.to_string();
        }
        entry
    }
}

#[derive(Debug, Clone)]
pub struct EvalOptions {
    pub title: String,
    pub protocol: ProtocolName,
    pub alignment: Alignment,
    pub stitching: Stitching,
    /// Headline steps; each estimator's default when `None`.
    pub steps: Option<usize>,
    /// The steps sweep (empty: none).
    pub sweep: Vec<usize>,
    /// Sequences the sweep and the ablation run on (all when `None`), to bound their cost.
    pub extra_max_sequences: Option<usize>,
    pub prompt_ablation: bool,
    /// Adds the standing-still reference run (zero velocity from the first pose).
    pub standing_still: bool,
    /// Adds the ground-truth labels as a prediction: the error floor the orientation source
    /// leaves to any model.
    pub labels_reference: bool,
    /// Adds ADVIO's ARKit track (every recording must be an ADVIO sequence; compare it under
    /// the 4-DoF alignment).
    pub arkit_reference: bool,
    pub computation: bool,
    pub embedding: bool,
    pub seed: u64,
    pub batch: usize,
    pub progress: bool,
    /// A zero-velocity update at rest before integration (not applied to the references).
    pub zero_velocity: Option<RestDetector>,
    /// Raised by the caller (e.g. on Ctrl-C) to stop between sequences with
    /// [`Error::Interrupted`].
    pub cancel: Option<Arc<AtomicBool>>,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            title: "PedestrianDiffusion evaluation".into(),
            protocol: ProtocolName::Euclidean,
            alignment: Alignment::None,
            stitching: Stitching::Dense,
            steps: None,
            sweep: PAPER_SWEEP.to_vec(),
            extra_max_sequences: None,
            prompt_ablation: true,
            standing_still: true,
            labels_reference: true,
            arkit_reference: false,
            computation: true,
            embedding: true,
            seed: DEFAULT_SEED,
            batch: DEFAULT_BATCH,
            progress: false,
            zero_velocity: None,
            cancel: None,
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
            let mut sources = run_config_sources(spec)?;
            for s in &mut sources {
                s.orientation = s.orientation.or(orientation);
                prepare(s, &mut |_, _| {})?;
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
            let recording = load_recording(spec, None, orientation)?;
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

/// One estimator's runs over some recordings.
struct Runner<'a> {
    scorer: Scorer,
    options: &'a EvalOptions,
    bar: ProgressBar,
}

impl Runner<'_> {
    fn infer_options(
        &self,
        entry: &Entry,
        steps: Option<usize>,
        prompt: PromptChoice,
    ) -> InferOptions {
        InferOptions {
            request: PredictRequest {
                steps,
                prompt,
                seed: self.options.seed,
                batch: self.options.batch,
            },
            stitching: self.options.stitching,
            zero_velocity: if entry.estimator.info().reference {
                None
            } else {
                self.options.zero_velocity
            },
        }
    }

    fn run(
        &self,
        entry: &Entry,
        data: &[SourcedRecording],
        options: &InferOptions,
        what: &str,
    ) -> Result<Vec<SequenceResult>> {
        let overlay = !entry.estimator.info().reference;
        let covered = |r: &&SourcedRecording| {
            let covers = entry.estimator.covers(&r.recording);
            if !covers {
                self.bar.inc(1);
            }
            covers
        };
        data.iter()
            .filter(covered)
            .map(|r| {
                if self
                    .options
                    .cancel
                    .as_ref()
                    .is_some_and(|c| c.load(Ordering::Relaxed))
                {
                    return Err(Error::Interrupted);
                }
                self.bar
                    .set_message(format!("{what}: {}", r.recording.metadata.sequence));
                let inferred = infer(entry.estimator.as_ref(), &r.recording, options)?;
                let result = self.scorer.score(r, &inferred.motion, overlay);
                self.bar.inc(1);
                result
            })
            .collect()
    }
}

/// Evaluates every entry on `data` (plus the reference runs the options ask for) and collects
/// the report.
pub fn evaluate(
    entries: Vec<Entry>,
    data: &[SourcedRecording],
    options: &EvalOptions,
) -> Result<EvalReport> {
    if entries.is_empty() {
        return Err(Error::invalid("no estimator to evaluate"));
    }
    let mut entries = entries;
    if options.labels_reference {
        entries.push(Entry::new(Box::new(GroundTruthLabels::default())));
    }
    if options.arkit_reference {
        let arkit = ArkitTrack::default();
        if !data.iter().any(|r| arkit.covers(&r.recording)) {
            return Err(Error::invalid(
                "--arkit: none of the test recordings is an ADVIO sequence, the only ones with \
                 ARKit's track",
            ));
        }
        entries.push(Entry::new(Box::new(arkit)));
    }
    if options.standing_still {
        entries.push(Entry::new(Box::new(StandingStill::default())));
    }
    let protocol = Protocol::by_name(options.protocol);
    let aggregation = Aggregation::for_protocol(&protocol);
    let extra = &data[..options
        .extra_max_sequences
        .unwrap_or(data.len())
        .min(data.len())];
    let sweep_entry = entries
        .iter()
        .position(|e| e.estimator.info().default_steps.is_some());
    let ablation_entry = options
        .prompt_ablation
        .then(|| entries.iter().position(|e| e.estimator.info().conditioned))
        .flatten();
    let units = data.len() * entries.len()
        + sweep_entry.map_or(0, |_| extra.len() * options.sweep.len())
        + ablation_entry.map_or(0, |_| extra.len());
    let runner = Runner {
        scorer: Scorer::new(options.protocol, options.alignment),
        options,
        bar: progress(options.progress, units),
    };

    let mut runs = Vec::new();
    let mut steps_sweep = None;
    let mut prompt_ablation = None;
    for (i, entry) in entries.iter().enumerate() {
        let info = entry.estimator.info();
        let steps = options.steps.or(info.default_steps);
        let run_steps = info.default_steps.and(steps);
        let headline = runner.run(
            entry,
            data,
            &runner.infer_options(entry, steps, PromptChoice::Recording),
            &match run_steps {
                Some(t) => format!("{} T={t}", entry.label),
                None => entry.label.clone(),
            },
        )?;
        let prompt = if info.conditioned {
            Prompt::Known
        } else {
            Prompt::None
        };
        let extra_known = &headline[..extra.len().min(headline.len())];
        if sweep_entry == Some(i) && !options.sweep.is_empty() {
            let mut sweep_runs = Vec::new();
            for &t in &options.sweep {
                let sequences = if Some(t) == steps {
                    runner.bar.inc(extra.len() as u64);
                    extra_known.to_vec()
                } else {
                    runner.run(
                        entry,
                        extra,
                        &runner.infer_options(entry, Some(t), PromptChoice::Recording),
                        &format!("{} sweep T={t}", entry.label),
                    )?
                };
                sweep_runs.push(ModelRun::new(
                    format!("{} T={t}", entry.label),
                    Some(t),
                    Prompt::Known,
                    sequences,
                    &aggregation,
                )?);
            }
            steps_sweep = Some(StepsSweep::new(sweep_runs)?);
        }
        if ablation_entry == Some(i) {
            let unknown = runner.run(
                entry,
                extra,
                &runner.infer_options(entry, steps, PromptChoice::Unknown),
                &format!("{} unknown prompt", entry.label),
            )?;
            prompt_ablation = Some(PromptAblation::new(
                ModelRun::new(
                    &entry.label,
                    run_steps,
                    Prompt::Known,
                    extra_known.to_vec(),
                    &aggregation,
                )?,
                ModelRun::new(
                    &entry.label,
                    run_steps,
                    Prompt::Unknown,
                    unknown,
                    &aggregation,
                )?,
            )?);
        }
        runs.push(ModelRun::new(
            &entry.label,
            run_steps,
            prompt,
            headline,
            &aggregation,
        )?);
    }
    runner.bar.finish_and_clear();

    let computation = if options.computation {
        entries
            .iter()
            .map(|e| computation_row(e, options))
            .collect::<Result<Vec<_>>>()?
            .into_iter()
            .flatten()
            .collect()
    } else {
        Vec::new()
    };
    let embeddings = if options.embedding {
        latent_embedding(&entries, data, options.seed)?
            .into_iter()
            .collect()
    } else {
        Vec::new()
    };
    let first = &entries[0];
    let info = first.estimator.info();
    let mut notes = vec![format!(
        "{} test sequences from {}.",
        data.len(),
        dataset_names(data).join(", ")
    )];
    notes.push(format!(
        "Positions are integrated from the first ground-truth position; velocities and angular \
         velocities are each estimator's output, stitched as '{}'.",
        options.stitching.name()
    ));
    let extra_runs =
        (sweep_entry.is_some() && !options.sweep.is_empty()) || ablation_entry.is_some();
    if extra_runs && extra.len() < data.len() {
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
    for entry in entries
        .iter()
        .filter(|e| !e.estimator.info().trained_on.is_empty())
    {
        notes.push(format!(
            "'{}' was trained on {}.",
            entry.label,
            entry.estimator.info().trained_on.join(", ")
        ));
    }
    let mut config: Vec<(String, String)> = info.settings.clone();
    config.extend(
        [
            (
                "zero-velocity update",
                options.zero_velocity.map_or("off".to_string(), |z| {
                    format!(
                        "at rest ({} samples, specific-force std below {} m/s², angular rate below {} rad/s)",
                        z.window, z.max_specific_force_std, z.max_angular_rate
                    )
                }),
            ),
            ("stitching", options.stitching.name().to_string()),
            ("protocol", options.protocol.name().to_string()),
            ("alignment", options.alignment.name().to_string()),
            ("seed", options.seed.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v)),
    );
    let report = EvalReport {
        title: options.title.clone(),
        created: utc_now(),
        model: ModelInfo {
            name: info.name.clone(),
            config: config.into_iter().collect(),
            parameters: info
                .parameters
                .iter()
                .map(|(part, count)| ParameterCount {
                    part: part.clone(),
                    count: *count,
                })
                .collect(),
            flops_per_window: first.estimator.flops_per_window(options.steps),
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

/// [`evaluate`] and [`write_report`] into `out_dir`.
pub fn run_eval(
    entries: Vec<Entry>,
    data: &[SourcedRecording],
    options: &EvalOptions,
    out_dir: &Path,
) -> Result<(EvalReport, ReportFiles)> {
    let report = evaluate(entries, data, options)?;
    let files = write_report(out_dir, &report)?;
    Ok((report, files))
}

/// Parameters, FLOPs, latency per window and per sample, and the process's peak memory; `None`
/// for an estimator that runs no network.
fn computation_row(entry: &Entry, options: &EvalOptions) -> Result<Option<ComputationRow>> {
    let info = entry.estimator.info();
    if info.reference {
        return Ok(None);
    }
    let steps = options.steps.or(info.default_steps);
    let request = PredictRequest {
        steps,
        prompt: PromptChoice::Unknown,
        seed: options.seed,
        batch: options.batch,
    };
    let mut latency = Vec::new();
    for batch in LATENCY_BATCHES {
        let Some(ms) = entry.estimator.milliseconds_per_window(batch, &request)? else {
            return Ok(None);
        };
        latency.push(Latency {
            batch,
            ms_per_window: ms,
        });
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    Ok(Some(ComputationRow {
        model: match info.default_steps.and(steps) {
            Some(t) => format!("{} (T={t})", entry.label),
            None => entry.label.clone(),
        },
        device: format!("CPU, {threads} threads (burn Flex, f32)"),
        params: info.total_parameters(),
        flops_per_window: entry.estimator.flops_per_window(steps),
        samples_per_window: entry.estimator.samples_per_window(),
        latency,
        peak_memory_mb: peak_memory_mb(),
    }))
}

/// The process's peak resident memory (Linux `VmHWM`), in MB.
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// t-SNE of the first latent-space estimator's latents of test windows, labelled by data set
/// and placement (the paper's embedding of the spectra by profile). `None` without such an
/// estimator or with too few windows for a meaningful layout.
fn latent_embedding(
    entries: &[Entry],
    data: &[SourcedRecording],
    seed: u64,
) -> Result<Option<Embedding>> {
    for entry in entries {
        let mut features = Vec::new();
        let mut labels = Vec::new();
        for r in data {
            let Some(latents) = entry.estimator.window_latents(&r.recording)? else {
                break;
            };
            let profile = Profile::from_metadata(&r.recording.metadata);
            labels.extend(std::iter::repeat_n(
                format!("{} / {}", r.dataset, profile.mounted),
                latents.len(),
            ));
            features.extend(latents);
        }
        if features.is_empty() {
            continue;
        }
        let keep = EMBEDDED_WINDOWS.min(features.len());
        if keep < 10 {
            return Ok(None);
        }
        let chosen: Vec<usize> = (0..keep).map(|k| k * features.len() / keep).collect();
        let tsne = TsneConfig {
            perplexity: (((keep - 1) / 3) as f64).min(30.0),
            seed,
            ..TsneConfig::default()
        };
        return Ok(Some(Embedding::tsne(
            "Latents of test windows by data set and placement",
            &chosen
                .iter()
                .map(|&i| features[i].clone())
                .collect::<Vec<_>>(),
            chosen.iter().map(|&i| labels[i].clone()).collect(),
            &tsne,
        )?));
    }
    Ok(None)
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
