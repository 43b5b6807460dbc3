//! The model a run trains: `[model]`'s preset, its objective and its overrides, and the
//! standardisation chosen in `[data]`, resolved into one [`PdConfig`].
//!
//! Overrides are merged key by key into the preset's own serialised form, so any setting of the
//! model's `config.json` can be changed from the run's TOML, and a key the preset does not have is
//! an error naming its full path (`model.overrides.unet.blok_out_channels`).

use pdnav_baselines::{BaselineConfig, BaselinePreset};
use pdnav_data::windows::{Standardization as DataStandardization, PAPER_STD_SCALING};
use pdnav_model::pedestrian_diffusion::PdConfig;
use pdnav_model::spectra::Standardization;
use serde_json::Value;

use crate::batches::TrainingSet;
use crate::config::{ModelConfig, ObjectiveChoice, StandardizationChoice};
use crate::{Error, Result};

/// The model of `[model]`, with standardisation divisors `standardization`.
pub fn resolve(model: &ModelConfig, standardization: Standardization) -> Result<PdConfig> {
    let mut config = PdConfig::by_name(&model.preset)?;
    if model.objective == ObjectiveChoice::Regression {
        config = config.regression();
    }
    config.standardization = standardization;
    if !model.overrides.is_empty() {
        let mut value = serde_json::to_value(&config).map_err(|e| {
            Error::invalid(format!("cannot serialise model '{}': {e}", config.name))
        })?;
        let overrides = serde_json::to_value(&model.overrides)
            .map_err(|e| Error::invalid(format!("[model] overrides: {e}")))?;
        merge(&mut value, &overrides, "model.overrides")?;
        config = serde_json::from_value(value)
            .map_err(|e| Error::invalid(format!("[model] overrides give an invalid model: {e}")))?;
    }
    config.validate()?;
    Ok(config)
}

/// The divisors `[data] standardization` asks for: the paper's, or those of the training set's
/// windows as cut.
pub fn standardization(
    choice: StandardizationChoice,
    train_set: &TrainingSet,
) -> Result<Standardization> {
    Ok(match choice {
        StandardizationChoice::Paper => Standardization::paper(),
        StandardizationChoice::Dataset => DataStandardization::from_windows(
            &train_set.nominal_windows(),
            &pdnav_core::signal::Stft::paper(),
            PAPER_STD_SCALING,
        )?
        .into(),
    })
}

/// The baseline of `[model]`: a `pdnav_baselines` preset (`tlio-pd`, ...) with its overrides
/// (keys of the baseline's `config.json`).
pub fn resolve_baseline(model: &ModelConfig) -> Result<BaselineConfig> {
    let mut config = BaselinePreset::by_name(&model.preset)?.config();
    if model.objective != ObjectiveChoice::Diffusion {
        return Err(Error::invalid(format!(
            "[model] objective applies to PD only; baseline '{}' has its own loss",
            model.preset
        )));
    }
    if !model.overrides.is_empty() {
        let mut value = serde_json::to_value(&config).map_err(|e| {
            Error::invalid(format!("cannot serialise baseline '{}': {e}", config.name))
        })?;
        let overrides = serde_json::to_value(&model.overrides)
            .map_err(|e| Error::invalid(format!("[model] overrides: {e}")))?;
        merge(&mut value, &overrides, "model.overrides")?;
        config = serde_json::from_value(value).map_err(|e| {
            Error::invalid(format!("[model] overrides give an invalid baseline: {e}"))
        })?;
    }
    config.validate()?;
    Ok(config)
}

/// Whether `[model] preset` names a baseline rather than a PD preset.
pub fn is_baseline(model: &ModelConfig) -> bool {
    BaselinePreset::by_name(&model.preset).is_ok()
}

/// Replaces the leaves of `base` named in `overrides`; tables merge recursively.
fn merge(base: &mut Value, overrides: &Value, path: &str) -> Result<()> {
    match (base, overrides) {
        (Value::Object(b), Value::Object(o)) => {
            for (key, value) in o {
                let here = format!("{path}.{key}");
                match b.get_mut(key) {
                    Some(slot) if slot.is_object() && value.is_object() => {
                        merge(slot, value, &here)?
                    }
                    Some(slot) => *slot = value.clone(),
                    None => {
                        let known: Vec<&String> = b.keys().collect();
                        return Err(Error::invalid(format!(
                            "unknown key {here} (the model has {known:?} here)"
                        )));
                    }
                }
            }
            Ok(())
        }
        (b, o) => {
            *b = o.clone();
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(preset: &str, overrides: &str) -> ModelConfig {
        ModelConfig {
            preset: preset.into(),
            overrides: toml::from_str(overrides).unwrap(),
            ..ModelConfig::default()
        }
    }

    #[test]
    fn presets_objectives_and_overrides() {
        let c = resolve(&model("tiny", ""), Standardization::paper()).unwrap();
        assert_eq!(c.name, "tiny");
        let mut m = model("tiny", "default_steps = 5");
        m.objective = ObjectiveChoice::Regression;
        let c = resolve(&m, Standardization::paper()).unwrap();
        assert_eq!(c.default_steps, 5);
        assert_eq!(c.name, "tiny-regression");
        let e = resolve(&model("tiny", "[unet]\nblok = 3"), Standardization::paper())
            .unwrap_err()
            .to_string();
        assert!(e.contains("model.overrides.unet.blok"), "{e}");
        assert!(resolve(&model("huge", ""), Standardization::paper()).is_err());
    }

    #[test]
    fn training_timesteps_override() {
        use pdnav_model::diffusion::TrainingTimesteps;
        use pdnav_model::pedestrian_diffusion::Objective;
        let mix = "[objective]\ntraining_timesteps = { terminal-mix = { terminal_share = 0.5 } }";
        let c = resolve(&model("tiny", mix), Standardization::paper()).unwrap();
        assert_eq!(
            c.objective,
            Objective::Diffusion {
                training_timesteps: TrainingTimesteps::TerminalMix {
                    terminal_share: 0.5
                }
            }
        );
        let quirk = "[objective]\ntraining_timesteps = \"authors-quirk\"";
        let c = resolve(&model("tiny", quirk), Standardization::paper()).unwrap();
        assert_eq!(
            c.objective,
            Objective::Diffusion {
                training_timesteps: TrainingTimesteps::AuthorsQuirk
            }
        );
        let bad = mix.replace("0.5", "2.0");
        let e = resolve(&model("tiny", &bad), Standardization::paper())
            .unwrap_err()
            .to_string();
        assert!(e.contains("terminal_share") && e.contains('2'), "{e}");
    }
}
