//! The learning-rate schedule: linear warm-up, then cosine decay over the real number of steps of
//! the first stage, then optionally a second stage whose rate is cut on validation plateaus.
//!
//! The authors' Lightning run computed the cosine's length from `max_epochs = -1`, so after the
//! warm-up their rate flipped between two values every step (docs/MODEL.md, authors' code §4); here the
//! length is the number of steps the run really takes. The state is plain serde data so that a
//! resumed run continues the same curve.

use serde::{Deserialize, Serialize};

use crate::config::{Stage2Config, TrainConfig};

/// The schedule and the plateau state of its second stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LrSchedule {
    pub base_lr: f64,
    pub min_lr: f64,
    pub warmup_steps: usize,
    /// Steps of the warm-up + cosine stage.
    pub stage1_steps: usize,
    pub stage2: Option<Plateau>,
}

/// Reduce-on-plateau: the rate is multiplied by `factor` after `patience` validations without a
/// new best, never below `min_lr`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plateau {
    pub steps: usize,
    pub lr: f64,
    pub factor: f64,
    pub patience: usize,
    pub min_lr: f64,
    /// Best validation metric seen in this stage, and validations since it.
    pub best: Option<f64>,
    pub stalled: usize,
}

impl LrSchedule {
    /// The schedule of `config` with `stage1_steps` first-stage steps.
    pub fn new(config: &TrainConfig, stage1_steps: usize) -> LrSchedule {
        LrSchedule {
            base_lr: config.lr,
            min_lr: config.min_lr,
            warmup_steps: (config.warmup * stage1_steps as f64).round() as usize,
            stage1_steps,
            stage2: config.stage2.as_ref().map(Plateau::new),
        }
    }

    /// Steps of both stages.
    pub fn total_steps(&self) -> usize {
        self.stage1_steps + self.stage2.as_ref().map_or(0, |p| p.steps)
    }

    /// Whether `step` (0-based) is in the second stage.
    pub fn in_stage2(&self, step: usize) -> bool {
        step >= self.stage1_steps && self.stage2.is_some()
    }

    /// The learning rate of optimiser step `step` (0-based).
    pub fn lr(&self, step: usize) -> f64 {
        // Linear ramp that reaches the base rate at the first step after the warm-up, so even a
        // one-step warm-up starts below it.
        if step < self.warmup_steps {
            return self.base_lr * (step + 1) as f64 / (self.warmup_steps + 1) as f64;
        }
        if step < self.stage1_steps {
            let span = (self.stage1_steps - self.warmup_steps).max(1) as f64;
            let progress = (step - self.warmup_steps) as f64 / span;
            let cosine = 0.5 * (1.0 + (std::f64::consts::PI * progress).cos());
            return self.min_lr + (self.base_lr - self.min_lr) * cosine;
        }
        match &self.stage2 {
            Some(p) => p.lr,
            None => self.min_lr,
        }
    }

    /// Feeds a validation metric (lower is better) taken after step `step`; in the second stage
    /// this may reduce the rate. Returns whether it did.
    pub fn on_validation(&mut self, step: usize, metric: f64) -> bool {
        if !self.in_stage2(step) {
            return false;
        }
        self.stage2.as_mut().is_some_and(|p| p.observe(metric))
    }
}

impl Plateau {
    fn new(config: &Stage2Config) -> Plateau {
        Plateau {
            steps: config.steps,
            lr: config.lr,
            factor: config.factor,
            patience: config.patience,
            min_lr: config.min_lr,
            best: None,
            stalled: 0,
        }
    }

    fn observe(&mut self, metric: f64) -> bool {
        if self.best.is_none_or(|b| metric < b) {
            self.best = Some(metric);
            self.stalled = 0;
            return false;
        }
        self.stalled += 1;
        if self.stalled > self.patience {
            self.stalled = 0;
            let reduced = (self.lr * self.factor).max(self.min_lr);
            let changed = reduced < self.lr;
            self.lr = reduced;
            return changed;
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn config(stage2: Option<Stage2Config>) -> TrainConfig {
        TrainConfig {
            lr: 1e-3,
            min_lr: 1e-5,
            warmup: 0.1,
            stage2,
            ..TrainConfig::default()
        }
    }

    #[test]
    fn warmup_then_cosine_over_the_real_length() {
        let s = LrSchedule::new(&config(None), 100);
        assert_eq!(s.warmup_steps, 10);
        assert_relative_eq!(s.lr(0), 1e-3 / 11.0);
        assert_relative_eq!(s.lr(9), 1e-3 * 10.0 / 11.0);
        assert_relative_eq!(s.lr(10), 1e-3);
        // Halfway through the cosine: the midpoint of base and min.
        assert_relative_eq!(s.lr(55), 1e-5 + (1e-3 - 1e-5) * 0.5, epsilon = 1e-12);
        // Monotone after the warm-up: no oscillation.
        for k in 10..99 {
            assert!(s.lr(k + 1) <= s.lr(k));
        }
        assert!(s.lr(99) > 1e-5 && s.lr(99) < 1.1e-5);
        assert_eq!(s.total_steps(), 100);
    }

    #[test]
    fn plateau_stage_cuts_the_rate_after_patience() {
        let stage2 = Stage2Config {
            steps: 50,
            lr: 1e-4,
            factor: 0.5,
            patience: 1,
            min_lr: 3e-5,
        };
        let mut s = LrSchedule::new(&config(Some(stage2)), 100);
        assert_eq!(s.total_steps(), 150);
        assert!(!s.on_validation(50, 1.0), "stage 1 ignores plateaus");
        assert_relative_eq!(s.lr(100), 1e-4);
        assert!(!s.on_validation(100, 1.0));
        assert!(!s.on_validation(110, 1.0));
        assert!(s.on_validation(120, 1.0));
        assert_relative_eq!(s.lr(121), 5e-5);
        assert!(!s.on_validation(130, 0.5));
        assert!(!s.on_validation(140, 0.6));
        assert!(s.on_validation(145, 0.6));
        assert_relative_eq!(s.lr(146), 3e-5, epsilon = 1e-15);
    }
}
