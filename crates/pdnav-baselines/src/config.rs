//! [`BaselineConfig`]: everything that defines a baseline, saved as a model folder's
//! `config.json`: the input view the caller must cut, the target, the network, the loss, how
//! outputs become a trajectory, and the training recipe. The presets are in
//! [`BaselinePreset`](crate::BaselinePreset); section numbers (§) refer to `baselines.md`.

use serde::{Deserialize, Serialize};

use crate::ionet::{Ionet6DofConfig, IonetConfig};
use crate::llio::LlioConfig;
use crate::ronin_lstm::RoninLstmConfig;
use crate::ronin_resnet::ResnetNetworkConfig;
use crate::ronin_tcn::RoninTcnConfig;
use crate::{check_positive, invalid, Result};

/// The most FLOPs per window a baseline may need: 22× the largest preset (`ronin-tcn`, 4.5e8).
/// Refusing more keeps every size a configuration gives (a damaged `config.json`, a typo of
/// three zeros) from overflowing the network's size arithmetic or allocating without bound.
pub const MAX_WINDOW_FLOPS: f64 = 1e10;

/// The rates a network's input may have (Hz): an IMU's, as pdnav-data's loaders accept them
/// (`PLAUSIBLE_RATE_HZ`).
const INPUT_RATE_HZ: (f64, f64) = (5.0, 2000.0);

/// A baseline: what it sees, predicts and is trained with.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BaselineConfig {
    /// The preset's name (`tlio-pd`, ...) or a custom one.
    pub name: String,
    pub input: InputSpec,
    pub target: TargetKind,
    pub network: Architecture,
    pub loss: LossKind,
    pub trajectory: Trajectory,
    pub recipe: Recipe,
}

/// The windows the network takes: the caller cuts and rotates them, the network checks the shape.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InputSpec {
    pub frame: InputFrame,
    /// Sample rate of the windows (Hz); also the `dt` of the targets.
    pub rate_hz: f64,
    /// Samples per window. Window-level networks take exactly this many; the dense ones (RoNIN
    /// LSTM and TCN) are trained on it but run on any length.
    pub window: usize,
    /// Samples between training windows (before any [`Augmentation::start_shift`]).
    pub train_stride: usize,
    /// Samples between test windows; `None`: the whole sequence in one pass, the LSTM state
    /// carried and the TCN causal over it (upstream RoNIN LSTM/TCN).
    pub test_stride: Option<usize>,
    pub channels: ChannelOrder,
}

/// The frame the IMU samples are rotated into before they reach the network.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum InputFrame {
    /// The device frame, no orientation used (IONet).
    Body,
    /// Gravity-aligned world frame with gravity kept (z up, acc_z ≈ +9.8 at rest) and a yaw
    /// fixed per sequence (RoNIN's HACF, PD's `dataX`).
    World,
    /// TLIO's local gravity-aligned frame: the world frame with the yaw of the window's first
    /// orientation removed (§6.5).
    LocalGravityAligned,
}

/// Order of the two xyz triplets in the 6 input channels (§1.1).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ChannelOrder {
    /// `[gyro_xyz, acc_xyz]` (RoNIN, TLIO).
    GyroAcc,
    /// `[acc_xyz, gyro_xyz]` (PD's `dataX`, pdnav's windows).
    AccGyro,
}

impl ChannelOrder {
    /// The first channels of the gyroscope and of the accelerometer triplets.
    pub fn gyro_acc_offsets(self) -> (usize, usize) {
        match self {
            ChannelOrder::GyroAcc => (0, 3),
            ChannelOrder::AccGyro => (3, 0),
        }
    }
}

/// What the network is trained to predict, built from dense labels by
/// [`BaselineConfig::build_target`].
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TargetKind {
    /// RoNIN ResNet: the mean horizontal velocity over the window (B, 2), m/s (§3).
    MeanHorizontalVelocity,
    /// The 3-D displacement over the window Σ v·dt (B, 3), m (TLIO, LLIO, the PD ports).
    Displacement,
    /// The per-sample velocity (B, dims, T), m/s: xy (`dims` 2, upstream LSTM/TCN) or xyz (3).
    DenseVelocity { dims: usize },
    /// IONet's polar vector (B, 2): the horizontal length Δl of the window's central chord of
    /// `stride` samples, and Δψ, its heading minus that of the chord before (§2.1).
    Polar { stride: usize },
    /// The PD IoNet port: displacement Σ v·dt (B, 3) and the rotation quaternion (B, 4, w x y z)
    /// integrated from world ω. `pd_quat_bug` reproduces PD's integrator, whose step axis has
    /// norm 1/dt (Q-P1: 2.57 rad for 0.1 rad/s over 1 s); off by default.
    DisplacementRotation {
        #[serde(default)]
        pd_quat_bug: bool,
    },
}

/// The network's trunk and head, each variant with its hyperparameters.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(rename_all = "snake_case")]
pub enum Architecture {
    /// RoNIN ResNet-1D with one FC head (§3).
    RoninResnet(ResnetNetworkConfig),
    /// TLIO's ResNet-1D with a mean and a log-σ head (§6.2).
    Tlio(ResnetNetworkConfig),
    /// RoNIN's Bilinear + stacked LSTM seq2seq network (§4).
    RoninLstm(RoninLstmConfig),
    /// RoNIN's weight-normalised causal TCN (§5).
    RoninTcn(RoninTcnConfig),
    /// The original IONet: stacked BiLSTM and a linear readout (§2.1).
    Ionet(IonetConfig),
    /// The 6-DoF two-stream Conv1d + BiLSTM IoNet (jpsml, PD's port) (§2.2, §2.3).
    Ionet6Dof(Ionet6DofConfig),
    /// LLIO's patch ResMLP (§7).
    Llio(LlioConfig),
}

/// The shape of what a network emits, which the target and the loss must fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Emits {
    /// One `dims`-vector per window, with a log σ of the same shape or not.
    Window { dims: usize, log_std: bool },
    /// Displacement (3) and quaternion (4).
    Pose,
    /// `dims` values per sample.
    Dense { dims: usize },
}

impl Architecture {
    pub(crate) fn emits(&self) -> Emits {
        match self {
            Architecture::RoninResnet(c) => Emits::Window {
                dims: c.head.outputs,
                log_std: false,
            },
            Architecture::Tlio(c) => Emits::Window {
                dims: c.head.outputs,
                log_std: true,
            },
            Architecture::Llio(c) => Emits::Window {
                dims: c.outputs,
                log_std: true,
            },
            Architecture::Ionet(c) => Emits::Window {
                dims: c.outputs,
                log_std: false,
            },
            Architecture::Ionet6Dof(_) => Emits::Pose,
            Architecture::RoninLstm(c) => Emits::Dense { dims: c.outputs },
            Architecture::RoninTcn(c) => Emits::Dense { dims: c.outputs },
        }
    }

    /// The variant's name as `config.json` spells it.
    pub(crate) fn name(&self) -> &'static str {
        match self {
            Architecture::RoninResnet(_) => "ronin_resnet",
            Architecture::Tlio(_) => "tlio",
            Architecture::RoninLstm(_) => "ronin_lstm",
            Architecture::RoninTcn(_) => "ronin_tcn",
            Architecture::Ionet(_) => "ionet",
            Architecture::Ionet6Dof(_) => "ionet6_dof",
            Architecture::Llio(_) => "llio",
        }
    }

    fn validate(&self, window: usize) -> Result<()> {
        let field = format!("network.{}", self.name());
        match self {
            Architecture::RoninResnet(c) | Architecture::Tlio(c) => c.validate(&field),
            Architecture::RoninLstm(c) => c.validate(&field),
            Architecture::RoninTcn(c) => c.validate(&field),
            Architecture::Ionet(c) => c.validate(&field),
            Architecture::Ionet6Dof(c) => c.validate(&field, window),
            Architecture::Llio(c) => c.validate(&field, window),
        }
    }
}

/// The training objective (§2-§7); none carries a dt factor where upstream has none (Q-R9).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum LossKind {
    /// Mean squared error over every element.
    Mse,
    /// TLIO's `get_loss`: the diagonal-Gaussian NLL (d̂−d)²/(2e^{2u'}) + u', u' = max(u, ln 1e-3),
    /// with u detached (no gradient to the σ head, the mean weighted by e^{−2u}) for the first
    /// `detached_epochs` epochs of a stage (Q-T1). Upstream TLIO detaches epochs 1-9 of a loop
    /// that starts at 1 (9); PD epochs 0-9 of each stage, restarting in stage 2 (10, Q-P5).
    GaussianNll { detached_epochs: usize },
    /// RoNIN's `GlobalPosLoss`: the MSE of the cumulative sums from the second frame on.
    GlobalPosition { mode: GlobalPositionMode },
    /// PD's dense-velocity loss: MSE(cumsum ŷ, cumsum y) over all frames, no dt.
    CumsumMse,
    /// IONet's Eq. 20 averaged over the batch: (Δl̂−Δl)² + κ(Δψ̂−Δψ)². The paper gives no κ;
    /// the presets take 1, an assumption.
    Polar { kappa: f64 },
    /// The jpsml/PD Kendall homoscedastic pair e^{−s₁}·MAE(Δp) + s₁ + e^{−s₂}·QME(Δq) + s₂ with
    /// two learnable log-variances (initialised to 0), trained with the network.
    KendallPose,
}

/// The two modes of RoNIN's `GlobalPosLoss` (P = cumsum from the second frame).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum GlobalPositionMode {
    /// MSE(P̂, P) (the LSTM's).
    Full,
    /// MSE of the `history`-frame position changes P_{j+history} − P_j (the TCN's, 253).
    Part { history: usize },
}

/// How the window outputs become a trajectory, for the caller's evaluation.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Trajectory {
    /// PD (§1.4, Q-P3): each window's displacement ×rate is one impulse at its last sample,
    /// integrated as cumsum/rate over the concatenated windows (a staircase at the window rate).
    /// The IoNet port writes its quaternion's roll/pitch/yaw the same way as ω impulses.
    Impulse,
    /// RoNIN ResNet: the window's mean velocity, integrated over the test stride's dt and
    /// stamped at the window `stamp`.
    Velocity {
        #[serde(default)]
        stamp: Stamp,
    },
    /// TLIO/LLIO upstream: displacement and log σ are the EKF's measurements (§6.5), R =
    /// meascov_scale · diag(e^{2 max(u, −4)}).
    Filter,
    /// IONet (Eq. 17): ψ_k = ψ_{k−1} + Δψ_k, x += Δl cos ψ, y += Δl sin ψ from the initial pose.
    Polar,
    /// Per-sample velocities, integrated. `drop_first`: RoNIN drops each sequence's first
    /// prediction (Q-R3); PD keeps every sample of every window, each run from a zero state.
    Dense { drop_first: bool },
}

/// Where a window's value is placed in time.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, Default, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Stamp {
    /// The window start: RoNIN's code, a half-window lead (Q-R3, legacy).
    Start,
    /// The window centre, where a mean velocity belongs.
    #[default]
    Centre,
}

/// How the upstream paper/repository or the PD harness trains the network (§1.4).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Recipe {
    /// Over the network's and the loss's parameters (the Kendall log-variances).
    pub optimizer: Optimizer,
    pub learning_rate: f64,
    /// Windows per step, all devices together.
    pub batch_size: usize,
    /// Clip the global gradient norm to this, if set.
    pub grad_clip_norm: Option<f64>,
    pub augmentation: Augmentation,
    /// Trained one after the other, each from the previous stage's best weights with a fresh
    /// optimiser and schedule (PD's two Trainers); the loss's epoch count restarts per stage.
    pub stages: Vec<Stage>,
}

/// The optimiser, with PyTorch's defaults otherwise (β 0.9/0.999, ε 1e-8).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Optimizer {
    Adam,
    /// Decoupled weight decay (PyTorch's default 0.01 in PD).
    AdamW {
        weight_decay: f64,
    },
}

/// One training stage.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Stage {
    pub schedule: Schedule,
    /// The epochs the source trained for, a hint: upstream runs are stopped by hand.
    pub epochs: Option<usize>,
    /// Wall-clock limit (PD: 5 h per stage on RoNIN).
    pub max_hours: Option<f64>,
    pub early_stopping: Option<EarlyStopping>,
}

/// The learning-rate schedule of a stage.
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Schedule {
    /// TLIO constructs a scheduler but never steps it (Q-T2).
    Constant,
    /// PyTorch's `ReduceLROnPlateau` on the validation loss or metric, stepped per epoch:
    /// `threshold` is relative.
    ReduceOnPlateau {
        factor: f64,
        patience: usize,
        threshold: f64,
        min_lr: f64,
    },
    /// Hugging Face's `get_cosine_schedule_with_warmup` stepped per batch: linear warmup over
    /// `warmup_epochs`, then 0.5·(1 + cos(π·p)), p = (step − warmup)/max(1, total − warmup),
    /// total = `total_epochs` × batches per epoch. PD passes Lightning's max_epochs = −1, so
    /// its total is negative, p = step − warmup, and the LR flips between two values every step
    /// after warmup (`total_epochs` −1 reproduces it).
    CosineWithWarmup {
        warmup_epochs: f64,
        total_epochs: f64,
    },
}

/// Stop when the monitored validation quantity has not improved by `min_delta` for `patience`
/// epochs (PD: the XY window-displacement error; Q-P6).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct EarlyStopping {
    pub patience: usize,
    pub min_delta: f64,
}

/// The training-time augmentations the source applies (the caller's windowing implements them).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct Augmentation {
    /// Rotate inputs and targets about world z by a uniform random yaw.
    pub random_yaw: bool,
    /// Shift each training window's start by a uniform integer in `[lo, hi)` samples (RoNIN
    /// ResNet [−5, 5), LSTM/TCN [−50, 50), TLIO [0, 10)).
    pub start_shift: Option<[i64; 2]>,
    /// TLIO's per-window perturbations (§6.1): constant biases (gyro U[±0.05] rad/s, acc
    /// U[±0.2] m/s²) and a gravity tilt of U[0, 5°] about a random horizontal axis, target not
    /// rotated.
    pub imu_perturbation: bool,
}

impl BaselineConfig {
    /// Checks every field and that the target, network and loss fit together, naming the field.
    pub fn validate(&self) -> Result<()> {
        self.validate_fields()
            .map_err(|e| invalid(format!("baseline config '{}': {e}", self.name)))
    }

    fn validate_fields(&self) -> Result<()> {
        if self.name.trim().is_empty() {
            return Err(invalid("name must not be empty"));
        }
        let i = &self.input;
        // An IMU's rate: the windows a network reads are resampled from 100 Hz ones, so a rate
        // near zero would ask for an unbounded span of them.
        let (lowest, highest) = INPUT_RATE_HZ;
        if !(lowest..=highest).contains(&i.rate_hz) {
            return Err(invalid(format!(
                "input.rate_hz must be an IMU's rate, {lowest} to {highest} Hz, got {}",
                i.rate_hz
            )));
        }
        check_positive(&[
            ("input.window", i.window),
            ("input.train_stride", i.train_stride),
            ("input.test_stride", i.test_stride.unwrap_or(1)),
        ])?;
        self.network.validate(i.window)?;
        let flops = self.network_flops();
        if flops.is_nan() || flops > MAX_WINDOW_FLOPS {
            return Err(invalid(format!(
                "network.{} would need {flops:.3e} FLOPs per window, more than the                  {MAX_WINDOW_FLOPS:e} a baseline may (the largest preset needs 4.5e8): a size in                  the configuration is wrong",
                self.network.name()
            )));
        }
        self.validate_target()?;
        self.validate_loss()?;
        self.recipe.validate()
    }

    fn validate_target(&self) -> Result<()> {
        let emits = self.network.emits();
        let expected = match self.target {
            TargetKind::MeanHorizontalVelocity => Emits::Window {
                dims: 2,
                log_std: false,
            },
            TargetKind::Displacement => Emits::Window {
                dims: 3,
                log_std: false,
            },
            TargetKind::Polar { stride } => {
                let window = self.input.window;
                if stride == 0 || stride.saturating_mul(3) > window {
                    return Err(invalid(format!(
                        "target.polar.stride must be 1 to window/3 = {} (the chord and the one \
                         before it must fit the window), got {stride}",
                        window / 3
                    )));
                }
                Emits::Window {
                    dims: 2,
                    log_std: false,
                }
            }
            TargetKind::DenseVelocity { dims } => {
                if !(2..=3).contains(&dims) {
                    return Err(invalid(format!(
                        "target.dense_velocity.dims must be 2 or 3, got {dims}"
                    )));
                }
                Emits::Dense { dims }
            }
            TargetKind::DisplacementRotation { .. } => Emits::Pose,
        };
        let fits = match (emits, expected) {
            (Emits::Window { dims, .. }, Emits::Window { dims: want, .. }) => dims == want,
            (a, b) => a == b,
        };
        if fits {
            Ok(())
        } else {
            Err(invalid(format!(
                "target {:?} needs {expected:?} from the network, {} gives {emits:?}",
                self.target,
                self.network.name()
            )))
        }
    }

    fn validate_loss(&self) -> Result<()> {
        let emits = self.network.emits();
        let fits = match self.loss {
            LossKind::Mse => !matches!(emits, Emits::Pose),
            LossKind::GaussianNll { .. } => matches!(emits, Emits::Window { log_std: true, .. }),
            LossKind::CumsumMse => matches!(emits, Emits::Dense { .. }),
            LossKind::GlobalPosition { mode } => {
                if let GlobalPositionMode::Part { history } = mode {
                    if history == 0 || history.saturating_add(1) >= self.input.window {
                        return Err(invalid(format!(
                            "loss.global_position.part.history must be 1 to window − 2 = {}, \
                             got {history}",
                            self.input.window.saturating_sub(2)
                        )));
                    }
                }
                matches!(emits, Emits::Dense { .. })
            }
            LossKind::Polar { kappa } => {
                if !(kappa.is_finite() && kappa >= 0.0) {
                    return Err(invalid(format!(
                        "loss.polar.kappa must be finite and ≥ 0, got {kappa}"
                    )));
                }
                matches!(self.target, TargetKind::Polar { .. })
            }
            LossKind::KendallPose => matches!(emits, Emits::Pose),
        };
        if fits {
            Ok(())
        } else {
            Err(invalid(format!(
                "loss {:?} does not apply to {} (which emits {emits:?}) with target {:?}",
                self.loss,
                self.network.name(),
                self.target
            )))
        }
    }
}

impl Recipe {
    fn validate(&self) -> Result<()> {
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(format!("recipe.{field} must be positive, got {v}")))
            }
        };
        positive("learning_rate", self.learning_rate)?;
        check_positive(&[("recipe.batch_size", self.batch_size)])?;
        if let Some(clip) = self.grad_clip_norm {
            positive("grad_clip_norm", clip)?;
        }
        if let Optimizer::AdamW { weight_decay } = self.optimizer {
            if !(weight_decay.is_finite() && weight_decay >= 0.0) {
                return Err(invalid(format!(
                    "recipe.optimizer.adam_w.weight_decay must be ≥ 0, got {weight_decay}"
                )));
            }
        }
        if let Some([lo, hi]) = self.augmentation.start_shift {
            if lo >= hi {
                return Err(invalid(format!(
                    "recipe.augmentation.start_shift [{lo}, {hi}) is empty"
                )));
            }
        }
        if self.stages.is_empty() {
            return Err(invalid("recipe.stages must name at least one stage"));
        }
        for (k, stage) in self.stages.iter().enumerate() {
            let field = |name: &str| format!("stages[{k}].{name}");
            match stage.schedule {
                Schedule::Constant => {}
                Schedule::ReduceOnPlateau {
                    factor,
                    threshold,
                    min_lr,
                    ..
                } => {
                    if !(factor > 0.0 && factor < 1.0) {
                        return Err(invalid(format!(
                            "recipe.{} must be in (0, 1), got {factor}",
                            field("schedule.factor")
                        )));
                    }
                    if !(threshold >= 0.0 && min_lr >= 0.0) {
                        return Err(invalid(format!(
                            "recipe.{} and min_lr must be ≥ 0, got {threshold} and {min_lr}",
                            field("schedule.threshold")
                        )));
                    }
                }
                Schedule::CosineWithWarmup {
                    warmup_epochs,
                    total_epochs,
                } => {
                    if !(warmup_epochs.is_finite()
                        && warmup_epochs >= 0.0
                        && total_epochs.is_finite())
                    {
                        return Err(invalid(format!(
                            "recipe.{} must be ≥ 0 and total_epochs finite, got {warmup_epochs} \
                             and {total_epochs}",
                            field("schedule.warmup_epochs")
                        )));
                    }
                }
            }
            if let Some(hours) = stage.max_hours {
                positive(&field("max_hours"), hours)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BaselinePreset;

    /// Fuzzing (tests/pdnav_cli/fuzz.rs, `model_folder`, seed 0 case 2045) found a `config.json`
    /// whose TCN kernel was 2^64 − 1 overflowing the weight-norm initialisation: sizes beyond
    /// the FLOPs budget are refused by validation, naming the network; so are rates no IMU has.
    #[test]
    fn fuzz_findings_are_refused_not_overflowed() {
        let mut tcn = BaselinePreset::RoninTcnPd.config();
        let Architecture::RoninTcn(c) = &mut tcn.network else {
            unreachable!()
        };
        c.kernel = usize::MAX;
        let e = tcn.validate().unwrap_err().to_string();
        assert!(
            e.contains("network.ronin_tcn") && e.contains("FLOPs"),
            "{e}"
        );
        for blocks in [vec![3, 4, usize::MAX, 3], vec![1; 17]] {
            let mut resnet = BaselinePreset::RoninResnetPd.config();
            let Architecture::RoninResnet(c) = &mut resnet.network else {
                unreachable!()
            };
            c.backbone.blocks = blocks;
            assert!(resnet.validate().is_err());
        }
        let mut ionet = BaselinePreset::Ionet.config();
        let window = std::mem::replace(&mut ionet.input.window, usize::MAX);
        assert!(ionet.validate().is_err());
        ionet.input.window = window;
        let TargetKind::Polar { stride } = &mut ionet.target else {
            unreachable!()
        };
        *stride = usize::MAX;
        let e = ionet.validate().unwrap_err().to_string();
        assert!(e.contains("polar.stride"), "{e}");
        // Seed 0 case 6902: a rate of 1e-300 Hz overflowed the span of 100 Hz samples a window
        // reads.
        let mut tlio = BaselinePreset::TlioPd.config();
        tlio.input.rate_hz = 1e-300;
        let e = tlio.validate().unwrap_err().to_string();
        assert!(e.contains("input.rate_hz"), "{e}");
        for preset in <BaselinePreset as strum::VariantArray>::VARIANTS {
            preset.config().validate().unwrap();
        }
    }
}
