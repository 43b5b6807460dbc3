//! DPM-Solver++ (Lu et al. 2022) multistep sampler for an x₀-predicting network, matching diffusers'
//! `DPMSolverMultistepScheduler` with the authors' settings: `algorithm_type = "dpmsolver++"`,
//! midpoint solver, `prediction_type = "sample"`, linspace timestep spacing and final sigma 0.
//!
//! With final sigma 0 the last step is always first order, which is what `lower_order_final` asks
//! for; for a second-order solver that setting has no further effect, so it is not a knob here.
//! The whole batch shares one timestep per step. The sampler is rank-generic: `Tensor<D>`.

use burn::prelude::*;
use serde::{Deserialize, Serialize};

use super::schedule::NoiseSchedule;
use crate::{Error, Result};

/// Largest number of inference steps the sampler accepts.
pub const MAX_INFERENCE_STEPS: usize = 50;

/// Order of the multistep update.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverOrder {
    /// First order (DDIM-equivalent). What the authors' loop really ran: it called `set_timesteps`
    /// before every step, which wiped the multistep history (docs/MODEL.md, authors' code §9).
    First,
    /// Second-order multistep (the paper's setting): the first step is first order for lack of history.
    #[default]
    Second,
}

/// Sampler settings.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DpmSolverConfig {
    pub order: SolverOrder,
}

/// The inference timesteps and their noise-to-signal ratios for one sampling run.
#[derive(Clone, Debug, PartialEq)]
pub struct InferenceSchedule {
    /// Descending training timesteps the network is evaluated at, one per step.
    pub timesteps: Vec<usize>,
    /// σ/α at each timestep, plus the final 0: `timesteps.len() + 1` entries.
    pub sigmas: Vec<f64>,
}

/// DPM-Solver++ over a [`NoiseSchedule`].
#[derive(Clone, Debug, PartialEq)]
pub struct DpmSolverPlusPlus {
    schedule: NoiseSchedule,
    config: DpmSolverConfig,
}

impl DpmSolverPlusPlus {
    pub fn new(schedule: NoiseSchedule, config: DpmSolverConfig) -> Self {
        Self { schedule, config }
    }

    /// The paper's sampler: second order over the paper's noise schedule.
    pub fn paper() -> Self {
        Self::new(NoiseSchedule::paper(), DpmSolverConfig::default())
    }

    pub fn schedule(&self) -> &NoiseSchedule {
        &self.schedule
    }

    pub fn config(&self) -> DpmSolverConfig {
        self.config
    }

    /// diffusers' linspace spacing: `linspace(0, T−1, steps+1).round()[::-1][:-1]` (numpy rounds
    /// half to even: 166.5 → 166 at 6 steps), then σ/α at those timesteps and a final 0.
    pub fn set_timesteps(&self, steps: usize) -> Result<InferenceSchedule> {
        if !(1..=MAX_INFERENCE_STEPS).contains(&steps) {
            return Err(Error::invalid_input(format!(
                "DPM-Solver++ needs 1 to {MAX_INFERENCE_STEPS} inference steps, got {steps}"
            )));
        }
        let last = (self.schedule.num_train_timesteps() - 1) as f64;
        let spacing = last / steps as f64;
        let timesteps: Vec<usize> = (1..=steps)
            .rev()
            .map(|i| {
                if i == steps {
                    last as usize
                } else {
                    (i as f64 * spacing).round_ties_even() as usize
                }
            })
            .collect();
        let mut sigmas = timesteps
            .iter()
            .map(|&t| self.schedule.noise_to_signal(t))
            .collect::<Result<Vec<f64>>>()?;
        sigmas.push(0.0);
        Ok(InferenceSchedule { timesteps, sigmas })
    }

    /// Start a step-by-step run of `steps` steps (for callers that drive the loop themselves).
    pub fn start<const D: usize>(&self, steps: usize) -> Result<DpmSolverRun<D>> {
        Ok(DpmSolverRun {
            plan: self.set_timesteps(steps)?,
            order: self.config.order,
            index: 0,
            previous_x0: None,
        })
    }

    /// Run the whole sampler from `x_start` (the pure-noise x_T): `model(x_t, t)` must return the
    /// x₀ prediction for the whole batch at timestep `t`, with the shape of `x_t`.
    pub fn sample<const D: usize>(
        &self,
        mut model: impl FnMut(&Tensor<D>, usize) -> Tensor<D>,
        x_start: Tensor<D>,
        steps: usize,
    ) -> Result<Tensor<D>> {
        let mut run = self.start::<D>(steps)?;
        let mut x = x_start;
        while let Some(t) = run.timestep() {
            let x0 = model(&x, t);
            x = run.step(x0, x)?;
        }
        Ok(x)
    }
}

/// State of one sampling run: where it is and the previous x₀ prediction (the multistep history).
#[derive(Clone, Debug)]
pub struct DpmSolverRun<const D: usize> {
    plan: InferenceSchedule,
    order: SolverOrder,
    index: usize,
    previous_x0: Option<Tensor<D>>,
}

impl<const D: usize> DpmSolverRun<D> {
    pub fn schedule(&self) -> &InferenceSchedule {
        &self.plan
    }

    /// Timestep at which to evaluate the model next; `None` once the run is finished.
    pub fn timestep(&self) -> Option<usize> {
        self.plan.timesteps.get(self.index).copied()
    }

    /// Advance `sample` (x at the current timestep) by one step given the model's x₀ prediction.
    pub fn step(&mut self, x0: Tensor<D>, sample: Tensor<D>) -> Result<Tensor<D>> {
        let steps = self.plan.timesteps.len();
        if self.index >= steps {
            return Err(Error::invalid_input(format!(
                "DPM-Solver++ run already finished its {steps} steps"
            )));
        }
        if x0.dims() != sample.dims() {
            return Err(Error::invalid_input(format!(
                "DPM-Solver++ step: model output shape {:?} differs from sample shape {:?}",
                x0.dims(),
                sample.dims()
            )));
        }
        let i = self.index;
        let (target, current) = (self.plan.sigmas[i + 1], self.plan.sigmas[i]);
        let next = if target == 0.0 {
            // σ_t = 0 means λ_t = ∞: the first-order update's limit is x₀ itself, bit for bit.
            x0.clone()
        } else {
            let (alpha_t, sigma_t) = vp_scales(target);
            let (alpha_s0, sigma_s0) = vp_scales(current);
            let h = half_log_snr(alpha_t, sigma_t) - half_log_snr(alpha_s0, sigma_s0);
            let decay = sigma_t / sigma_s0;
            let weight = -alpha_t * (-h).exp_m1();
            match (&self.previous_x0, self.order) {
                (Some(previous), SolverOrder::Second) => {
                    let (alpha_s1, sigma_s1) = vp_scales(self.plan.sigmas[i - 1]);
                    let h_0 = half_log_snr(alpha_s0, sigma_s0) - half_log_snr(alpha_s1, sigma_s1);
                    let d1 = (x0.clone() - previous.clone()).mul_scalar((h / h_0) as f32);
                    sample.mul_scalar(decay as f32)
                        + x0.clone().mul_scalar(weight as f32)
                        + d1.mul_scalar((0.5 * weight) as f32)
                }
                _ => sample.mul_scalar(decay as f32) + x0.clone().mul_scalar(weight as f32),
            }
        };
        self.previous_x0 = Some(x0);
        self.index += 1;
        Ok(next)
    }
}

/// (α, σ) of the variance-preserving process from the ratio σ/α: α = 1/√(1+r²), σ = r·α.
fn vp_scales(noise_to_signal: f64) -> (f64, f64) {
    let alpha = 1.0 / (noise_to_signal * noise_to_signal + 1.0).sqrt();
    (alpha, noise_to_signal * alpha)
}

fn half_log_snr(alpha: f64, sigma: f64) -> f64 {
    alpha.ln() - sigma.ln()
}
