//! LLIO's `TwoLayerModel` (§7): the window cut into patches of `patch_len` samples (tokens of
//! patch_len × 6 values, element τ·6 + c = x[c, patch_len·l + τ]), embedded linearly, `layers`
//! ResMLP layers (patch mixing, then a feature MLP, each wrapped in [`Papls`]), an affine, the
//! mean over patches, a GELU MLP and two parallel output linears (displacement and log σ).
//! 7,191,654 parameters; PyTorch default initialisation, since upstream's `_initialize` is
//! never called (Q-L4).

use burn::module::Param;
use burn::nn::conv::{Conv1d, Conv1dConfig};
use burn::nn::{Dropout, DropoutConfig, Initializer, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::gelu;
use serde::{Deserialize, Serialize};

use crate::{check_dropout, check_positive, invalid, Result, IMU_CHANNELS};

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LlioConfig {
    /// Samples per patch (25); the window must be a whole number of patches.
    pub patch_len: usize,
    /// Token width (512).
    pub features: usize,
    /// ResMLP layers (6).
    pub layers: usize,
    /// Hidden width of the feature MLP, in multiples of `features` (2).
    pub expansion: usize,
    /// Dropout inside the feature MLP (0.2).
    pub dropout: f64,
    /// GELU layers of the regression MLP (3).
    pub regression_layers: usize,
    /// Shared by the regression layers; 0.5 and not configurable upstream (Q-L1).
    pub regression_dropout: f64,
    pub outputs: usize,
}

impl LlioConfig {
    pub(crate) fn validate(&self, field: &str, window: usize) -> Result<()> {
        check_positive(&[
            (&format!("{field}.patch_len"), self.patch_len),
            (&format!("{field}.features"), self.features),
            (&format!("{field}.layers"), self.layers),
            (&format!("{field}.expansion"), self.expansion),
            (&format!("{field}.outputs"), self.outputs),
        ])?;
        check_dropout(&format!("{field}.dropout"), self.dropout)?;
        check_dropout(
            &format!("{field}.regression_dropout"),
            self.regression_dropout,
        )?;
        if !window.is_multiple_of(self.patch_len) {
            return Err(invalid(format!(
                "input.window {window} is not a whole number of {field}.patch_len {} patches",
                self.patch_len
            )));
        }
        Ok(())
    }

    /// FLOPs (2·MAC) for a window of `window` samples.
    pub(crate) fn flops(&self, window: usize) -> f64 {
        let (f, patches) = (self.features as f64, (window / self.patch_len) as f64);
        let layer = patches * patches * f + 2.0 * patches * f * self.expansion as f64 * f;
        let macs = patches * self.patch_len as f64 * IMU_CHANNELS as f64 * f
            + self.layers as f64 * layer
            + self.regression_layers as f64 * f * f
            + 2.0 * f * self.outputs as f64;
        2.0 * macs
    }
}

/// x·g + b with g, b of shape [1, 1, F] (1 and 0 at init).
#[derive(Module, Debug)]
pub struct Affine {
    pub g: Param<Tensor<3>>,
    pub b: Param<Tensor<3>>,
}

impl Affine {
    fn new(features: usize, device: &Device) -> Self {
        Self {
            g: Initializer::Ones.init([1, 1, features], device),
            b: Initializer::Zeros.init([1, 1, features], device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        x * self.g.val() + self.b.val()
    }
}

/// LLIO's pre-affine, post-affine layer scale around a function f:
/// `affine_out(x + s ⊙ f(affine_in(x)))`, s of shape [1, 1, F] at 0.1 (the affine after the
/// residual: Q-L5).
#[derive(Module, Debug)]
pub struct Papls {
    pub affine_in: Affine,
    pub scale: Param<Tensor<3>>,
    pub affine_out: Affine,
}

impl Papls {
    fn new(features: usize, device: &Device) -> Self {
        Self {
            affine_in: Affine::new(features, device),
            scale: Initializer::Constant { value: 0.1 }.init([1, 1, features], device),
            affine_out: Affine::new(features, device),
        }
    }

    fn apply(&self, x: Tensor<3>, f: impl FnOnce(Tensor<3>) -> Tensor<3>) -> Tensor<3> {
        let y = f(self.affine_in.forward(x.clone()));
        self.affine_out.forward(x + y * self.scale.val())
    }
}

/// Patch mixing (a bias-free 1×1 convolution over the patch axis, a patches × patches matrix
/// per feature), then the feature MLP F → expansion·F → F (bias-free, GELU, Dropout).
#[derive(Module, Debug)]
pub struct ResMlpLayer {
    pub patch: Papls,
    pub patch_mix: Conv1d,
    pub feature: Papls,
    pub fc1: Linear,
    pub fc2: Linear,
    pub dropout: Dropout,
}

impl ResMlpLayer {
    fn new(cfg: &LlioConfig, patches: usize, device: &Device) -> Self {
        let (f, hidden) = (cfg.features, cfg.expansion * cfg.features);
        Self {
            patch: Papls::new(f, device),
            patch_mix: Conv1dConfig::new(patches, patches, 1)
                .with_bias(false)
                .init(device),
            feature: Papls::new(f, device),
            fc1: LinearConfig::new(f, hidden).with_bias(false).init(device),
            fc2: LinearConfig::new(hidden, f).with_bias(false).init(device),
            dropout: DropoutConfig::new(cfg.dropout).init(),
        }
    }

    /// (B, patches, F) → (B, patches, F).
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let x = self.patch.apply(x, |y| self.patch_mix.forward(y));
        self.feature.apply(x, |y| {
            self.fc2
                .forward(self.dropout.forward(gelu(self.fc1.forward(y))))
        })
    }
}

/// (B, 6, window) → (displacement, log σ), each (B, outputs).
#[derive(Module, Debug)]
pub struct Llio {
    pub embed: Linear,
    pub layers: Vec<ResMlpLayer>,
    pub affine: Affine,
    pub regression: Vec<Linear>,
    pub regression_dropout: Dropout,
    pub output: Linear,
    pub output_log_std: Linear,
    #[module(skip)]
    patch_len: usize,
}

impl Llio {
    pub(crate) fn new(cfg: &LlioConfig, window: usize, device: &Device) -> Self {
        let (f, patches) = (cfg.features, window / cfg.patch_len);
        Self {
            embed: LinearConfig::new(cfg.patch_len * IMU_CHANNELS, f).init(device),
            layers: (0..cfg.layers)
                .map(|_| ResMlpLayer::new(cfg, patches, device))
                .collect(),
            affine: Affine::new(f, device),
            regression: (0..cfg.regression_layers)
                .map(|_| LinearConfig::new(f, f).init(device))
                .collect(),
            regression_dropout: DropoutConfig::new(cfg.regression_dropout).init(),
            output: LinearConfig::new(f, cfg.outputs).init(device),
            output_log_std: LinearConfig::new(f, cfg.outputs).init(device),
            patch_len: cfg.patch_len,
        }
    }

    /// 'b c (l w) -> b l (w c)': (B, 6, L·w) → (B, L, w·6).
    fn patches(&self, x: Tensor<3>) -> Tensor<3> {
        let [b, c, t] = x.dims();
        let (w, l) = (self.patch_len, t / self.patch_len);
        x.reshape([b, c, l, w])
            .permute([0, 2, 3, 1])
            .reshape([b, l, w * c])
    }

    pub fn forward(&self, x: Tensor<3>) -> (Tensor<2>, Tensor<2>) {
        let tokens = self.embed.forward(self.patches(x));
        let tokens = self.layers.iter().fold(tokens, |x, layer| layer.forward(x));
        let [b, _, f] = tokens.dims();
        let pooled = self.affine.forward(tokens).mean_dim(1).reshape([b, f]);
        let z = self.regression.iter().fold(pooled, |z, linear| {
            self.regression_dropout.forward(gelu(linear.forward(z)))
        });
        (
            self.output.forward(z.clone()),
            self.output_log_std.forward(z),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patches_interleave_channels_within_each_patch() {
        let device = Device::flex();
        let cfg = LlioConfig {
            patch_len: 2,
            features: 4,
            layers: 1,
            expansion: 1,
            dropout: 0.0,
            regression_layers: 1,
            regression_dropout: 0.0,
            outputs: 3,
        };
        let llio = Llio::new(&cfg, 4, &device);
        // x[c, t] = 10·c + t for 6 channels and 4 samples: token l, element τ·6 + c.
        let values: Vec<f32> = (0..6)
            .flat_map(|c| (0..4).map(move |t| (10 * c + t) as f32))
            .collect();
        let x = Tensor::<1>::from_data(values.as_slice(), &device).reshape([1, 6, 4]);
        let tokens: Vec<f32> = llio.patches(x).into_data().try_to_vec().unwrap();
        let expected: Vec<f32> = (0..2)
            .flat_map(|l| {
                (0..2).flat_map(move |tau| (0..6).map(move |c| (10 * c + 2 * l + tau) as f32))
            })
            .collect();
        assert_eq!(tokens, expected);
    }
}
