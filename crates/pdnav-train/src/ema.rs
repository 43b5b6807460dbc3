//! The exponential moving average of the weights, `ema ← d·ema + (1 − d)·θ` after every step.
//!
//! The average is kept as a second copy of the module without autodiff; its parameters carry the
//! trained module's ids, which is how each average finds its parameter.

use std::collections::HashMap;

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::prelude::*;

/// Flattened current values of the trained module's float parameters, by id.
struct Gather {
    values: HashMap<ParamId, Tensor<1>>,
}

impl ModuleVisitor for Gather {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let value = param.val();
        let n = value.shape().num_elements();
        self.values.insert(param.id, value.reshape([n]));
    }
}

struct Blend {
    values: HashMap<ParamId, Tensor<1>>,
    decay: f64,
}

impl ModuleMapper for Blend {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let Some(current) = self.values.remove(&param.id) else {
            return param;
        };
        let decay = self.decay;
        param.map(|avg| {
            let shape = avg.shape();
            avg.mul_scalar(decay)
                .add(current.reshape(shape).mul_scalar(1.0 - decay))
        })
    }
}

/// Moves `average` towards `model` (a module on the same inner device, e.g. `trained.valid()`).
pub fn update<M: Module>(average: M, model: &M, decay: f64) -> M {
    let mut gather = Gather {
        values: HashMap::new(),
    };
    model.visit(&mut gather);
    average.map(&mut Blend {
        values: gather.values,
        decay,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::{Linear, LinearConfig};

    #[test]
    fn blends_each_parameter_with_its_own_average() {
        let device = Device::flex();
        let model: Linear = LinearConfig::new(2, 1).init(&device);
        let average = model.clone();
        let shifted = model.clone().map(&mut Shift);
        let blended = update(average, &shifted, 0.75);
        let w0: Vec<f32> = model.weight.val().into_data().try_to_vec::<f32>().unwrap();
        let w1: Vec<f32> = blended
            .weight
            .val()
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
        for (a, b) in w0.iter().zip(&w1) {
            // 0.75·w + 0.25·(w + 4) = w + 1
            assert!((b - a - 1.0).abs() < 1e-6, "{a} {b}");
        }
    }

    struct Shift;
    impl ModuleMapper for Shift {
        fn map_float<const D: usize>(&mut self, p: Param<Tensor<D>>) -> Param<Tensor<D>> {
            p.map(|t| t.add_scalar(4.0))
        }
    }
}
