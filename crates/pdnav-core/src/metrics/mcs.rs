//! Mean cosine similarity: how well the direction of motion agrees, step by step.
//!
//! The per-step displacement is the velocity times the sample interval, so the cosine of
//! displacements equals the authors' cosine of velocities; the summary (per sequence or pooled
//! over timesteps) is the protocol's choice.

use nalgebra::{UnitQuaternion, Vector3};

/// a·b / (‖a‖‖b‖), or 0 when either vector is zero (the authors' convention for a resting ground
/// truth; the paper's formula is undefined there).
pub fn cosine(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let den = a.norm() * b.norm();
    if den > 0.0 {
        a.dot(b) / den
    } else {
        0.0
    }
}

/// Cosine between estimated and ground-truth per-step displacements, one per step (n − 1 values).
pub fn displacement_cosines(gt: &[Vector3<f64>], est: &[Vector3<f64>]) -> Vec<f64> {
    gt.windows(2)
        .zip(est.windows(2))
        .map(|(g, e)| cosine(&(e[1] - e[0]), &(g[1] - g[0])))
        .collect()
}

/// Cosine between estimated and ground-truth per-step rotation vectors Log(q_i·q_{i−1}⁻¹)
/// (world frame, i.e. the direction of the world angular velocity), one per step.
pub fn rotation_step_cosines(gt: &[UnitQuaternion<f64>], est: &[UnitQuaternion<f64>]) -> Vec<f64> {
    let step = |w: &[UnitQuaternion<f64>]| (w[1] * w[0].inverse()).scaled_axis();
    gt.windows(2)
        .zip(est.windows(2))
        .map(|(g, e)| cosine(&step(e), &step(g)))
        .collect()
}

/// Mean of the cosines (NaN for none; callers ensure at least one step).
pub fn mean_cosine(cosines: &[f64]) -> f64 {
    cosines.iter().sum::<f64>() / cosines.len() as f64
}
