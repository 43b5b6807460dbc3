//! The paper's tables, built once as data and rendered by both the Markdown and the HTML writer.
//!
//! Values are printed as the paper prints them: two decimals, "mean ± std", metres for
//! position and radians for orientation. Every caption states the protocol, the alignment and
//! the aggregation, so a table copied out of the report still says what its numbers mean.

use crate::aggregate::{DatasetSummary, PoseSummary, Stat, SummarySet};
use crate::schema::{EvalReport, ModelRun, Prompt};
use crate::sequence::MetricSet;

/// One table: a title, a caption, a header and rows (data or section headings).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// A stable anchor name (`performance-1`, `computation`, ...).
    pub id: String,
    pub title: String,
    pub caption: String,
    pub header: Vec<String>,
    /// Leading columns holding text (left-aligned); the rest are numbers (right-aligned).
    pub text_columns: usize,
    pub rows: Vec<Row>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Row {
    /// A heading spanning the table ("Orientation (rad)", a data set name, ...).
    Section(String),
    Cells(Vec<String>),
}

/// Shown where a value is undefined or was not measured.
pub const MISSING: &str = "–";

/// "mean ± std" with two decimals.
pub fn format_stat(stat: &Stat) -> String {
    format!("{:.2} ± {:.2}", stat.mean, stat.std)
}

fn format_opt_stat(stat: Option<&Stat>) -> String {
    stat.map_or_else(|| MISSING.to_string(), format_stat)
}

fn format_opt(value: Option<f64>, decimals: usize) -> String {
    value.map_or_else(|| MISSING.to_string(), |v| format!("{v:.decimals$}"))
}

fn format_steps(steps: Option<usize>) -> String {
    steps.map_or_else(|| MISSING.to_string(), |t| format!("T = {t}"))
}

/// What every caption states: aggregation, protocol, alignment, orientation source, units.
pub fn protocol_note(report: &EvalReport) -> String {
    let source = if report.protocol_source.is_empty() {
        String::new()
    } else {
        format!(" ({})", report.protocol_source)
    };
    format!(
        "Values: {}. Protocol: {}{source}; alignment: {}; orientation: {}. ATE and RTE in m \
         (position) and rad (orientation), lower is better; TLR and MCS are best at 1.",
        report.aggregation.describe(),
        report.protocol,
        report.alignment,
        report.orientation_source
    )
}

fn run_name(run: &ModelRun) -> String {
    match run.steps {
        _ if run.prompt == Prompt::None => run.label.clone(),
        Some(t) => format!("{}, T = {t}, {} prompts", run.label, run.prompt.name()),
        None => format!("{}, {} prompts", run.label, run.prompt.name()),
    }
}

/// Every table of the report, in reading order.
pub fn tables(report: &EvalReport) -> Vec<Table> {
    let mut out = vec![model_table(report)];
    out.extend(
        report
            .runs
            .iter()
            .enumerate()
            .map(|(i, run)| performance_table(report, run, i)),
    );
    out.extend(table_2d(report));
    out.extend(steps_table(report));
    out.extend(prompt_table(report));
    out.extend(computation_table(report));
    out.extend(
        report
            .runs
            .iter()
            .enumerate()
            .map(|(i, run)| sequences_table(report, run, i)),
    );
    out
}

/// The model's name, parameter counts per part, FLOPs and key settings.
pub fn model_table(report: &EvalReport) -> Table {
    let m = &report.model;
    let mut rows = vec![Row::Cells(vec!["Model".into(), m.name.clone()])];
    for p in &m.parameters {
        rows.push(Row::Cells(vec![
            format!("Parameters: {}", p.part),
            format!("{} ({:.2} M)", p.count, p.count as f64 / 1e6),
        ]));
    }
    if m.parameters.len() > 1 {
        let total: u64 = m.parameters.iter().map(|p| p.count).sum();
        rows.push(Row::Cells(vec![
            "Parameters: total".into(),
            format!("{total} ({:.2} M)", total as f64 / 1e6),
        ]));
    }
    if let Some(f) = m.flops_per_window {
        rows.push(Row::Cells(vec![
            "FLOPs per window".into(),
            format!("{:.2} G", f / 1e9),
        ]));
    }
    rows.extend(
        m.config
            .iter()
            .map(|(k, v)| Row::Cells(vec![k.clone(), v.clone()])),
    );
    Table {
        id: "model".into(),
        title: "Model".into(),
        caption: "FLOPs = 2 × multiply-accumulates for one window.".into(),
        header: vec!["Item".into(), "Value".into()],
        text_columns: 2,
        rows,
    }
}

fn four(set: Option<&SummarySet>) -> [String; 4] {
    match set {
        Some(s) => [
            format_stat(&s.ate),
            format_stat(&s.rte),
            format_opt_stat(s.tlr.as_ref()),
            format_stat(&s.mcs),
        ],
        None => std::array::from_fn(|_| MISSING.to_string()),
    }
}

/// Orientation then position, four metrics each (the paper's ablation layout).
fn eight(summary: Option<&PoseSummary>) -> Vec<String> {
    let mut cells = four(summary.and_then(|s| s.orientation.as_ref())).to_vec();
    cells.extend(four(summary.map(|s| &s.position)));
    cells
}

fn eight_header(first: &str) -> Vec<String> {
    let mut h = vec![first.to_string()];
    for q in ["Ori.", "Pos."] {
        let unit = if q == "Ori." { "rad" } else { "m" };
        h.extend([
            format!("{q} ATE ({unit})"),
            format!("{q} RTE ({unit})"),
            format!("{q} TLR"),
            format!("{q} MCS"),
        ]);
    }
    h
}

/// The rows to show for a run: each data set, then the total if there is more than one.
fn groups(run: &ModelRun) -> Vec<&DatasetSummary> {
    let mut g: Vec<&DatasetSummary> = run.per_dataset.iter().collect();
    if run.per_dataset.len() > 1 {
        g.push(&run.total);
    }
    g
}

/// Chooses position or orientation from a summary.
type PickSet = fn(&PoseSummary) -> Option<&SummarySet>;

/// The paper's "overall performance" table for one run (3D): per data set and in total,
/// orientation then position.
pub fn performance_table(report: &EvalReport, run: &ModelRun, index: usize) -> Table {
    let mut rows = Vec::new();
    let has_orientation = run
        .per_dataset
        .iter()
        .any(|d| d.summary_3d.orientation.is_some());
    let mut sections: Vec<(&str, PickSet)> = Vec::new();
    if has_orientation {
        sections.push(("Orientation (rad)", |p| p.orientation.as_ref()));
    }
    sections.push(("Position (m)", |p| Some(&p.position)));
    for (name, pick) in sections {
        rows.push(Row::Section(name.into()));
        for d in groups(run) {
            let set = pick(&d.summary_3d);
            let mut cells = vec![
                d.dataset.clone(),
                set.map_or_else(|| MISSING.into(), |s| s.ate.n.to_string()),
            ];
            cells.extend(four(set));
            rows.push(Row::Cells(cells));
        }
    }
    Table {
        id: format!("performance-{}", index + 1),
        title: format!("3D performance: {}", run_name(run)),
        caption: protocol_note(report),
        header: ["Dataset", "Seq", "ATE", "RTE", "TLR", "MCS"]
            .map(String::from)
            .to_vec(),
        text_columns: 1,
        rows,
    }
}

/// Position and yaw ATE/RTE after projecting onto the horizontal plane, for every run that has
/// 2D metrics (the paper's 2D comparison table).
pub fn table_2d(report: &EvalReport) -> Option<Table> {
    let mut rows = Vec::new();
    for run in &report.runs {
        for d in groups(run) {
            let Some(s) = &d.summary_2d else { continue };
            let o = s.orientation.as_ref();
            rows.push(Row::Cells(vec![
                run.label.clone(),
                d.dataset.clone(),
                s.position.ate.n.to_string(),
                format_stat(&s.position.ate),
                format_stat(&s.position.rte),
                format_opt_stat(o.map(|o| &o.ate)),
                format_opt_stat(o.map(|o| &o.rte)),
            ]));
        }
    }
    (!rows.is_empty()).then(|| Table {
        id: "performance-2d".into(),
        title: "2D performance (projected onto the horizontal plane; orientation = yaw)".into(),
        caption: protocol_note(report),
        header: [
            "Method",
            "Dataset",
            "Seq",
            "Pos. ATE (m)",
            "Pos. RTE (m)",
            "Yaw ATE (rad)",
            "Yaw RTE (rad)",
        ]
        .map(String::from)
        .to_vec(),
        text_columns: 2,
        rows,
    })
}

/// Metrics against the number of inference steps, one section per data set.
pub fn steps_table(report: &EvalReport) -> Option<Table> {
    let sweep = report.steps_sweep.as_ref()?;
    let first = sweep.runs.first()?;
    let mut names: Vec<&str> = sweep.datasets();
    if names.len() > 1 {
        names.push(crate::aggregate::TOTAL);
    }
    let mut rows = Vec::new();
    for name in names {
        rows.push(Row::Section(name.to_string()));
        for run in &sweep.runs {
            let summary = if name == crate::aggregate::TOTAL {
                Some(&run.total)
            } else {
                run.dataset(name)
            };
            let mut cells = vec![format_steps(run.steps)];
            cells.extend(eight(summary.map(|d| &d.summary_3d)));
            rows.push(Row::Cells(cells));
        }
    }
    Some(Table {
        id: "steps".into(),
        title: format!(
            "Inference steps sweep (3D): {}, {} prompts",
            first.label,
            first.prompt.name()
        ),
        caption: protocol_note(report),
        header: eight_header("Steps"),
        text_columns: 1,
        rows,
    })
}

/// Known against "unknown" prompts, one section per data set.
pub fn prompt_table(report: &EvalReport) -> Option<Table> {
    let ablation = report.prompt_ablation.as_ref()?;
    let runs = [&ablation.unknown, &ablation.known];
    let mut rows = Vec::new();
    for d in groups(&ablation.known) {
        rows.push(Row::Section(d.dataset.clone()));
        for run in runs {
            let summary = if d.dataset == crate::aggregate::TOTAL {
                Some(&run.total)
            } else {
                run.dataset(&d.dataset)
            };
            let mut cells = vec![run.prompt.name().to_string()];
            cells.extend(eight(summary.map(|s| &s.summary_3d)));
            rows.push(Row::Cells(cells));
        }
    }
    Some(Table {
        id: "prompts".into(),
        title: format!(
            "Prompt ablation (3D): {}, {}",
            ablation.known.label,
            format_steps(ablation.known.steps)
        ),
        caption: protocol_note(report),
        header: eight_header("Prompt"),
        text_columns: 1,
        rows,
    })
}

/// Parameters, FLOPs, memory, and latency per window and per output sample at each measured batch
/// size (the paper's "per frame": one of the window's 100 dense output samples).
pub fn computation_table(report: &EvalReport) -> Option<Table> {
    if report.computation.is_empty() {
        return None;
    }
    let mut batches: Vec<usize> = report
        .computation
        .iter()
        .flat_map(|r| r.latency.iter().map(|l| l.batch))
        .collect();
    batches.sort_unstable();
    batches.dedup();
    let mut header: Vec<String> = [
        "Model",
        "Device",
        "Params (M)",
        "FLOPs/window (G)",
        "N (samples)",
        "Peak memory (MB)",
    ]
    .map(String::from)
    .to_vec();
    for b in &batches {
        header.push(format!("ms/window (batch {b})"));
        header.push(format!("ms/sample (batch {b})"));
    }
    let rows = report
        .computation
        .iter()
        .map(|r| {
            let mut cells = vec![
                r.model.clone(),
                r.device.clone(),
                format!("{:.2}", r.params as f64 / 1e6),
                format_opt(r.flops_per_window.map(|f| f / 1e9), 2),
                r.samples_per_window.to_string(),
                format_opt(r.peak_memory_mb, 2),
            ];
            for &b in &batches {
                cells.push(format_opt(r.ms_per_window(b), 2));
                cells.push(format_opt(r.ms_per_sample(b), 3));
            }
            Row::Cells(cells)
        })
        .collect();
    Some(Table {
        id: "computation".into(),
        title: "Computation".into(),
        caption: "Latency per window = batch wall time / batch size; per sample = per window / N \
                  (amortised over the window's dense output; the paper's 'per frame'). FLOPs = 2 × multiply-accumulates \
                  for one window."
            .into(),
        header,
        text_columns: 2,
        rows,
    })
}

fn four_values(set: Option<&MetricSet>) -> [String; 4] {
    match set {
        Some(m) => [
            format!("{:.2}", m.ate),
            format!("{:.2}", m.rte),
            format_opt(m.tlr, 2),
            format!("{:.2}", m.mcs),
        ],
        None => std::array::from_fn(|_| MISSING.to_string()),
    }
}

/// Every sequence of a run (3D), as an appendix.
pub fn sequences_table(report: &EvalReport, run: &ModelRun, index: usize) -> Table {
    let rows = run
        .sequences
        .iter()
        .map(|s| {
            let mut cells = vec![s.dataset.clone(), s.sequence.clone(), s.samples.to_string()];
            cells.extend(four_values(s.metrics_3d.orientation.as_ref()));
            cells.extend(four_values(Some(&s.metrics_3d.position)));
            Row::Cells(cells)
        })
        .collect();
    let mut header = vec!["Dataset".to_string(), "Sequence".to_string()];
    header.extend(eight_header("Samples"));
    Table {
        id: format!("sequences-{}", index + 1),
        title: format!("Per-sequence results (3D): {}", run_name(run)),
        caption: format!(
            "One value per sequence. Protocol: {}; alignment: {}; orientation: {}.",
            report.protocol, report.alignment, report.orientation_source
        ),
        header,
        text_columns: 2,
        rows,
    }
}
