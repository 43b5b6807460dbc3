//! Aligning an estimated trajectory to ground truth before it is scored.
//!
//! Published numbers differ as much by alignment as by method (RoNIN and the authors' code align
//! nothing, evo aligns only on request, rpg_trajectory_evaluation defaults to Sim(3)), so the
//! alignment is always an explicit [`Alignment`] and is reported next to every metric.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// How the estimate is moved onto the ground truth.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::Display,
    strum::EnumString,
    strum::VariantArray,
)]
#[serde(rename_all = "kebab-case")]
#[strum(
    serialize_all = "kebab-case",
    parse_err_ty = Error,
    parse_err_fn = unknown_alignment
)]
pub enum Alignment {
    /// Leave the estimate as it is.
    None,
    /// Translate the estimate so that its first position equals the ground truth's.
    Origin,
    /// Apply T_gt,0 · T_est,0⁻¹ (the full first pose, evo's `--align_origin`); needs orientations.
    OriginPose,
    /// Least-squares rotation + translation of all positions (Umeyama, evo's `-a`).
    Se3,
    /// Least-squares rotation + translation + scale (Umeyama, evo's `-as`).
    Sim3,
    /// Least-squares translation + rotation about the gravity axis z only (4-DoF, the
    /// visual-inertial convention of rpg_trajectory_evaluation's `posyaw`).
    // Not the kebab case of the variant, so serde and strum both spell it out.
    #[serde(rename = "posyaw")]
    #[strum(serialize = "posyaw")]
    PosYaw,
}

impl Alignment {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        self.into()
    }
}

fn unknown_alignment(s: &str) -> Error {
    Error::invalid(format!(
        "unknown alignment '{s}' (expected one of {})",
        crate::names::comma_separated::<Alignment>()
    ))
}

/// A similarity transform p -> s·R·p + t (orientations: q -> R·q).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    pub rotation: UnitQuaternion<f64>,
    pub translation: Vector3<f64>,
    pub scale: f64,
}

impl Similarity {
    pub fn identity() -> Self {
        Similarity {
            rotation: UnitQuaternion::identity(),
            translation: Vector3::zeros(),
            scale: 1.0,
        }
    }

    /// s·R·p + t.
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.scale * (self.rotation * p) + self.translation
    }

    /// The trajectory moved by this transform: positions s·R·p + t, orientations R·q.
    pub fn apply(&self, traj: &Trajectory) -> Trajectory {
        Trajectory {
            t: traj.t.clone(),
            p: traj.p.iter().map(|p| self.transform_point(p)).collect(),
            q: traj
                .q
                .as_ref()
                .map(|q| q.iter().map(|q| self.rotation * q).collect()),
        }
    }
}

/// Least-squares similarity (Umeyama 1991) taking `est` onto `gt`: minimises
/// Σ‖gt_i − (s·R·est_i + t)‖², with s = 1 unless `with_scale`.
///
/// R is forced to be a proper rotation (det = +1): when det(U)·det(V) < 0 the smallest singular
/// direction is flipped, as Umeyama's eq. 43 prescribes, instead of returning a reflection.
/// Errors on unequal lengths, fewer than three points, or a covariance of rank < 2 (collinear
/// points), where the rotation is not determined.
pub fn umeyama(est: &[Vector3<f64>], gt: &[Vector3<f64>], with_scale: bool) -> Result<Similarity> {
    check_pairs(est, gt, 3, "Umeyama alignment")?;
    let n = est.len() as f64;
    let mean_est = mean(est);
    let mean_gt = mean(gt);
    let var_est = est
        .iter()
        .map(|x| (x - mean_est).norm_squared())
        .sum::<f64>()
        / n;
    let cov = est.iter().zip(gt).fold(Matrix3::zeros(), |acc, (x, y)| {
        acc + (y - mean_gt) * (x - mean_est).transpose()
    }) / n;
    let svd = cov.svd(true, true);
    let (u, v_t) = match (svd.u, svd.v_t) {
        (Some(u), Some(v_t)) => (u, v_t),
        _ => return Err(Error::invalid("Umeyama alignment: SVD did not converge")),
    };
    let d = svd.singular_values;
    let tiny = f64::EPSILON * d.max().max(1.0);
    if d.iter().filter(|&&s| s > tiny).count() < 2 {
        return Err(Error::invalid(
            "Umeyama alignment: degenerate covariance (points are collinear or coincide)",
        ));
    }
    let mut s = Vector3::new(1.0, 1.0, 1.0);
    if u.determinant() * v_t.determinant() < 0.0 {
        s[d.imin()] = -1.0;
    }
    let r = u * Matrix3::from_diagonal(&s) * v_t;
    let rotation = UnitQuaternion::from_matrix(&r);
    let scale = if with_scale { d.dot(&s) / var_est } else { 1.0 };
    Ok(Similarity {
        rotation,
        translation: mean_gt - scale * (rotation * mean_est),
        scale,
    })
}

/// Least-squares translation + rotation about z taking `est` onto `gt` (4-DoF, closed form).
///
/// With both sets centred, the yaw maximising Σ gt_i·Rz(θ)·est_i is
/// θ = atan2(Σ (x_e·y_g − y_e·x_g), Σ (x_e·x_g + y_e·y_g)); the translation then matches the
/// centroids. Errors when the xy spread is zero, where the yaw is not determined.
pub fn align_position_yaw(est: &[Vector3<f64>], gt: &[Vector3<f64>]) -> Result<Similarity> {
    check_pairs(est, gt, 2, "position+yaw alignment")?;
    let mean_est = mean(est);
    let mean_gt = mean(gt);
    let (mut sin_sum, mut cos_sum) = (0.0, 0.0);
    for (e, g) in est.iter().zip(gt) {
        let (a, b) = (e - mean_est, g - mean_gt);
        sin_sum += a.x * b.y - a.y * b.x;
        cos_sum += a.x * b.x + a.y * b.y;
    }
    if sin_sum == 0.0 && cos_sum == 0.0 {
        return Err(Error::invalid(
            "position+yaw alignment: no horizontal spread, the yaw is not determined",
        ));
    }
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), sin_sum.atan2(cos_sum));
    Ok(Similarity {
        rotation,
        translation: mean_gt - rotation * mean_est,
        scale: 1.0,
    })
}

/// Aligns `est` to `gt` (already matched pose by pose) and returns the moved estimate together
/// with the transform that was applied.
pub fn align_trajectory(
    gt: &Trajectory,
    est: &Trajectory,
    method: Alignment,
) -> Result<(Trajectory, Similarity)> {
    if gt.len() != est.len() {
        return Err(Error::invalid(format!(
            "alignment needs matched trajectories: ground truth has {} poses, estimate {}",
            gt.len(),
            est.len()
        )));
    }
    if gt.is_empty() {
        return Err(Error::invalid("cannot align empty trajectories"));
    }
    let sim = match method {
        Alignment::None => Similarity::identity(),
        Alignment::Origin => Similarity {
            translation: gt.p[0] - est.p[0],
            ..Similarity::identity()
        },
        Alignment::OriginPose => {
            let (Some(q_gt), Some(q_est)) = (&gt.q, &est.q) else {
                return Err(Error::invalid(
                    "alignment origin-pose needs orientations in both trajectories \
                     (use 'origin' for positions only)",
                ));
            };
            let rotation = q_gt[0] * q_est[0].inverse();
            Similarity {
                rotation,
                translation: gt.p[0] - rotation * est.p[0],
                scale: 1.0,
            }
        }
        Alignment::Se3 => umeyama(&est.p, &gt.p, false)?,
        Alignment::Sim3 => umeyama(&est.p, &gt.p, true)?,
        Alignment::PosYaw => align_position_yaw(&est.p, &gt.p)?,
    };
    Ok((sim.apply(est), sim))
}

fn mean(x: &[Vector3<f64>]) -> Vector3<f64> {
    x.iter().sum::<Vector3<f64>>() / x.len() as f64
}

fn check_pairs(est: &[Vector3<f64>], gt: &[Vector3<f64>], min: usize, what: &str) -> Result<()> {
    if est.len() != gt.len() {
        return Err(Error::invalid(format!(
            "{what}: {} estimated points but {} ground-truth points",
            est.len(),
            gt.len()
        )));
    }
    if est.len() < min {
        return Err(Error::invalid(format!(
            "{what} needs at least {min} points, got {}",
            est.len()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use strum::VariantArray;

    #[test]
    fn names_round_trip() {
        let names: Vec<_> = Alignment::VARIANTS.iter().map(|a| a.name()).collect();
        assert_eq!(
            names,
            ["none", "origin", "origin-pose", "se3", "sim3", "posyaw"]
        );
        for &a in Alignment::VARIANTS {
            assert_eq!(a.to_string(), a.name());
            assert_eq!(a.name().parse::<Alignment>().unwrap(), a);
            let json = serde_json::to_string(&a).unwrap();
            assert_eq!(json, format!("\"{}\"", a.name()));
        }
        assert!("Se3".parse::<Alignment>().is_err());
        assert!("pos-yaw".parse::<Alignment>().is_err());
        assert_eq!(
            "x".parse::<Alignment>().unwrap_err().to_string(),
            "unknown alignment 'x' (expected one of none, origin, origin-pose, se3, sim3, posyaw)"
        );
    }
}
