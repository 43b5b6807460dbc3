//! The VAE's pre-training objective (the authors' ControlVAE loss).
//!
//! Four reconstruction terms, Kendall-weighted with learned log-variances (init 0):
//! time-domain MSE of the accelerometer and of the gyroscope, each measured in a resolution unit
//! (1e-4 m/s², 0.01°/s), and Huber losses on the normalised accelerometer and gyroscope spectra
//! (arguments ×1e3, δ = 1e-3, i.e. ≈ mean absolute error). Plus β·KL with β from a [`KlController`].
//!
//! Unlike the authors' code, whose time-domain path normalises the reconstruction a second time
//! instead of denormalising it (so that term ran at 1/28.9 and 1/11.9 of its intended scale), the
//! time-domain inputs here are in physical units: `recon_time = SpectralCodec::imu_time(recon_spec)`
//! and `time` the IMU window itself (m/s², rad/s), which is what the resolution units imply.

use burn::module::Param;
use burn::prelude::*;
use pdnav_data::windows::AXES;
use serde::{Deserialize, Serialize};

use super::config::PAPER_LATENT;
use super::KlController;
use crate::loss::terms::{huber, mse};
use crate::spectra::shape;
use crate::{Error, Result};

/// Accelerometer resolution of the time-domain MSE, m/s².
const AUTHORS_ACC_UNIT: f64 = 1e-4;
/// Gyroscope resolution of the time-domain MSE: 0.01° in rad.
const AUTHORS_GYRO_UNIT: f64 = 0.01 / 180.0 * std::f64::consts::PI;
/// Spectrum Huber arguments are divided by this (×1e3).
const AUTHORS_SPECTRUM_SCALE: f64 = 1e-3;
const AUTHORS_SPECTRUM_DELTA: f64 = 1e-3;
/// Kendall-weighted reconstruction terms.
const RECONSTRUCTION_TERMS: usize = 4;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VaeLossConfig {
    /// Accelerometer time-domain residuals are divided by it before squaring (m/s²).
    pub acc_time_unit: f64,
    /// Gyroscope time-domain residuals are divided by it before squaring (rad/s).
    pub gyro_time_unit: f64,
    /// Spectrum Huber arguments are divided by it.
    pub spectrum_scale: f64,
    /// Huber threshold on the scaled spectrum arguments.
    pub spectrum_delta: f64,
    /// The KL (summed over latent dimensions, averaged over the batch) is divided by it.
    pub latent: usize,
}

impl VaeLossConfig {
    /// The authors' values, for the paper's 512-d latent (the KL is reported per latent
    /// dimension).
    pub fn authors() -> Self {
        Self {
            acc_time_unit: AUTHORS_ACC_UNIT,
            gyro_time_unit: AUTHORS_GYRO_UNIT,
            spectrum_scale: AUTHORS_SPECTRUM_SCALE,
            spectrum_delta: AUTHORS_SPECTRUM_DELTA,
            latent: PAPER_LATENT,
        }
    }

    /// The loss module with its four log-variances at 0.
    pub fn init(&self, device: &Device) -> VaeLoss {
        VaeLoss {
            log_vars: Param::from_tensor(Tensor::zeros([RECONSTRUCTION_TERMS], device)),
            config: *self,
        }
    }
}

/// What the loss compares.
#[derive(Debug, Clone)]
pub struct VaeLossInput {
    /// Decoder output, normalised spectrum `(B, 6, 16, 8, 2)`.
    pub recon_spec: Tensor<5>,
    /// Encoder input, normalised spectrum `(B, 6, 16, 8, 2)`.
    pub spec: Tensor<5>,
    /// Reconstruction in the time domain, physical units `(B, 6, samples)`.
    pub recon_time: Tensor<3>,
    /// The IMU window, physical units `(B, 6, samples)`.
    pub time: Tensor<3>,
    pub mu: Tensor<2>,
    pub logvar: Tensor<2>,
}

/// Whether this batch moves the KL controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerStep {
    /// Training: update β from this batch's KL first, then weight the KL with the new β (the authors'
    /// order).
    Update,
    /// Validation and test: weight with the current β and leave the controller alone.
    Hold,
}

#[derive(Debug, Clone)]
pub struct VaeLossOutput {
    /// `Σ_i exp(−s_i)·r_i + s_i + β·KL`.
    pub total: Tensor<1>,
    /// KL per latent dimension, [`kl_divergence`].
    pub kl: Tensor<1>,
    /// The β used in `total`.
    pub beta: f64,
    pub time_acc: Tensor<1>,
    pub time_gyro: Tensor<1>,
    pub spectrum_acc: Tensor<1>,
    pub spectrum_gyro: Tensor<1>,
}

/// The loss as a module: its parameters are the four reconstruction log-variances
/// (time accel, time gyro, spectrum accel, spectrum gyro).
#[derive(Module, Debug)]
pub struct VaeLoss {
    pub log_vars: Param<Tensor<1>>,
    #[module(skip)]
    config: VaeLossConfig,
}

impl VaeLoss {
    pub fn config(&self) -> VaeLossConfig {
        self.config
    }

    pub fn forward(
        &self,
        input: VaeLossInput,
        controller: &mut KlController,
        step: ControllerStep,
    ) -> Result<VaeLossOutput> {
        let VaeLossInput {
            recon_spec,
            spec,
            recon_time,
            time,
            mu,
            logvar,
        } = input;
        shape::check_same(
            "VAE loss: reconstructed spectrum",
            recon_spec.dims(),
            "input spectrum",
            spec.dims(),
        )?;
        shape::check_same(
            "VAE loss: reconstructed window",
            recon_time.dims(),
            "input window",
            time.dims(),
        )?;
        shape::check(
            "VAE loss: spectrum (batch, 6, ...)",
            spec.dims(),
            [None, Some(2 * AXES), None, None, None],
        )?;
        shape::check(
            "VAE loss: window (batch, 6, samples)",
            time.dims(),
            [None, Some(2 * AXES), None],
        )?;

        let c = &self.config;
        let acc = |x: Tensor<3>| x.narrow(1, 0, AXES);
        let gyro = |x: Tensor<3>| x.narrow(1, AXES, AXES);
        let acc_f = |x: Tensor<5>| x.narrow(1, 0, AXES);
        let gyro_f = |x: Tensor<5>| x.narrow(1, AXES, AXES);
        let in_unit = |x: Tensor<3>, unit: f64| x.div_scalar(unit);
        let scaled = |x: Tensor<5>| x.div_scalar(c.spectrum_scale);

        let time_acc = mse(
            in_unit(acc(recon_time.clone()), c.acc_time_unit),
            in_unit(acc(time.clone()), c.acc_time_unit),
        );
        let time_gyro = mse(
            in_unit(gyro(recon_time), c.gyro_time_unit),
            in_unit(gyro(time), c.gyro_time_unit),
        );
        let spectrum_acc = huber(
            scaled(acc_f(recon_spec.clone())),
            scaled(acc_f(spec.clone())),
            c.spectrum_delta,
        );
        let spectrum_gyro = huber(
            scaled(gyro_f(recon_spec)),
            scaled(gyro_f(spec)),
            c.spectrum_delta,
        );

        let kl = kl_divergence(mu, logvar, c.latent)?;
        let beta = match step {
            ControllerStep::Update => {
                let value = kl
                    .clone()
                    .try_into_scalar::<f32>()
                    .map_err(|e| Error::ReadBack {
                        what: "VAE loss: the KL".into(),
                        cause: format!("{e:?}"),
                    })?;
                controller.update(f64::from(value))?
            }
            ControllerStep::Hold => controller.beta(),
        };

        let log_vars = self.log_vars.val();
        let terms = [
            time_acc.clone(),
            time_gyro.clone(),
            spectrum_acc.clone(),
            spectrum_gyro.clone(),
        ];
        let mut total = kl.clone().mul_scalar(beta);
        for (i, term) in terms.into_iter().enumerate() {
            let s = log_vars.clone().narrow(0, i, 1);
            total = total.add(s.clone().neg().exp().mul(term)).add(s);
        }
        Ok(VaeLossOutput {
            total,
            kl,
            beta,
            time_acc,
            time_gyro,
            spectrum_acc,
            spectrum_gyro,
        })
    }
}

/// `KL(N(μ, σ²) ‖ N(0, I))` summed over the latent, averaged over the batch, divided by `latent`
/// (the authors' per-dimension normalisation): `mean_b(−½ Σ_j (1 + log σ² − μ² − σ²)) / latent`.
pub fn kl_divergence(mu: Tensor<2>, logvar: Tensor<2>, latent: usize) -> Result<Tensor<1>> {
    shape::check_same("KL divergence: logvar", logvar.dims(), "mu", mu.dims())?;
    if latent == 0 {
        return Err(Error::invalid_input(
            "KL divergence: latent size must be positive",
        ));
    }
    let per_sample = logvar
        .clone()
        .add_scalar(1.0)
        .sub(mu.square())
        .sub(logvar.exp())
        .sum_dim(1)
        .mul_scalar(-0.5);
    Ok(per_sample.mean().div_scalar(latent as f64))
}
