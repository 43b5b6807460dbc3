//! ControlVAE's PI controller for the KL weight β.
//!
//! A fixed β either lets the posterior collapse (β too large) or leaves the latent unregularised (too
//! small). The controller instead steers the observed KL towards a target: with `e = KL − target` and
//! the running sum `I = Σ e` (no anti-windup, as the authors have it) it updates multiplicatively,
//! `β ← clamp(β · exp(clamp(kp·e + ki·I, ±max_log_step)), beta_min, beta_max)`, so β rises while the
//! KL is above the target and falls while it is below.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The authors' target: KL per latent dimension (their batch-mean KL / 512).
const AUTHORS_TARGET_KL: f64 = 0.1;
const AUTHORS_KP: f64 = 0.01;
const AUTHORS_KI: f64 = 1e-4;
const AUTHORS_BETA_INIT: f64 = 1.0;
const AUTHORS_BETA_MIN: f64 = 1e-5;
const AUTHORS_BETA_MAX: f64 = 1000.0;
/// Largest |log β| change in one update (the authors clamp the PI output to ±2).
const AUTHORS_MAX_LOG_STEP: f64 = 2.0;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KlControllerConfig {
    /// Target KL, in the units of [`super::kl_divergence`] (per latent dimension).
    pub target_kl: f64,
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain.
    pub ki: f64,
    pub beta_init: f64,
    pub beta_min: f64,
    pub beta_max: f64,
    /// Bound on the PI output, i.e. on |log β_new − log β_old|.
    pub max_log_step: f64,
}

impl KlControllerConfig {
    /// The authors' settings: target 0.1, kp 0.01, ki 1e-4, β from 1 in [1e-5, 1000], steps ±2.
    pub fn authors() -> Self {
        Self {
            target_kl: AUTHORS_TARGET_KL,
            kp: AUTHORS_KP,
            ki: AUTHORS_KI,
            beta_init: AUTHORS_BETA_INIT,
            beta_min: AUTHORS_BETA_MIN,
            beta_max: AUTHORS_BETA_MAX,
            max_log_step: AUTHORS_MAX_LOG_STEP,
        }
    }

    pub fn init(&self) -> Result<KlController> {
        KlController::new(*self)
    }
}

/// The controller's state; serialisable so that training can checkpoint and resume it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KlController {
    config: KlControllerConfig,
    beta: f64,
    integral: f64,
}

impl KlController {
    pub fn new(config: KlControllerConfig) -> Result<Self> {
        let c = &config;
        let positive = [c.beta_init, c.beta_min, c.beta_max, c.max_log_step];
        if !positive.iter().all(|v| v.is_finite() && *v > 0.0)
            || ![c.target_kl, c.kp, c.ki].iter().all(|v| v.is_finite())
            || c.beta_min > c.beta_max
        {
            return Err(Error::invalid_config(format!(
                "KL controller: need finite gains and 0 < beta_min <= beta_max, positive beta_init \
                 and max_log_step, got {config:?}"
            )));
        }
        Ok(Self {
            config,
            beta: c.beta_init.clamp(c.beta_min, c.beta_max),
            integral: 0.0,
        })
    }

    pub fn config(&self) -> KlControllerConfig {
        self.config
    }

    /// The current weight β.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// The accumulated error Σ (KL − target).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// One controller step with this batch's KL; returns the new β. A non-finite KL is an error and
    /// leaves the state unchanged (it would poison the integral for the rest of training).
    pub fn update(&mut self, kl: f64) -> Result<f64> {
        if !kl.is_finite() {
            return Err(Error::invalid_input(format!(
                "KL controller: non-finite KL {kl}"
            )));
        }
        let c = &self.config;
        let error = kl - c.target_kl;
        self.integral += error;
        let step = (c.kp * error + c.ki * self.integral).clamp(-c.max_log_step, c.max_log_step);
        self.beta = (self.beta * step.exp()).clamp(c.beta_min, c.beta_max);
        Ok(self.beta)
    }
}
