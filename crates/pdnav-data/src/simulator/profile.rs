//! Smooth functions of time with exact derivatives: the building blocks of the simulated motion.
//!
//! * [`RampProfile`]: piecewise-constant targets joined by quintic smootherstep ramps (C², so the
//!   acceleration it implies is continuous): speed, cadence, heading, climb rate.
//! * [`Oscillation`]: a sum of sinusoids with random phases, for slow wandering (hand pose, head
//!   yaw, heading) and fast jitter (hand tremor, trolley wheels).
//! * [`HermiteIntegral`]: the running integral of a sampled jet (position from velocity, gait
//!   phase from cadence), fourth-order accurate because it uses the derivative as well.

use std::f64::consts::TAU;

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use super::kinematics::Jet;

/// One smooth change of a [`RampProfile`]: from `start_s` on, over `duration_s`, by `delta`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ramp {
    pub start_s: f64,
    pub duration_s: f64,
    pub delta: f64,
}

/// A value that holds between ramps and moves along the smootherstep
/// `S(u) = 10u³ − 15u⁴ + 6u⁵` during each (ramps sorted, not overlapping).
#[derive(Debug, Clone, PartialEq)]
pub struct RampProfile {
    ramps: Vec<Ramp>,
    /// The value before each ramp starts.
    before: Vec<f64>,
    last: f64,
}

impl RampProfile {
    /// `ramps` must be sorted by start and not overlap (the scenario guarantees it).
    pub fn new(initial: f64, ramps: Vec<Ramp>) -> RampProfile {
        let mut before = Vec::with_capacity(ramps.len());
        let mut value = initial;
        for r in &ramps {
            before.push(value);
            value += r.delta;
        }
        RampProfile {
            ramps,
            before,
            last: value,
        }
    }

    pub fn eval(&self, t: f64) -> Jet {
        let started = self.ramps.partition_point(|r| r.start_s <= t);
        if started == 0 {
            return Jet::constant(self.before.first().copied().unwrap_or(self.last));
        }
        let i = started - 1;
        let r = &self.ramps[i];
        let u = (t - r.start_s) / r.duration_s;
        if u >= 1.0 {
            let done = self.before.get(i + 1).copied().unwrap_or(self.last);
            return Jet::constant(done);
        }
        let s = smootherstep(u);
        Jet::new(
            self.before[i] + r.delta * s.value,
            r.delta * s.rate / r.duration_s,
            r.delta * s.accel / (r.duration_s * r.duration_s),
        )
    }
}

/// `S(u) = 10u³ − 15u⁴ + 6u⁵` and its derivatives in `u`, for `u` in [0, 1].
fn smootherstep(u: f64) -> Jet {
    let u2 = u * u;
    Jet::new(
        u2 * u * (10.0 + u * (-15.0 + 6.0 * u)),
        30.0 * u2 * (1.0 - u) * (1.0 - u),
        60.0 * u * (1.0 - u) * (1.0 - 2.0 * u),
    )
}

/// `Σ aₖ sin(2π fₖ t + φₖ)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Oscillation {
    terms: Vec<(f64, f64, f64)>,
}

impl Oscillation {
    pub fn none() -> Oscillation {
        Oscillation { terms: Vec::new() }
    }

    /// `count` sinusoids with frequencies uniform in `[low_hz, high_hz]`, random phases, and equal
    /// amplitudes scaled so that the sum's RMS is `rms`.
    pub fn random<R: Rng>(
        rng: &mut R,
        rms: f64,
        low_hz: f64,
        high_hz: f64,
        count: usize,
    ) -> Oscillation {
        let amplitude = rms * (2.0 / count.max(1) as f64).sqrt();
        let terms = (0..count)
            .map(|_| {
                let f = rng.random_range(low_hz..=high_hz);
                (amplitude, TAU * f, rng.random_range(0.0..TAU))
            })
            .collect();
        Oscillation { terms }
    }

    /// The sum of two oscillations.
    pub fn plus(mut self, other: Oscillation) -> Oscillation {
        self.terms.extend(other.terms);
        self
    }

    /// The highest frequency present (Hz), 0 for none.
    pub fn max_frequency_hz(&self) -> f64 {
        self.terms.iter().map(|t| t.1 / TAU).fold(0.0, f64::max)
    }

    pub fn eval(&self, t: f64) -> Jet {
        self.terms.iter().fold(Jet::ZERO, |acc, &(a, w, p)| {
            let (s, c) = (w * t + p).sin_cos();
            acc + Jet::new(a * s, a * w * c, -a * w * w * s)
        })
    }
}

/// The running integral `∫ x dt` of a function sampled at a fixed step, from its value and
/// derivative at each sample (cubic Hermite, exact for cubics):
/// `I += h/2 (x₀ + x₁) + h²/12 (ẋ₀ − ẋ₁)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HermiteIntegral {
    integral: f64,
    last: Option<(f64, f64)>,
}

impl HermiteIntegral {
    pub fn new(initial: f64) -> HermiteIntegral {
        HermiteIntegral {
            integral: initial,
            last: None,
        }
    }

    /// Advances by `step_s` to a sample where the integrand is `x` (value and rate), returning the
    /// integral there as a jet (`value` = integral, `rate` = x, `accel` = ẋ). The first call only
    /// records the starting sample.
    pub fn advance(&mut self, step_s: f64, x: Jet) -> Jet {
        if let Some((x0, d0)) = self.last {
            self.integral += 0.5 * step_s * (x0 + x.value) + step_s * step_s / 12.0 * (d0 - x.rate);
        }
        self.last = Some((x.value, x.rate));
        Jet::new(self.integral, x.value, x.rate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn ramps_hold_move_and_are_smooth() {
        let p = RampProfile::new(
            1.0,
            vec![
                Ramp {
                    start_s: 2.0,
                    duration_s: 1.0,
                    delta: 2.0,
                },
                Ramp {
                    start_s: 5.0,
                    duration_s: 2.0,
                    delta: -3.0,
                },
            ],
        );
        assert_eq!(p.eval(0.0), Jet::constant(1.0));
        assert_eq!(p.eval(4.0), Jet::constant(3.0));
        assert_eq!(p.eval(9.0), Jet::constant(0.0));
        let mid = p.eval(2.5);
        assert!((mid.value - 2.0).abs() < 1e-12);
        // Peak slope of the smootherstep is 15/8 delta / duration.
        assert!((mid.rate - 2.0 * 15.0 / 8.0).abs() < 1e-12);
        // Derivatives against finite differences inside a ramp, and continuity at its ends.
        let h = 1e-5;
        for t in [5.3, 6.1, 6.9] {
            let j = p.eval(t);
            let d = (p.eval(t + h).value - p.eval(t - h).value) / (2.0 * h);
            let dd = (p.eval(t + h).rate - p.eval(t - h).rate) / (2.0 * h);
            assert!(
                (j.rate - d).abs() < 1e-8 && (j.accel - dd).abs() < 1e-6,
                "{t}"
            );
        }
        for t in [2.0, 3.0 - 1e-12, 5.0, 7.0 - 1e-12] {
            let j = p.eval(t);
            assert!(j.rate.abs() < 1e-9 && j.accel.abs() < 1e-9, "{t}: {j:?}");
        }
    }

    #[test]
    fn oscillation_has_the_requested_rms() {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(3);
        let o = Oscillation::random(&mut rng, 0.5, 0.2, 0.4, 4);
        let n = 200_000;
        let ms: f64 = (0..n)
            .map(|k| o.eval(k as f64 * 0.05).value.powi(2))
            .sum::<f64>()
            / n as f64;
        assert!((ms.sqrt() - 0.5).abs() < 0.02, "{}", ms.sqrt());
        assert!(o.max_frequency_hz() <= 0.4);
    }

    #[test]
    fn hermite_integral_is_exact_for_cubics() {
        // x(t) = t³ - t, ∫₀ᵗ x = t⁴/4 - t²/2.
        let mut i = HermiteIntegral::new(0.0);
        let h = 0.1;
        let mut last = Jet::ZERO;
        for k in 0..=30 {
            let t = k as f64 * h;
            last = i.advance(h, Jet::new(t * t * t - t, 3.0 * t * t - 1.0, 6.0 * t));
        }
        let t: f64 = 3.0;
        assert!((last.value - (t.powi(4) / 4.0 - t * t / 2.0)).abs() < 1e-10);
    }
}
