//! The network measurement (baselines.md §6.5 `_process_update`): the [`MeasurementSource`] trait
//! that any displacement estimator implements, the [`LocalWindow`] it is given, and the
//! measurement model `h = R_z(γ_i)ᵀ (p_j − p_i)` with its Jacobian.
//!
//! The window is expressed in the *local gravity-aligned frame of clone i with its yaw removed*:
//! the frame TLIO's network was trained in (z along gravity, heading that of clone i), so the
//! network never sees the unobservable absolute yaw, and the filter turns its answer back by γ_i.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::config::{Cadence, EkfConfig, WindowRotation};
use crate::imu::{sample_at, ImuSample};
use crate::so3::{self, skew};
use crate::state::ClonePose;
use crate::{Error, Result};

/// Below this |cos β| (pitch of clone i near ±90°) the yaw and `H` are singular; the update is
/// dropped.
pub const MIN_COS_PITCH: f64 = 1e-5;

/// A displacement over one window with its covariance, both in the window's local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// `p(t_j) − p(t_i)` in the local frame of clone i (m).
    pub displacement: Vector3<f64>,
    /// The source's own covariance of `displacement` (m²), symmetric positive definite; the
    /// filter multiplies it by [`EkfConfig::meascov_scale`].
    pub covariance: Matrix3<f64>,
}

/// What a [`MeasurementSource`] sees: the IMU between clone i and clone j, resampled to the
/// source's rate and rotated into clone i's local gravity-aligned, yaw-free frame.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalWindow {
    /// Time of clone i, where the window starts (s).
    pub t_i: f64,
    /// Time of clone j, one window after `t_i` (s); the last sample is one period before it.
    pub t_j: f64,
    /// The filter's yaw γ_i at clone i, removed from the frame (rad), for diagnostics. A
    /// ground-truth source should rotate by the ground truth's own yaw at `t_i` instead: that is
    /// what a perfect network would answer, since the window does not depend on the filter's yaw.
    pub yaw_i: f64,
    /// Sample times `t_i + k / rate`, `k = 0 … n − 1` (s).
    pub t: Vec<f64>,
    /// Angular rate in the local frame (rad/s), not bias-corrected (as TLIO feeds its network).
    pub gyro: Vec<Vector3<f64>>,
    /// Specific force in the local frame (m/s²), gravity included (about +9.81 on z), not
    /// bias-corrected.
    pub acc: Vec<Vector3<f64>>,
}

impl LocalWindow {
    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// A displacement estimator the filter asks for one measurement per clone period.
///
/// Implementations wrap a trained network (TLIO: mean and `Σ = diag(e^{2u})` with `u` clamped at
/// −4 as TLIO does; LLIO; PedestrianDiffusion with the sample covariance of K draws) or any other
/// source (ground truth in tests). The filter checks the window length and rate once, before the
/// first sample, against [`EkfConfig::update_freq_hz`].
///
/// ```
/// use nalgebra::{Matrix3, Vector3};
/// use pdnav_filter::{LocalWindow, Measurement, MeasurementSource, Result};
///
/// /// Says "standing still" with 10 cm of uncertainty, whatever the IMU shows.
/// struct Still;
///
/// impl MeasurementSource for Still {
///     fn window_seconds(&self) -> f64 {
///         1.0
///     }
///     fn sample_rate_hz(&self) -> f64 {
///         100.0
///     }
///     fn measure(&mut self, window: &LocalWindow) -> Result<Option<Measurement>> {
///         assert_eq!(window.len(), 100);
///         Ok(Some(Measurement {
///             displacement: Vector3::zeros(),
///             covariance: Matrix3::identity() * 0.01,
///         }))
///     }
/// }
/// ```
pub trait MeasurementSource {
    /// Length of a window, `t_j − t_i` (s): a whole number of clone periods.
    fn window_seconds(&self) -> f64;
    /// Rate of the window's samples (Hz): a multiple of the update rate, at most the raw rate.
    fn sample_rate_hz(&self) -> f64;
    /// The displacement over `window`, or `None` to skip this update (the clones are dropped all
    /// the same). Map an error of your own with [`Error::measurement_source`].
    fn measure(&mut self, window: &LocalWindow) -> Result<Option<Measurement>>;
}

impl Measurement {
    /// The measurement covariance the filter uses, `meascov_scale · Σ` symmetrised, after
    /// checking the displacement is finite and `Σ` symmetric positive definite.
    pub(crate) fn scaled_covariance(
        &self,
        config: &EkfConfig,
        t_i: f64,
        t_j: f64,
    ) -> Result<Matrix3<f64>> {
        let fail = |msg: String| Error::Measurement { t_i, t_j, msg };
        if !self.displacement.iter().all(|c| c.is_finite()) {
            return Err(fail(format!(
                "displacement {:?} is not finite",
                self.displacement
            )));
        }
        let c = &self.covariance;
        if !c.iter().all(|x| x.is_finite()) {
            return Err(fail(format!("covariance {c:?} is not finite")));
        }
        let asymmetry = (c - c.transpose()).amax();
        if asymmetry > 1e-9 * c.amax() {
            return Err(fail(format!(
                "covariance {c:?} is not symmetric (asymmetry {asymmetry:e})"
            )));
        }
        let r = config.meascov_scale * 0.5 * (c + c.transpose());
        if r.cholesky().is_none() {
            return Err(fail(format!("covariance {c:?} is not positive definite")));
        }
        Ok(r)
    }
}

/// Builds the window between clone `i` and `t_j` from the raw stream `samples` (the filter's start
/// first, nothing later than the current sample), with the filter's gyro bias `bg`.
///
/// Relative rotations come from the gyro minus `bg`, `ΔR_0 = I`, re-anchored so that the sample
/// at `t_i` has `R_z(γ_i)ᵀ R_i`; each sample is then rotated by its own orientation.
pub(crate) fn local_window(
    samples: &[ImuSample],
    clone_i: &ClonePose,
    t_j: f64,
    bg: &Vector3<f64>,
    cadence: &Cadence,
    config: &EkfConfig,
) -> LocalWindow {
    let n = cadence.samples_per_window;
    let dt = cadence.sample_period;
    let (yaw_i, _) = so3::yaw_pitch(&clone_i.r);
    let t: Vec<f64> = (0..n).map(|k| clone_i.t + k as f64 * dt).collect();
    let (gyro_raw, acc_raw): (Vec<_>, Vec<_>) = t
        .iter()
        .map(|&tk| sample_at(samples, tk, config.imu_interpolation))
        .unzip();
    let mut r: Rotation3<f64> = so3::rot_z(yaw_i).inverse() * clone_i.r;
    let mut gyro = Vec::with_capacity(n);
    let mut acc = Vec::with_capacity(n);
    for k in 0..n {
        if k > 0 {
            let w = match config.window_rotation {
                WindowRotation::LaterSample => gyro_raw[k],
                WindowRotation::EarlierSample => gyro_raw[k - 1],
            };
            r *= so3::exp(&((w - bg) * dt));
        }
        gyro.push(r * gyro_raw[k]);
        acc.push(r * acc_raw[k]);
    }
    LocalWindow {
        t_i: clone_i.t,
        t_j,
        yaw_i,
        t,
        gyro,
        acc,
    }
}

/// `h` and its non-zero Jacobian blocks for the clones i and j.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DisplacementModel {
    /// `R_z(γ_i)ᵀ (p_j − p_i)`.
    pub h: Vector3<f64>,
    /// `∂h/∂δθ_i = R_z(γ_i)ᵀ [p_j − p_i]× H_z`, with `H_z` mapping δθ onto δγ.
    pub d_theta_i: Matrix3<f64>,
    /// `∂h/∂δp_j = R_z(γ_i)ᵀ`; `∂h/∂δp_i` is its negation.
    pub d_p_j: Matrix3<f64>,
}

impl DisplacementModel {
    /// The model, or `None` where clone i's pitch is too close to ±90° for a yaw.
    pub fn new(clone_i: &ClonePose, clone_j: &ClonePose) -> Option<DisplacementModel> {
        let (yaw, pitch) = so3::yaw_pitch(&clone_i.r);
        if pitch.cos().abs() < MIN_COS_PITCH {
            return None;
        }
        let rz_t = so3::rot_z(yaw).inverse().into_inner();
        let d = clone_j.p - clone_i.p;
        // A left perturbation δθ changes the yaw by [cos γ tan β, sin γ tan β, 1]·δθ.
        let tan = pitch.tan();
        let mut h_z = Matrix3::zeros();
        h_z.set_row(
            2,
            &nalgebra::RowVector3::new(yaw.cos() * tan, yaw.sin() * tan, 1.0),
        );
        Some(DisplacementModel {
            h: rz_t * d,
            d_theta_i: rz_t * skew(&d) * h_z,
            d_p_j: rz_t,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn tilted_clone(t: f64, roll: f64, pitch: f64, yaw: f64, p: Vector3<f64>) -> ClonePose {
        ClonePose {
            t,
            r: Rotation3::from_euler_angles(roll, pitch, yaw),
            p,
        }
    }

    #[test]
    fn h_is_the_displacement_turned_by_minus_the_yaw() {
        let ci = tilted_clone(0.0, 0.1, 0.2, std::f64::consts::FRAC_PI_2, Vector3::zeros());
        let cj = tilted_clone(1.0, 0.0, 0.0, 0.0, Vector3::new(0.0, 2.0, 0.5));
        // Heading +y: a step along world +y is a step along local +x.
        let m = DisplacementModel::new(&ci, &cj).unwrap();
        assert_relative_eq!(m.h, Vector3::new(2.0, 0.0, 0.5), epsilon = 1e-15);
    }

    #[test]
    fn h_jacobian_matches_central_differences() {
        let ci = tilted_clone(0.0, 0.35, -0.6, 1.9, Vector3::new(1.0, -2.0, 0.3));
        let cj = tilted_clone(1.0, -0.2, 0.1, 2.4, Vector3::new(2.5, -1.1, 0.1));
        let m = DisplacementModel::new(&ci, &cj).unwrap();
        let eps = 1e-6;
        let h = |ci: &ClonePose, cj: &ClonePose| DisplacementModel::new(ci, cj).unwrap().h;
        for c in 0..3 {
            let d = Vector3::ith(c, eps);
            let turn = |s: f64| ClonePose {
                r: so3::exp(&(d * s)) * ci.r,
                ..ci
            };
            let column = (h(&turn(1.0), &cj) - h(&turn(-1.0), &cj)) / (2.0 * eps);
            assert_relative_eq!(column, m.d_theta_i.column(c).into_owned(), epsilon = 1e-8);

            let shift_i = |s: f64| ClonePose {
                p: ci.p + d * s,
                ..ci
            };
            let column = (h(&shift_i(1.0), &cj) - h(&shift_i(-1.0), &cj)) / (2.0 * eps);
            assert_relative_eq!(column, -m.d_p_j.column(c).into_owned(), epsilon = 1e-8);

            let shift_j = |s: f64| ClonePose {
                p: cj.p + d * s,
                ..cj
            };
            let column = (h(&ci, &shift_j(1.0)) - h(&ci, &shift_j(-1.0))) / (2.0 * eps);
            assert_relative_eq!(column, m.d_p_j.column(c).into_owned(), epsilon = 1e-8);

            // h does not depend on clone j's rotation.
            let turn_j = ClonePose {
                r: so3::exp(&d) * cj.r,
                ..cj
            };
            assert_eq!(h(&ci, &turn_j), m.h);
        }
    }

    #[test]
    fn the_model_is_dropped_at_ninety_degrees_of_pitch() {
        let cj = tilted_clone(1.0, 0.0, 0.0, 0.0, Vector3::x());
        let up = tilted_clone(0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.3, Vector3::zeros());
        assert!(DisplacementModel::new(&up, &cj).is_none());
        let near = tilted_clone(
            0.0,
            0.0,
            std::f64::consts::FRAC_PI_2 - 1e-3,
            0.3,
            Vector3::zeros(),
        );
        assert!(DisplacementModel::new(&near, &cj).is_some());
    }

    #[test]
    fn covariances_that_are_not_positive_definite_are_errors() {
        let config = EkfConfig::default();
        let m = |c: Matrix3<f64>| Measurement {
            displacement: Vector3::zeros(),
            covariance: c,
        };
        let good = m(Matrix3::new(2.0, 0.5, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 1.0));
        let r = good.scaled_covariance(&config, 0.0, 1.0).unwrap();
        assert_relative_eq!(r, good.covariance * 10.0);
        for (bad, needle) in [
            (
                m(Matrix3::from_diagonal(&Vector3::new(1.0, 0.0, 1.0))),
                "positive definite",
            ),
            (
                m(Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0))),
                "positive definite",
            ),
            (
                m(Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)),
                "symmetric",
            ),
            (m(Matrix3::identity() * f64::NAN), "not finite"),
        ] {
            let err = bad.scaled_covariance(&config, 2.0, 3.0).unwrap_err();
            let text = err.to_string();
            assert!(
                matches!(err, Error::Measurement { .. }) && text.contains(needle),
                "{text}"
            );
            assert!(text.contains("[2, 3]"), "{text}");
        }
    }

    #[test]
    fn the_window_of_a_level_turning_device_shows_its_rate_on_z() {
        // A level device turning at 0.5 rad/s about z, heading 1 rad at t_i: in the local frame
        // the gyro is (0, 0, 0.5) and gravity is on z, however far it has turned.
        let rate = 0.5;
        let samples: Vec<ImuSample> = (0..=300)
            .map(|k| ImuSample {
                t: k as f64 * 0.005,
                gyro: Vector3::new(0.0, 0.0, rate),
                acc: Vector3::new(0.0, 0.0, 9.81),
            })
            .collect();
        let clone_i = ClonePose {
            t: 0.25,
            r: so3::rot_z(1.0),
            p: Vector3::zeros(),
        };
        let config = EkfConfig::default();
        let cadence = config.cadence(1.0, 100.0).unwrap();
        let w = local_window(
            &samples,
            &clone_i,
            1.25,
            &Vector3::zeros(),
            &cadence,
            &config,
        );
        assert_eq!(w.len(), 100);
        assert_relative_eq!(w.yaw_i, 1.0, epsilon = 1e-15);
        assert_relative_eq!(w.t[99], 1.24, epsilon = 1e-12);
        for (g, a) in w.gyro.iter().zip(&w.acc) {
            assert_relative_eq!(*g, Vector3::new(0.0, 0.0, rate), epsilon = 1e-12);
            assert_relative_eq!(*a, Vector3::new(0.0, 0.0, 9.81), epsilon = 1e-12);
        }
    }

    #[test]
    fn the_window_rotates_a_tilted_device_by_its_integrated_gyro() {
        // A device rolled by 90° about world x (body z points along world −y), spinning about its
        // body x axis at 1 rad/s. After time s its body y axis points along
        // R_x(90°) R_x(s) e_y; a constant body-y specific force shows that direction.
        let samples: Vec<ImuSample> = (0..=200)
            .map(|k| ImuSample {
                t: k as f64 * 0.01,
                gyro: Vector3::new(1.0, 0.0, 0.0),
                acc: Vector3::new(0.0, 1.0, 0.0),
            })
            .collect();
        let r_i = Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2);
        let clone_i = ClonePose {
            t: 0.0,
            r: r_i,
            p: Vector3::zeros(),
        };
        let config = EkfConfig::default();
        let cadence = config.cadence(1.0, 100.0).unwrap();
        let w = local_window(
            &samples,
            &clone_i,
            1.0,
            &Vector3::zeros(),
            &cadence,
            &config,
        );
        for (k, a) in w.acc.iter().enumerate() {
            let s = k as f64 * 0.01;
            let want =
                Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2 + s)
                    * Vector3::y();
            assert_relative_eq!(*a, want, epsilon = 1e-12);
        }
        // A gyro bias equal to the rate freezes the rotation.
        let frozen = local_window(&samples, &clone_i, 1.0, &Vector3::x(), &cadence, &config);
        assert_relative_eq!(frozen.acc[99], r_i * Vector3::y(), epsilon = 1e-12);
    }

    #[test]
    fn window_rotation_picks_the_later_or_the_earlier_gyro_sample() {
        // A level device turning about z at a rate growing by 1 rad/s every sample: after k steps
        // the later-sample rule has turned by Σ_{m=1..k} m·dt, the earlier one by Σ_{m=0..k−1}.
        let dt = 0.01;
        let samples: Vec<ImuSample> = (0..=100)
            .map(|k| ImuSample {
                t: k as f64 * dt,
                gyro: Vector3::new(0.0, 0.0, k as f64),
                acc: Vector3::x(),
            })
            .collect();
        let clone_i = ClonePose {
            t: 0.0,
            r: Rotation3::identity(),
            p: Vector3::zeros(),
        };
        for (rule, first) in [
            (WindowRotation::LaterSample, 1),
            (WindowRotation::EarlierSample, 0),
        ] {
            let config = EkfConfig {
                window_rotation: rule,
                ..EkfConfig::default()
            };
            let cadence = config.cadence(1.0, 100.0).unwrap();
            let w = local_window(
                &samples,
                &clone_i,
                1.0,
                &Vector3::zeros(),
                &cadence,
                &config,
            );
            for (k, a) in w.acc.iter().enumerate() {
                let angle: f64 = (first..first + k).map(|m| m as f64 * dt).sum();
                let want = so3::rot_z(angle) * Vector3::x();
                assert_relative_eq!(*a, want, epsilon = 1e-9);
            }
        }
    }
}
