//! RoNIN's ResNet-1D (§3): the [`Resnet1d`] trunk and one [`FcHead`]. Upstream it is ResNet-18
//! with a 512-wide head regressing the window's mean horizontal velocity (4,634,882 parameters);
//! PD's port is the BasicBlock ResNet-101 with a 1024-wide head regressing the 3-D window
//! displacement (15,566,339).

use burn::prelude::*;
use serde::{Deserialize, Serialize};

use crate::fc_head::{FcHead, FcHeadConfig};
use crate::resnet1d::{Resnet1d, ResnetConfig};
use crate::Result;

/// A ResNet-1D trunk and its head(s), for [`RoninResnet`] and [`Tlio`](crate::tlio::Tlio).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ResnetNetworkConfig {
    pub backbone: ResnetConfig,
    pub head: FcHeadConfig,
}

impl ResnetNetworkConfig {
    pub(crate) fn validate(&self, field: &str) -> Result<()> {
        self.backbone.validate(&format!("{field}.backbone"))?;
        self.head.validate(&format!("{field}.head"))
    }

    /// A head sized for the trunk's output at `window` samples.
    pub(crate) fn init_head(&self, window: usize, device: &Device) -> FcHead {
        self.head.init(
            self.backbone.out_planes(),
            self.backbone.out_length(window),
            device,
        )
    }

    /// FLOPs (2·MAC) of the trunk and `heads` heads for one window.
    pub(crate) fn flops(&self, window: usize, heads: u32) -> f64 {
        let head = self.head.flops(
            self.backbone.out_planes_f64(),
            self.backbone.out_length(window),
        );
        self.backbone.flops(window) + f64::from(heads) * head
    }
}

/// (B, 6, window) → (B, outputs).
#[derive(Module, Debug)]
pub struct RoninResnet {
    pub backbone: Resnet1d,
    pub head: FcHead,
}

impl RoninResnet {
    pub(crate) fn new(cfg: &ResnetNetworkConfig, window: usize, device: &Device) -> Self {
        Self {
            backbone: cfg.backbone.init(device),
            head: cfg.init_head(window, device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> Tensor<2> {
        self.head.forward(self.backbone.forward(x))
    }
}
