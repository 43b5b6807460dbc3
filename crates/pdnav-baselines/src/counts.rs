//! A baseline's size: trainable parameters per part, PyTorch's convention (what `sum(p.numel())`
//! counts: no BatchNorm running statistics, two LSTM bias vectors per gate), and FLOPs per
//! window, analytic from the configuration.

use burn::module::{ModuleVisitor, Param};
use burn::prelude::*;
use serde::Serialize;

use crate::config::{Architecture, BaselineConfig};
use crate::model::Baseline;
use crate::Result;

/// Parameters per part of a [`Baseline`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct ParameterCounts {
    pub network: usize,
    /// The loss's learnable log-variances (2 for the Kendall loss, else 0).
    pub loss: usize,
    pub total: usize,
}

impl ParameterCounts {
    pub fn new(network: usize, loss: usize) -> Self {
        Self {
            network,
            loss,
            total: network + loss,
        }
    }
}

/// The elements of `module`'s trainable tensors: burn's `num_params` also counts BatchNorm's
/// running mean and variance, which PyTorch keeps as buffers, not parameters.
pub fn trainable_params<M: Module>(module: &M) -> usize {
    let mut counter = Trainable::default();
    module.visit(&mut counter);
    counter.count
}

#[derive(Default)]
struct Trainable {
    /// The field names from the root to the tensor visited.
    path: Vec<String>,
    count: usize,
}

impl ModuleVisitor for Trainable {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.into());
    }

    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }

    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let buffer = matches!(
            self.path.last().map(String::as_str),
            Some("running_mean" | "running_var")
        );
        if !buffer {
            self.count += param.lazy_shape().num_elements();
        }
    }
}

impl BaselineConfig {
    /// Parameters per part, counted on a model built lazily (burn draws no weights until they
    /// are used, so even ResNet-101 costs nothing but the TCN's small weight-norm tensors).
    pub fn parameter_counts(&self) -> Result<ParameterCounts> {
        Ok(Baseline::new(self, &Device::flex())?.parameter_counts())
    }

    /// FLOPs of one window through the network at batch 1, counted as 2 × multiply-accumulates
    /// of the convolutions, linear layers, bilinear form and LSTM gate products (PyTorch FLOP
    /// counters' convention); normalisation, activations, pooling, bias additions and the
    /// LSTM's elementwise gate arithmetic are not counted. The PD paper's FLOPs column is 4× (the
    /// TCN's 16×) these (§0.4).
    pub fn window_flops(&self) -> Result<u64> {
        self.validate()?;
        Ok(self.network_flops() as u64)
    }

    /// [`Self::window_flops`] of a network whose fields are checked, in floating point: exact
    /// for any network pdnav builds, and without overflow for any configuration (the check
    /// against [`MAX_WINDOW_FLOPS`](crate::MAX_WINDOW_FLOPS) relies on it).
    pub(crate) fn network_flops(&self) -> f64 {
        let w = self.input.window;
        match &self.network {
            Architecture::RoninResnet(c) => c.flops(w, 1),
            Architecture::Tlio(c) => c.flops(w, 2),
            Architecture::RoninLstm(c) => c.flops(w),
            Architecture::RoninTcn(c) => c.flops(w),
            Architecture::Ionet(c) => c.flops(w),
            Architecture::Ionet6Dof(c) => c.flops(w),
            Architecture::Llio(c) => c.flops(w),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::BatchNormConfig;

    #[test]
    fn batch_norm_statistics_are_not_parameters() {
        let bn = BatchNormConfig::new(4).init(&Device::flex());
        // γ and β; burn counts the running mean and variance too.
        assert_eq!(trainable_params(&bn), 8);
        assert_eq!(bn.num_params(), 16);
    }
}
