//! Relative trajectory error: the drift accumulated over a window, in the world frame.
//!
//! Unlike evo's RPE (see [`super::rpe`]), the displacements are compared in the world frame
//! without the ground-truth orientation, which is what RoNIN, the authors and the paper compute:
//! e_i = (p̂_{i+Δ} − p̂_i) − (p_{i+Δ} − p_i).

use nalgebra::{UnitQuaternion, Vector3};

use super::protocol::{OrientationRte, Protocol, RteWindow, ShortSequence};
use crate::trajectory::median_interval;
use crate::{Error, Result};

/// Frames spanned by `seconds` at the median sample interval of `t` (at least one frame).
pub fn window_frames(t: &[f64], seconds: f64) -> Result<usize> {
    let median = median_interval(t)
        .ok_or_else(|| Error::invalid("a time window needs at least two samples"))?;
    if !(median > 0.0 && seconds.is_finite() && seconds > 0.0) {
        return Err(Error::invalid(format!(
            "cannot convert a {seconds} s window with a median sample interval of {median} s"
        )));
    }
    Ok(((seconds / median).round() as usize).max(1))
}

/// Displacement offset Δ (frames) and scale factor of a sliding window on `n` samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowPlan {
    pub delta: usize,
    pub scale: f64,
}

/// The window of `window` frames when the sequence is long enough (n > window); otherwise the
/// whole sequence (Δ = n − 1), unscaled or, as RoNIN, scaled by window/n.
pub fn sliding_plan(n: usize, window: usize, short: ShortSequence) -> WindowPlan {
    if n > window {
        return WindowPlan {
            delta: window,
            scale: 1.0,
        };
    }
    let delta = n.saturating_sub(1);
    let scale = match short {
        ShortSequence::WholeSequence => 1.0,
        ShortSequence::RoninScaled => window as f64 / n as f64,
    };
    WindowPlan { delta, scale }
}

/// World-frame displacement errors over Δ frames, one per start index.
pub fn displacement_errors(
    gt: &[Vector3<f64>],
    est: &[Vector3<f64>],
    delta: usize,
) -> Vec<Vector3<f64>> {
    (0..gt.len().saturating_sub(delta))
        .map(|i| (est[i + delta] - est[i]) - (gt[i + delta] - gt[i]))
        .collect()
}

/// Geodesic angle (rad) between the relative rotations g_i⁻¹g_j and ê_i⁻¹ê_j.
pub fn relative_rotation_error(
    gt: &[UnitQuaternion<f64>],
    est: &[UnitQuaternion<f64>],
    i: usize,
    j: usize,
) -> f64 {
    let rel_gt = gt[i].inverse() * gt[j];
    let rel_est = est[i].inverse() * est[j];
    rel_gt.angle_to(&rel_est)
}

fn plan(protocol: &Protocol, t: &[f64]) -> Result<WindowPlan> {
    match protocol.rte_window {
        RteWindow::PerStep => Ok(WindowPlan {
            delta: 1,
            scale: 1.0,
        }),
        RteWindow::Sliding { seconds, short } => {
            Ok(sliding_plan(t.len(), window_frames(t, seconds)?, short))
        }
    }
}

fn check(n: usize, m: usize, t: usize) -> Result<()> {
    if n != m || n != t {
        return Err(Error::invalid(format!(
            "RTE needs matched series: {n} ground-truth samples, {m} estimated, {t} timestamps"
        )));
    }
    if n < 2 {
        return Err(Error::invalid(format!(
            "RTE needs at least 2 samples, got {n}"
        )));
    }
    Ok(())
}

/// Position RTE (m) under `protocol`; `axes` is the component-wise divisor.
pub fn position_rte(
    gt: &[Vector3<f64>],
    est: &[Vector3<f64>],
    t: &[f64],
    protocol: &Protocol,
    axes: usize,
) -> Result<f64> {
    check(gt.len(), est.len(), t.len())?;
    let plan = plan(protocol, t)?;
    let errors = displacement_errors(gt, est, plan.delta);
    Ok(protocol.rte.reduce(&errors, axes) * plan.scale)
}

/// Orientation RTE (rad) under `protocol`: geodesic angles between relative rotations, over the
/// position RTE's windows or, for [`OrientationRte::Blocks`], over non-overlapping blocks of the
/// window length (first to last sample of each block; the last block ends at the last sample),
/// averaged.
pub fn orientation_rte(
    gt: &[UnitQuaternion<f64>],
    est: &[UnitQuaternion<f64>],
    t: &[f64],
    protocol: &Protocol,
) -> Result<f64> {
    check(gt.len(), est.len(), t.len())?;
    let n = gt.len();
    match protocol.orientation_rte {
        OrientationRte::LikePosition => {
            let plan = plan(protocol, t)?;
            let angles: Vec<f64> = (0..n - plan.delta)
                .map(|i| relative_rotation_error(gt, est, i, i + plan.delta))
                .collect();
            Ok(protocol.rte.reduce_angles(&angles) * plan.scale)
        }
        OrientationRte::Blocks => {
            let block = match protocol.rte_window {
                RteWindow::PerStep => 2,
                RteWindow::Sliding { seconds, .. } => window_frames(t, seconds)?.max(2),
            };
            let angles: Vec<f64> = (0..n.div_ceil(block))
                .map(|k| {
                    let a = k * block;
                    relative_rotation_error(gt, est, a, (a + block - 1).min(n - 1))
                })
                .collect();
            Ok(angles.iter().sum::<f64>() / angles.len() as f64)
        }
    }
}
