//! [`BaselineNetwork`]: the network a [`BaselineConfig`] describes, behind one forward pass that
//! checks its input.

use burn::prelude::*;

use crate::config::{Architecture, BaselineConfig};
use crate::counts::trainable_params;
use crate::ionet::{Ionet, Ionet6Dof};
use crate::llio::Llio;
use crate::output::BaselineOutput;
use crate::ronin_lstm::RoninLstm;
use crate::ronin_resnet::RoninResnet;
use crate::ronin_tcn::RoninTcn;
use crate::tlio::Tlio;
use crate::{Error, Result, IMU_CHANNELS};

/// One network per [`Architecture`] variant; parameters are saved under the variant's name.
// One per model, built once: boxing the variants would only add an indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Module, Debug)]
pub enum Net {
    RoninResnet(RoninResnet),
    Tlio(Tlio),
    RoninLstm(RoninLstm),
    RoninTcn(RoninTcn),
    Ionet(Ionet),
    Ionet6Dof(Ionet6Dof),
    Llio(Llio),
}

/// A baseline network: windows (B, 6, T) in the configuration's channel order and frame, to a
/// [`BaselineOutput`].
#[derive(Module, Debug)]
pub struct BaselineNetwork {
    pub net: Net,
    /// The length window-level networks need; `None` for the dense ones, which take any.
    #[module(skip)]
    window: Option<usize>,
}

impl BaselineNetwork {
    /// Fresh weights, initialised as the configuration's source does.
    pub fn new(cfg: &BaselineConfig, device: &Device) -> Result<Self> {
        cfg.validate()?;
        let window = cfg.input.window;
        let net = match &cfg.network {
            Architecture::RoninResnet(c) => Net::RoninResnet(RoninResnet::new(c, window, device)),
            Architecture::Tlio(c) => Net::Tlio(Tlio::new(c, window, device)),
            Architecture::RoninLstm(c) => Net::RoninLstm(RoninLstm::new(c, device)),
            Architecture::RoninTcn(c) => Net::RoninTcn(RoninTcn::new(c, device)),
            Architecture::Ionet(c) => Net::Ionet(Ionet::new(c, device)),
            Architecture::Ionet6Dof(c) => {
                Net::Ionet6Dof(Ionet6Dof::new(c, cfg.input.channels, device))
            }
            Architecture::Llio(c) => Net::Llio(Llio::new(c, window, device)),
        };
        let dense = matches!(net, Net::RoninLstm(_) | Net::RoninTcn(_));
        Ok(Self {
            net,
            window: (!dense).then_some(window),
        })
    }

    /// Trainable parameters by PyTorch's convention (burn's `Module::num_params` also counts
    /// BatchNorm's running statistics).
    pub fn num_params(&self) -> usize {
        trainable_params(self)
    }

    /// `x`: (B, 6, window), or (B, 6, T) for any T ≥ 1 for the dense networks.
    pub fn forward(&self, x: Tensor<3>) -> Result<BaselineOutput> {
        let [batch, channels, length] = x.dims();
        let length_ok = match self.window {
            Some(window) => length == window,
            None => length > 0,
        };
        if batch == 0 || channels != IMU_CHANNELS || !length_ok {
            let length = self.window.map_or("T ≥ 1".into(), |w| w.to_string());
            return Err(Error::ShapeMismatch {
                tensor: "baseline input".into(),
                expected: format!("(B ≥ 1, {IMU_CHANNELS}, {length})"),
                actual: x.dims().to_vec(),
            });
        }
        Ok(match &self.net {
            Net::RoninResnet(n) => BaselineOutput::Window {
                value: n.forward(x),
                log_std: None,
            },
            Net::Tlio(n) => {
                let (value, log_std) = n.forward(x);
                BaselineOutput::Window {
                    value,
                    log_std: Some(log_std),
                }
            }
            Net::Llio(n) => {
                let (value, log_std) = n.forward(x);
                BaselineOutput::Window {
                    value,
                    log_std: Some(log_std),
                }
            }
            Net::Ionet(n) => BaselineOutput::Window {
                value: n.forward(x),
                log_std: None,
            },
            Net::Ionet6Dof(n) => {
                let (displacement, rotation) = n.forward(x);
                BaselineOutput::Pose {
                    displacement,
                    rotation,
                }
            }
            Net::RoninLstm(n) => BaselineOutput::Dense(n.forward(x)),
            Net::RoninTcn(n) => BaselineOutput::Dense(n.forward(x)),
        })
    }
}
