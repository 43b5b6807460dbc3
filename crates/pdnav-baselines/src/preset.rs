//! The eleven presets: `NAME` follows its upstream paper and repository, `NAME-pd` the PD
//! authors' port behind the paper's Table 1 (§1.4: world frame with gravity, [acc, gyro],
//! 100 Hz, 1-s windows, AdamW, two stages, impulse outputs). Where a source leaves a setting
//! open the preset says which value it assumes.

use crate::config::{
    Architecture, Augmentation, BaselineConfig, ChannelOrder, EarlyStopping, GlobalPositionMode,
    InputFrame, InputSpec, LossKind, Optimizer, Recipe, Schedule, Stage, Stamp, TargetKind,
    Trajectory,
};
use crate::fc_head::FcHeadConfig;
use crate::ionet::{BiLstmReadout, Ionet6DofConfig, IonetConfig};
use crate::llio::LlioConfig;
use crate::resnet1d::ResnetConfig;
use crate::ronin_lstm::RoninLstmConfig;
use crate::ronin_resnet::ResnetNetworkConfig;
use crate::ronin_tcn::RoninTcnConfig;
use crate::{invalid, Result};

/// A named configuration; [`BaselinePreset::config`] builds it, `VARIANTS` lists them all.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    strum::EnumString,
    strum::IntoStaticStr,
    strum::Display,
    strum::VariantArray,
    strum::VariantNames,
)]
#[strum(serialize_all = "kebab-case")]
pub enum BaselinePreset {
    /// ResNet-18-1D on 200-Hz 1-s windows → mean horizontal velocity (4,634,882 parameters).
    RoninResnet,
    /// ResNet-101-1D, fc 1024 → 3-D window displacement (15,566,339).
    RoninResnetPd,
    /// Bilinear + 3×LSTM(100), 400-frame seq2seq, xy velocity (216,620).
    RoninLstm,
    /// The same, 3 outputs, dropout 0.1, 1-s windows (217,301).
    RoninLstmPd,
    /// TCN [32, 64, 128, 256, 72, 36], 400-frame seq2seq (540,488).
    RoninTcn,
    /// TCN of six 64-channel blocks, 3 outputs (138,517).
    RoninTcnPd,
    /// ResNet-18-1D with mean and log-σ heads, 200-Hz windows, the EKF's measurement (5,424,646).
    Tlio,
    /// The same at 100 samples, no EKF (5,031,430).
    TlioPd,
    /// Patch ResMLP with mean and log-σ outputs in TLIO's system (7,191,654).
    Llio,
    /// The original IONet: 2×BiLSTM(96) on body-frame 2-s windows → (Δl, Δψ) (302,978).
    Ionet,
    /// PD's port of the jpsml 6-DoF IoNet → displacement + quaternion (1,161,735 + 2 loss).
    IonetPd,
}

impl BaselinePreset {
    /// The name `config.json` records and [`by_name`](Self::by_name) takes.
    pub fn name(self) -> &'static str {
        self.into()
    }

    /// The preset by name (`tlio-pd`, ...).
    pub fn by_name(name: &str) -> Result<Self> {
        name.parse().map_err(|_| {
            invalid(format!(
                "unknown baseline preset '{name}' (known: {})",
                <Self as strum::VariantNames>::VARIANTS.join(", ")
            ))
        })
    }

    pub fn config(self) -> BaselineConfig {
        use BaselinePreset::*;
        let (input, target, network, loss, trajectory, recipe) = match self {
            RoninResnet => (
                input(
                    InputFrame::World,
                    200.0,
                    200,
                    10,
                    Some(10),
                    ChannelOrder::GyroAcc,
                ),
                TargetKind::MeanHorizontalVelocity,
                Architecture::RoninResnet(resnet(vec![2, 2, 2, 2], 512, 2)),
                LossKind::Mse,
                Trajectory::Velocity {
                    stamp: Stamp::Centre,
                },
                // ReduceLROnPlateau(0.1, 10) on the val MSE; ≈100 epochs in the paper.
                recipe(
                    Optimizer::Adam,
                    1e-4,
                    128,
                    None,
                    ronin_augmentation([-5, 5]),
                    plateau(0.1, 10, 1e-4, 0.0),
                    Some(100),
                ),
            ),
            RoninResnetPd => (
                pd_input(),
                TargetKind::Displacement,
                Architecture::RoninResnet(resnet(vec![3, 4, 23, 3], 1024, 3)),
                LossKind::Mse,
                Trajectory::Impulse,
                pd_recipe(),
            ),
            RoninLstm => (
                input(
                    InputFrame::World,
                    200.0,
                    400,
                    100,
                    None,
                    ChannelOrder::GyroAcc,
                ),
                TargetKind::DenseVelocity { dims: 2 },
                Architecture::RoninLstm(lstm(0.0, 2)),
                LossKind::GlobalPosition {
                    mode: GlobalPositionMode::Full,
                },
                Trajectory::Dense { drop_first: true },
                // `--use_scheduler` as the README runs it; 1000 epochs in the config (the paper
                // ≈300).
                recipe(
                    Optimizer::Adam,
                    3e-4,
                    72,
                    None,
                    ronin_augmentation([-50, 50]),
                    plateau(0.75, 10, 1e-4, 0.0),
                    Some(1000),
                ),
            ),
            RoninLstmPd => (
                pd_input(),
                TargetKind::DenseVelocity { dims: 3 },
                Architecture::RoninLstm(lstm(0.1, 3)),
                LossKind::CumsumMse,
                Trajectory::Dense { drop_first: false },
                pd_recipe(),
            ),
            RoninTcn => (
                input(
                    InputFrame::World,
                    200.0,
                    400,
                    100,
                    None,
                    ChannelOrder::GyroAcc,
                ),
                TargetKind::DenseVelocity { dims: 2 },
                Architecture::RoninTcn(RoninTcnConfig {
                    channels: vec![32, 64, 128, 256, 72, 36],
                    kernel: 3,
                    dropout: 0.2,
                    outputs: 2,
                }),
                LossKind::GlobalPosition {
                    mode: GlobalPositionMode::Part { history: 253 },
                },
                Trajectory::Dense { drop_first: true },
                recipe(
                    Optimizer::Adam,
                    3e-4,
                    72,
                    None,
                    ronin_augmentation([-50, 50]),
                    plateau(0.75, 10, 1e-4, 0.0),
                    Some(1000),
                ),
            ),
            RoninTcnPd => (
                pd_input(),
                TargetKind::DenseVelocity { dims: 3 },
                Architecture::RoninTcn(RoninTcnConfig {
                    channels: vec![64; 6],
                    kernel: 3,
                    dropout: 0.1,
                    outputs: 3,
                }),
                // PD's `tcn_loss_mode` "full": the cumsum MSE, not RoNIN's "part".
                LossKind::CumsumMse,
                Trajectory::Dense { drop_first: false },
                pd_recipe(),
            ),
            // The EKF's frame; the released training data are world-frame with a random yaw,
            // the same up to the yaw that augmentation randomises.
            Tlio => (
                input(
                    InputFrame::LocalGravityAligned,
                    200.0,
                    200,
                    10,
                    Some(10),
                    ChannelOrder::GyroAcc,
                ),
                TargetKind::Displacement,
                Architecture::Tlio(resnet(vec![2, 2, 2, 2], 512, 3)),
                LossKind::GaussianNll { detached_epochs: 9 },
                Trajectory::Filter,
                tlio_recipe(),
            ),
            TlioPd => (
                pd_input(),
                TargetKind::Displacement,
                Architecture::Tlio(resnet(vec![2, 2, 2, 2], 512, 3)),
                LossKind::GaussianNll {
                    detached_epochs: 10,
                },
                Trajectory::Impulse,
                pd_recipe(),
            ),
            // LLIO publishes the network only; its data view, loss, recipe and EKF are
            // assumed TLIO's (§7, §11), at 100 Hz with TLIO's 20-Hz update (stride 5).
            Llio => (
                input(
                    InputFrame::LocalGravityAligned,
                    100.0,
                    100,
                    5,
                    Some(5),
                    ChannelOrder::GyroAcc,
                ),
                TargetKind::Displacement,
                Architecture::Llio(LlioConfig {
                    patch_len: 25,
                    features: 512,
                    layers: 6,
                    expansion: 2,
                    dropout: 0.2,
                    regression_layers: 3,
                    regression_dropout: 0.5,
                    outputs: 3,
                }),
                LossKind::GaussianNll { detached_epochs: 9 },
                Trajectory::Filter,
                tlio_recipe(),
            ),
            // The paper gives (a, ω) windows, Adam 1.5e-3 and ≈100 epochs; the batch (jpsml's
            // 32) and the constant schedule are assumptions.
            Ionet => (
                input(
                    InputFrame::Body,
                    100.0,
                    200,
                    10,
                    Some(10),
                    ChannelOrder::AccGyro,
                ),
                TargetKind::Polar { stride: 10 },
                Architecture::Ionet(IonetConfig {
                    hidden: 96,
                    layers: 2,
                    dropout: 0.25,
                    outputs: 2,
                    readout: BiLstmReadout::FinalStates,
                }),
                LossKind::Polar { kappa: 1.0 },
                Trajectory::Polar,
                recipe(
                    Optimizer::Adam,
                    1.5e-3,
                    32,
                    None,
                    Augmentation {
                        random_yaw: false,
                        start_shift: None,
                        imu_perturbation: false,
                    },
                    Schedule::Constant,
                    Some(100),
                ),
            ),
            IonetPd => (
                pd_input(),
                TargetKind::DisplacementRotation { pd_quat_bug: false },
                Architecture::Ionet6Dof(Ionet6DofConfig {
                    conv_channels: 128,
                    kernel: 11,
                    pool: 3,
                    hidden: 128,
                    dropout: 0.25,
                    conv_relu: true,
                    readout: BiLstmReadout::LastStep,
                }),
                LossKind::KendallPose,
                Trajectory::Impulse,
                // PD's IoNet override: Adam over model and loss, ReduceLROnPlateau(0.1, 10) on
                // the val loss in both stages.
                Recipe {
                    optimizer: Optimizer::Adam,
                    stages: vec![pd_stage(plateau(0.1, 10, 1e-4, 0.0)); 2],
                    ..pd_recipe()
                },
            ),
        };
        BaselineConfig {
            name: self.name().into(),
            input,
            target,
            network,
            loss,
            trajectory,
            recipe,
        }
    }
}

fn input(
    frame: InputFrame,
    rate_hz: f64,
    window: usize,
    train_stride: usize,
    test_stride: Option<usize>,
    channels: ChannelOrder,
) -> InputSpec {
    InputSpec {
        frame,
        rate_hz,
        window,
        train_stride,
        test_stride,
        channels,
    }
}

/// PD's `dataX`: world frame with gravity, [acc, gyro], 1-s windows at 100 Hz, stride 33 in
/// training and 100 at test.
fn pd_input() -> InputSpec {
    input(
        InputFrame::World,
        100.0,
        100,
        33,
        Some(100),
        ChannelOrder::AccGyro,
    )
}

/// RoNIN's ResNet trunk (BasicBlocks, base 64, kernel 3) and head (128 transition planes,
/// dropout 0.5).
fn resnet(blocks: Vec<usize>, fc_dim: usize, outputs: usize) -> ResnetNetworkConfig {
    ResnetNetworkConfig {
        backbone: ResnetConfig {
            blocks,
            base_planes: 64,
            kernel: 3,
        },
        head: FcHeadConfig {
            trans_planes: 128,
            fc_dim,
            dropout: 0.5,
            outputs,
        },
    }
}

/// RoNIN's LSTM: bilinear 24, 3 × 100 units, the output linears 5 × outputs wide.
fn lstm(dropout: f64, outputs: usize) -> RoninLstmConfig {
    RoninLstmConfig {
        bilinear_features: 24,
        hidden: 100,
        layers: 3,
        dropout,
        head_features: 5 * outputs,
        outputs,
    }
}

fn plateau(factor: f64, patience: usize, threshold: f64, min_lr: f64) -> Schedule {
    Schedule::ReduceOnPlateau {
        factor,
        patience,
        threshold,
        min_lr,
    }
}

/// The random yaw and RoNIN's random start shift.
fn ronin_augmentation(start_shift: [i64; 2]) -> Augmentation {
    Augmentation {
        random_yaw: true,
        start_shift: Some(start_shift),
        imu_perturbation: false,
    }
}

/// An upstream recipe: one stage, no early stopping (checkpoints kept on the best val loss).
fn recipe(
    optimizer: Optimizer,
    learning_rate: f64,
    batch_size: usize,
    grad_clip_norm: Option<f64>,
    augmentation: Augmentation,
    schedule: Schedule,
    epochs: Option<usize>,
) -> Recipe {
    Recipe {
        optimizer,
        learning_rate,
        batch_size,
        grad_clip_norm,
        augmentation,
        stages: vec![Stage {
            schedule,
            epochs,
            max_hours: None,
            early_stopping: None,
        }],
    }
}

/// TLIO: Adam 1e-4, batch 1024, clip 0.1, a scheduler never stepped (Q-T2), its three
/// augmentations; ≈10 epochs detached + ≈10 NLL in the paper.
fn tlio_recipe() -> Recipe {
    recipe(
        Optimizer::Adam,
        1e-4,
        1024,
        Some(0.1),
        Augmentation {
            random_yaw: true,
            start_shift: Some([0, 10]),
            imu_perturbation: true,
        },
        Schedule::Constant,
        Some(20),
    )
}

/// A PD stage: 5 h on RoNIN, early stopping on the XY window error (patience 10, 1e-4).
fn pd_stage(schedule: Schedule) -> Stage {
    Stage {
        schedule,
        epochs: None,
        max_hours: Some(5.0),
        early_stopping: Some(EarlyStopping {
            patience: 10,
            min_delta: 1e-4,
        }),
    }
}

/// §1.4: AdamW 1e-4 (weight decay 0.01), batch 256, clip 1.0, random yaw; stage 1 the
/// warmup-cosine whose −1 total makes it oscillate, stage 2 ReduceLROnPlateau(0.5, 3,
/// threshold 0.01, min_lr 1e-8).
fn pd_recipe() -> Recipe {
    Recipe {
        optimizer: Optimizer::AdamW { weight_decay: 0.01 },
        learning_rate: 1e-4,
        batch_size: 256,
        grad_clip_norm: Some(1.0),
        augmentation: Augmentation {
            random_yaw: true,
            start_shift: None,
            imu_perturbation: false,
        },
        stages: vec![
            pd_stage(Schedule::CosineWithWarmup {
                warmup_epochs: 0.05,
                total_epochs: -1.0,
            }),
            pd_stage(plateau(0.5, 3, 0.01, 1e-8)),
        ],
    }
}
