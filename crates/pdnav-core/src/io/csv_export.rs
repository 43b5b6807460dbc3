//! CSV export of trajectories and of per-sequence metrics, for spreadsheets and plotting.
//!
//! Every metrics row carries its protocol, alignment and dimensions, so a number never leaves
//! the program without the definition that produced it. Both files are written whole or not at
//! all ([`crate::io::atomic`]): a crash or a full disk leaves any previous file as it was.

use std::path::Path;

use crate::geometry::{quat_components, QuatOrder};
use crate::metrics::{MetricSet, MetricsConfig, SequenceMetrics};
use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// Writes `t,x,y,z[,qx,qy,qz,qw]` with a header row (quaternion scalar last, as TUM).
pub fn write_trajectory_csv(path: impl AsRef<Path>, traj: &Trajectory) -> Result<()> {
    let path = path.as_ref();
    traj.validate()?;
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["t", "x", "y", "z"];
    if traj.q.is_some() {
        header.extend(["qx", "qy", "qz", "qw"]);
    }
    w.write_record(&header).map_err(|e| csv_err(path, e))?;
    for i in 0..traj.len() {
        let p = &traj.p[i];
        let mut rec = vec![traj.t[i], p.x, p.y, p.z];
        if let Some(q) = &traj.q {
            rec.extend(quat_components(&q[i], QuatOrder::Xyzw));
        }
        w.write_record(rec.iter().map(f64::to_string))
            .map_err(|e| csv_err(path, e))?;
    }
    write_out(path, w)
}

/// One sequence's metrics and the configuration that produced them.
#[derive(Debug, Clone, Copy)]
pub struct MetricsRow<'a> {
    pub sequence: &'a str,
    pub config: &'a MetricsConfig,
    pub metrics: &'a SequenceMetrics,
}

/// Writes one row per sequence: name, protocol, alignment, dims, poses, alignment scale, then
/// position metrics (m) and orientation metrics (rad; empty cells when there are none). All rows
/// must use the same RPE deltas, which name the RPE columns.
pub fn write_metrics_csv(path: impl AsRef<Path>, rows: &[MetricsRow]) -> Result<()> {
    let path = path.as_ref();
    let deltas = rows
        .first()
        .map(|r| r.config.rpe_deltas.clone())
        .unwrap_or_default();
    if let Some(r) = rows.iter().find(|r| r.config.rpe_deltas != deltas) {
        return Err(Error::invalid(format!(
            "{}: sequence '{}' uses other RPE deltas than the first row",
            path.display(),
            r.sequence
        )));
    }
    let mut header: Vec<String> = [
        "sequence",
        "protocol",
        "alignment",
        "dims",
        "poses",
        "scale",
    ]
    .map(String::from)
    .to_vec();
    for (unit, suffix) in [("m", ""), ("rad", "_rad")] {
        header.push(format!("ate_{unit}"));
        header.push(format!("rte_{unit}"));
        for d in &deltas {
            header.push(format!("rpe_{unit}[{d}]"));
        }
        header.push(format!("tlr{suffix}"));
        header.push(format!("mcs{suffix}"));
    }
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(&header).map_err(|e| csv_err(path, e))?;
    for r in rows {
        let m = r.metrics;
        let mut rec = vec![
            r.sequence.to_string(),
            r.config.protocol.name.to_string(),
            r.config.alignment.to_string(),
            r.config.dims.count().to_string(),
            m.poses.to_string(),
            m.alignment.scale.to_string(),
        ];
        rec.extend(set_cells(Some(&m.position), deltas.len()));
        rec.extend(set_cells(m.orientation.as_ref(), deltas.len()));
        w.write_record(&rec).map_err(|e| csv_err(path, e))?;
    }
    write_out(path, w)
}

fn set_cells(set: Option<&MetricSet>, n_rpe: usize) -> Vec<String> {
    let Some(s) = set else {
        return vec![String::new(); 4 + n_rpe];
    };
    let opt = |v: Option<f64>| v.map(|v| v.to_string()).unwrap_or_default();
    let mut cells = vec![s.ate.to_string(), s.rte.to_string()];
    cells.extend(s.rpe.iter().map(|r| r.value.to_string()));
    cells.push(opt(s.tlr));
    cells.push(s.mcs.to_string());
    cells
}

/// Writes what `w` holds (in memory) to `path` through a temporary file beside it.
fn write_out(path: &Path, w: csv::Writer<Vec<u8>>) -> Result<()> {
    let bytes = w.into_inner().map_err(|e| Error::File {
        path: path.to_path_buf(),
        msg: e.to_string(),
    })?;
    crate::io::atomic::write_file(path, &bytes)
}

fn csv_err(path: &Path, e: csv::Error) -> Error {
    Error::File {
        path: path.to_path_buf(),
        msg: e.to_string(),
    }
}
