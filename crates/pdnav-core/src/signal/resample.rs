//! Resampling of irregularly timed series onto a fixed-rate grid: linear interpolation for
//! vectors, spherical linear interpolation (shortest path) for orientations.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use crate::{Error, Result};

/// `t0, t0 + 1/rate, ...` up to and including `t1` (within 1e-9 of a sample period, so float
/// round-off does not drop the last sample); never past `t1`, so the grid can always be resampled
/// from a series spanning `[t0, t1]`. Empty when `t1 < t0`, or when any argument is not finite or
/// the rate is not positive.
pub fn uniform_grid(t0: f64, t1: f64, rate_hz: f64) -> Vec<f64> {
    if !(t0.is_finite() && t1.is_finite() && rate_hz.is_finite()) || rate_hz <= 0.0 || t1 < t0 {
        return Vec::new();
    }
    let last = ((t1 - t0) * rate_hz + 1e-9).floor() as usize;
    // t0 + k / rate rather than a running sum, so long grids do not drift.
    (0..=last)
        .map(|k| (t0 + k as f64 / rate_hz).min(t1))
        .collect()
}

/// Checks that input times are finite and strictly increasing, match the sample count, and that
/// every output time lies in the covered range.
fn check_times(what: &str, t: &[f64], samples: usize, t_out: &[f64]) -> Result<()> {
    if t.len() != samples {
        return Err(Error::invalid(format!(
            "{what}: {} timestamps but {samples} samples",
            t.len()
        )));
    }
    if t.is_empty() {
        return Err(Error::invalid(format!("{what}: no input samples")));
    }
    if let Some(i) = t.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(format!(
            "{what}: input timestamp t[{i}] is not finite: {}",
            t[i]
        )));
    }
    if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
        let kind = if t[i + 1] == t[i] {
            "duplicate"
        } else {
            "unsorted"
        };
        return Err(Error::invalid(format!(
            "{what}: {kind} input timestamps: t[{}] = {} after t[{i}] = {}",
            i + 1,
            t[i + 1],
            t[i]
        )));
    }
    let (first, last) = (t[0], t[t.len() - 1]);
    if let Some(i) = t_out.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(format!(
            "{what}: output time t_out[{i}] is not finite: {}",
            t_out[i]
        )));
    }
    if let Some(i) = t_out.iter().position(|&v| v < first || v > last) {
        return Err(Error::invalid(format!(
            "{what}: output time t_out[{i}] = {} is outside the input range [{first}, {last}] \
             (no extrapolation)",
            t_out[i]
        )));
    }
    Ok(())
}

/// The input interval `[t[i], t[i + 1]]` holding `time` and the fraction of the way through it,
/// for a time known to lie within `[t[0], t[last]]`; `(i, 0.0)` when `time` is exactly `t[i]`.
fn bracket(t: &[f64], time: f64) -> (usize, f64) {
    // Index of the last input time not after `time` (at least 0, as `time >= t[0]`).
    let i = t.partition_point(|&v| v <= time) - 1;
    if t[i] == time {
        (i, 0.0)
    } else {
        (i, (time - t[i]) / (t[i + 1] - t[i]))
    }
}

/// Linear interpolation of `x(t)` at `t_out` (like `numpy.interp` per component); `t_out` may be in
/// any order but must lie within `[t[0], t[last]]`.
pub fn resample_linear(t: &[f64], x: &[Vector3<f64>], t_out: &[f64]) -> Result<Vec<Vector3<f64>>> {
    check_times("resample_linear", t, x.len(), t_out)?;
    if let Some(i) = x.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
        return Err(Error::invalid(format!(
            "resample_linear: sample x[{i}] is not finite: {:?}",
            x[i]
        )));
    }
    Ok(t_out
        .iter()
        .map(|&time| {
            let (i, s) = bracket(t, time);
            if s == 0.0 {
                x[i]
            } else {
                x[i] + (x[i + 1] - x[i]) * s
            }
        })
        .collect())
}

/// Spherical linear interpolation of orientations at `t_out`, always along the shorter arc
/// (q and -q are the same rotation, so each pair is sign-aligned first); at a constant angular
/// rate this is exact. `t_out` may be in any order but must lie within `[t[0], t[last]]`.
pub fn resample_slerp(
    t: &[f64],
    q: &[UnitQuaternion<f64>],
    t_out: &[f64],
) -> Result<Vec<UnitQuaternion<f64>>> {
    check_times("resample_slerp", t, q.len(), t_out)?;
    if let Some(i) = q
        .iter()
        .position(|v| !v.coords.iter().all(|c| c.is_finite()))
    {
        return Err(Error::invalid(format!(
            "resample_slerp: orientation q[{i}] is not finite: {:?}",
            q[i].coords
        )));
    }
    Ok(t_out
        .iter()
        .map(|&time| {
            let (i, s) = bracket(t, time);
            if s == 0.0 {
                q[i]
            } else {
                slerp_shortest(&q[i], &q[i + 1], s)
            }
        })
        .collect())
}

/// `a * Exp(s * Log(a^-1 b))` with the relative rotation taken on the shorter arc. The angle comes
/// from `atan2`, which stays accurate for the tiny rotations between consecutive samples.
fn slerp_shortest(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, s: f64) -> UnitQuaternion<f64> {
    let d = a.inverse() * b;
    let (w, v) = if d.scalar() < 0.0 {
        (-d.scalar(), -d.imag())
    } else {
        (d.scalar(), d.imag())
    };
    let sin_half = v.norm();
    if sin_half == 0.0 {
        return *a;
    }
    let half_angle = sin_half.atan2(w) * s;
    let axis = v / sin_half;
    let step = Quaternion::from_parts(half_angle.cos(), axis * half_angle.sin());
    a * UnitQuaternion::new_unchecked(step)
}
