//! Repairing flagged samples by interpolation from their good neighbours, and the bookkeeping that
//! reports every repair.
//!
//! Vectors are interpolated linearly and orientations by slerp, in time. Flagged samples before
//! the first (after the last) good sample take its value: there is nothing to interpolate from.

use std::ops::Range;
use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::signal::{resample_linear, resample_slerp};

use crate::recording::{Repair, RepairKind};
use crate::{Error, Result};

/// Maximal runs of flagged (`true`) samples.
pub(crate) fn flagged_runs(flagged: &[bool]) -> Vec<Range<usize>> {
    let mut runs = Vec::new();
    let mut start = None;
    for (i, &f) in flagged.iter().enumerate() {
        match (f, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                runs.push(s..i);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        runs.push(s..flagged.len());
    }
    runs
}

/// The repair record for the flagged samples of `file`, or `None` if nothing was flagged.
pub(crate) fn record(kind: RepairKind, file: &Path, flagged: &[bool]) -> Option<Repair> {
    let runs = flagged_runs(flagged);
    (!runs.is_empty()).then(|| Repair {
        kind,
        file: file.to_path_buf(),
        samples: runs.iter().map(|r| r.len()).sum(),
        longest_run: runs.iter().map(|r| r.len()).max().unwrap_or(0),
    })
}

/// Errors when a run of flagged samples spans more than `max_s` seconds of `t`, naming the
/// file lines it covers (`lines[i]` is the line of sample `i`).
pub(crate) fn check_runs(
    file: &Path,
    what: &str,
    t: &[f64],
    lines: &[usize],
    flagged: &[bool],
    max_s: f64,
) -> Result<()> {
    for run in flagged_runs(flagged) {
        let before = run.start.saturating_sub(1);
        let after = run.end.min(t.len() - 1);
        let span = t[after] - t[before];
        if span > max_s {
            return Err(Error::parse(
                file,
                lines[run.start],
                format!(
                    "{what} in lines {}-{} ({} samples, {span:.3} s); at most {max_s} s can be \
                     repaired by interpolation",
                    lines[run.start],
                    lines[run.end - 1],
                    run.len()
                ),
            ));
        }
    }
    Ok(())
}

/// Replaces the flagged vectors by linear interpolation in time between good neighbours.
pub(crate) fn fill_vec3(
    t: &[f64],
    x: &mut [Vector3<f64>],
    flagged: &[bool],
) -> pdnav_core::Result<()> {
    let Some((good_t, targets)) = split(t, flagged)? else {
        return Ok(());
    };
    let good: Vec<_> = good_indices(flagged).map(|i| x[i]).collect();
    let filled = resample_linear(
        &good_t,
        &good,
        &targets.iter().map(|(_, s)| *s).collect::<Vec<_>>(),
    )?;
    for ((i, _), v) in targets.iter().zip(filled) {
        x[*i] = v;
    }
    Ok(())
}

/// Replaces the flagged orientations by slerp in time between good neighbours.
pub(crate) fn fill_quat(
    t: &[f64],
    q: &mut [UnitQuaternion<f64>],
    flagged: &[bool],
) -> pdnav_core::Result<()> {
    let Some((good_t, targets)) = split(t, flagged)? else {
        return Ok(());
    };
    let good: Vec<_> = good_indices(flagged).map(|i| q[i]).collect();
    let filled = resample_slerp(
        &good_t,
        &good,
        &targets.iter().map(|(_, s)| *s).collect::<Vec<_>>(),
    )?;
    for ((i, _), v) in targets.iter().zip(filled) {
        q[*i] = v;
    }
    Ok(())
}

fn good_indices(flagged: &[bool]) -> impl Iterator<Item = usize> + '_ {
    flagged
        .iter()
        .enumerate()
        .filter(|(_, f)| !**f)
        .map(|(i, _)| i)
}

/// The times of the good samples, and each flagged sample's index with its time clamped into the
/// good samples' span; `None` when nothing is flagged.
#[allow(clippy::type_complexity)]
fn split(t: &[f64], flagged: &[bool]) -> pdnav_core::Result<Option<(Vec<f64>, Vec<(usize, f64)>)>> {
    if t.len() != flagged.len() {
        return Err(pdnav_core::Error::invalid(format!(
            "repair: {} timestamps but {} flags",
            t.len(),
            flagged.len()
        )));
    }
    if !flagged.iter().any(|f| *f) {
        return Ok(None);
    }
    let good_t: Vec<f64> = good_indices(flagged).map(|i| t[i]).collect();
    let (Some(&first), Some(&last)) = (good_t.first(), good_t.last()) else {
        return Err(pdnav_core::Error::invalid(
            "repair: every sample is flagged, nothing to interpolate from",
        ));
    };
    let targets = flagged
        .iter()
        .enumerate()
        .filter(|(_, f)| **f)
        .map(|(i, _)| (i, t[i].clamp(first, last)))
        .collect();
    Ok(Some((good_t, targets)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn runs_are_maximal() {
        let f = [true, false, true, true, false, false, true];
        assert_eq!(flagged_runs(&f), vec![0..1, 2..4, 6..7]);
        assert!(flagged_runs(&[false, false]).is_empty());
        let r = record(RepairKind::HeldSamples, Path::new("x"), &f).unwrap();
        assert_eq!((r.samples, r.longest_run), (4, 2));
        assert!(record(RepairKind::HeldSamples, Path::new("x"), &[false]).is_none());
    }

    #[test]
    fn fills_interior_linearly_and_holds_the_ends() {
        let t: Vec<f64> = (0..6).map(|i| i as f64).collect();
        let mut x: Vec<_> = t.iter().map(|&s| Vector3::new(s, 2.0 * s, -s)).collect();
        let truth = x.clone();
        let flagged = [true, false, true, true, false, true];
        for i in [0, 2, 3, 5] {
            x[i] = Vector3::repeat(f64::NAN);
        }
        fill_vec3(&t, &mut x, &flagged).unwrap();
        assert!((x[2] - truth[2]).norm() < 1e-12);
        assert!((x[3] - truth[3]).norm() < 1e-12);
        assert_eq!(x[0], truth[1]);
        assert_eq!(x[5], truth[4]);
    }

    #[test]
    fn fills_orientations_by_slerp() {
        let t = [0.0, 1.0, 2.0];
        let axis = Vector3::new(0.0, 0.6, 0.8);
        let mut q: Vec<_> = t
            .iter()
            .map(|&s| UnitQuaternion::from_scaled_axis(axis * s))
            .collect();
        let truth = q[1];
        q[1] = UnitQuaternion::identity();
        fill_quat(&t, &mut q, &[false, true, false]).unwrap();
        assert_relative_eq!(q[1].angle_to(&truth), 0.0, epsilon = 1e-12);
    }

    #[test]
    fn long_runs_are_errors_naming_lines() {
        let t: Vec<f64> = (0..10).map(|i| i as f64 * 0.01).collect();
        let lines: Vec<usize> = (0..10).map(|i| i + 5).collect();
        let mut flagged = [false; 10];
        flagged[3..8].fill(true);
        let e = check_runs(
            Path::new("f.csv"),
            "missing values",
            &t,
            &lines,
            &flagged,
            0.05,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("f.csv:8:") && e.contains("lines 8-12"), "{e}");
        assert!(check_runs(Path::new("f.csv"), "x", &t, &lines, &flagged, 0.1).is_ok());
    }

    #[test]
    fn everything_flagged_is_an_error() {
        let mut x = vec![Vector3::zeros(); 2];
        assert!(fill_vec3(&[0.0, 1.0], &mut x, &[true, true]).is_err());
    }
}
