//! RoNIN's `TCNSeqNetwork` (§5, after locuslab's TCN): causal dilated [`TemporalBlock`]s, block
//! i dilated by 2^i, then Dropout and a 1×1 output convolution. Dense and strictly causal, with
//! a receptive field of 1 + 2(k − 1)(2^blocks − 1) samples (253 for six blocks of kernel 3).
//! Upstream 540,488 parameters; PD's port, six blocks of 64 channels, 138,517.

use burn::module::Param;
use burn::nn::conv::Conv1d;
use burn::nn::{Dropout, DropoutConfig, Initializer, PRelu, PReluConfig, PaddingConfig1d};
use burn::prelude::*;
use burn::tensor::module::conv1d;
use burn::tensor::ops::ConvOptions;
use burn::tensor::Distribution;
use serde::{Deserialize, Serialize};

use crate::{check_dropout, check_positive, invalid, Result, IMU_CHANNELS};

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RoninTcnConfig {
    /// Channels of each block (upstream `[32, 64, 128, 256, 72, 36]`; PD `[64; 6]`).
    pub channels: Vec<usize>,
    pub kernel: usize,
    pub dropout: f64,
    pub outputs: usize,
}

impl RoninTcnConfig {
    pub(crate) fn validate(&self, field: &str) -> Result<()> {
        check_positive(&[
            (&format!("{field}.kernel"), self.kernel),
            (&format!("{field}.outputs"), self.outputs),
        ])?;
        if self.channels.is_empty() || self.channels.contains(&0) || self.channels.len() > 16 {
            return Err(invalid(format!(
                "{field}.channels must list 1 to 16 blocks of at least one channel, got {:?}",
                self.channels
            )));
        }
        check_dropout(&format!("{field}.dropout"), self.dropout)
    }

    /// How many samples back an output sees, itself included.
    pub fn receptive_field(&self) -> usize {
        1 + 2 * (self.kernel - 1) * ((1 << self.channels.len()) - 1)
    }

    /// FLOPs (2·MAC) for a window of `window` samples. Each dilated convolution is counted as
    /// run: over the window padded on both sides, `window + (k − 1)·d` outputs before the chomp.
    pub(crate) fn flops(&self, window: usize) -> f64 {
        let (window, kernel) = (window as f64, self.kernel as f64);
        let mut c_in = IMU_CHANNELS as f64;
        let mut macs = 0.0;
        for (i, &c) in self.channels.iter().enumerate() {
            let c = c as f64;
            let computed = window + (kernel - 1.0) * 2f64.powi(i as i32);
            macs += computed * c * (c_in + c) * kernel;
            if c_in != c {
                macs += window * c * c_in;
            }
            c_in = c;
        }
        macs += window * self.outputs as f64 * c_in;
        2.0 * macs
    }
}

/// A dilated causal convolution under PyTorch's `weight_norm` (dim 0): W = g·v/‖v‖, the norm
/// per output channel (burn has no weight normalisation). Padded by (k − 1)·d on both sides
/// and chomped on the right, as upstream. v and the bias are PyTorch's default Conv1d draw and
/// g = ‖v‖, the effective init (upstream's N(0, 0.01) draw on the weight has no effect, Q-R8).
#[derive(Module, Debug)]
pub struct WeightNormConv1d {
    /// g, [C_out, 1, 1].
    pub weight_g: Param<Tensor<3>>,
    /// v, [C_out, C_in, k].
    pub weight_v: Param<Tensor<3>>,
    pub bias: Param<Tensor<1>>,
    pub dilation: usize,
}

impl WeightNormConv1d {
    fn new(c_in: usize, c_out: usize, kernel: usize, dilation: usize, device: &Device) -> Self {
        let bound = 1.0 / ((c_in * kernel) as f64).sqrt();
        let v = Tensor::<3>::random(
            [c_out, c_in, kernel],
            Distribution::Uniform(-bound, bound),
            device,
        );
        Self {
            weight_g: Param::from_tensor(channel_norm(v.clone())),
            weight_v: Param::from_tensor(v),
            bias: Initializer::Uniform {
                min: -bound,
                max: bound,
            }
            .init([c_out], device),
            dilation,
        }
    }

    /// (B, C_in, T) → (B, C_out, T), output t seeing inputs t − (k − 1)·d … t.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let v = self.weight_v.val();
        let kernel = v.dims()[2];
        let weight = v.clone() * (self.weight_g.val() / channel_norm(v));
        let length = x.dims()[2];
        let pad = (kernel - 1) * self.dilation;
        let y = conv1d(
            x,
            weight,
            Some(self.bias.val()),
            ConvOptions::new([1], [pad], [self.dilation], 1),
        );
        y.narrow(2, 0, length)
    }
}

/// ‖v‖ over everything but the output channel, [C_out, 1, 1].
fn channel_norm(v: Tensor<3>) -> Tensor<3> {
    v.powi_scalar(2).sum_dims(&[1, 2]).sqrt()
}

/// A 1×1 convolution with its own weight and bias initialisers.
fn pointwise(
    c_in: usize,
    c_out: usize,
    weight: Initializer,
    bias: Initializer,
    device: &Device,
) -> Conv1d {
    Conv1d {
        weight: weight.init([c_out, c_in, 1], device),
        bias: Some(bias.init([c_out], device)),
        stride: 1,
        kernel_size: 1,
        dilation: 1,
        groups: 1,
        padding: PaddingConfig1d::Valid,
    }
}

/// `Dropout(PReLU(conv1(x)))` → `Dropout(PReLU(conv2(·)))`, plus x (through a 1×1 convolution
/// where the width changes), then PReLU. Each PReLU has one parameter, 0.25 at init.
#[derive(Module, Debug)]
pub struct TemporalBlock {
    pub conv1: WeightNormConv1d,
    pub prelu1: PRelu,
    pub conv2: WeightNormConv1d,
    pub prelu2: PRelu,
    pub downsample: Option<Conv1d>,
    pub prelu: PRelu,
    pub dropout: Dropout,
}

impl TemporalBlock {
    fn new(
        c_in: usize,
        c_out: usize,
        kernel: usize,
        dilation: usize,
        dropout: f64,
        device: &Device,
    ) -> Self {
        let prelu = || PReluConfig::new().init(device);
        let bound = 1.0 / (c_in as f64).sqrt();
        Self {
            conv1: WeightNormConv1d::new(c_in, c_out, kernel, dilation, device),
            prelu1: prelu(),
            conv2: WeightNormConv1d::new(c_out, c_out, kernel, dilation, device),
            prelu2: prelu(),
            downsample: (c_in != c_out).then(|| {
                pointwise(
                    c_in,
                    c_out,
                    Initializer::Normal {
                        mean: 0.0,
                        std: 0.01,
                    },
                    Initializer::Uniform {
                        min: -bound,
                        max: bound,
                    },
                    device,
                )
            }),
            prelu: prelu(),
            dropout: DropoutConfig::new(dropout).init(),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let y = self
            .dropout
            .forward(self.prelu1.forward(self.conv1.forward(x.clone())));
        let y = self
            .dropout
            .forward(self.prelu2.forward(self.conv2.forward(y)));
        let residual = match &self.downsample {
            Some(conv) => conv.forward(x),
            None => x,
        };
        self.prelu.forward(y + residual)
    }
}

/// (B, 6, T) → (B, outputs, T).
#[derive(Module, Debug)]
pub struct RoninTcn {
    pub blocks: Vec<TemporalBlock>,
    pub dropout: Dropout,
    /// 1×1, weight N(0, 0.01), bias N(0, 0.001).
    pub output: Conv1d,
}

impl RoninTcn {
    pub(crate) fn new(cfg: &RoninTcnConfig, device: &Device) -> Self {
        let mut c_in = IMU_CHANNELS;
        let blocks = cfg
            .channels
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                let block = TemporalBlock::new(c_in, c, cfg.kernel, 1 << i, cfg.dropout, device);
                c_in = c;
                block
            })
            .collect();
        let normal = |std| Initializer::Normal { mean: 0.0, std };
        Self {
            blocks,
            dropout: DropoutConfig::new(cfg.dropout).init(),
            output: pointwise(c_in, cfg.outputs, normal(0.01), normal(0.001), device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let y = self.blocks.iter().fold(x, |x, block| block.forward(x));
        self.output.forward(self.dropout.forward(y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn upstream() -> RoninTcnConfig {
        RoninTcnConfig {
            channels: vec![32, 64, 128, 256, 72, 36],
            kernel: 3,
            dropout: 0.2,
            outputs: 2,
        }
    }

    #[test]
    fn an_impulse_reaches_exactly_the_receptive_field_and_never_the_past() {
        assert_eq!(upstream().receptive_field(), 253);
        // Three blocks reach 1 + 2·2·(1 + 2 + 4) = 29 samples; at six the farthest of the 253
        // is reached through twelve taps' product, below f32 resolution of the output.
        let cfg = RoninTcnConfig {
            channels: vec![4, 4, 4],
            ..upstream()
        };
        assert_eq!(cfg.receptive_field(), 29);
        let device = Device::flex();
        let tcn = RoninTcn::new(&cfg, &device);
        let length = 60;
        let zero = tcn.forward(Tensor::zeros([1, 6, length], &device));
        // Which outputs an impulse of 100 on channel 0 at `t` changes.
        let changed = |t: usize| -> Vec<bool> {
            let mut x = vec![0.0_f32; 6 * length];
            x[t] = 100.0;
            let x = Tensor::<1>::from_data(x.as_slice(), &device).reshape([1, 6, length]);
            let d: Vec<f32> = (tcn.forward(x) - zero.clone())
                .abs()
                .sum_dim(1)
                .into_data()
                .try_to_vec()
                .unwrap();
            d.iter().map(|&v| v > 0.0).collect()
        };
        let from_start = changed(0);
        assert!(from_start[..29].iter().all(|&c| c), "{from_start:?}");
        assert!(from_start[29..].iter().all(|&c| !c), "{from_start:?}");
        let later = changed(20);
        assert!(later[..20].iter().all(|&c| !c) && later[20], "{later:?}");
    }

    #[test]
    fn weight_norm_starts_at_the_drawn_weight() {
        let device = Device::flex();
        let conv = WeightNormConv1d::new(4, 3, 3, 2, &device);
        let v = conv.weight_v.val();
        let w = v.clone() * (conv.weight_g.val() / channel_norm(v.clone()));
        let gap: f32 = (w - v).abs().max().into_scalar();
        assert!(gap < 1e-6, "{gap}");
        // 3 g + 3·4·3 v + 3 biases.
        assert_eq!(conv.num_params(), 3 + 36 + 3);
    }
}
