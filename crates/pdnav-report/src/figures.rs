//! The report's figures: trajectory overlays, metrics against inference steps, embeddings.

use crate::aggregate::SummarySet;
use crate::embedding::Embedding;
use crate::schema::StepsSweep;
use crate::sequence::SequenceResult;
use crate::svg::{colour, Plot, Series, Style};

const GT_COLOUR: &str = "#222222";
const ESTIMATE_COLOUR: &str = "#d62728";
const START_COLOUR: &str = "#2ca02c";

/// Ground truth against estimate in the horizontal plane, equal aspect, start marked; `None` when
/// the sequence has no overlay.
pub fn trajectory_overlay(sequence: &SequenceResult) -> Option<String> {
    let overlay = sequence.overlay.as_ref()?;
    let mut plot = Plot::new(sequence.name(), "x (m)", "y (m)")
        .with_size(300.0, 300.0)
        .with_equal_aspect()
        .with_series(Series::new(
            "ground truth",
            overlay.gt_xy.clone(),
            Style::Line,
            GT_COLOUR,
        ))
        .with_series(Series::new(
            "estimate",
            overlay.est_xy.clone(),
            Style::Line,
            ESTIMATE_COLOUR,
        ));
    if let Some(start) = overlay.gt_xy.first() {
        plot = plot.with_series(Series::new(
            "start",
            vec![*start],
            Style::Points(4.5),
            START_COLOUR,
        ));
    }
    Some(plot.render())
}

/// Which quantity a steps plot shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Position,
    Orientation,
}

impl Quantity {
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Position => "position",
            Quantity::Orientation => "orientation",
        }
    }

    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Position => "m",
            Quantity::Orientation => "rad",
        }
    }
}

/// One of the four table metrics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    Ate,
    Rte,
    Tlr,
    Mcs,
}

impl Metric {
    pub const ALL: [Metric; 4] = [Metric::Ate, Metric::Rte, Metric::Tlr, Metric::Mcs];

    pub fn name(self) -> &'static str {
        match self {
            Metric::Ate => "ATE",
            Metric::Rte => "RTE",
            Metric::Tlr => "TLR",
            Metric::Mcs => "MCS",
        }
    }

    /// ATE and RTE carry the quantity's unit; TLR and MCS are ratios.
    pub fn has_unit(self) -> bool {
        matches!(self, Metric::Ate | Metric::Rte)
    }

    /// The metric's mean in a summary (`None` where TLR is undefined).
    pub fn mean(self, set: &SummarySet) -> Option<f64> {
        match self {
            Metric::Ate => Some(set.ate.mean),
            Metric::Rte => Some(set.rte.mean),
            Metric::Tlr => set.tlr.map(|s| s.mean),
            Metric::Mcs => Some(set.mcs.mean),
        }
    }
}

/// Mean `metric` of `quantity` (3D) against T, one line per data set; `None` if no data set has
/// the quantity.
pub fn metric_vs_steps(sweep: &StepsSweep, quantity: Quantity, metric: Metric) -> Option<String> {
    let y_label = if metric.has_unit() {
        format!("{} ({})", metric.name(), quantity.unit())
    } else {
        metric.name().to_string()
    };
    let mut plot = Plot::new(
        format!("{} {}", quantity.name(), metric.name()),
        "inference steps T",
        y_label,
    );
    for (i, dataset) in sweep.datasets().into_iter().enumerate() {
        let points: Vec<[f64; 2]> = sweep
            .runs
            .iter()
            .filter_map(|run| {
                let summary = &run.dataset(dataset)?.summary_3d;
                let set = match quantity {
                    Quantity::Position => Some(&summary.position),
                    Quantity::Orientation => summary.orientation.as_ref(),
                }?;
                Some([run.steps? as f64, metric.mean(set)?])
            })
            .collect();
        if !points.is_empty() {
            plot = plot.with_series(Series::new(
                dataset,
                points,
                Style::LinePoints(3.0),
                colour(i),
            ));
        }
    }
    (!plot.series.is_empty()).then(|| plot.render())
}

/// The embedding as a scatter plot, one colour per label, with a legend.
pub fn embedding_scatter(embedding: &Embedding) -> String {
    let mut plot =
        Plot::new(embedding.title.clone(), "dimension 1", "dimension 2").with_size(420.0, 360.0);
    for (i, class) in embedding.classes().into_iter().enumerate() {
        let points = embedding
            .points
            .iter()
            .zip(&embedding.labels)
            .filter(|(_, l)| *l == class)
            .map(|(p, _)| *p)
            .collect();
        plot = plot.with_series(Series::new(class, points, Style::Points(2.5), colour(i)));
    }
    plot.render()
}
