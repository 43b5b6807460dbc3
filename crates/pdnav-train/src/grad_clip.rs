//! Gradient clipping by norm, over all gradients together or each on its own.
//!
//! The authors' Lightning `gradient_clip_val = 1.0` is `torch.nn.utils.clip_grad_norm_`: every
//! gradient is scaled by one factor `min(1, c / ‖g‖)`, `‖g‖` the norm of all gradients stacked,
//! which keeps the direction of the step. burn's `GradientClippingConfig::Norm` clips each
//! parameter's gradient by its own norm instead (the `parameter` scope, kept to reproduce runs
//! made with it).

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use crate::loss_value::scalar;
use crate::Result;

/// Which norm `clip` bounds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ClipScope {
    /// The norm of all gradients together (PyTorch's `clip_grad_norm_`, the authors').
    #[default]
    Global,
    /// Each parameter's gradient by its own norm (burn's `GradientClippingConfig::Norm`).
    Parameter,
}

/// Sum of squares of the gradients of a module's float parameters.
struct SquaredNorm<'a> {
    grads: &'a GradientsParams,
    total: Option<Tensor<1>>,
}

impl ModuleVisitor for SquaredNorm<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(param.id) {
            let squares = g.square().sum();
            self.total = Some(match self.total.take() {
                Some(t) => t.add(squares),
                None => squares,
            });
        }
    }
}

/// Multiplies every gradient of a module's float parameters by `factor`.
struct Scale<'a> {
    grads: &'a mut GradientsParams,
    factor: f64,
}

impl ModuleVisitor for Scale<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.remove::<D>(param.id) {
            self.grads.register(param.id, g.mul_scalar(self.factor));
        }
    }
}

/// Scales the gradients of `model` so that their global norm is at most `max_norm`; returns
/// the norm before clipping.
pub fn clip_global_norm<M: Module>(
    model: &M,
    grads: &mut GradientsParams,
    max_norm: f64,
) -> Result<f64> {
    let mut squares = SquaredNorm { grads, total: None };
    model.visit(&mut squares);
    let Some(total) = squares.total else {
        return Ok(0.0);
    };
    let norm = scalar(&total)?.sqrt();
    if norm > max_norm {
        // PyTorch's epsilon, so that a zero norm never divides.
        let factor = max_norm / (norm + 1e-6);
        model.visit(&mut Scale { grads, factor });
    }
    Ok(norm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::{Linear, LinearConfig};

    /// y = w·x + b with x = (3, 4): dy/dw = (3, 4), dy/db = 1, global norm √26.
    fn gradients() -> (Linear, GradientsParams) {
        let device = Device::flex().autodiff();
        let model: Linear = LinearConfig::new(2, 1).init(&device);
        let x = Tensor::<2>::from_data([[3.0f32, 4.0]], &device);
        let y = model.forward(x).sum();
        let grads = GradientsParams::from_grads(y.backward(), &model);
        (model, grads)
    }

    fn values<const D: usize>(grads: &GradientsParams, param: &Param<Tensor<D>>) -> Vec<f32> {
        grads
            .get::<D>(param.id)
            .unwrap()
            .into_data()
            .try_to_vec::<f32>()
            .unwrap()
    }

    #[test]
    fn one_factor_scales_every_gradient_to_the_global_bound() {
        let (model, mut grads) = gradients();
        let norm = clip_global_norm(&model, &mut grads, 1.0).unwrap();
        assert!((norm - 26f64.sqrt()).abs() < 1e-5, "{norm}");
        let s = 1.0 / 26f64.sqrt();
        let w = values(&grads, &model.weight);
        let b = values(&grads, model.bias.as_ref().unwrap());
        for (got, want) in w.iter().chain(&b).zip([3.0 * s, 4.0 * s, s]) {
            assert!((f64::from(*got) - want).abs() < 1e-5, "{w:?} {b:?}");
        }
    }

    #[test]
    fn gradients_within_the_bound_are_left_alone() {
        let (model, mut grads) = gradients();
        let norm = clip_global_norm(&model, &mut grads, 10.0).unwrap();
        assert!((norm - 26f64.sqrt()).abs() < 1e-5);
        assert_eq!(values(&grads, &model.weight), vec![3.0, 4.0]);
    }
}
