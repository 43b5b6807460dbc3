//! The loss functions against values computed by hand.

use approx::assert_relative_eq;
use burn::prelude::*;
use pdnav_baselines::{
    cumsum_mse, gaussian_nll, global_position_loss, kendall_pose_loss, mse, polar_loss,
    quaternion_multiplicative_error, BaselineLoss, BaselineOutput, GlobalPositionMode, LossKind,
    Target, MIN_LOG_STD,
};

use crate::support::{error, scalar, values};

fn t2(rows: &[&[f32]]) -> Tensor<2> {
    let device = Device::flex();
    let flat: Vec<f32> = rows.iter().flat_map(|r| r.iter().copied()).collect();
    Tensor::<1>::from_data(flat.as_slice(), &device).reshape([rows.len(), rows[0].len()])
}

/// A (1, 1, T) series.
fn series(v: &[f32]) -> Tensor<3> {
    Tensor::<1>::from_data(v, &Device::flex()).reshape([1, 1, v.len()])
}

#[test]
fn mse_averages_every_element() {
    assert_relative_eq!(scalar(mse(t2(&[&[1.0, 2.0]]), t2(&[&[0.0, 0.0]]))), 2.5);
}

#[test]
fn the_tlio_nll_weights_the_error_floors_log_sigma_and_detaches_it() {
    // (1 − 0)²/(2·e⁰) + 0 = 0.5 and 0/(2·4) + ln 2, averaged.
    let u = t2(&[&[0.0, 2f32.ln()]]);
    let nll = gaussian_nll(t2(&[&[1.0, 0.0]]), u, t2(&[&[0.0, 0.0]]), false);
    assert_relative_eq!(scalar(nll), (0.5 + 2f64.ln()) / 2.0, epsilon = 1e-6);
    // u = −10 is floored at ln 1e-3: 0.001²/(2·1e-6) + ln 1e-3.
    assert_relative_eq!(MIN_LOG_STD, 1e-3f64.ln());
    let floored = gaussian_nll(t2(&[&[0.001]]), t2(&[&[-10.0]]), t2(&[&[0.0]]), false);
    assert_relative_eq!(scalar(floored), 0.5 + 1e-3f64.ln(), epsilon = 1e-4);

    // Gradients on (mean 2 and 0, target 0, u 0): ∂/∂u = (1 − e²e^{−2u})/2 per element = (−1.5,
    // 0.5); ∂/∂mean = e·e^{−2u}/2 = (1, 0). Detached, u gets none and the mean's is the same.
    let device = Device::flex().autodiff();
    for detach in [false, true] {
        let mean = Tensor::<2>::from_data([[2.0, 0.0]], &device).require_grad();
        let u = Tensor::<2>::zeros([1, 2], &device).require_grad();
        let loss = gaussian_nll(
            mean.clone(),
            u.clone(),
            Tensor::zeros([1, 2], &device),
            detach,
        );
        assert_relative_eq!(scalar(loss.clone()), 1.0, epsilon = 1e-6);
        let grads = loss.backward();
        assert_eq!(values(mean.grad(&grads).unwrap()), [1.0, 0.0]);
        match u.grad(&grads) {
            Some(g) if !detach => assert_eq!(values(g), [-1.5, 0.5]),
            None if detach => {}
            other => panic!("detach {detach}: log σ gradient {other:?}"),
        }
    }
}

#[test]
fn global_position_loss_skips_the_first_frame_and_compares_position_changes() {
    // Full, pred = targ + 0.5 on T = 4: P̂ − P = 0.5·(1, 2, 3), MSE = 0.25·14/3.
    let targ = series(&[0.3, -1.0, 2.0, 0.5]);
    let pred = targ.clone() + 0.5;
    let full = global_position_loss(pred, targ.clone(), GlobalPositionMode::Full).unwrap();
    assert_relative_eq!(scalar(full), 0.25 * 14.0 / 3.0, epsilon = 1e-6);
    // A difference in frame 0 only is not seen.
    let first = series(&[9.3, -1.0, 2.0, 0.5]);
    let blind = global_position_loss(first.clone(), targ.clone(), GlobalPositionMode::Full);
    assert_eq!(scalar(blind.unwrap()), 0.0);
    // ... while PD's cumsum MSE sees it in every cumulative sum: 9² on each of 4 frames.
    assert_relative_eq!(scalar(cumsum_mse(first, targ)), 81.0, epsilon = 1e-4);

    // Part (history 253), pred = targ + δ: every change is off by 253·δ (§10), on T = 300.
    let targ: Vec<f32> = (0..300).map(|k| (k as f32 * 0.1).sin()).collect();
    let targ = series(&targ);
    let delta = 0.1_f64;
    let part = global_position_loss(
        targ.clone() + delta,
        targ.clone(),
        GlobalPositionMode::Part { history: 253 },
    )
    .unwrap();
    assert_relative_eq!(scalar(part), (253.0 * delta).powi(2), max_relative = 1e-4);
    let e = error(global_position_loss(
        targ.clone().narrow(2, 0, 254),
        targ.narrow(2, 0, 254),
        GlobalPositionMode::Part { history: 253 },
    ));
    assert!(
        e.contains("254 samples are too short (at least 255)"),
        "{e}"
    );
}

#[test]
fn cumsum_mse_integrates_a_constant_offset() {
    // δ = 1 on T = 3: cumulative offsets 1, 2, 3, MSE 14/3.
    let targ = series(&[0.0, 1.0, 2.0]);
    assert_relative_eq!(
        scalar(cumsum_mse(targ.clone() + 1.0, targ)),
        14.0 / 3.0,
        epsilon = 1e-6
    );
}

#[test]
fn polar_loss_weights_the_heading_by_kappa_and_averages_the_batch() {
    // Row 1: 1² + 2·0.5² = 1.5; row 2 exact; mean 0.75.
    let pred = t2(&[&[1.0, 0.5], &[0.2, 0.1]]);
    let targ = t2(&[&[0.0, 0.0], &[0.2, 0.1]]);
    assert_relative_eq!(scalar(polar_loss(pred, targ, 2.0)), 0.75, epsilon = 1e-6);
}

#[test]
fn quaternion_error_is_scale_and_sign_invariant() {
    let identity = t2(&[&[1.0, 0.0, 0.0, 0.0]]);
    // q̂ = 2·identity, or −identity: no error.
    assert_eq!(
        scalar(quaternion_multiplicative_error(
            t2(&[&[2.0, 0.0, 0.0, 0.0]]),
            identity.clone()
        )),
        0.0
    );
    assert_eq!(
        scalar(quaternion_multiplicative_error(
            t2(&[&[-1.0, 0.0, 0.0, 0.0]]),
            identity.clone()
        )),
        0.0
    );
    // A 60° turn about z against the identity: vec = (0, 0, sin 30°), mean |2·vec| = 1/3.
    let half = std::f32::consts::PI / 6.0;
    let turn = t2(&[&[half.cos(), 0.0, 0.0, half.sin()]]);
    assert_relative_eq!(
        scalar(quaternion_multiplicative_error(
            turn.clone() * 3.0,
            identity.clone()
        )),
        1.0 / 3.0,
        epsilon = 1e-6
    );
    // The same turn predicted for a target that has it: none.
    let e = scalar(quaternion_multiplicative_error(turn.clone(), turn));
    assert!(e.abs() < 1e-6, "{e}");
}

#[test]
fn kendall_loss_weights_each_term_by_its_log_variance() {
    // s = (ln 2, 0): MAE/2 + ln 2 + QME + 0 with MAE = (1 + 2 + 0)/3 = 1 and QME = 1/3.
    let half = std::f32::consts::PI / 6.0;
    let (total, mae, qme) = kendall_pose_loss(
        t2(&[&[1.0, -2.0, 0.0]]),
        t2(&[&[half.cos(), 0.0, 0.0, half.sin()]]),
        t2(&[&[0.0, 0.0, 0.0]]),
        t2(&[&[1.0, 0.0, 0.0, 0.0]]),
        Tensor::from_data([2f32.ln(), 0.0], &Device::flex()),
    );
    assert_relative_eq!(scalar(mae), 1.0, epsilon = 1e-6);
    assert_relative_eq!(scalar(qme), 1.0 / 3.0, epsilon = 1e-6);
    assert_relative_eq!(scalar(total), 0.5 + 2f64.ln() + 1.0 / 3.0, epsilon = 1e-6);

    // As a module its two log-variances start at 0 and are parameters.
    let device = Device::flex();
    let loss = BaselineLoss::new(LossKind::KendallPose, &device);
    assert_eq!(loss.num_params(), 2);
    let out = BaselineOutput::Pose {
        displacement: t2(&[&[1.0, -2.0, 0.0]]),
        rotation: t2(&[&[1.0, 0.0, 0.0, 0.0]]),
    };
    let target = Target::Pose {
        displacement: t2(&[&[0.0, 0.0, 0.0]]),
        rotation: t2(&[&[1.0, 0.0, 0.0, 0.0]]),
    };
    let scored = loss.forward(&out, &target, 0).unwrap();
    assert_relative_eq!(scalar(scored.total), 1.0, epsilon = 1e-6);
    let names: Vec<&str> = scored.parts.iter().map(|(n, _)| *n).collect();
    assert_eq!(
        names,
        ["mae", "qme", "log_var_displacement", "log_var_rotation"]
    );
}

#[test]
fn a_loss_refuses_outputs_and_targets_it_cannot_score() {
    let device = Device::flex();
    let mse_loss = BaselineLoss::new(LossKind::Mse, &device);
    let pose = BaselineOutput::Pose {
        displacement: t2(&[&[0.0, 0.0, 0.0]]),
        rotation: t2(&[&[1.0, 0.0, 0.0, 0.0]]),
    };
    let e = error(mse_loss.forward(&pose, &Target::Window(t2(&[&[0.0, 0.0, 0.0]])), 0));
    assert!(
        e.contains("cannot score a pose against a window value"),
        "{e}"
    );
    let window = BaselineOutput::Window {
        value: t2(&[&[0.0, 0.0, 0.0]]),
        log_std: None,
    };
    let e = error(mse_loss.forward(&window, &Target::Window(t2(&[&[0.0, 0.0]])), 0));
    assert!(
        e.contains("[1, 2]") && e.contains("[1, 3] (the prediction's)"),
        "{e}"
    );
}
