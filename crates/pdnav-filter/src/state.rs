//! The filter's state: the evolving IMU state, the stochastic clones, and their joint error-state
//! covariance in TLIO's order `[clone₀(δθ, δp), …, clone_{N−1}(δθ, δp), δθ, δv, δp, δb_g, δb_a]`.
//!
//! Rotation errors are left (global): `R ← Exp(δθ) R`, so δθ_z is a yaw error about the world's
//! gravity axis and its initial σ can differ from roll and pitch. Everything else is additive.

use nalgebra::{DMatrix, DVector, Rotation3, SMatrix, UnitQuaternion, Vector3};

use crate::config::EkfConfig;
use crate::so3;

/// Length of the evolving error state.
pub(crate) const EVOLVING_DIM: usize = 15;
/// Length of one clone's error state.
pub(crate) const CLONE_DIM: usize = 6;
/// Offsets inside the evolving error state.
pub(crate) const THETA: usize = 0;
pub(crate) const VEL: usize = 3;
pub(crate) const POS: usize = 6;
pub(crate) const BG: usize = 9;
pub(crate) const BA: usize = 12;
/// Offsets inside a clone's error state.
pub(crate) const CLONE_THETA: usize = 0;
pub(crate) const CLONE_POS: usize = 3;

pub(crate) type Matrix15 = SMatrix<f64, 15, 15>;

/// The evolving IMU state X = (R, v, p, b_g, b_a), as the filter's input and output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavState {
    /// Orientation world ← body.
    pub orientation: UnitQuaternion<f64>,
    /// Velocity in the world frame (m/s).
    pub velocity: Vector3<f64>,
    /// Position in the world frame (m).
    pub position: Vector3<f64>,
    /// Gyro bias in the body frame (rad/s), subtracted from the gyro.
    pub gyro_bias: Vector3<f64>,
    /// Accelerometer bias in the body frame (m/s²), subtracted from the accelerometer.
    pub accel_bias: Vector3<f64>,
}

impl NavState {
    /// At rest at the origin with the given orientation and zero biases.
    pub fn at_rest(orientation: UnitQuaternion<f64>) -> NavState {
        NavState {
            orientation,
            velocity: Vector3::zeros(),
            position: Vector3::zeros(),
            gyro_bias: Vector3::zeros(),
            accel_bias: Vector3::zeros(),
        }
    }

    pub(crate) fn is_finite(&self) -> bool {
        self.orientation.coords.iter().all(|c| c.is_finite())
            && [
                self.velocity,
                self.position,
                self.gyro_bias,
                self.accel_bias,
            ]
            .iter()
            .all(|v| v.iter().all(|c| c.is_finite()))
    }
}

/// The internal form of [`NavState`]: a rotation matrix, as every Jacobian needs one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Imu {
    pub r: Rotation3<f64>,
    pub v: Vector3<f64>,
    pub p: Vector3<f64>,
    pub bg: Vector3<f64>,
    pub ba: Vector3<f64>,
}

impl From<&NavState> for Imu {
    fn from(s: &NavState) -> Imu {
        Imu {
            r: s.orientation.to_rotation_matrix(),
            v: s.velocity,
            p: s.position,
            bg: s.gyro_bias,
            ba: s.accel_bias,
        }
    }
}

impl From<&Imu> for NavState {
    fn from(s: &Imu) -> NavState {
        NavState {
            orientation: UnitQuaternion::from_rotation_matrix(&s.r),
            velocity: s.v,
            position: s.p,
            gyro_bias: s.bg,
            accel_bias: s.ba,
        }
    }
}

/// A stochastic clone: the pose at a past time `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ClonePose {
    pub t: f64,
    pub r: Rotation3<f64>,
    pub p: Vector3<f64>,
}

/// Everything the filter carries from one IMU sample to the next.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FilterState {
    /// Time of the evolving state (s).
    pub t: f64,
    pub imu: Imu,
    /// Oldest first.
    pub clones: Vec<ClonePose>,
    /// Joint error-state covariance, `(6N + 15)²`.
    pub covariance: DMatrix<f64>,
    /// Time of the last (re)initialisation, from which convergence is counted.
    pub t_reset: f64,
}

impl FilterState {
    /// A state with no clones and the initial covariance of `config`.
    pub fn new(t: f64, imu: Imu, config: &EkfConfig) -> FilterState {
        let mut state = FilterState {
            t,
            imu,
            clones: Vec::new(),
            covariance: DMatrix::zeros(EVOLVING_DIM, EVOLVING_DIM),
            t_reset: t,
        };
        state.reset_covariance(config);
        state
    }

    /// Index of the evolving state in the error state: after the clones.
    pub fn evolving_offset(&self) -> usize {
        CLONE_DIM * self.clones.len()
    }

    pub fn dim(&self) -> usize {
        self.evolving_offset() + EVOLVING_DIM
    }

    /// The initial covariance: no cross terms; each clone gets the attitude and position
    /// variances of the evolving state (TLIO's `reset_covariance`).
    pub fn reset_covariance(&mut self, config: &EkfConfig) {
        let att = config.init_attitude_sigma.powi(2);
        let yaw = config.init_yaw_sigma.powi(2);
        let pos = config.init_pos_sigma.powi(2);
        let clone_diag = [att, att, yaw, pos, pos, pos];
        let [vel, bg, ba] = [
            config.init_vel_sigma,
            config.init_bg_sigma,
            config.init_ba_sigma,
        ]
        .map(|s| s * s);
        let evolving_diag = [
            att, att, yaw, vel, vel, vel, pos, pos, pos, bg, bg, bg, ba, ba, ba,
        ];
        let diag: Vec<f64> = (0..self.clones.len())
            .flat_map(|_| clone_diag)
            .chain(evolving_diag)
            .collect();
        self.covariance = DMatrix::from_diagonal(&DVector::from_vec(diag));
    }

    /// Applies an error-state correction `δx` (left rotations, additive elsewhere).
    pub fn apply_correction(&mut self, dx: &DVector<f64>) {
        for (k, clone) in self.clones.iter_mut().enumerate() {
            let o = CLONE_DIM * k;
            clone.r = so3::exp(&dx.fixed_rows::<3>(o + CLONE_THETA).into_owned()) * clone.r;
            clone.p += dx.fixed_rows::<3>(o + CLONE_POS);
        }
        let e = self.evolving_offset();
        let imu = &mut self.imu;
        imu.r = so3::exp(&dx.fixed_rows::<3>(e + THETA).into_owned()) * imu.r;
        imu.r.renormalize();
        imu.v += dx.fixed_rows::<3>(e + VEL);
        imu.p += dx.fixed_rows::<3>(e + POS);
        imu.bg += dx.fixed_rows::<3>(e + BG);
        imu.ba += dx.fixed_rows::<3>(e + BA);
    }

    /// Drops the clones `0..=last` and their rows and columns of the covariance.
    pub fn marginalize_through(&mut self, last: usize) {
        let n = CLONE_DIM * (last + 1);
        let keep = self.dim() - n;
        self.covariance = self.covariance.view((n, n), (keep, keep)).clone_owned();
        self.clones.drain(..=last);
    }

    /// The diagonal of the evolving state's covariance, in the order δθ, δv, δp, δb_g, δb_a.
    pub fn evolving_variance(&self) -> SMatrix<f64, 15, 1> {
        let e = self.evolving_offset();
        SMatrix::from_fn(|k, _| self.covariance[(e + k, e + k)])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn clone_at(t: f64, angle: f64, p: Vector3<f64>) -> ClonePose {
        ClonePose {
            t,
            r: so3::rot_z(angle),
            p,
        }
    }

    #[test]
    fn correction_rotates_on_the_left_and_adds_elsewhere() {
        let config = EkfConfig::default();
        let imu = Imu {
            r: Rotation3::from_euler_angles(0.2, -0.1, 1.0),
            v: Vector3::new(1.0, 2.0, 3.0),
            p: Vector3::zeros(),
            bg: Vector3::zeros(),
            ba: Vector3::zeros(),
        };
        let mut s = FilterState::new(0.0, imu, &config);
        s.clones.push(clone_at(0.0, 0.5, Vector3::x()));
        s.reset_covariance(&config);
        let mut dx = DVector::zeros(s.dim());
        dx[2] = 0.1; // clone yaw
        dx[4] = -0.5; // clone p_y
        dx[6 + 2] = 0.3; // evolving yaw
        dx[6 + 3] = 1.0; // v_x
        dx[6 + 13] = 0.01; // b_a,y
        s.apply_correction(&dx);
        assert_relative_eq!(s.clones[0].r, so3::rot_z(0.6), epsilon = 1e-15);
        assert_relative_eq!(s.clones[0].p, Vector3::new(1.0, -0.5, 0.0));
        let want = so3::rot_z(0.3) * imu.r;
        assert_relative_eq!(s.imu.r, want, epsilon = 1e-14);
        assert_relative_eq!(s.imu.v, Vector3::new(2.0, 2.0, 3.0));
        assert_relative_eq!(s.imu.ba, Vector3::new(0.0, 0.01, 0.0));
    }

    #[test]
    fn marginalization_keeps_the_later_clones_and_their_covariance() {
        let config = EkfConfig::default();
        let imu = Imu::from(&NavState::at_rest(UnitQuaternion::identity()));
        let mut s = FilterState::new(0.0, imu, &config);
        s.clones = (0..4)
            .map(|k| clone_at(k as f64, 0.0, Vector3::zeros()))
            .collect();
        let n = s.dim();
        s.covariance = DMatrix::from_fn(n, n, |r, c| (r * 1000 + c) as f64);
        s.marginalize_through(1);
        assert_eq!(s.clones.iter().map(|c| c.t).collect::<Vec<_>>(), [2.0, 3.0]);
        assert_eq!(s.covariance.shape(), (n - 12, n - 12));
        // Entry (0, 0) was (12, 12); the last stays the last.
        assert_eq!(s.covariance[(0, 0)], 12012.0);
        assert_eq!(s.covariance[(n - 13, n - 13)], ((n - 1) * 1001) as f64);
    }

    #[test]
    fn reset_covariance_gives_clones_attitude_and_position_variances() {
        let config = EkfConfig::default();
        let imu = Imu::from(&NavState::at_rest(UnitQuaternion::identity()));
        let mut s = FilterState::new(0.0, imu, &config);
        s.clones.push(clone_at(0.0, 0.0, Vector3::zeros()));
        s.reset_covariance(&config);
        let d = s.covariance.diagonal();
        let att = config.init_attitude_sigma.powi(2);
        let yaw = config.init_yaw_sigma.powi(2);
        assert_relative_eq!(d[0], att);
        assert_relative_eq!(d[2], yaw);
        assert_relative_eq!(d[3], 1e-6);
        assert_relative_eq!(d[6 + VEL], 1.0);
        assert_relative_eq!(d[6 + BA], 0.02 * 0.02);
        assert_eq!(s.covariance.sum(), d.sum(), "no cross terms");
    }
}
