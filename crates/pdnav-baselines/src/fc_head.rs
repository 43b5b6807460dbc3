//! The fully connected head of RoNIN's ResNet (`FCOutputModule`) and TLIO's (`FcBlock`), which
//! are the same layers: a 1×1 transition convolution with BatchNorm and no ReLU, then flatten →
//! Linear, ReLU, Dropout → Linear, ReLU, Dropout → Linear. Linears are N(0, 0.01) with zero
//! bias, the transition kaiming-normal, as upstream's `_initialize`.

use burn::nn::conv::Conv1d;
use burn::nn::{BatchNorm, Dropout, DropoutConfig, Initializer, Linear};
use burn::prelude::*;
use burn::tensor::activation::relu;
use serde::{Deserialize, Serialize};

use crate::resnet1d::{batch_norm, conv};
use crate::{check_dropout, check_positive, Result};

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FcHeadConfig {
    /// Channels of the transition convolution (128).
    pub trans_planes: usize,
    /// Width of the two hidden linears (512; 1024 in PD's ResNet-101, Q-R5).
    pub fc_dim: usize,
    pub dropout: f64,
    pub outputs: usize,
}

impl FcHeadConfig {
    pub(crate) fn validate(&self, field: &str) -> Result<()> {
        check_positive(&[
            (&format!("{field}.trans_planes"), self.trans_planes),
            (&format!("{field}.fc_dim"), self.fc_dim),
            (&format!("{field}.outputs"), self.outputs),
        ])?;
        check_dropout(&format!("{field}.dropout"), self.dropout)
    }

    /// A head on `planes` × `length` trunk features.
    pub(crate) fn init(&self, planes: usize, length: usize, device: &Device) -> FcHead {
        let flat = self.trans_planes * length;
        FcHead {
            transition: conv(planes, self.trans_planes, 1, 1, 0, device),
            transition_bn: batch_norm(self.trans_planes, device),
            fc1: small_linear(flat, self.fc_dim, device),
            fc2: small_linear(self.fc_dim, self.fc_dim, device),
            fc3: small_linear(self.fc_dim, self.outputs, device),
            dropout: DropoutConfig::new(self.dropout).init(),
        }
    }

    /// FLOPs (2·MAC) for trunk features of `planes` × `length`.
    pub(crate) fn flops(&self, planes: f64, length: usize) -> f64 {
        let (trans, fc, length) = (self.trans_planes as f64, self.fc_dim as f64, length as f64);
        let macs =
            length * trans * planes + trans * length * fc + fc * fc + fc * self.outputs as f64;
        2.0 * macs
    }
}

/// A linear layer initialised N(0, 0.01) with zero bias.
fn small_linear(d_in: usize, d_out: usize, device: &Device) -> Linear {
    Linear {
        weight: Initializer::Normal {
            mean: 0.0,
            std: 0.01,
        }
        .init([d_in, d_out], device),
        bias: Some(Initializer::Zeros.init([d_out], device)),
    }
}

/// (B, planes, length) → (B, outputs).
#[derive(Module, Debug)]
pub struct FcHead {
    pub transition: Conv1d,
    pub transition_bn: BatchNorm,
    pub fc1: Linear,
    pub fc2: Linear,
    pub fc3: Linear,
    pub dropout: Dropout,
}

impl FcHead {
    pub fn forward(&self, x: Tensor<3>) -> Tensor<2> {
        let x = self.transition_bn.forward(self.transition.forward(x));
        let [b, c, l] = x.dims();
        let x = x.reshape([b, c * l]);
        let x = self.dropout.forward(relu(self.fc1.forward(x)));
        let x = self.dropout.forward(relu(self.fc2.forward(x)));
        self.fc3.forward(x)
    }
}
