//! How the filter starts (TLIO's `imu_tracker_runner.py`): from a known state, from a reference
//! trajectory as with `--initialize_with_vio`, or from gravity alone.

use nalgebra::{UnitQuaternion, Vector3};

use crate::config::EkfConfig;
use crate::imu::ImuSample;
use crate::state::{FilterState, Imu, NavState};
use crate::{Error, Result};

/// Poses and velocities of a reference (ground truth, VIO), interpolated linearly (orientations
/// by slerp) wherever the filter needs them.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceTrajectory {
    t: Vec<f64>,
    orientation: Vec<UnitQuaternion<f64>>,
    position: Vec<Vector3<f64>>,
    velocity: Vec<Vector3<f64>>,
}

impl ReferenceTrajectory {
    /// A checked reference: equal lengths, at least one sample, finite values, strictly increasing
    /// times. `orientation` is world ← body, with the IMU's body frame.
    pub fn new(
        t: Vec<f64>,
        orientation: Vec<UnitQuaternion<f64>>,
        position: Vec<Vector3<f64>>,
        velocity: Vec<Vector3<f64>>,
    ) -> Result<ReferenceTrajectory> {
        let n = t.len();
        if n == 0 || [orientation.len(), position.len(), velocity.len()] != [n; 3] {
            return Err(Error::init(format!(
                "reference has {n} times, {} orientations, {} positions and {} velocities",
                orientation.len(),
                position.len(),
                velocity.len()
            )));
        }
        let finite = |v: &[f64]| v.iter().all(|c| c.is_finite());
        for k in 0..n {
            let values = [
                orientation[k].coords.as_slice(),
                position[k].as_slice(),
                velocity[k].as_slice(),
            ];
            if !t[k].is_finite() || !values.iter().all(|v| finite(v)) {
                return Err(Error::init(format!(
                    "reference sample {k} (t = {} s) is not finite",
                    t[k]
                )));
            }
            if k > 0 && t[k] <= t[k - 1] {
                return Err(Error::init(format!(
                    "reference time {} s at sample {k} does not follow {} s",
                    t[k],
                    t[k - 1]
                )));
            }
        }
        Ok(ReferenceTrajectory {
            t,
            orientation,
            position,
            velocity,
        })
    }

    /// Orientation, velocity and position at `t`, which must lie within the reference (to
    /// rounding).
    fn at(&self, t: f64) -> Result<(UnitQuaternion<f64>, Vector3<f64>, Vector3<f64>)> {
        let (first, last) = (self.t[0], self.t[self.t.len() - 1]);
        let slack = crate::config::TIME_TOLERANCE_S;
        if !(first - slack..=last + slack).contains(&t) {
            return Err(Error::init(format!(
                "reference covers [{first}, {last}] s, not t = {t} s"
            )));
        }
        let hi = self.t.partition_point(|&s| s < t).min(self.t.len() - 1);
        if hi == 0 {
            return Ok((self.orientation[0], self.velocity[0], self.position[0]));
        }
        let lo = hi - 1;
        let w = ((t - self.t[lo]) / (self.t[hi] - self.t[lo])).clamp(0.0, 1.0);
        Ok((
            self.orientation[lo].slerp(&self.orientation[hi], w),
            self.velocity[lo].lerp(&self.velocity[hi], w),
            self.position[lo].lerp(&self.position[hi], w),
        ))
    }
}

/// The filter's starting point and what it does at its first update.
#[derive(Debug, Clone, PartialEq)]
pub enum Initialization {
    /// This state at the first IMU sample; nothing is reset later.
    State(NavState),
    /// TLIO's `--initialize_with_vio`: the reference's state at the first IMU sample with these
    /// biases; at the first update every clone and the evolving state are reset from the
    /// reference (biases kept) and so is the covariance, which restarts the convergence clock.
    Reference {
        reference: ReferenceTrajectory,
        gyro_bias: Vector3<f64>,
        accel_bias: Vector3<f64>,
    },
    /// TLIO without a reference: the rotation taking the first accelerometer sample (less the
    /// bias) onto +z (yaw arbitrary), at rest at the origin; at the first update every position
    /// and the velocity are reset to zero and the covariance is reset.
    Gravity {
        gyro_bias: Vector3<f64>,
        accel_bias: Vector3<f64>,
    },
}

impl Initialization {
    /// The state at the first sample.
    pub(crate) fn initial_state(&self, first: &ImuSample) -> Result<NavState> {
        let state = match self {
            Initialization::State(s) => *s,
            Initialization::Reference {
                reference,
                gyro_bias,
                accel_bias,
            } => {
                let (orientation, velocity, position) = reference.at(first.t)?;
                NavState {
                    orientation,
                    velocity,
                    position,
                    gyro_bias: *gyro_bias,
                    accel_bias: *accel_bias,
                }
            }
            Initialization::Gravity {
                gyro_bias,
                accel_bias,
            } => NavState {
                gyro_bias: *gyro_bias,
                accel_bias: *accel_bias,
                ..NavState::at_rest(level_from_gravity(&(first.acc - accel_bias))?)
            },
        };
        if !state.is_finite() {
            return Err(Error::init(format!(
                "initial state {state:?} is not finite"
            )));
        }
        Ok(state)
    }

    /// What TLIO's first-update callback does, just before the first measurement.
    pub(crate) fn reset_at_first_update(
        &self,
        state: &mut FilterState,
        config: &EkfConfig,
    ) -> Result<()> {
        match self {
            Initialization::State(_) => return Ok(()),
            Initialization::Reference { reference, .. } => {
                for clone in &mut state.clones {
                    let (q, _, p) = reference.at(clone.t)?;
                    clone.r = q.to_rotation_matrix();
                    clone.p = p;
                }
                let (q, v, p) = reference.at(state.t)?;
                state.imu = Imu {
                    r: q.to_rotation_matrix(),
                    v,
                    p,
                    ..state.imu
                };
            }
            Initialization::Gravity { .. } => {
                state.clones.iter_mut().for_each(|c| c.p = Vector3::zeros());
                state.imu.v = Vector3::zeros();
                state.imu.p = Vector3::zeros();
            }
        }
        state.reset_covariance(config);
        state.t_reset = state.t;
        Ok(())
    }
}

/// The world ← body rotation taking the specific force `acc` onto +z.
fn level_from_gravity(acc: &Vector3<f64>) -> Result<UnitQuaternion<f64>> {
    if acc.norm() <= 1e-3 {
        return Err(Error::init(format!(
            "accelerometer sample {acc:?} is too small to give the gravity direction"
        )));
    }
    Ok(UnitQuaternion::rotation_between(acc, &Vector3::z())
        // Only an accelerometer pointing straight down has no unique shortest rotation.
        .unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn gravity_initialisation_levels_the_accelerometer() {
        for acc in [
            Vector3::new(1.0, -2.0, 9.5),
            Vector3::new(9.81, 0.0, 0.0),
            Vector3::new(0.0, 0.0, -9.81),
        ] {
            let q = level_from_gravity(&acc).unwrap();
            assert_relative_eq!(q * acc.normalize(), Vector3::z(), epsilon = 1e-12);
        }
        assert!(level_from_gravity(&Vector3::zeros()).is_err());
    }

    #[test]
    fn reference_interpolates_and_refuses_to_extrapolate() {
        let q1 = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.0);
        let r = ReferenceTrajectory::new(
            vec![0.0, 2.0],
            vec![UnitQuaternion::identity(), q1],
            vec![Vector3::zeros(), Vector3::new(2.0, 0.0, 0.0)],
            vec![Vector3::x(), Vector3::x()],
        )
        .unwrap();
        let (q, v, p) = r.at(0.5).unwrap();
        assert_relative_eq!(q.angle(), 0.25, epsilon = 1e-14);
        assert_relative_eq!(p, Vector3::new(0.5, 0.0, 0.0), epsilon = 1e-15);
        assert_relative_eq!(v, Vector3::x());
        assert!(r
            .at(2.1)
            .unwrap_err()
            .to_string()
            .contains("reference covers"));
        let unsorted = ReferenceTrajectory::new(
            vec![0.0, 0.0],
            vec![UnitQuaternion::identity(); 2],
            vec![Vector3::zeros(); 2],
            vec![Vector3::zeros(); 2],
        );
        assert!(unsorted
            .unwrap_err()
            .to_string()
            .contains("does not follow"));
    }
}
