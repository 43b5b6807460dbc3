//! The measurement update: χ² gating, the Kalman update itself and what each update did.
//!
//! The update is TLIO's: `K = ΣHᵀS⁻¹`, `Σ ← Σ − KHΣ` then symmetrised, without Joseph form. The
//! gate rejects `rᵀS⁻¹r` above [`EkfConfig::chi2_threshold`] only once the filter has converged,
//! and stands aside after failing for too long, since the filter is then more likely wrong than
//! the network.

use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::config::{EkfConfig, GateRecovery};
use crate::measurement::DisplacementModel;
use crate::state::{FilterState, CLONE_DIM, CLONE_POS, CLONE_THETA};
use crate::{Error, Result};

/// What became of one window's measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UpdateOutcome {
    /// Applied.
    Applied,
    /// Failed the gate and applied with the covariance scaled by
    /// [`EkfConfig::mahalanobis_fail_scale`].
    Inflated,
    /// Failed the gate and skipped.
    Rejected,
    /// Skipped: |cos β| < 1e-5, clone i's pitch being so close to ±90° that its yaw is undefined.
    Singular,
    /// The source returned no measurement.
    NoMeasurement,
}

/// The gate's memory across updates.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Gate {
    converged: bool,
    /// State time of the last update that passed the test or was not tested.
    last_pass: Option<f64>,
    /// [`GateRecovery::Upstream`]: the gate cannot stand aside again before this time.
    forced_until: Option<f64>,
    /// [`GateRecovery::Disable`]: the gate stands aside until this time.
    disabled_until: Option<f64>,
}

/// Gate decision for one tested measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verdict {
    Apply,
    Inflate,
    Reject,
}

impl Gate {
    /// Convergence is latched once the oldest clone is more than `converge_time_s` past the last
    /// reset (TLIO's `check_filter_convergence`, evaluated at each update).
    fn check_convergence(&mut self, state: &FilterState, config: &EkfConfig) {
        if let Some(oldest) = state.clones.first() {
            self.converged |= oldest.t - state.t_reset > config.converge_time_s;
        }
    }

    /// Whether the test may reject now, updating the recovery timers (`t`: the state time).
    fn active(&mut self, t: f64, config: &EkfConfig) -> bool {
        if !self.converged {
            return false;
        }
        let failing_too_long = self
            .last_pass
            .is_some_and(|pass| t > pass + config.gate_fail_time_s);
        match config.gate_recovery {
            GateRecovery::Upstream => {
                if self.forced_until.is_some_and(|until| t < until) {
                    return true;
                }
                if failing_too_long {
                    self.last_pass = None;
                    self.forced_until = Some(t + config.gate_recovery_time_s);
                    return false;
                }
                true
            }
            GateRecovery::Disable => {
                if self.disabled_until.is_some_and(|until| t < until) {
                    return false;
                }
                if failing_too_long {
                    self.disabled_until = Some(t + config.gate_recovery_time_s);
                    return false;
                }
                true
            }
        }
    }

    fn judge(&mut self, t: f64, chi2: f64, config: &EkfConfig) -> Verdict {
        let Some(threshold) = config.chi2_threshold else {
            return Verdict::Apply;
        };
        // Asked before the test, as TLIO does, so that its timers run on every update.
        let active = self.active(t, config);
        if active && chi2 > threshold {
            if config.mahalanobis_fail_scale == 0.0 {
                Verdict::Reject
            } else {
                Verdict::Inflate
            }
        } else {
            self.last_pass = Some(t);
            Verdict::Apply
        }
    }
}

/// The result of [`update`]: what happened and the test statistic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Applied {
    pub outcome: UpdateOutcome,
    pub chi2: Option<f64>,
}

/// Updates `state` with the displacement `z` (local frame, covariance `r` already scaled) between
/// clones `i` and `j`.
pub(crate) fn update(
    state: &mut FilterState,
    gate: &mut Gate,
    (i, j): (usize, usize),
    z: &Vector3<f64>,
    r: &Matrix3<f64>,
    config: &EkfConfig,
) -> Result<Applied> {
    gate.check_convergence(state, config);
    let Some(model) = DisplacementModel::new(&state.clones[i], &state.clones[j]) else {
        return Ok(Applied {
            outcome: UpdateOutcome::Singular,
            chi2: None,
        });
    };
    let n = state.dim();
    let mut h = DMatrix::zeros(3, n);
    h.fixed_view_mut::<3, 3>(0, CLONE_DIM * i + CLONE_THETA)
        .copy_from(&model.d_theta_i);
    h.fixed_view_mut::<3, 3>(0, CLONE_DIM * i + CLONE_POS)
        .copy_from(&-model.d_p_j);
    h.fixed_view_mut::<3, 3>(0, CLONE_DIM * j + CLONE_POS)
        .copy_from(&model.d_p_j);
    let residual = z - model.h;
    let ph_t = &state.covariance * h.transpose();
    let hph: Matrix3<f64> = (&h * &ph_t).fixed_view::<3, 3>(0, 0).into_owned();

    let numerical = |msg: &str| Error::Numerical {
        t: state.t,
        msg: format!("innovation covariance {msg}"),
    };
    let s = hph + r;
    let chol = s
        .cholesky()
        .ok_or_else(|| numerical("is not positive definite"))?;
    let chi2 = residual.dot(&chol.solve(&residual));
    let (outcome, s) = match gate.judge(state.t, chi2, config) {
        Verdict::Reject => {
            return Ok(Applied {
                outcome: UpdateOutcome::Rejected,
                chi2: Some(chi2),
            })
        }
        Verdict::Apply => (UpdateOutcome::Applied, chol),
        Verdict::Inflate => {
            let inflated = hph + r * config.mahalanobis_fail_scale;
            let chol = inflated
                .cholesky()
                .ok_or_else(|| numerical("(inflated) is not positive definite"))?;
            (UpdateOutcome::Inflated, chol)
        }
    };
    // K = ΣHᵀS⁻¹ = (S⁻¹ HΣ)ᵀ, S and Σ being symmetric.
    let h_p = ph_t.transpose();
    let k_t = s.solve(&h_p);
    let k = k_t.transpose();
    let dx = &k * residual;
    state.apply_correction(&dx);
    let p = &state.covariance - &k * h_p;
    state.covariance = 0.5 * (&p + p.transpose());
    Ok(Applied {
        outcome,
        chi2: Some(chi2),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DVector, Rotation3};

    use crate::so3;
    use crate::state::{ClonePose, Imu};

    fn angle(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
        so3::log(&(a * b.inverse())).norm()
    }

    /// Three clones on a tilted, turning walk, with a dense positive definite covariance.
    fn walking_state() -> FilterState {
        let config = EkfConfig::default();
        let imu = Imu {
            r: Rotation3::from_euler_angles(0.1, 0.2, 0.9),
            v: Vector3::new(1.0, 0.4, 0.0),
            p: Vector3::new(2.1, 0.9, 0.1),
            bg: Vector3::zeros(),
            ba: Vector3::zeros(),
        };
        let mut s = FilterState::new(1.0, imu, &config);
        s.clones = (0..3)
            .map(|k| ClonePose {
                t: k as f64 * 0.5,
                r: Rotation3::from_euler_angles(0.3 - 0.1 * k as f64, -0.4, 0.5 + 0.2 * k as f64),
                p: Vector3::new(k as f64, 0.4 * k as f64, 0.05 * k as f64),
            })
            .collect();
        let d = s.dim();
        let l = DMatrix::from_fn(d, d, |r, c| ((r * 5 + c * 7) % 13) as f64 * 1e-3);
        s.covariance = DMatrix::identity(d, d) * 1e-3 + &l * l.transpose();
        s
    }

    /// The update against a dense Kalman update whose H is a central difference of `h` over the
    /// whole error state: checks where each block of H lands as well as the algebra.
    #[test]
    fn update_matches_a_dense_kalman_update_with_a_numerical_jacobian() {
        let config = EkfConfig::default();
        let s0 = walking_state();
        let (i, j) = (0, 2);
        let h = |s: &FilterState| {
            DisplacementModel::new(&s.clones[i], &s.clones[j])
                .unwrap()
                .h
        };
        let d = s0.dim();
        let eps = 1e-6;
        let mut h_num = DMatrix::zeros(3, d);
        for c in 0..d {
            let shifted = |sign: f64| {
                let mut s = s0.clone();
                s.apply_correction(&DVector::from_fn(
                    d,
                    |r, _| if r == c { sign * eps } else { 0.0 },
                ));
                h(&s)
            };
            h_num
                .column_mut(c)
                .copy_from(&((shifted(1.0) - shifted(-1.0)) / (2.0 * eps)));
        }
        let z = h(&s0) + Vector3::new(0.05, -0.03, 0.02);
        let r = Matrix3::from_diagonal(&Vector3::new(4e-3, 5e-3, 2e-3));
        let p = &s0.covariance;
        let s_mat = &h_num * p * h_num.transpose() + DMatrix::from_fn(3, 3, |a, b| r[(a, b)]);
        let k = p * h_num.transpose() * s_mat.try_inverse().unwrap();
        let dx = &k * (z - h(&s0));
        let mut want = s0.clone();
        want.apply_correction(&dx);
        let p_want = p - &k * &h_num * p;

        let mut got = s0.clone();
        let applied = update(&mut got, &mut Gate::default(), (i, j), &z, &r, &config).unwrap();
        assert_eq!(applied.outcome, UpdateOutcome::Applied);
        for (a, b) in got.clones.iter().zip(&want.clones) {
            assert!((a.p - b.p).amax() < 1e-9 && angle(&a.r, &b.r) < 1e-9);
        }
        assert!((got.imu.p - want.imu.p).amax() < 1e-9 && (got.imu.v - want.imu.v).amax() < 1e-9);
        assert!(angle(&got.imu.r, &want.imu.r) < 1e-9);
        assert!((&got.covariance - &p_want).amax() < 1e-9 * p.amax());
        assert_eq!(got.covariance, got.covariance.transpose());
    }

    fn converged_gate(last_pass: f64) -> Gate {
        Gate {
            converged: true,
            last_pass: Some(last_pass),
            ..Gate::default()
        }
    }

    /// A run of failures every 70 ms after a pass at t = 0 (a spacing that keeps every time clear
    /// of the 0.5 s and 1 s boundaries): the indices k of the times 0.07·k that are applied.
    fn applied(config: &EkfConfig) -> Vec<usize> {
        let mut gate = converged_gate(0.0);
        (1..=60)
            .filter(|&k| gate.judge(k as f64 * 0.07, 1e6, config) == Verdict::Apply)
            .collect()
    }

    #[test]
    fn upstream_recovery_lets_one_update_through_then_forces_the_gate_for_a_second() {
        // 0.56 is the first failure more than 0.5 s after the pass; the gate is then forced on
        // until 1.56, and 1.61 is both past that and more than 0.5 s after 0.56; and so on.
        assert_eq!(applied(&EkfConfig::default()), [8, 23, 38, 53]);
    }

    #[test]
    fn disable_recovery_stands_aside_for_a_second() {
        let config = EkfConfig {
            gate_recovery: GateRecovery::Disable,
            ..EkfConfig::default()
        };
        // Off from 0.56 to 1.56 (k = 8..=22); the updates it lets through count as passes, so
        // failures resume at 1.61 and it stands aside again after 0.5 s more (2.10, k = 30).
        let want: Vec<usize> = (8..=22).chain(30..=44).chain(52..=60).collect();
        assert_eq!(applied(&config), want);
    }

    #[test]
    fn a_clone_i_pitched_at_ninety_degrees_drops_the_update_untouched() {
        let mut s = walking_state();
        s.clones[0].r = Rotation3::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.3);
        let before = s.clone();
        let r = Matrix3::identity() * 1e-3;
        let applied = update(
            &mut s,
            &mut Gate::default(),
            (0, 2),
            &Vector3::x(),
            &r,
            &EkfConfig::default(),
        );
        assert_eq!(applied.unwrap().outcome, UpdateOutcome::Singular);
        assert!(s == before);
    }

    #[test]
    fn the_gate_is_inactive_before_convergence_and_without_a_threshold() {
        let mut gate = Gate::default();
        assert_eq!(gate.judge(1.0, 1e9, &EkfConfig::default()), Verdict::Apply);
        let mut gate = converged_gate(0.0);
        let off = EkfConfig {
            chi2_threshold: None,
            ..EkfConfig::default()
        };
        assert_eq!(gate.judge(0.05, 1e9, &off), Verdict::Apply);
        assert_eq!(gate.judge(0.1, 1e9, &EkfConfig::default()), Verdict::Reject);
        assert_eq!(
            gate.judge(0.15, 11.0, &EkfConfig::default()),
            Verdict::Apply
        );
        let inflate = EkfConfig {
            mahalanobis_fail_scale: 100.0,
            ..EkfConfig::default()
        };
        assert_eq!(gate.judge(0.2, 1e9, &inflate), Verdict::Inflate);
    }
}
