//! The evaluation report: the paper's tables (per data set, 2D, steps sweep, prompt ablation,
//! computation) and plots (trajectory overlays, metrics against steps, spectra embedding),
//! written as one self-contained HTML file plus Markdown and JSON.
//!
//! Evaluation code builds an [`EvalReport`] (per-sequence [`SequenceResult`]s grouped into
//! [`ModelRun`]s, whose summaries [`ModelRun::new`] computes) and calls [`write_report`].

pub mod aggregate;
pub mod embedding;
pub mod figures;
pub mod files;
pub mod html;
pub mod markdown;
pub mod model;
pub mod pca;
mod random;
pub mod svg;
pub mod tables;
pub mod tsne;

pub use aggregate::{
    summarize, summarize_by_dataset, summarize_set, Aggregation, DatasetSummary, Moments,
    PoseSummary, Stat, StdConvention, SummarySet, TOTAL,
};
pub use embedding::{Embedding, EmbeddingMethod};
pub use files::{
    parse_json, read_report, render_json, write_report, ReportFiles, HTML_FILE, JSON_FILE,
    MARKDOWN_FILE,
};
pub use html::render_html;
pub use markdown::render_markdown;
pub use model::{
    ComputationRow, EvalReport, Latency, MetricSet, ModelInfo, ModelRun, ParameterCount,
    PoseMetrics, Prompt, PromptAblation, SequenceResult, StepsSweep, TrajectoryOverlay,
};
pub use pca::Pca;
pub use tables::{tables, Row, Table};
pub use tsne::{Tsne, TsneConfig};
