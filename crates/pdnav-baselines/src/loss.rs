//! The baselines' training losses (§2-§7) as functions of tensors, and [`BaselineLoss`], the
//! one a configuration names, which holds the Kendall log-variances where its loss has them so
//! that one optimiser trains them with the network.

use burn::module::Param;
use burn::nn::Initializer;
use burn::prelude::*;

use crate::config::{GlobalPositionMode, LossKind};
use crate::output::{BaselineOutput, Target};
use crate::{Error, Result};

/// TLIO's floor on the predicted log σ: ln 1e-3.
pub const MIN_LOG_STD: f64 = -6.907_755_278_982_137;

/// Mean squared error over every element.
pub fn mse<const D: usize>(prediction: Tensor<D>, target: Tensor<D>) -> Tensor<1> {
    (prediction - target).powi_scalar(2).mean()
}

/// TLIO's `loss_distribution_diag`, averaged over batch and axes:
/// (d̂ − d)²/(2e^{2u'}) + u' with u' = max(u, [`MIN_LOG_STD`]). With `detach_log_std` (TLIO's
/// first epochs) u is a constant: the σ head gets no gradient and the mean's error is weighted
/// by e^{−2u}.
pub fn gaussian_nll(
    mean: Tensor<2>,
    log_std: Tensor<2>,
    target: Tensor<2>,
    detach_log_std: bool,
) -> Tensor<1> {
    let u = if detach_log_std {
        log_std.detach()
    } else {
        log_std
    }
    .clamp_min(MIN_LOG_STD);
    ((mean - target).powi_scalar(2) / (u.clone() * 2.0).exp() * 0.5 + u).mean()
}

/// RoNIN's `GlobalPosLoss` on dense (B, D, T) series: P = cumsum over time from the second
/// sample on (no dt, Q-R9); `Full` is MSE(P̂, P), `Part { history }` the MSE of
/// P_{j+history} − P_j, T − 1 − history terms per series.
pub fn global_position_loss(
    prediction: Tensor<3>,
    target: Tensor<3>,
    mode: GlobalPositionMode,
) -> Result<Tensor<1>> {
    same_shape("global position loss target", &prediction, &target)?;
    let steps = prediction.dims()[2];
    let positions = |v: Tensor<3>| v.narrow(2, 1, steps - 1).cumsum(2);
    let needed = match mode {
        GlobalPositionMode::Full => 2,
        GlobalPositionMode::Part { history } => history + 2,
    };
    if steps < needed {
        return Err(Error::InvalidInput(format!(
            "global position loss {mode:?}: series of {steps} samples are too short (at least \
             {needed})"
        )));
    }
    let (p_hat, p) = (positions(prediction), positions(target));
    Ok(match mode {
        GlobalPositionMode::Full => mse(p_hat, p),
        GlobalPositionMode::Part { history } => {
            let n = steps - 1 - history;
            let change = |p: Tensor<3>| p.clone().narrow(2, history, n) - p.narrow(2, 0, n);
            mse(change(p_hat), change(p))
        }
    })
}

/// PD's dense-velocity loss: MSE(cumsum ŷ, cumsum y) over all T samples of (B, D, T), no dt.
pub fn cumsum_mse(prediction: Tensor<3>, target: Tensor<3>) -> Tensor<1> {
    mse(prediction.cumsum(2), target.cumsum(2))
}

/// IONet's Eq. 20 averaged over the batch: (Δl̂ − Δl)² + κ(Δψ̂ − Δψ)², on (B, 2) = (Δl, Δψ).
pub fn polar_loss(prediction: Tensor<2>, target: Tensor<2>, kappa: f64) -> Tensor<1> {
    let e2 = (prediction - target).powi_scalar(2);
    let [b, _] = e2.dims();
    let weights = Tensor::<1>::from_data([1.0, kappa as f32], &e2.device()).reshape([1, 2]);
    (e2 * weights).sum() / b as f32
}

/// The quaternion multiplicative error of jpsml's loss: mean |2·vec(q̂/‖q̂‖ ⊗ q*)| over the
/// batch and the three vector components, on (B, 4) w, x, y, z quaternions. Zero when q̂ is q
/// up to scale and sign.
pub fn quaternion_multiplicative_error(prediction: Tensor<2>, target: Tensor<2>) -> Tensor<1> {
    let norm = prediction.clone().powi_scalar(2).sum_dim(1).sqrt();
    let a = prediction / norm;
    let c = |q: &Tensor<2>, k: usize| q.clone().narrow(1, k, 1);
    let (a0, a1, a2, a3) = (c(&a, 0), c(&a, 1), c(&a, 2), c(&a, 3));
    // b = conj(target) = (w, −x, −y, −z).
    let (b0, b1, b2, b3) = (
        c(&target, 0),
        -c(&target, 1),
        -c(&target, 2),
        -c(&target, 3),
    );
    let x = a0.clone() * b1.clone() + a1.clone() * b0.clone() + a2.clone() * b3.clone()
        - a3.clone() * b2.clone();
    let y = a0.clone() * b2.clone() - a1.clone() * b3.clone()
        + a2.clone() * b0.clone()
        + a3.clone() * b1.clone();
    let z = a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0;
    (Tensor::cat(vec![x, y, z], 1) * 2.0).abs().mean()
}

/// The Kendall homoscedastic pair of jpsml/PD:
/// e^{−s₁}·MAE(Δp) + s₁ + e^{−s₂}·QME(Δq) + s₂, `log_vars` = (s₁, s₂). Returns the total, the
/// MAE and the QME.
pub fn kendall_pose_loss(
    displacement: Tensor<2>,
    rotation: Tensor<2>,
    target_displacement: Tensor<2>,
    target_rotation: Tensor<2>,
    log_vars: Tensor<1>,
) -> (Tensor<1>, Tensor<1>, Tensor<1>) {
    let mae = (displacement - target_displacement).abs().mean();
    let qme = quaternion_multiplicative_error(rotation, target_rotation);
    let s1 = log_vars.clone().narrow(0, 0, 1);
    let s2 = log_vars.narrow(0, 1, 1);
    let total = (-s1.clone()).exp() * mae.clone() + s1 + (-s2.clone()).exp() * qme.clone() + s2;
    (total, mae, qme)
}

/// The value to minimise and its parts for logging.
#[derive(Clone, Debug)]
pub struct LossOutput {
    /// Shape `[1]`; call `backward()` on it.
    pub total: Tensor<1>,
    /// Detached terms that the total weights (empty for a plain loss): TLIO's and LLIO's
    /// `"mse"` of the mean; the Kendall loss's `"mae"`, `"qme"`, `"log_var_displacement"` and
    /// `"log_var_rotation"`.
    pub parts: Vec<(&'static str, Tensor<1>)>,
}

/// The loss of a configuration, with its learnable parameters.
#[derive(Module, Debug)]
pub struct BaselineLoss {
    /// The Kendall log-variances (s₁ displacement, s₂ rotation), 0 at init; `None` for the
    /// losses without parameters.
    pub log_vars: Option<Param<Tensor<1>>>,
    #[module(skip)]
    kind: LossKind,
}

impl BaselineLoss {
    pub fn new(kind: LossKind, device: &Device) -> Self {
        Self {
            log_vars: matches!(kind, LossKind::KendallPose)
                .then(|| Initializer::Zeros.init([2], device)),
            kind,
        }
    }

    pub fn kind(&self) -> LossKind {
        self.kind
    }

    /// The loss of `output` against `target`. `epoch` is the 0-based epoch of the current
    /// training stage; only TLIO's loss uses it (the detached-σ phase).
    pub fn forward(
        &self,
        output: &BaselineOutput,
        target: &Target,
        epoch: usize,
    ) -> Result<LossOutput> {
        let plain = |total| LossOutput {
            total,
            parts: vec![],
        };
        Ok(match (self.kind, output, target) {
            (LossKind::Mse, BaselineOutput::Window { value, .. }, Target::Window(t)) => {
                same_shape("target", value, t)?;
                plain(mse(value.clone(), t.clone()))
            }
            (LossKind::Mse, BaselineOutput::Dense(y), Target::Dense(t)) => {
                same_shape("target", y, t)?;
                plain(mse(y.clone(), t.clone()))
            }
            (
                LossKind::GaussianNll { detached_epochs },
                BaselineOutput::Window {
                    value,
                    log_std: Some(u),
                },
                Target::Window(t),
            ) => {
                same_shape("target", value, t)?;
                LossOutput {
                    total: gaussian_nll(
                        value.clone(),
                        u.clone(),
                        t.clone(),
                        epoch < detached_epochs,
                    ),
                    parts: vec![("mse", mse(value.clone(), t.clone()).detach())],
                }
            }
            (LossKind::GlobalPosition { mode }, BaselineOutput::Dense(y), Target::Dense(t)) => {
                plain(global_position_loss(y.clone(), t.clone(), mode)?)
            }
            (LossKind::CumsumMse, BaselineOutput::Dense(y), Target::Dense(t)) => {
                same_shape("target", y, t)?;
                plain(cumsum_mse(y.clone(), t.clone()))
            }
            (
                LossKind::Polar { kappa },
                BaselineOutput::Window { value, .. },
                Target::Window(t),
            ) => {
                same_shape("target", value, t)?;
                if value.dims()[1] != 2 {
                    return Err(Error::ShapeMismatch {
                        tensor: "polar prediction".into(),
                        expected: "(_, 2)".into(),
                        actual: value.dims().to_vec(),
                    });
                }
                plain(polar_loss(value.clone(), t.clone(), kappa))
            }
            (
                LossKind::KendallPose,
                BaselineOutput::Pose {
                    displacement,
                    rotation,
                },
                Target::Pose {
                    displacement: td,
                    rotation: tr,
                },
            ) => {
                same_shape("target displacement", displacement, td)?;
                same_shape("target rotation", rotation, tr)?;
                let log_vars = self.log_vars.as_ref().map(Param::val).ok_or_else(|| {
                    Error::InvalidInput("the Kendall loss has no log-variances".into())
                })?;
                let (total, mae, qme) = kendall_pose_loss(
                    displacement.clone(),
                    rotation.clone(),
                    td.clone(),
                    tr.clone(),
                    log_vars.clone(),
                );
                let log_vars = log_vars.detach();
                LossOutput {
                    total,
                    parts: vec![
                        ("mae", mae.detach()),
                        ("qme", qme.detach()),
                        ("log_var_displacement", log_vars.clone().narrow(0, 0, 1)),
                        ("log_var_rotation", log_vars.narrow(0, 1, 1)),
                    ],
                }
            }
            (kind, output, target) => {
                return Err(Error::InvalidInput(format!(
                    "loss {kind:?} cannot score {} against {}",
                    output.kind(),
                    target.kind()
                )))
            }
        })
    }
}

/// `Err` unless `target` has the shape of `prediction`.
fn same_shape<const D: usize>(
    what: &str,
    prediction: &Tensor<D>,
    target: &Tensor<D>,
) -> Result<()> {
    if prediction.dims() == target.dims() {
        Ok(())
    } else {
        Err(Error::ShapeMismatch {
            tensor: what.into(),
            expected: format!("{:?} (the prediction's)", prediction.dims()),
            actual: target.dims().to_vec(),
        })
    }
}
