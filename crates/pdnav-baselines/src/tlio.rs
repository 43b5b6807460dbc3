//! TLIO's network (§6.2): the RoNIN [`Resnet1d`] trunk and two independent [`FcHead`]s, one for
//! the 3-D window displacement and one for its per-axis log σ (Σ = diag(e^{2u})). 5,424,646
//! parameters at 200 samples, 5,031,430 at PD's 100.

use burn::prelude::*;

use crate::fc_head::FcHead;
use crate::resnet1d::Resnet1d;
use crate::ronin_resnet::ResnetNetworkConfig;

/// (B, 6, window) → (mean, log σ), each (B, outputs).
#[derive(Module, Debug)]
pub struct Tlio {
    pub backbone: Resnet1d,
    pub mean_head: FcHead,
    pub log_std_head: FcHead,
}

impl Tlio {
    pub(crate) fn new(cfg: &ResnetNetworkConfig, window: usize, device: &Device) -> Self {
        Self {
            backbone: cfg.backbone.init(device),
            mean_head: cfg.init_head(window, device),
            log_std_head: cfg.init_head(window, device),
        }
    }

    pub fn forward(&self, x: Tensor<3>) -> (Tensor<2>, Tensor<2>) {
        let features = self.backbone.forward(x);
        (
            self.mean_head.forward(features.clone()),
            self.log_std_head.forward(features),
        )
    }
}
