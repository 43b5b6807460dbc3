//! Absolute trajectory error: the pose-by-pose difference of matched, aligned trajectories.

use nalgebra::{UnitQuaternion, Vector3};

use super::protocol::Reduction;
use crate::{Error, Result};

/// p̂_i − p_i.
pub fn position_errors(gt: &[Vector3<f64>], est: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    gt.iter().zip(est).map(|(g, e)| e - g).collect()
}

/// Geodesic angle (rad) of q_i⁻¹·q̂_i: evo's APE `rotation_angle_rad`.
pub fn orientation_errors(gt: &[UnitQuaternion<f64>], est: &[UnitQuaternion<f64>]) -> Vec<f64> {
    gt.iter().zip(est).map(|(g, e)| g.angle_to(e)).collect()
}

/// Position ATE (m); `axes` is the component-wise divisor.
pub fn position_ate(
    gt: &[Vector3<f64>],
    est: &[Vector3<f64>],
    reduction: Reduction,
    axes: usize,
) -> Result<f64> {
    check(gt.len(), est.len())?;
    Ok(reduction.reduce(&position_errors(gt, est), axes))
}

/// Orientation ATE (rad): RMS of the geodesic angles (every protocol).
pub fn orientation_ate(gt: &[UnitQuaternion<f64>], est: &[UnitQuaternion<f64>]) -> Result<f64> {
    check(gt.len(), est.len())?;
    Ok(Reduction::EuclideanRmse.reduce_angles(&orientation_errors(gt, est)))
}

fn check(n: usize, m: usize) -> Result<()> {
    if n != m || n == 0 {
        return Err(Error::invalid(format!(
            "ATE needs matched, non-empty series: {n} ground-truth samples, {m} estimated"
        )));
    }
    Ok(())
}
