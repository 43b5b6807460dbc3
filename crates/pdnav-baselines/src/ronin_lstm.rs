//! RoNIN's `BilinearLSTMSeqNetwork` (§4): per sample, a bilinear form of the input with itself
//! appended to it, a stacked unidirectional [`Lstm`], and two linears (no activation between)
//! on the LSTM output concatenated with its input. Dense: one velocity per sample. Upstream
//! 216,620 parameters (2 outputs); PD's port 217,301 (3 outputs, LSTM dropout 0.1).

use burn::module::Param;
use burn::nn::{Initializer, Linear, LinearConfig};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use crate::lstm::Lstm;
use crate::{check_dropout, check_positive, Result, IMU_CHANNELS};

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RoninLstmConfig {
    /// Outputs of the bilinear form (upstream: 4 × input channels = 24).
    pub bilinear_features: usize,
    pub hidden: usize,
    pub layers: usize,
    /// PyTorch LSTM dropout between layers (0 upstream, 0.1 in PD's port).
    pub dropout: f64,
    /// Width between the two output linears (upstream: 5 × outputs).
    pub head_features: usize,
    pub outputs: usize,
}

impl RoninLstmConfig {
    pub(crate) fn validate(&self, field: &str) -> Result<()> {
        check_positive(&[
            (
                &format!("{field}.bilinear_features"),
                self.bilinear_features,
            ),
            (&format!("{field}.hidden"), self.hidden),
            (&format!("{field}.layers"), self.layers),
            (&format!("{field}.head_features"), self.head_features),
            (&format!("{field}.outputs"), self.outputs),
        ])?;
        check_dropout(&format!("{field}.dropout"), self.dropout)
    }

    /// Features per sample into the LSTM: the input and its bilinear form.
    fn mixed(&self) -> usize {
        IMU_CHANNELS.saturating_add(self.bilinear_features)
    }

    /// FLOPs (2·MAC) for a window of `window` samples.
    pub(crate) fn flops(&self, window: usize) -> f64 {
        let (bilinear, head) = (self.bilinear_features as f64, self.head_features as f64);
        let per_sample = bilinear * (IMU_CHANNELS * IMU_CHANNELS) as f64
            + (self.mixed() as f64 + self.hidden as f64) * head
            + head * self.outputs as f64;
        2.0 * per_sample * window as f64
            + Lstm::flops(self.mixed(), self.hidden, self.layers, false, window)
    }
}

/// PyTorch's `nn.Bilinear(n, n, m)` applied to (x, x): y_k = xᵀA_k x + b_k (burn has no
/// bilinear layer). `weight` is PyTorch's [m, n, n]; weight and bias are U(±1/√n).
#[derive(Module, Debug)]
pub struct Bilinear {
    pub weight: Param<Tensor<3>>,
    pub bias: Param<Tensor<1>>,
}

impl Bilinear {
    fn new(features: usize, outputs: usize, device: &Device) -> Self {
        let k = 1.0 / (features as f64).sqrt();
        let init = Initializer::Uniform { min: -k, max: k };
        Self {
            weight: init.init([outputs, features, features], device),
            bias: init.init([outputs], device),
        }
    }

    /// (N, n) → (N, m).
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let [m, n, _] = self.weight.dims();
        let rows = x.dims()[0];
        let outer =
            (x.clone().unsqueeze_dim::<3>(2) * x.unsqueeze_dim::<3>(1)).reshape([rows, n * n]);
        outer.matmul(self.weight.val().reshape([m, n * n]).transpose())
            + self.bias.val().reshape([1, m])
    }
}

/// (B, 6, T) → (B, outputs, T), every window from a zero state.
#[derive(Module, Debug)]
pub struct RoninLstm {
    pub bilinear: Bilinear,
    pub lstm: Lstm,
    pub linear1: Linear,
    pub linear2: Linear,
}

impl RoninLstm {
    pub(crate) fn new(cfg: &RoninLstmConfig, device: &Device) -> Self {
        Self {
            bilinear: Bilinear::new(IMU_CHANNELS, cfg.bilinear_features, device),
            lstm: Lstm::new(
                cfg.mixed(),
                cfg.hidden,
                cfg.layers,
                false,
                cfg.dropout,
                device,
            ),
            linear1: LinearConfig::new(cfg.mixed() + cfg.hidden, cfg.head_features).init(device),
            linear2: LinearConfig::new(cfg.head_features, cfg.outputs).init(device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let [b, c, t] = x.dims();
        let x = x.swap_dims(1, 2);
        let mix = self
            .bilinear
            .forward(x.clone().reshape([b * t, c]))
            .reshape([b, t, self.bilinear.bias.dims()[0]]);
        let u = Tensor::cat(vec![x, mix], 2);
        let h = self.lstm.forward(u.clone());
        let y = self
            .linear2
            .forward(self.linear1.forward(Tensor::cat(vec![u, h], 2)));
        y.swap_dims(1, 2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_is_the_quadratic_form() {
        let device = Device::flex();
        // m = 1, n = 2: A = [[1, 2], [3, 4]], b = 0.5; x = (1, −2): xᵀAx = 1 − 4 − 6 + 16 = 7.
        let layer = Bilinear {
            weight: Param::from_data([[[1.0, 2.0], [3.0, 4.0]]], &device),
            bias: Param::from_data([0.5], &device),
        };
        let y = layer.forward(Tensor::from_data([[1.0, -2.0]], &device));
        assert_eq!(y.into_data().try_to_vec::<f32>().unwrap(), [7.5]);
    }
}
