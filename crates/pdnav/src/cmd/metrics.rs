//! `pdnav metrics GT EST`: trajectory metrics of an estimate against ground truth (TUM files).
//!
//! Every number is printed next to the protocol, alignment and dimensions that produced it, since
//! the same "ATE" differs by √2 or √3 between protocols and by far more between alignments.

use std::path::{Path, PathBuf};

use anyhow::Context;
use pdnav_core::geometry::align::Alignment;
use pdnav_core::io::csv_export::{write_metrics_csv, MetricsRow};
use pdnav_core::io::tum::read_tum;
use pdnav_core::metrics::{
    associate, evaluate, Dims, MetricSet, MetricsConfig, Protocol, ProtocolName, RpeDelta,
    RteWindow, SequenceMetrics, DEFAULT_MAX_DT,
};
use pdnav_core::trajectory::Trajectory;
use serde_json::{json, Value};

#[derive(clap::Args)]
pub struct Args {
    /// Ground-truth trajectory, TUM format (`t x y z qx qy qz qw`, or `t x y z`).
    pub gt: PathBuf,
    /// Estimated trajectory, TUM format.
    pub est: PathBuf,
    /// Alignment of the estimate to the ground truth, applied in 3D before any projection.
    #[arg(long, default_value = "none", value_parser = super::parsers::named::<Alignment>())]
    pub align: Alignment,
    /// Metric protocol (docs/PROTOCOLS.md): evo's Euclidean RMSE, RoNIN's, the authors' code's, or
    /// the paper's equations.
    #[arg(long, default_value = "euclidean", value_parser = super::parsers::named::<ProtocolName>())]
    pub protocol: ProtocolName,
    /// Evaluated dimensions: 2 = the xy plane (orientations reduced to yaw), 3 = full 3D.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub dims: u8,
    /// RPE pose-pair spacing in frames (default 1 when no other delta is given).
    #[arg(long)]
    pub rpe_delta_frames: Option<usize>,
    /// RPE pose-pair spacing in seconds (the pose nearest in time, within half a sample).
    #[arg(long)]
    pub rpe_delta_seconds: Option<f64>,
    /// RPE over every start index instead of consecutive, non-overlapping pairs.
    #[arg(long)]
    pub rpe_all_pairs: bool,
    /// Largest time difference (s) at which an estimated pose matches a ground-truth pose.
    #[arg(long, default_value_t = DEFAULT_MAX_DT)]
    pub max_dt: f64,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write the metrics as a one-row CSV file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let gt = read_tum(&args.gt)?;
    let est = read_tum(&args.est)?;
    let matched = associate(&gt, &est, args.max_dt).with_context(|| {
        format!(
            "matching the timestamps of {} to {}",
            args.est.display(),
            args.gt.display()
        )
    })?;
    let mut rpe_deltas = Vec::new();
    if let Some(n) = args.rpe_delta_frames {
        rpe_deltas.push(RpeDelta::Frames(n));
    }
    if let Some(s) = args.rpe_delta_seconds {
        rpe_deltas.push(RpeDelta::Seconds(s));
    }
    if rpe_deltas.is_empty() {
        rpe_deltas.push(RpeDelta::Frames(1));
    }
    let config = MetricsConfig {
        protocol: Protocol::by_name(args.protocol),
        alignment: args.align,
        dims: Dims::from_count(args.dims)?,
        rpe_deltas,
        rpe_all_pairs: args.rpe_all_pairs,
    };
    let metrics = evaluate(&matched.gt, &matched.est, &config).with_context(|| {
        format!(
            "evaluating {} against {}",
            args.est.display(),
            args.gt.display()
        )
    })?;
    if let Some(path) = &args.csv {
        let name = args.est.display().to_string();
        write_metrics_csv(
            path,
            &[MetricsRow {
                sequence: &name,
                config: &config,
                metrics: &metrics,
            }],
        )?;
    }
    let report = Report {
        args: &args,
        gt: &gt,
        est: &est,
        max_abs_dt: matched.max_abs_dt,
        config: &config,
        metrics: &metrics,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report.json())?);
    } else {
        print!("{}", report.table());
    }
    Ok(())
}

struct Report<'a> {
    args: &'a Args,
    gt: &'a Trajectory,
    est: &'a Trajectory,
    max_abs_dt: f64,
    config: &'a MetricsConfig,
    metrics: &'a SequenceMetrics,
}

impl Report<'_> {
    fn rte_label(&self) -> String {
        match self.config.protocol.rte_window {
            RteWindow::PerStep => "RTE (per step)".into(),
            RteWindow::Sliding { seconds, .. } => format!("RTE ({seconds} s)"),
        }
    }

    fn json(&self) -> Value {
        let m = self.metrics;
        let sim = &m.alignment;
        let rot = sim.rotation;
        let mut out = json!({
            "gt": self.args.gt.display().to_string(),
            "est": self.args.est.display().to_string(),
            "protocol": self.config.protocol.name.name(),
            "protocol_source": self.config.protocol.source,
            "alignment": self.config.alignment.name(),
            "dims": self.config.dims.count(),
            "gt_poses": self.gt.len(),
            "est_poses": self.est.len(),
            "matched_poses": m.poses,
            "max_dt": self.args.max_dt,
            "max_abs_dt": self.max_abs_dt,
            "alignment_transform": {
                "scale": sim.scale,
                "translation": [sim.translation.x, sim.translation.y, sim.translation.z],
                "rotation_xyzw": [rot.i, rot.j, rot.k, rot.w],
                "rotation_angle_rad": rot.angle(),
            },
            "rte_label": self.rte_label(),
            "rpe_all_pairs": self.config.rpe_all_pairs,
        });
        let fields = |set: &MetricSet, suffix: &str, out: &mut Value| {
            out[format!("ate{suffix}")] = json!(set.ate);
            out[format!("rte{suffix}")] = json!(set.rte);
            out[format!("rpe{suffix}")] = json!(set.rpe.first().map(|r| r.value));
            out[format!("tlr{suffix}")] = json!(set.tlr);
            out[format!("mcs{suffix}")] = json!(set.mcs);
            out[format!("rpe_all{suffix}")] = set
                .rpe
                .iter()
                .map(|r| json!({"delta": r.delta, "label": r.delta.to_string(), "pairs": r.pairs, "value": r.value}))
                .collect();
        };
        fields(&m.position, "", &mut out);
        if let Some(o) = &m.orientation {
            fields(o, "_rad", &mut out);
        }
        out
    }

    fn table(&self) -> String {
        let m = self.metrics;
        let cfg = self.config;
        let sim = &m.alignment;
        let has_q = |t: &Trajectory| {
            if t.has_orientation() {
                "with orientations"
            } else {
                "positions only"
            }
        };
        let tag = format!(
            "[{}, align {}, {}D]",
            cfg.protocol.name,
            cfg.alignment,
            cfg.dims.count()
        );
        let mut s = String::new();
        s += "pdnav metrics\n";
        s += &format!(
            "  ground truth : {} ({} poses, {})\n",
            self.args.gt.display(),
            self.gt.len(),
            has_q(self.gt)
        );
        s += &format!(
            "  estimate     : {} ({} poses, {})\n",
            self.args.est.display(),
            self.est.len(),
            has_q(self.est)
        );
        s += &format!(
            "  matched      : {} poses, max |dt| {:.3} ms (tolerance {:.3} ms)\n",
            m.poses,
            self.max_abs_dt * 1e3,
            self.args.max_dt * 1e3
        );
        s += &format!(
            "  protocol     : {}: {}\n",
            cfg.protocol.name, cfg.protocol.source
        );
        s += &format!(
            "  alignment    : {} (scale {:.6}, rotation {:.4} deg, translation [{:.4}, {:.4}, {:.4}] m)\n",
            cfg.alignment,
            sim.scale,
            sim.rotation.angle().to_degrees(),
            sim.translation.x,
            sim.translation.y,
            sim.translation.z
        );
        s += &format!(
            "  dims         : {}\n\n",
            match cfg.dims {
                Dims::Xy => "2 (xy plane; orientation = yaw)",
                Dims::Xyz => "3",
            }
        );
        let o = m.orientation.as_ref();
        let unit = |v: f64, u: &str| format!("{v:.6} {u}");
        let ratio = |v: Option<f64>| v.map_or("undefined".to_string(), |v| format!("{v:.6}"));
        let orient = |f: &dyn Fn(&MetricSet) -> String| o.map_or("-".to_string(), f);
        let mut rows: Vec<(String, String, String)> = vec![
            (
                "ATE".into(),
                unit(m.position.ate, "m"),
                orient(&|o| unit(o.ate, "rad")),
            ),
            (
                self.rte_label(),
                unit(m.position.rte, "m"),
                orient(&|o| unit(o.rte, "rad")),
            ),
        ];
        for (k, r) in m.position.rpe.iter().enumerate() {
            let pairs = if cfg.rpe_all_pairs {
                "all pairs"
            } else {
                "consecutive"
            };
            rows.push((
                format!("RPE ({}, {pairs})", r.delta),
                unit(r.value, "m"),
                orient(&|o| unit(o.rpe[k].value, "rad")),
            ));
        }
        rows.push((
            "TLR".into(),
            ratio(m.position.tlr),
            orient(&|o| ratio(o.tlr)),
        ));
        rows.push((
            "MCS".into(),
            format!("{:.6}", m.position.mcs),
            orient(&|o| format!("{:.6}", o.mcs)),
        ));
        let w = rows.iter().map(|r| r.0.len()).max().unwrap_or(0).max(6);
        s += &format!(
            "  {:<w$}  {:>16}  {:>16}  definition\n",
            "metric", "position", "orientation"
        );
        for (name, pos, ori) in rows {
            s += &format!("  {name:<w$}  {pos:>16}  {ori:>16}  {tag}\n");
        }
        if o.is_none() {
            s += &format!(
                "\n  orientation metrics need orientations in both files ({})\n",
                missing_orientation(self.gt, self.est, &self.args.gt, &self.args.est)
            );
        }
        s
    }
}

fn missing_orientation(
    gt: &Trajectory,
    est: &Trajectory,
    gt_path: &Path,
    est_path: &Path,
) -> String {
    let missing: Vec<String> = [(gt, gt_path), (est, est_path)]
        .iter()
        .filter(|(t, _)| !t.has_orientation())
        .map(|(_, p)| p.display().to_string())
        .collect();
    format!("none in {}", missing.join(" and "))
}
