//! The VAE pre-training (`pdnav train vae`): the spectral VAE and its ControlVAE loss on the IMU
//! spectra of the training windows, with the KL weight steered by the PI controller. PD then takes
//! the trained encoder, frozen.

use std::path::Path;

use burn::prelude::*;
use pdnav_model::spectra::{SpectralCodec, Standardization, Stft};
use pdnav_model::vae::{
    ControllerStep, KlController, KlControllerConfig, LatentMode, Vae, VaeConfig, VaeEncoder,
    VaeLoss, VaeLossConfig, VaeLossInput,
};
use serde::{Deserialize, Serialize};

use crate::batches::SampleBatch;
use crate::loss_value::scalar;
use crate::trainer::{StepLoss, Task, Validation};
use crate::weights::{load_weights, save_weights};
use crate::{Error, Result};
use pdnav_model::model_folder::{read_config, write_config, ModelKind, MODEL_FILE};

/// The VAE and its loss (whose log-variances are trained with it).
#[derive(Module, Debug)]
pub struct VaeModel {
    pub vae: Vae,
    pub loss: VaeLoss,
}

/// What `config.json` beside the VAE's weights holds (tagged `"kind": "vae"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VaeModelConfig {
    pub vae: VaeConfig,
    pub loss: VaeLossConfig,
    pub standardization: Standardization,
}

impl VaeModelConfig {
    pub fn new(vae: VaeConfig, standardization: Standardization) -> VaeModelConfig {
        VaeModelConfig {
            vae,
            loss: VaeLossConfig {
                latent: vae.latent,
                ..VaeLossConfig::authors()
            },
            standardization,
        }
    }
}

/// The VAE pre-training task.
#[derive(Debug)]
pub struct VaeTask {
    config: VaeModelConfig,
    controller: KlController,
    train_codec: Option<SpectralCodec>,
    eval_codec: Option<SpectralCodec>,
}

impl VaeTask {
    pub fn new(vae: VaeConfig, standardization: Standardization) -> Result<VaeTask> {
        Ok(VaeTask {
            config: VaeModelConfig::new(vae, standardization),
            controller: KlControllerConfig::authors().init()?,
            train_codec: None,
            eval_codec: None,
        })
    }

    pub fn controller(&self) -> &KlController {
        &self.controller
    }

    fn codec(&mut self, device: &Device) -> Result<SpectralCodec> {
        let slot = if device.is_autodiff() {
            &mut self.train_codec
        } else {
            &mut self.eval_codec
        };
        if slot.is_none() {
            *slot = Some(SpectralCodec::new(
                Stft::paper(device)?,
                self.config.standardization,
            ));
        }
        Ok(slot.clone().expect("set above"))
    }
}

impl Task for VaeTask {
    type Model = VaeModel;

    fn kind(&self) -> &'static str {
        ModelKind::Vae.name()
    }

    fn init(&self, device: &Device) -> Result<VaeModel> {
        Ok(VaeModel {
            vae: self.config.vae.init(device)?,
            loss: self.config.loss.init(device),
        })
    }

    fn loss(
        &mut self,
        model: &VaeModel,
        batch: &SampleBatch,
        _epoch: usize,
        _seed: u64,
        device: &Device,
    ) -> Result<StepLoss> {
        let codec = self.codec(device)?;
        let (imu, _) = batch.tensors(device);
        let out = vae_loss(
            model,
            &codec,
            imu,
            &mut self.controller,
            ControllerStep::Update,
            LatentMode::Sample,
        )?;
        Ok(out)
    }

    fn validate(
        &mut self,
        model: &VaeModel,
        batches: &[SampleBatch],
        _steps: usize,
        _seed: u64,
        device: &Device,
    ) -> Result<Validation> {
        let codec = self.codec(device)?;
        let mut controller = self.controller.clone();
        let (mut sums, mut count) = (Vec::<(String, f64)>::new(), 0usize);
        for batch in batches {
            let (imu, _) = batch.tensors(device);
            let out = vae_loss(
                model,
                &codec,
                imu,
                &mut controller,
                ControllerStep::Hold,
                LatentMode::Mean,
            )?;
            for (i, (name, v)) in out.parts.into_iter().enumerate() {
                match sums.get_mut(i) {
                    Some(s) => s.1 += v * batch.size as f64,
                    None => sums.push((name, v * batch.size as f64)),
                }
            }
            count += batch.size;
        }
        if count == 0 {
            return Err(Error::invalid("VAE validation: no validation windows"));
        }
        let parts: Vec<(String, f64)> = sums
            .into_iter()
            .map(|(n, s)| (n, s / count as f64))
            .collect();
        let get = |name: &str| parts.iter().find(|(n, _)| n == name).map_or(0.0, |p| p.1);
        // Reconstruction error of the spectra, in the normalised units: comparable across steps
        // (unlike the total, whose weights and β move).
        let metric = get("spectrum_acc") + get("spectrum_gyro");
        Ok(Validation { metric, parts })
    }

    fn save(&self, model: &VaeModel, dir: &Path) -> Result<()> {
        save_weights(model, &dir.join(MODEL_FILE))?;
        Ok(write_config(dir, ModelKind::Vae, &self.config)?)
    }

    fn load(&self, dir: &Path, device: &Device) -> Result<VaeModel> {
        let (config, model) = load_vae(dir, device)?;
        if config.vae != self.config.vae {
            return Err(Error::checkpoint(
                dir,
                format!(
                    "holds VAE {:?}, the configuration asks for {:?}",
                    config.vae, self.config.vae
                ),
            ));
        }
        Ok(model)
    }

    fn state(&self) -> serde_json::Value {
        serde_json::to_value(&self.controller).unwrap_or(serde_json::Value::Null)
    }

    fn restore(&mut self, state: &serde_json::Value) -> Result<()> {
        self.controller = serde_json::from_value(state.clone()).map_err(|e| {
            Error::invalid(format!(
                "checkpoint: the KL controller state does not parse: {e}"
            ))
        })?;
        Ok(())
    }
}

fn vae_loss(
    model: &VaeModel,
    codec: &SpectralCodec,
    imu: Tensor<3>,
    controller: &mut KlController,
    step: ControllerStep,
    mode: LatentMode,
) -> Result<StepLoss> {
    let spec = codec.imu_spectrum(imu.clone())?;
    let out = model.vae.forward(spec.clone(), mode)?;
    let recon_time = codec.imu_time(out.reconstruction.clone())?;
    let loss = model.loss.forward(
        VaeLossInput {
            recon_spec: out.reconstruction,
            spec,
            recon_time,
            time: imu,
            mu: out.mu,
            logvar: out.logvar,
        },
        controller,
        step,
    )?;
    let parts = vec![
        ("kl".to_string(), scalar(&loss.kl)?),
        ("beta".to_string(), loss.beta),
        ("time_acc".to_string(), scalar(&loss.time_acc)?),
        ("time_gyro".to_string(), scalar(&loss.time_gyro)?),
        ("spectrum_acc".to_string(), scalar(&loss.spectrum_acc)?),
        ("spectrum_gyro".to_string(), scalar(&loss.spectrum_gyro)?),
    ];
    Ok(StepLoss {
        total: loss.total,
        parts,
    })
}

/// Reads a saved VAE (`model.safetensors` + `config.json`).
pub fn load_vae(dir: &Path, device: &Device) -> Result<(VaeModelConfig, VaeModel)> {
    let config: VaeModelConfig = read_config(dir, ModelKind::Vae)?;
    let model = VaeModel {
        vae: config.vae.init(device)?,
        loss: config.loss.init(device),
    };
    Ok((config, load_weights(model, &dir.join(MODEL_FILE))?))
}

/// The trained encoder of a VAE run folder or saved VAE, for PD, with the configuration it
/// was trained with.
pub fn load_vae_encoder(path: &Path, device: &Device) -> Result<(VaeModelConfig, VaeEncoder)> {
    let dir = pdnav_model::model_folder::resolve_model_dir(path)?;
    let (config, model) = load_vae(&dir, device)?;
    Ok((config, model.vae.encoder))
}
