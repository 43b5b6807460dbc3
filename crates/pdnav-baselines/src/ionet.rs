//! The two IoNets: the original IONet (Chen et al. 2018, §2.1), a stacked bidirectional LSTM
//! on the raw body-frame window with a linear readout to the polar vector (Δl, Δψ), 302,978
//! parameters by PyTorch's count (per layer and direction 4h·(in + h) weights and 8h biases:
//! 2·39,936 for layer 1, 2·111,360 for layer 2 on both directions' 192 features, 386 for the
//! readout; Keras' single bias per gate gives 301,442); and the 6-DoF two-stream network (jpsml, §2.2) that PD ported (§2.3): per
//! stream (gyro, acc) two valid Conv1d k11 and a max-pool, the streams concatenated into a
//! 2-layer BiLSTM, and a displacement and a quaternion head, 1,161,735 parameters in PD's form.

use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::pool::{MaxPool1d, MaxPool1dConfig};
use burn::nn::{Dropout, DropoutConfig, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;
use serde::{Deserialize, Serialize};

use crate::config::ChannelOrder;
use crate::lstm::Lstm;
use crate::{check_dropout, check_positive, invalid, Result, IMU_CHANNELS};

/// Components of one IMU triplet.
const AXES: usize = 3;

/// Which BiLSTM outputs summarise the window.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum BiLstmReadout {
    /// Keras' final states: the forward direction's output at T − 1 with the backward one's at
    /// t = 0, each having seen the whole window.
    FinalStates,
    /// PD's `out[:, T − 1, :]`, whose backward half has seen one step (Q-P2).
    LastStep,
}

impl BiLstmReadout {
    /// (B, T, 2h) → (B, 2h).
    fn apply(self, out: Tensor<3>) -> Tensor<2> {
        let [b, t, f] = out.dims();
        let last = out.clone().narrow(1, t - 1, 1);
        let read = match self {
            BiLstmReadout::LastStep => last,
            BiLstmReadout::FinalStates => Tensor::cat(
                vec![
                    last.narrow(2, 0, f / 2),
                    out.narrow(1, 0, 1).narrow(2, f / 2, f / 2),
                ],
                2,
            ),
        };
        read.reshape([b, f])
    }
}

/// The original IONet.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IonetConfig {
    /// Units per direction (96; the OxIOD paper's DeepIO 128).
    pub hidden: usize,
    pub layers: usize,
    /// After every BiLSTM layer, as jpsml places it (the paper names the rate only).
    pub dropout: f64,
    pub outputs: usize,
    pub readout: BiLstmReadout,
}

impl IonetConfig {
    pub(crate) fn validate(&self, field: &str) -> Result<()> {
        check_positive(&[
            (&format!("{field}.hidden"), self.hidden),
            (&format!("{field}.layers"), self.layers),
            (&format!("{field}.outputs"), self.outputs),
        ])?;
        check_dropout(&format!("{field}.dropout"), self.dropout)
    }

    /// FLOPs (2·MAC) for a window of `window` samples.
    pub(crate) fn flops(&self, window: usize) -> f64 {
        Lstm::flops(IMU_CHANNELS, self.hidden, self.layers, true, window)
            + 4.0 * self.hidden as f64 * self.outputs as f64
    }
}

/// (B, 6, T) → (B, outputs).
#[derive(Module, Debug)]
pub struct Ionet {
    pub lstm: Lstm,
    pub dropout: Dropout,
    pub linear: Linear,
    #[module(skip)]
    readout: BiLstmReadout,
}

impl Ionet {
    pub(crate) fn new(cfg: &IonetConfig, device: &Device) -> Self {
        Self {
            lstm: Lstm::new(
                IMU_CHANNELS,
                cfg.hidden,
                cfg.layers,
                true,
                cfg.dropout,
                device,
            ),
            dropout: DropoutConfig::new(cfg.dropout).init(),
            linear: LinearConfig::new(2 * cfg.hidden, cfg.outputs).init(device),
            readout: cfg.readout,
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<2> {
        let out = self.dropout.forward(self.lstm.forward(x.swap_dims(1, 2)));
        self.linear.forward(self.readout.apply(out))
    }
}

/// The 6-DoF IoNet.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Ionet6DofConfig {
    /// Channels of each stream's two convolutions (128).
    pub conv_channels: usize,
    /// Kernel of the valid convolutions (11).
    pub kernel: usize,
    /// Max-pool kernel and stride (3).
    pub pool: usize,
    /// BiLSTM units per direction (128), two layers.
    pub hidden: usize,
    /// After each BiLSTM layer.
    pub dropout: f64,
    /// ReLU after each convolution: PD's port adds them, jpsml's Keras model has none (Q-P2).
    pub conv_relu: bool,
    pub readout: BiLstmReadout,
}

/// BiLSTM layers of the 6-DoF IoNet.
const IONET6DOF_LSTM_LAYERS: usize = 2;
/// Outputs of the two heads: displacement xyz and quaternion wxyz.
const DISPLACEMENT: usize = 3;
const QUATERNION: usize = 4;

impl Ionet6DofConfig {
    pub(crate) fn validate(&self, field: &str, window: usize) -> Result<()> {
        check_positive(&[
            (&format!("{field}.conv_channels"), self.conv_channels),
            (&format!("{field}.kernel"), self.kernel),
            (&format!("{field}.pool"), self.pool),
            (&format!("{field}.hidden"), self.hidden),
        ])?;
        check_dropout(&format!("{field}.dropout"), self.dropout)?;
        if self.lengths(window).is_none() {
            return Err(invalid(format!(
                "input.window {window} is too short for {field}: two valid convolutions of \
                 kernel {} and a pool of {} need at least {}",
                self.kernel,
                self.pool,
                2 * (self.kernel - 1) + self.pool
            )));
        }
        Ok(())
    }

    /// The lengths after each convolution and after the pool, if the window is long enough.
    fn lengths(&self, window: usize) -> Option<[usize; 3]> {
        let l1 = window.checked_sub(self.kernel - 1)?;
        let l2 = l1.checked_sub(self.kernel - 1)?;
        let pooled = l2.checked_sub(self.pool)? / self.pool + 1;
        Some([l1, l2, pooled])
    }

    /// FLOPs (2·MAC) for a window of `window` samples.
    pub(crate) fn flops(&self, window: usize) -> f64 {
        let Some([l1, l2, steps]) = self.lengths(window) else {
            return 0.0;
        };
        let (c, kernel) = (self.conv_channels as f64, self.kernel as f64);
        let convs = 2.0 * (l1 as f64 * c * AXES as f64 * kernel + l2 as f64 * c * c * kernel);
        let heads = 2.0 * self.hidden as f64 * (DISPLACEMENT + QUATERNION) as f64;
        2.0 * (convs + heads)
            + Lstm::flops(
                self.conv_channels.saturating_mul(2),
                self.hidden,
                IONET6DOF_LSTM_LAYERS,
                true,
                steps,
            )
    }
}

/// One stream's two valid convolutions.
#[derive(Module, Debug)]
pub struct ConvStream {
    pub conv1: Conv1d,
    pub conv2: Conv1d,
}

impl ConvStream {
    fn new(cfg: &Ionet6DofConfig, device: &Device) -> Self {
        let c = cfg.conv_channels;
        Self {
            conv1: Conv1dConfig::new(AXES, c, cfg.kernel).init(device),
            conv2: Conv1dConfig::new(c, c, cfg.kernel).init(device),
        }
    }

    fn forward(&self, x: Tensor<3>, activate: bool) -> Tensor<3> {
        let act = |y: Tensor<3>| if activate { relu(y) } else { y };
        act(self.conv2.forward(act(self.conv1.forward(x))))
    }
}

/// (B, 6, T) → displacement (B, 3) and quaternion (B, 4, w x y z, not normalised).
#[derive(Module, Debug)]
pub struct Ionet6Dof {
    pub gyro: ConvStream,
    pub acc: ConvStream,
    pub pool: MaxPool1d,
    pub lstm: Lstm,
    pub dropout: Dropout,
    pub displacement: Linear,
    pub rotation: Linear,
    #[module(skip)]
    conv_relu: bool,
    #[module(skip)]
    readout: BiLstmReadout,
    #[module(skip)]
    channels: ChannelOrder,
}

impl Ionet6Dof {
    pub(crate) fn new(cfg: &Ionet6DofConfig, channels: ChannelOrder, device: &Device) -> Self {
        Self {
            gyro: ConvStream::new(cfg, device),
            acc: ConvStream::new(cfg, device),
            pool: MaxPool1dConfig::new(cfg.pool).init(),
            lstm: Lstm::new(
                2 * cfg.conv_channels,
                cfg.hidden,
                IONET6DOF_LSTM_LAYERS,
                true,
                cfg.dropout,
                device,
            ),
            dropout: DropoutConfig::new(cfg.dropout).init(),
            displacement: LinearConfig::new(2 * cfg.hidden, DISPLACEMENT).init(device),
            rotation: LinearConfig::new(2 * cfg.hidden, QUATERNION).init(device),
            conv_relu: cfg.conv_relu,
            readout: cfg.readout,
            channels,
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> (Tensor<2>, Tensor<2>) {
        let (gyro, acc) = self.channels.gyro_acc_offsets();
        let stream = |s: &ConvStream, first: usize| {
            self.pool
                .forward(s.forward(x.clone().narrow(1, first, AXES), self.conv_relu))
        };
        let features = Tensor::cat(vec![stream(&self.gyro, gyro), stream(&self.acc, acc)], 1);
        let out = self
            .dropout
            .forward(self.lstm.forward(features.swap_dims(1, 2)));
        let summary = self.readout.apply(out);
        (
            self.displacement.forward(summary.clone()),
            self.rotation.forward(summary),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readouts_pick_the_documented_time_steps() {
        let device = Device::flex();
        // (1, 3, 4): value 10·t + feature, features 0-1 forward, 2-3 backward.
        let out = Tensor::<1>::from_data(
            [0., 1., 2., 3., 10., 11., 12., 13., 20., 21., 22., 23.],
            &device,
        )
        .reshape([1, 3, 4]);
        let values = |r: BiLstmReadout| {
            r.apply(out.clone())
                .into_data()
                .try_to_vec::<f32>()
                .unwrap()
        };
        assert_eq!(values(BiLstmReadout::LastStep), [20., 21., 22., 23.]);
        assert_eq!(values(BiLstmReadout::FinalStates), [20., 21., 2., 3.]);
    }

    #[test]
    fn pd_lengths_are_90_80_26() {
        let cfg = Ionet6DofConfig {
            conv_channels: 128,
            kernel: 11,
            pool: 3,
            hidden: 128,
            dropout: 0.25,
            conv_relu: true,
            readout: BiLstmReadout::LastStep,
        };
        assert_eq!(cfg.lengths(100), Some([90, 80, 26]));
        assert_eq!(cfg.lengths(200), Some([190, 180, 60]));
        assert_eq!(cfg.lengths(22), None);
    }
}
