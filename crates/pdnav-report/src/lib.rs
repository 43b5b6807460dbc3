//! pdnav-report: the evaluation report, i.e. the paper's tables (per data set, 2D, steps sweep,
//! prompt ablation, computation) and plots (trajectory overlays, metrics against steps, spectra embedding),
//! written as one self-contained HTML file plus Markdown and JSON.
//!
//! Evaluation code builds an [`EvalReport`] (per-sequence [`SequenceResult`]s grouped into
//! [`ModelRun`]s, whose summaries [`ModelRun::new`] computes) and calls [`write_report`].
//!
//! It depends on no deep-learning crate, so it builds and tests in seconds. The t-SNE and the
//! SVG plots are hand-written: no maintained Rust crate gives exact t-SNE with a fixed seed, or
//! self-contained SVG without a font or rendering stack.

pub mod aggregate;
pub mod embedding;
pub mod figures;
pub mod files;
pub mod html;
pub mod markdown;
pub mod schema;
pub mod sequence;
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
pub use schema::{
    ComputationRow, EvalReport, Latency, ModelInfo, ModelRun, ParameterCount, Prompt,
    PromptAblation, StepsSweep,
};
pub use sequence::{MetricSet, PoseMetrics, SequenceResult, TrajectoryOverlay};
pub use tables::{tables, Row, Table};
pub use tsne::{Tsne, TsneConfig};
