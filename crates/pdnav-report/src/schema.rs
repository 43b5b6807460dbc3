//! The evaluation report as data: what `pdnav eval` measured, before any rendering.
//!
//! Evaluation code fills an [`EvalReport`]; the renderers turn the same value into Markdown, JSON
//! and HTML, so the three files can never disagree. Every number carries enough context (protocol,
//! alignment, aggregation) to be quoted on its own.

use std::collections::BTreeMap;

use pdnav_core::{Error, Result};
use serde::{Deserialize, Serialize};

use crate::aggregate::{summarize_by_dataset, Aggregation, DatasetSummary};
use crate::embedding::Embedding;
use crate::sequence::SequenceResult;

/// One evaluation of one model on one or more data sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    pub title: String,
    /// When the evaluation ran, as the caller formats it (e.g. RFC 3339).
    pub created: String,
    pub model: ModelInfo,
    /// The metric protocol's name (`euclidean`, `pd-code`, ...).
    pub protocol: String,
    /// Where the protocol's definitions come from.
    #[serde(default)]
    pub protocol_source: String,
    /// The trajectory alignment applied before the metrics (`none`, `se3`, ...).
    pub alignment: String,
    /// How the estimated orientation was obtained (e.g. "integrated ω from the GT initial pose").
    pub orientation_source: String,
    /// How per-sequence numbers were summarised in every table.
    pub aggregation: Aggregation,
    /// The headline evaluations, one per model variant (PD, a regression ablation, ...).
    pub runs: Vec<ModelRun>,
    /// The same model at several inference step counts (the paper's "steps vs metrics" figure).
    #[serde(default)]
    pub steps_sweep: Option<StepsSweep>,
    /// The same model with known and with "unknown" prompts.
    #[serde(default)]
    pub prompt_ablation: Option<PromptAblation>,
    #[serde(default)]
    pub computation: Vec<ComputationRow>,
    #[serde(default)]
    pub embeddings: Vec<Embedding>,
    /// Free-text remarks printed at the end of the report.
    #[serde(default)]
    pub notes: Vec<String>,
}

/// What was evaluated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelInfo {
    pub name: String,
    /// Key settings (checkpoint, window, steps, ...), shown as a key/value table.
    #[serde(default)]
    pub config: BTreeMap<String, String>,
    /// Trainable parameters per part (VAE encoder, UNet, ...).
    #[serde(default)]
    pub parameters: Vec<ParameterCount>,
    /// Floating-point operations for one window (FLOPs = 2 · MACs), if measured.
    #[serde(default)]
    pub flops_per_window: Option<f64>,
}

/// The parameter count of one part of the model.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ParameterCount {
    pub part: String,
    pub count: u64,
}

/// Which text prompts conditioned the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Prompt {
    /// Prompts built from each recording's metadata.
    Known,
    /// Every attribute replaced by the "unknown" token.
    Unknown,
    /// No model, hence no prompt: the standing-still reference.
    None,
}

impl Prompt {
    pub fn name(self) -> &'static str {
        match self {
            Prompt::Known => "known",
            Prompt::Unknown => "unknown",
            Prompt::None => "no",
        }
    }
}

/// One model variant, at one step count and prompt mode, over every test sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelRun {
    /// e.g. "PD (diffusion)", "PD regression ablation".
    pub label: String,
    /// Inference steps T; `None` for a model without a sampler (regression).
    pub steps: Option<usize>,
    pub prompt: Prompt,
    pub sequences: Vec<SequenceResult>,
    /// Mean ± std per data set, in order of first appearance in `sequences`.
    pub per_dataset: Vec<DatasetSummary>,
    /// Mean ± std over all sequences of all data sets (the paper's "Total" row).
    pub total: DatasetSummary,
}

impl ModelRun {
    /// A run with its summaries computed from `sequences` as `aggregation` prescribes.
    pub fn new(
        label: impl Into<String>,
        steps: Option<usize>,
        prompt: Prompt,
        sequences: Vec<SequenceResult>,
        aggregation: &Aggregation,
    ) -> Result<ModelRun> {
        let label = label.into();
        let (per_dataset, total) = summarize_by_dataset(&sequences, aggregation)
            .map_err(|e| Error::invalid(format!("run '{label}': {e}")))?;
        Ok(ModelRun {
            label,
            steps,
            prompt,
            sequences,
            per_dataset,
            total,
        })
    }

    /// The summary of one data set, if the run has it.
    pub fn dataset(&self, name: &str) -> Option<&DatasetSummary> {
        self.per_dataset.iter().find(|d| d.dataset == name)
    }
}

/// One model (same label and prompt) at several inference step counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepsSweep {
    /// Sorted by increasing steps. Only the headline runs' overlays are drawn, so these can leave
    /// [`SequenceResult::overlay`] empty (which keeps the JSON small).
    pub runs: Vec<ModelRun>,
}

impl StepsSweep {
    /// Checks that every run has a distinct step count and sorts them by it.
    pub fn new(mut runs: Vec<ModelRun>) -> Result<StepsSweep> {
        if let Some(r) = runs.iter().find(|r| r.steps.is_none()) {
            return Err(Error::invalid(format!(
                "steps sweep: run '{}' has no step count",
                r.label
            )));
        }
        runs.sort_by_key(|r| r.steps);
        if let Some(w) = runs.windows(2).find(|w| w[0].steps == w[1].steps) {
            return Err(Error::invalid(format!(
                "steps sweep: two runs with T = {}",
                w[0].steps.unwrap_or_default()
            )));
        }
        Ok(StepsSweep { runs })
    }

    /// The data sets of the sweep, in order of first appearance.
    pub fn datasets(&self) -> Vec<&str> {
        let mut names: Vec<&str> = Vec::new();
        for d in self.runs.iter().flat_map(|r| &r.per_dataset) {
            if !names.contains(&d.dataset.as_str()) {
                names.push(&d.dataset);
            }
        }
        names
    }
}

/// The same model evaluated with known and with "unknown" prompts (overlays not drawn).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PromptAblation {
    pub known: ModelRun,
    pub unknown: ModelRun,
}

impl PromptAblation {
    /// Checks that the two runs really are the known and the unknown variant.
    pub fn new(known: ModelRun, unknown: ModelRun) -> Result<PromptAblation> {
        if known.prompt != Prompt::Known || unknown.prompt != Prompt::Unknown {
            return Err(Error::invalid(format!(
                "prompt ablation: expected a known and an unknown run, got {} and {}",
                known.prompt.name(),
                unknown.prompt.name()
            )));
        }
        Ok(PromptAblation { known, unknown })
    }
}

/// Cost of one model on one device (the paper's computation table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ComputationRow {
    pub model: String,
    /// e.g. "NVIDIA H100 (fp32)", "2-core CPU".
    pub device: String,
    pub params: u64,
    #[serde(default)]
    pub flops_per_window: Option<f64>,
    /// Output samples one window yields (N = 100 for PD's dense output).
    pub samples_per_window: usize,
    /// One entry per measured batch size.
    pub latency: Vec<Latency>,
    #[serde(default)]
    pub peak_memory_mb: Option<f64>,
}

/// Wall time per window at one batch size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Latency {
    pub batch: usize,
    /// Batch time divided by the batch size.
    pub ms_per_window: f64,
}

impl ComputationRow {
    /// Latency per window at `batch`, if measured.
    pub fn ms_per_window(&self, batch: usize) -> Option<f64> {
        self.latency
            .iter()
            .find(|l| l.batch == batch)
            .map(|l| l.ms_per_window)
    }

    /// Amortised latency per output sample at `batch` (per window / samples per window).
    pub fn ms_per_sample(&self, batch: usize) -> Option<f64> {
        self.ms_per_window(batch)
            .map(|ms| ms / self.samples_per_window as f64)
    }
}

impl EvalReport {
    /// Fails on anything the renderers could not show faithfully: non-finite numbers (JSON would
    /// turn them into `null`), mismatched embeddings, computation rows without frames.
    pub fn validate(&self) -> Result<()> {
        let runs = self
            .runs
            .iter()
            .chain(self.steps_sweep.iter().flat_map(|s| &s.runs))
            .chain(
                self.prompt_ablation
                    .iter()
                    .flat_map(|a| [&a.known, &a.unknown]),
            );
        for run in runs {
            for s in &run.sequences {
                s.validate()
                    .map_err(|e| Error::invalid(format!("run '{}': {e}", run.label)))?;
            }
            for d in run.per_dataset.iter().chain([&run.total]) {
                d.validate().map_err(|e| {
                    Error::invalid(format!("run '{}', {}: {e}", run.label, d.dataset))
                })?;
            }
        }
        if let Some(f) = self.model.flops_per_window.filter(|f| !f.is_finite()) {
            return Err(Error::invalid(format!("model FLOPs are not finite ({f})")));
        }
        for row in &self.computation {
            let mut numbers = row
                .latency
                .iter()
                .map(|l| l.ms_per_window)
                .chain(row.flops_per_window)
                .chain(row.peak_memory_mb);
            if numbers.any(|v| !v.is_finite()) || row.samples_per_window == 0 {
                return Err(Error::invalid(format!(
                    "computation row '{}': non-finite value or zero frames per window",
                    row.model
                )));
            }
        }
        for e in &self.embeddings {
            e.validate()?;
        }
        Ok(())
    }
}
