//! IMU propagation (baselines.md §6.5 `propagate_rvt_and_jac`) and the covariance steps it drives:
//! plain propagation at every IMU sample, and propagation with a new clone appended where the
//! sample crosses a clone time.

use nalgebra::{DMatrix, Matrix3, Matrix6, SMatrix, Vector3};

use crate::config::EkfConfig;
use crate::so3::{self, skew};
use crate::state::{
    ClonePose, FilterState, Imu, Matrix15, BA, BG, CLONE_DIM, EVOLVING_DIM, POS, THETA, VEL,
};

/// Jacobian of the evolving error state with respect to the noise `[n_g, n_a]`.
pub(crate) type NoiseJacobian = SMatrix<f64, 15, 6>;

/// One propagation over `dt`: the new rotation, velocity and position, and `A = ∂δx⁺/∂δx`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Step {
    pub r: nalgebra::Rotation3<f64>,
    pub v: Vector3<f64>,
    pub p: Vector3<f64>,
    pub a: Matrix15,
}

/// Propagates `imu` over `dt` with the gyro and accelerometer sample that ends the interval
/// (biases are held constant):
///
/// ```text
/// dθ = (ω − b_g)dt ; R⁺ = R Exp(dθ) ; Δv = R(a − b_a)dt
/// v⁺ = v + Δv + g dt ; p⁺ = p + v dt + ½Δv dt + ½g dt²
/// ```
pub(crate) fn propagate(
    imu: &Imu,
    gyro: &Vector3<f64>,
    acc: &Vector3<f64>,
    gravity: &Vector3<f64>,
    dt: f64,
) -> Step {
    let dtheta = (gyro - imu.bg) * dt;
    let mut r = imu.r * so3::exp(&dtheta);
    r.renormalize();
    let rot = imu.r.matrix();
    let dv = rot * (acc - imu.ba) * dt;
    let v = imu.v + dv + gravity * dt;
    let p = imu.p + imu.v * dt + 0.5 * dv * dt + 0.5 * gravity * dt * dt;

    let mut a = Matrix15::identity();
    let mut set = |row: usize, col: usize, m: Matrix3<f64>| {
        a.fixed_view_mut::<3, 3>(row, col).copy_from(&m);
    };
    set(VEL, THETA, -skew(&dv));
    set(POS, THETA, -skew(&(0.5 * dv * dt)));
    set(POS, VEL, Matrix3::identity() * dt);
    set(THETA, BG, -r.matrix() * so3::right_jacobian(&dtheta) * dt);
    set(VEL, BA, -rot * dt);
    set(POS, BA, -0.5 * rot * dt * dt);
    Step { r, v, p, a }
}

/// `B`, read off `A`: the gyro noise enters like the negated gyro bias and the accelerometer noise
/// like the negated accelerometer bias.
pub(crate) fn noise_jacobian(a: &Matrix15) -> NoiseJacobian {
    let mut b = NoiseJacobian::zeros();
    b.fixed_view_mut::<3, 3>(THETA, 0)
        .copy_from(&-a.fixed_view::<3, 3>(THETA, BG));
    b.fixed_view_mut::<3, 3>(VEL, 3)
        .copy_from(&-a.fixed_view::<3, 3>(VEL, BA));
    b.fixed_view_mut::<3, 3>(POS, 3)
        .copy_from(&-a.fixed_view::<3, 3>(POS, BA));
    b
}

/// The per-sample noise covariances: `W = diag(σ_ng² I, σ_na² I)` (not scaled by dt: B carries it)
/// and the bias random walk `Q = diag(η_bg² I, η_ba² I)`, which is scaled by dt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Noise {
    pub w: Matrix6<f64>,
    pub q: Matrix6<f64>,
}

impl Noise {
    pub fn new(config: &EkfConfig) -> Noise {
        let diag = |a: f64, b: f64| {
            Matrix6::from_diagonal(&nalgebra::Vector6::new(a, a, a, b, b, b).map(|s| s * s))
        };
        Noise {
            w: diag(config.sigma_ng, config.sigma_na),
            q: diag(config.eta_bg, config.eta_ba),
        }
    }
}

/// Propagates the evolving state and its covariance over one sample without a new clone:
/// `Σ_ev ← AΣ_evAᵀ + BWBᵀ`, bias block `+= dt·Q`, `Σ_clones,ev ← Σ_clones,ev Aᵀ`.
pub(crate) fn propagate_state(
    state: &mut FilterState,
    step: &Step,
    t: f64,
    dt: f64,
    noise: &Noise,
) {
    let e = state.evolving_offset();
    let a = &step.a;
    let b = noise_jacobian(a);
    let p = &mut state.covariance;
    let cross = p.view((0, e), (e, EVOLVING_DIM)) * a.transpose();
    p.view_mut((0, e), (e, EVOLVING_DIM)).copy_from(&cross);
    p.view_mut((e, 0), (EVOLVING_DIM, e))
        .copy_from(&cross.transpose());
    let mut ev: Matrix15 =
        a * p.fixed_view::<15, 15>(e, e) * a.transpose() + b * noise.w * b.transpose();
    add_bias_walk(&mut ev, noise, dt);
    p.fixed_view_mut::<15, 15>(e, e).copy_from(&ev);
    set_imu(state, step, t);
}

/// Like [`propagate_state`], appending the clone `partial` reached by the same sample at
/// `t_clone` (the partial propagation over `t_clone − t_start`). The clone error is
/// `δc = J δx + G n` with `J` the θ and p rows of the partial `A_d` and `G` the matching rows of
/// its noise Jacobian; it shares the noise `n` of this sample with the full propagation, hence the
/// cross term `G W Bᵀ` between the new clone and the evolving state.
pub(crate) fn propagate_with_clone(
    state: &mut FilterState,
    step: &Step,
    partial: &Step,
    t_clone: f64,
    t: f64,
    dt: f64,
    noise: &Noise,
) {
    let e = state.evolving_offset();
    let n_new = e + CLONE_DIM + EVOLVING_DIM;
    // Rows of the new [clone; evolving] block as functions of the old evolving error and noise.
    let mut m = SMatrix::<f64, 21, 15>::zeros();
    let mut g = SMatrix::<f64, 21, 6>::zeros();
    let b_d = noise_jacobian(&partial.a);
    for (row, src) in [(0, THETA), (3, POS)] {
        m.fixed_view_mut::<3, 15>(row, 0)
            .copy_from(&partial.a.fixed_view::<3, 15>(src, 0));
        g.fixed_view_mut::<3, 6>(row, 0)
            .copy_from(&b_d.fixed_view::<3, 6>(src, 0));
    }
    m.fixed_view_mut::<15, 15>(CLONE_DIM, 0).copy_from(&step.a);
    g.fixed_view_mut::<15, 6>(CLONE_DIM, 0)
        .copy_from(&noise_jacobian(&step.a));

    let old = &state.covariance;
    let mut p = DMatrix::zeros(n_new, n_new);
    p.view_mut((0, 0), (e, e))
        .copy_from(&old.view((0, 0), (e, e)));
    let cross = old.view((0, e), (e, EVOLVING_DIM)) * m.transpose();
    p.view_mut((0, e), (e, 21)).copy_from(&cross);
    p.view_mut((e, 0), (21, e)).copy_from(&cross.transpose());
    let mut block =
        m * old.fixed_view::<15, 15>(e, e) * m.transpose() + g * noise.w * g.transpose();
    let mut ev = block
        .fixed_view::<15, 15>(CLONE_DIM, CLONE_DIM)
        .into_owned();
    add_bias_walk(&mut ev, noise, dt);
    block
        .fixed_view_mut::<15, 15>(CLONE_DIM, CLONE_DIM)
        .copy_from(&ev);
    p.view_mut((e, e), (21, 21)).copy_from(&block);
    state.covariance = p;
    state.clones.push(ClonePose {
        t: t_clone,
        r: partial.r,
        p: partial.p,
    });
    set_imu(state, step, t);
}

fn add_bias_walk(ev: &mut Matrix15, noise: &Noise, dt: f64) {
    let mut bias = ev.fixed_view_mut::<6, 6>(BG, BG);
    bias += noise.q * dt;
}

fn set_imu(state: &mut FilterState, step: &Step, t: f64) {
    state.imu.r = step.r;
    state.imu.v = step.v;
    state.imu.p = step.p;
    state.t = t;
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, SVector, UnitQuaternion};

    use crate::state::NavState;

    fn gravity() -> Vector3<f64> {
        Vector3::new(0.0, 0.0, -9.81)
    }

    fn moving_state() -> Imu {
        Imu {
            r: Rotation3::from_euler_angles(0.3, -0.4, 2.0),
            v: Vector3::new(1.2, -0.4, 0.1),
            p: Vector3::new(3.0, 1.0, -2.0),
            bg: Vector3::new(0.01, -0.02, 0.005),
            ba: Vector3::new(0.1, 0.05, -0.2),
        }
    }

    /// `x ⊞ δ`: left rotation, additive elsewhere (the error-state convention).
    fn perturb(x: &Imu, d: &SVector<f64, 15>) -> Imu {
        Imu {
            r: so3::exp(&d.fixed_rows::<3>(THETA).into_owned()) * x.r,
            v: x.v + d.fixed_rows::<3>(VEL),
            p: x.p + d.fixed_rows::<3>(POS),
            bg: x.bg + d.fixed_rows::<3>(BG),
            ba: x.ba + d.fixed_rows::<3>(BA),
        }
    }

    /// `y ⊟ x` restricted to (θ, v, p); biases pass through propagation unchanged.
    fn difference(y: &Step, x: &Step, dby: &Imu, dbx: &Imu) -> SVector<f64, 15> {
        let mut d = SVector::<f64, 15>::zeros();
        d.fixed_rows_mut::<3>(THETA)
            .copy_from(&so3::log(&(y.r * x.r.inverse())));
        d.fixed_rows_mut::<3>(VEL).copy_from(&(y.v - x.v));
        d.fixed_rows_mut::<3>(POS).copy_from(&(y.p - x.p));
        d.fixed_rows_mut::<3>(BG).copy_from(&(dby.bg - dbx.bg));
        d.fixed_rows_mut::<3>(BA).copy_from(&(dby.ba - dbx.ba));
        d
    }

    #[test]
    fn a_matches_central_differences_of_the_propagation() {
        let (gyro, acc) = (Vector3::new(0.8, -1.5, 2.2), Vector3::new(1.0, -2.0, 9.0));
        let x = moving_state();
        // A long step makes every term of A, Jr included, matter.
        for dt in [0.005, 0.2] {
            let step = propagate(&x, &gyro, &acc, &gravity(), dt);
            let eps = 1e-6;
            for c in 0..15 {
                let d = SVector::<f64, 15>::ith(c, eps);
                let (xp, xm) = (perturb(&x, &d), perturb(&x, &-d));
                let sp = propagate(&xp, &gyro, &acc, &gravity(), dt);
                let sm = propagate(&xm, &gyro, &acc, &gravity(), dt);
                let column = (difference(&sp, &step, &xp, &x) - difference(&sm, &step, &xm, &x))
                    / (2.0 * eps);
                let want = step.a.column(c);
                let err = (column - want).abs().max();
                assert!(err < 1e-7, "dt {dt}, column {c}: {column} vs {want}");
            }
        }
    }

    #[test]
    fn b_matches_central_differences_with_respect_to_the_samples() {
        let x = moving_state();
        let (gyro, acc) = (Vector3::new(0.8, -1.5, 2.2), Vector3::new(1.0, -2.0, 9.0));
        let dt = 0.2;
        let step = propagate(&x, &gyro, &acc, &gravity(), dt);
        let b = noise_jacobian(&step.a);
        let eps = 1e-6;
        for c in 0..6 {
            // B's sign has the noise added to the samples (the sign does not matter to BWBᵀ).
            let n = nalgebra::Vector6::ith(c, eps);
            let (dg, da) = (n.fixed_rows::<3>(0), n.fixed_rows::<3>(3));
            let sp = propagate(&x, &(gyro + dg), &(acc + da), &gravity(), dt);
            let sm = propagate(&x, &(gyro - dg), &(acc - da), &gravity(), dt);
            let column =
                (difference(&sp, &step, &x, &x) - difference(&sm, &step, &x, &x)) / (2.0 * eps);
            let err = (column - b.column(c)).abs().max();
            assert!(err < 1e-7, "column {c}: {column} vs {}", b.column(c));
        }
    }

    #[test]
    fn gravity_alone_keeps_a_resting_state_at_rest() {
        let r = UnitQuaternion::from_euler_angles(0.4, 0.2, -1.0);
        let x = Imu::from(&NavState::at_rest(r));
        let acc = r.inverse() * Vector3::new(0.0, 0.0, 9.81);
        let step = propagate(&x, &Vector3::zeros(), &acc, &gravity(), 0.01);
        assert!(step.v.norm() < 1e-15 && step.p.norm() < 1e-15);
        assert!(so3::log(&(step.r * x.r.inverse())).norm() < 1e-15);
    }

    fn state_with_clones(n: usize) -> FilterState {
        let config = EkfConfig::default();
        let mut s = FilterState::new(0.0, moving_state(), &config);
        s.clones = (0..n)
            .map(|k| ClonePose {
                t: k as f64,
                r: Rotation3::identity(),
                p: Vector3::zeros(),
            })
            .collect();
        s.reset_covariance(&config);
        // Correlate everything so that the cross terms are exercised.
        let d = s.dim();
        let l = DMatrix::from_fn(d, d, |r, c| ((r * 7 + c * 3) % 11) as f64 * 1e-3);
        s.covariance += &l * l.transpose();
        s
    }

    /// A clone taken where the sample ends *is* the propagated pose: its rows of the joint
    /// covariance must equal the evolving θ and p rows, which fails unless the clone and the
    /// evolving state share the sample's noise.
    #[test]
    fn a_clone_at_the_end_of_the_sample_is_perfectly_correlated_with_the_state() {
        let noise = Noise::new(&EkfConfig::default());
        let (gyro, acc) = (Vector3::new(0.8, -1.5, 2.2), Vector3::new(1.0, -2.0, 9.0));
        let mut s = state_with_clones(2);
        let dt = 0.01;
        let step = propagate(&s.imu, &gyro, &acc, &gravity(), dt);
        propagate_with_clone(&mut s, &step, &step, dt, dt, dt, &noise);
        let c = CLONE_DIM * 2;
        let e = s.evolving_offset();
        assert_eq!(e, c + CLONE_DIM);
        for (clone_row, ev_row) in [(0, THETA), (3, POS)] {
            for k in 0..3 {
                let a = s.covariance.row(c + clone_row + k);
                let b = s.covariance.row(e + ev_row + k);
                let scale = b.amax();
                assert!((a - b).amax() <= 1e-14 * scale, "row {clone_row}+{k}");
            }
        }
        assert_eq!(s.clones[2].r, step.r);
    }

    /// A clone taken where the sample starts is the old pose: its covariance with everything
    /// that was there before is the old evolving θ, p rows.
    #[test]
    fn a_clone_at_the_start_of_the_sample_is_the_old_pose() {
        let noise = Noise::new(&EkfConfig::default());
        let (gyro, acc) = (Vector3::new(0.8, -1.5, 2.2), Vector3::new(1.0, -2.0, 9.0));
        let mut s = state_with_clones(1);
        let before = s.clone();
        let dt = 0.01;
        let step = propagate(&s.imu, &gyro, &acc, &gravity(), dt);
        let partial = propagate(&s.imu, &gyro, &acc, &gravity(), 0.0);
        propagate_with_clone(&mut s, &step, &partial, 0.0, dt, dt, &noise);
        let (c, e_old) = (CLONE_DIM, before.evolving_offset());
        let idx = |base: usize| [0, 1, 2, POS, POS + 1, POS + 2].map(|k| base + k);
        let old = idx(e_old);
        for (a, &i) in (c..c + CLONE_DIM).zip(&old) {
            for (b, &j) in (c..c + CLONE_DIM).zip(&old) {
                let got = s.covariance[(a, b)];
                let want = before.covariance[(i, j)];
                assert!((got - want).abs() <= 1e-15, "({a}, {b}): {got} vs {want}");
            }
            for k in 0..CLONE_DIM {
                assert_eq!(s.covariance[(a, k)], before.covariance[(old[a - c], k)]);
            }
        }
        assert_eq!(s.clones[1].p, before.imu.p);
    }

    #[test]
    fn plain_propagation_matches_the_dense_formula() {
        let noise = Noise::new(&EkfConfig::default());
        let (gyro, acc) = (Vector3::new(0.8, -1.5, 2.2), Vector3::new(1.0, -2.0, 9.0));
        let mut s = state_with_clones(2);
        let before = s.covariance.clone();
        let dt = 0.01;
        let step = propagate(&s.imu, &gyro, &acc, &gravity(), dt);
        propagate_state(&mut s, &step, dt, dt, &noise);
        // Φ = diag(I, A), Γ = [0; B]: Σ⁺ = ΦΣΦᵀ + ΓWΓᵀ + dt·Q on the bias block.
        let d = before.nrows();
        let e = d - EVOLVING_DIM;
        let mut phi = DMatrix::<f64>::identity(d, d);
        phi.view_mut((e, e), (15, 15)).copy_from(&step.a);
        let mut gamma = DMatrix::<f64>::zeros(d, 6);
        gamma
            .view_mut((e, 0), (15, 6))
            .copy_from(&noise_jacobian(&step.a));
        let w = DMatrix::from_fn(6, 6, |r, c| noise.w[(r, c)]);
        let mut want = &phi * &before * phi.transpose() + &gamma * w * gamma.transpose();
        for k in 0..6 {
            want[(e + BG + k, e + BG + k)] += noise.q[(k, k)] * dt;
        }
        assert!((&s.covariance - &want).amax() < 1e-13 * want.amax());
    }
}
