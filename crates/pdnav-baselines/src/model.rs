//! [`Baseline`]: a configuration's network and loss as one module, so that one optimiser trains
//! both (the Kendall log-variances with the 6-DoF IoNet, as PD's recipe does) and one file
//! saves both.

use burn::prelude::*;

use crate::config::BaselineConfig;
use crate::counts::{trainable_params, ParameterCounts};
use crate::loss::{BaselineLoss, LossOutput};
use crate::network::BaselineNetwork;
use crate::output::{BaselineOutput, Target};
use crate::Result;

#[derive(Module, Debug)]
pub struct Baseline {
    pub network: BaselineNetwork,
    pub loss: BaselineLoss,
}

impl Baseline {
    /// Fresh weights on `device` (an autodiff device to train: dropout and batch statistics are
    /// active there, as burn decides by the device).
    pub fn new(cfg: &BaselineConfig, device: &Device) -> Result<Self> {
        Ok(Self {
            network: BaselineNetwork::new(cfg, device)?,
            loss: BaselineLoss::new(cfg.loss, device),
        })
    }

    /// The network on windows `x` (B, 6, T); see [`BaselineNetwork::forward`].
    pub fn forward(&self, x: Tensor<3>) -> Result<BaselineOutput> {
        self.network.forward(x)
    }

    /// The configuration's loss of `output` against `target`, `epoch` being the 0-based epoch
    /// of the current training stage (see [`LossKind::GaussianNll`](crate::LossKind)).
    pub fn loss(
        &self,
        output: &BaselineOutput,
        target: &Target,
        epoch: usize,
    ) -> Result<LossOutput> {
        self.loss.forward(output, target, epoch)
    }

    /// Trainable parameters per part (BatchNorm running statistics are not parameters).
    pub fn parameter_counts(&self) -> ParameterCounts {
        ParameterCounts::new(self.network.num_params(), trainable_params(&self.loss))
    }
}
