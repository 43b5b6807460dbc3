//! Integration: dense motion to a trajectory. Positions by the trapezoid rule from the first
//! ground-truth position (the origin without ground truth); orientations by integrating the
//! world-frame angular velocity (`q ← Exp(ω dt) ⊗ q`) from the first ground-truth orientation
//! (else the device orientation at sample 0).

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::{
    integrate_angular_velocity, integrate_velocity, AngularVelocityFrame, Integrator,
};
use pdnav_core::trajectory::Trajectory;
use pdnav_data::{Recording, RECORDING_RATE_HZ};

use crate::estimator::DenseMotion;
use crate::Result;

/// The trajectory of `motion`, started from the recording's first ground-truth pose (or the
/// origin and the device orientation at sample 0).
pub fn integrate(motion: &DenseMotion, recording: &Recording) -> Result<Trajectory> {
    let (p0, q0) = match &recording.ground_truth {
        Some(gt) => (gt.position[0], gt.orientation[0]),
        None => (
            Vector3::zeros(),
            recording
                .orientation
                .first()
                .copied()
                .unwrap_or_else(UnitQuaternion::identity),
        ),
    };
    integrate_from(motion, p0, q0)
}

/// Positions by the trapezoid rule from `p0`, orientations (where predicted) by the world-frame
/// rule from `q0`.
pub fn integrate_from(
    motion: &DenseMotion,
    p0: Vector3<f64>,
    q0: UnitQuaternion<f64>,
) -> Result<Trajectory> {
    let dt = 1.0 / RECORDING_RATE_HZ;
    let p = integrate_velocity(&motion.velocity, dt, p0, Integrator::Trapezoid);
    let q = motion
        .angular_velocity
        .as_ref()
        .map(|w| integrate_angular_velocity(w, dt, q0, AngularVelocityFrame::World));
    Ok(Trajectory::new(motion.t.clone(), p, q)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integration_starts_at_the_given_pose_and_follows_closed_forms() {
        let n = 201;
        let motion = DenseMotion {
            t: (0..n).map(|i| i as f64 * 0.01).collect(),
            velocity: vec![Vector3::new(1.0, -2.0, 0.5); n],
            angular_velocity: Some(vec![Vector3::new(0.0, 0.0, 0.5); n]),
        };
        let p0 = Vector3::new(3.0, 4.0, 5.0);
        let q0 = UnitQuaternion::from_euler_angles(0.1, 0.0, 0.0);
        let traj = integrate_from(&motion, p0, q0).unwrap();
        // 2 s at constant velocity, then a yaw of 0.5 rad/s · 2 s = 1 rad applied in the world.
        let end = p0 + Vector3::new(2.0, -4.0, 1.0);
        assert!((traj.p[n - 1] - end).norm() < 1e-12);
        let q_end = UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0) * q0;
        assert!(traj.q.as_ref().unwrap()[n - 1].angle_to(&q_end) < 1e-9);
        assert_eq!(traj.p[0], p0);

        let no_rotation = DenseMotion {
            angular_velocity: None,
            ..motion
        };
        assert!(integrate_from(&no_rotation, p0, q0).unwrap().q.is_none());
    }
}
