//! The ResNet-1D trunk shared by RoNIN's ResNet and TLIO (§3 rows 1-6, §6.2): a Conv1d k7 s2
//! stem with BatchNorm, ReLU and max-pool k3 s2, then groups of [`BasicBlock1d`]s of doubling
//! width, every group after the first halving the length. Convolutions have no bias and are
//! initialised kaiming-normal (fan_out, ReLU gain) as upstream's `_initialize`; BatchNorm is
//! PyTorch's default (eps 1e-5, momentum 0.1, weight 1, bias 0).

use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::pool::{MaxPool1d, MaxPool1dConfig};
use burn::nn::{BatchNorm, BatchNormConfig, Initializer, PaddingConfig1d};
use burn::prelude::*;
use burn::tensor::activation::relu;
use serde::{Deserialize, Serialize};

use crate::{check_positive, invalid, Result, IMU_CHANNELS};

/// The stem convolution's kernel (stride 2, padding 3).
const STEM_KERNEL: usize = 7;

/// The trunk's shape.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ResnetConfig {
    /// BasicBlocks per group: [2, 2, 2, 2] is ResNet-18, [3, 4, 23, 3] RoNIN's BasicBlock
    /// "ResNet-101".
    pub blocks: Vec<usize>,
    /// Channels of the stem and the first group; group g has `base_planes`·2^g.
    pub base_planes: usize,
    /// Kernel of the block convolutions (odd, padded by kernel/2).
    pub kernel: usize,
}

impl ResnetConfig {
    pub(crate) fn validate(&self, field: &str) -> Result<()> {
        check_positive(&[(&format!("{field}.base_planes"), self.base_planes)])?;
        if self.blocks.is_empty() || self.blocks.contains(&0) || self.blocks.len() > 16 {
            return Err(invalid(format!(
                "{field}.blocks must list 1 to 16 groups, each of at least one block, got {:?}",
                self.blocks
            )));
        }
        if self.kernel.is_multiple_of(2) {
            return Err(invalid(format!(
                "{field}.kernel must be odd, got {}",
                self.kernel
            )));
        }
        Ok(())
    }

    /// Channels out of the last group.
    pub fn out_planes(&self) -> usize {
        self.planes(self.blocks.len() - 1)
    }

    fn planes(&self, group: usize) -> usize {
        self.base_planes << group
    }

    /// The length out of the trunk for `window` samples (computed, not RoNIN's `window//32+1`,
    /// which is wrong for multiples of 32: Q-R6).
    pub fn out_length(&self, window: usize) -> usize {
        (0..self.blocks.len()).fold(halved(window), |l, _| halved(l))
    }

    /// Channels out of the last group, in floating point (for [`Self::flops`]).
    pub(crate) fn out_planes_f64(&self) -> f64 {
        self.base_planes as f64 * 2f64.powi(self.blocks.len() as i32 - 1)
    }

    /// FLOPs (2·MAC) of the convolutions for one window, in floating point so that no size
    /// overflows (the first block of a group may downsample; the others are alike).
    pub(crate) fn flops(&self, window: usize) -> f64 {
        let mut length = halved(window);
        let base = self.base_planes as f64;
        let kernel = self.kernel as f64;
        let mut macs = length as f64 * base * (IMU_CHANNELS * STEM_KERNEL) as f64;
        length = halved(length);
        let mut planes_in = base;
        for (group, &blocks) in self.blocks.iter().enumerate() {
            let planes = base * 2f64.powi(group as i32);
            let out = halved_if(length, block_stride(group, 0) == 2);
            let (first, rest) = (out as f64, (blocks - 1) as f64 * out as f64);
            macs += first * planes * (planes_in + planes) * kernel;
            if block_stride(group, 0) != 1 || planes_in != planes {
                macs += first * planes * planes_in;
            }
            macs += rest * planes * 2.0 * planes * kernel;
            (length, planes_in) = (out, planes);
        }
        2.0 * macs
    }

    pub(crate) fn init(&self, device: &Device) -> Resnet1d {
        let mut planes_in = self.base_planes;
        let groups = self
            .blocks
            .iter()
            .enumerate()
            .map(|(group, &blocks)| {
                let planes = self.planes(group);
                (0..blocks)
                    .map(|block| {
                        let b = BasicBlock1d::new(
                            planes_in,
                            planes,
                            self.kernel,
                            block_stride(group, block),
                            device,
                        );
                        planes_in = planes;
                        b
                    })
                    .collect()
            })
            .collect();
        Resnet1d {
            stem: conv(
                IMU_CHANNELS,
                self.base_planes,
                STEM_KERNEL,
                2,
                STEM_KERNEL / 2,
                device,
            ),
            stem_bn: batch_norm(self.base_planes, device),
            pool: MaxPool1dConfig::new(3)
                .with_stride(2)
                .with_padding(PaddingConfig1d::Explicit(1, 1))
                .init(),
            groups,
        }
    }
}

/// The first block of every group after the first halves the length.
fn block_stride(group: usize, block: usize) -> usize {
    if group > 0 && block == 0 {
        2
    } else {
        1
    }
}

/// The length after a stride-2 layer of odd kernel k padded by k/2: ⌊(L − 1)/2⌋ + 1.
fn halved(length: usize) -> usize {
    length.saturating_sub(1) / 2 + 1
}

fn halved_if(length: usize, stride_2: bool) -> usize {
    if stride_2 {
        halved(length)
    } else {
        length
    }
}

/// A bias-free convolution, kaiming-normal (fan_out, gain √2) as RoNIN's and TLIO's.
pub(crate) fn conv(
    c_in: usize,
    c_out: usize,
    kernel: usize,
    stride: usize,
    padding: usize,
    device: &Device,
) -> Conv1d {
    Conv1dConfig::new(c_in, c_out, kernel)
        .with_stride(stride)
        .with_padding(PaddingConfig1d::Explicit(padding, padding))
        .with_bias(false)
        .with_initializer(Initializer::KaimingNormal {
            gain: std::f64::consts::SQRT_2,
            fan_out_only: true,
        })
        .init(device)
}

/// PyTorch's default BatchNorm1d (burn's running variance is the biased batch variance,
/// PyTorch's the unbiased one: n/(n − 1) apart, under 0.5 % from 200 values per channel on).
pub(crate) fn batch_norm(channels: usize, device: &Device) -> BatchNorm {
    BatchNormConfig::new(channels)
        .with_epsilon(1e-5)
        .with_momentum(0.1)
        .init(device)
}

/// conv k → BN → ReLU → conv k → BN, plus the input (through a 1×1 convolution and BN where
/// the stride or the width changes), then ReLU.
#[derive(Module, Debug)]
pub struct BasicBlock1d {
    pub conv1: Conv1d,
    pub bn1: BatchNorm,
    pub conv2: Conv1d,
    pub bn2: BatchNorm,
    pub downsample: Option<Downsample>,
}

/// The shortcut's 1×1 strided convolution and BatchNorm.
#[derive(Module, Debug)]
pub struct Downsample {
    pub conv: Conv1d,
    pub bn: BatchNorm,
}

impl BasicBlock1d {
    fn new(c_in: usize, c_out: usize, kernel: usize, stride: usize, device: &Device) -> Self {
        Self {
            conv1: conv(c_in, c_out, kernel, stride, kernel / 2, device),
            bn1: batch_norm(c_out, device),
            conv2: conv(c_out, c_out, kernel, 1, kernel / 2, device),
            bn2: batch_norm(c_out, device),
            downsample: (stride != 1 || c_in != c_out).then(|| Downsample {
                conv: conv(c_in, c_out, 1, stride, 0, device),
                bn: batch_norm(c_out, device),
            }),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let out = relu(self.bn1.forward(self.conv1.forward(x.clone())));
        let out = self.bn2.forward(self.conv2.forward(out));
        let identity = match &self.downsample {
            Some(d) => d.bn.forward(d.conv.forward(x)),
            None => x,
        };
        relu(out + identity)
    }
}

/// The trunk: (B, 6, T) → (B, out_planes, out_length).
#[derive(Module, Debug)]
pub struct Resnet1d {
    pub stem: Conv1d,
    pub stem_bn: BatchNorm,
    pub pool: MaxPool1d,
    pub groups: Vec<Vec<BasicBlock1d>>,
}

impl Resnet1d {
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let x = relu(self.stem_bn.forward(self.stem.forward(x)));
        self.groups
            .iter()
            .flatten()
            .fold(self.pool.forward(x), |x, block| block.forward(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(blocks: Vec<usize>) -> ResnetConfig {
        ResnetConfig {
            blocks,
            base_planes: 64,
            kernel: 3,
        }
    }

    #[test]
    fn lengths_follow_the_spec_chains() {
        // §10: 100/50/50/25/13/7 at T = 200 and 50/25/25/13/7/4 at T = 100, ending at 7 and 4.
        let c = config(vec![2, 2, 2, 2]);
        assert_eq!(c.out_length(200), 7);
        assert_eq!(c.out_length(100), 4);
        // A multiple of 32, where RoNIN's window//32+1 would say 9: ⌈256/64⌉ = 8 (Q-R6).
        assert_eq!(c.out_length(256), 8);
        let trunk = ResnetConfig {
            base_planes: 4,
            ..config(vec![1, 1, 1, 1])
        }
        .init(&Device::flex());
        let y = trunk.forward(Tensor::zeros([1, 6, 100], &Device::flex()));
        assert_eq!(y.dims(), [1, 32, 4]);
    }
}
