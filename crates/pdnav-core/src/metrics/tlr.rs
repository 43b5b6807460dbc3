//! Total length ratio: estimated path length over ground-truth path length (1 is best; above 1
//! means jitter, below 1 oversmoothing, as the paper reads it).

use nalgebra::{UnitQuaternion, Vector3};

/// Ground-truth lengths (m, or rad for orientation) at or below which the ratio is undefined.
pub const MIN_GT_LENGTH: f64 = 1e-9;

/// Σ‖p̂_i − p̂_{i−1}‖ / Σ‖p_i − p_{i−1}‖; `None` when the ground truth does not move.
pub fn position_tlr(gt: &[Vector3<f64>], est: &[Vector3<f64>]) -> Option<f64> {
    let len = |p: &[Vector3<f64>]| p.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>();
    ratio(len(est), len(gt))
}

/// Σ angle(q̂_{i−1}⁻¹q̂_i) / Σ angle(q_{i−1}⁻¹q_i) (rad over rad); `None` when the ground truth
/// does not turn.
pub fn orientation_tlr(gt: &[UnitQuaternion<f64>], est: &[UnitQuaternion<f64>]) -> Option<f64> {
    let len = |q: &[UnitQuaternion<f64>]| q.windows(2).map(|w| w[0].angle_to(&w[1])).sum::<f64>();
    ratio(len(est), len(gt))
}

fn ratio(est: f64, gt: f64) -> Option<f64> {
    (gt > MIN_GT_LENGTH).then(|| est / gt)
}
