//! The paper's dual-domain consistent loss with homoscedastic uncertainty weighting (Kendall et al.).
//!
//! Per modality m (velocity, angular velocity: channels 0-2 and 3-5) five Huber terms compare the
//! prediction with the target, in the normalised spectral domain and in the physical time domain:
//! ℓ1 spectrum, ℓ2 window integral `Σ y Δt`, ℓ3 time samples, ℓ4 time cosine, ℓ5 spectrum cosine.
//! They are combined as `Σ_m Σ_k exp(−s_mk)·ℓ_mk + s_mk` with learned log-variances `s` (2×5, init 0).

use burn::module::Param;
use burn::prelude::*;
use pdnav_data::windows::AXES;

use super::terms::{cosine_dissimilarity, huber};
use super::LossConfig;
use crate::spectra::shape;
use crate::spectra::{StftConfig, COMPLEX_PARTS, SPECTRUM_CHANNELS};
use crate::Result;

/// Loss terms per modality.
const TERMS_PER_MODALITY: usize = 5;
/// The five terms' names, in the order of the log-variance columns.
pub const TERMS: [&str; TERMS_PER_MODALITY] = [
    "spectrum",
    "integral",
    "time",
    "time_cosine",
    "spectrum_cosine",
];

/// The two predicted quantities, in channel order (and log-variance row order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, strum::IntoStaticStr)]
#[strum(serialize_all = "snake_case")]
pub enum Modality {
    Velocity,
    AngularVelocity,
}

impl LossConfig {
    /// The loss module with its 2×5 log-variances initialised to 0, as the authors do.
    pub fn init(&self, device: &Device) -> DualDomainLoss {
        DualDomainLoss::new(*self, device)
    }
}

impl Modality {
    pub const ALL: [Modality; 2] = [Modality::Velocity, Modality::AngularVelocity];

    /// `"velocity"` or `"angular_velocity"`, the first part of the loss parts' names.
    pub fn name(self) -> &'static str {
        self.into()
    }

    fn index(self) -> usize {
        match self {
            Modality::Velocity => 0,
            Modality::AngularVelocity => 1,
        }
    }
}

/// The five raw (unweighted) terms ℓ_m1..ℓ_m5 of one modality, each a scalar tensor.
#[derive(Debug, Clone)]
pub struct ModalityLoss {
    /// ℓ1: Huber on the normalised spectrum.
    pub spectrum: Tensor<1>,
    /// ℓ2: Huber on the window integral (displacement in m, rotation in rad per window).
    pub integral: Tensor<1>,
    /// ℓ3: Huber on the time samples (with `time_factor`).
    pub time: Tensor<1>,
    /// ℓ4: Huber on the time-domain `1 − cos` (with `similarity_factor`).
    pub time_cosine: Tensor<1>,
    /// ℓ5: Huber on the spectral `1 − cos` (with `similarity_factor`).
    pub spectrum_cosine: Tensor<1>,
}

impl ModalityLoss {
    /// The terms in [`TERMS`] order.
    pub fn terms(&self) -> [Tensor<1>; TERMS_PER_MODALITY] {
        [
            self.spectrum.clone(),
            self.integral.clone(),
            self.time.clone(),
            self.time_cosine.clone(),
            self.spectrum_cosine.clone(),
        ]
    }
}

/// The weighted total and its ten raw parts.
#[derive(Debug, Clone)]
pub struct DualDomainLossOutput {
    /// `Σ_m Σ_k exp(−s_mk)·ℓ_mk + s_mk`, the value to minimise.
    pub total: Tensor<1>,
    pub velocity: ModalityLoss,
    pub angular_velocity: ModalityLoss,
}

impl DualDomainLossOutput {
    /// The ten raw parts named `"<modality>/<term>"`, e.g. `"velocity/time_cosine"`, for logging.
    pub fn parts(&self) -> Vec<(String, Tensor<1>)> {
        Modality::ALL
            .iter()
            .flat_map(|&m| {
                let loss = match m {
                    Modality::Velocity => &self.velocity,
                    Modality::AngularVelocity => &self.angular_velocity,
                };
                TERMS
                    .iter()
                    .zip(loss.terms())
                    .map(move |(term, value)| (format!("{}/{term}", m.name()), value))
            })
            .collect()
    }
}

/// The loss as a module: its only parameter is the 2×5 log-variance matrix `s` (rows: modality,
/// columns: [`TERMS`]), which the optimiser trains with the network.
#[derive(Module, Debug)]
pub struct DualDomainLoss {
    pub log_vars: Param<Tensor<2>>,
    #[module(skip)]
    config: LossConfig,
}

impl DualDomainLoss {
    /// Log-variances initialised to 0 (every term weighted 1).
    pub fn new(config: LossConfig, device: &Device) -> Self {
        Self {
            log_vars: Param::from_tensor(Tensor::zeros(
                [Modality::ALL.len(), TERMS_PER_MODALITY],
                device,
            )),
            config,
        }
    }

    pub fn config(&self) -> LossConfig {
        self.config
    }

    /// `pred_spec`, `target_spec`: normalised spectra `(B, 6, 16, 8, 2)`; `pred_time`, `target_time`:
    /// physical windows `(B, 6, samples)` (m/s, rad/s), i.e. after denormalising and the iSTFT.
    pub fn forward(
        &self,
        pred_spec: Tensor<5>,
        target_spec: Tensor<5>,
        pred_time: Tensor<3>,
        target_time: Tensor<3>,
    ) -> Result<DualDomainLossOutput> {
        let stft = StftConfig::paper();
        shape::check(
            "dual-domain loss: predicted spectrum (batch, 6, 16, 8, 2)",
            pred_spec.dims(),
            [
                None,
                Some(SPECTRUM_CHANNELS),
                Some(stft.bins()),
                Some(stft.frames()),
                Some(COMPLEX_PARTS),
            ],
        )?;
        shape::check_same(
            "dual-domain loss: predicted spectrum",
            pred_spec.dims(),
            "target spectrum",
            target_spec.dims(),
        )?;
        let [batch, ..] = pred_spec.dims();
        shape::check(
            "dual-domain loss: predicted window (batch, 6, samples)",
            pred_time.dims(),
            [Some(batch), Some(SPECTRUM_CHANNELS), None],
        )?;
        shape::check_same(
            "dual-domain loss: predicted window",
            pred_time.dims(),
            "target window",
            target_time.dims(),
        )?;

        let [velocity, angular_velocity] = Modality::ALL.map(|m| {
            let axes = |x: Tensor<5>| x.narrow(1, AXES * m.index(), AXES);
            let axes_t = |x: Tensor<3>| x.narrow(1, AXES * m.index(), AXES);
            self.modality(
                axes(pred_spec.clone()),
                axes(target_spec.clone()),
                axes_t(pred_time.clone()),
                axes_t(target_time.clone()),
            )
        });
        let log_vars = self.log_vars.val();
        let mut total = Tensor::<1>::zeros([1], &pred_spec.device());
        for (m, loss) in Modality::ALL.iter().zip([&velocity, &angular_velocity]) {
            for (k, term) in loss.terms().into_iter().enumerate() {
                let s = log_vars
                    .clone()
                    .narrow(0, m.index(), 1)
                    .narrow(1, k, 1)
                    .reshape([1]);
                total = total.add(s.clone().neg().exp().mul(term)).add(s);
            }
        }
        Ok(DualDomainLossOutput {
            total,
            velocity,
            angular_velocity,
        })
    }

    /// The five terms of one modality from its three channels.
    fn modality(
        &self,
        pred_spec: Tensor<5>,
        target_spec: Tensor<5>,
        pred_time: Tensor<3>,
        target_time: Tensor<3>,
    ) -> ModalityLoss {
        let c = &self.config;
        let scaled = |factor: f64| factor / c.scale;
        let integral = |x: Tensor<3>| x.sum_dim(2).mul_scalar(c.dt);
        let flat = |x: Tensor<5>| {
            let [b, a, f, t, p] = x.dims();
            x.reshape([b, a, f * t * p])
        };
        let similarity = |s: Tensor<1>| {
            let zero = s.zeros_like();
            huber(s.mul_scalar(scaled(c.similarity_factor)), zero, c.delta)
        };
        ModalityLoss {
            spectrum: huber(
                pred_spec.clone().mul_scalar(scaled(1.0)),
                target_spec.clone().mul_scalar(scaled(1.0)),
                c.delta,
            ),
            integral: huber(
                integral(pred_time.clone()).mul_scalar(scaled(1.0)),
                integral(target_time.clone()).mul_scalar(scaled(1.0)),
                c.delta,
            ),
            time: huber(
                pred_time.clone().mul_scalar(scaled(c.time_factor)),
                target_time.clone().mul_scalar(scaled(c.time_factor)),
                c.delta,
            ),
            time_cosine: similarity(cosine_dissimilarity(pred_time, target_time)),
            spectrum_cosine: similarity(cosine_dissimilarity(flat(pred_spec), flat(target_spec))),
        }
    }
}
