//! The tiny model learns: a handful of synthetic windows with a learnable relation (velocity =
//! 0.5 × gravity-free acceleration, angular velocity = gyro) is fitted with AdamW until the raw
//! dual-domain loss has fallen tenfold, and the one-step prediction error with it. The weights
//! and the dropout draw from the global RNG, seeded first, so the run is reproducible.

use std::time::Instant;

use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use pdnav_model::pedestrian_diffusion::{PdConfig, PdLossOutput, PedestrianDiffusion};
use rand::rngs::StdRng;
use rand::SeedableRng;

use crate::own_global_rng;
use crate::pd_support::{prompts, windows};

const WINDOWS: usize = 4;
const LEARNING_RATE: f64 = 3e-3;

/// The sum of the ten unweighted terms (the learned log-variances can make the weighted total
/// negative, so it is not a measure of fit).
fn raw(out: &PdLossOutput) -> f64 {
    out.parts[..10].iter().map(|(_, v)| v).sum()
}

fn mean_abs_error(model: &PedestrianDiffusion, imu: &Tensor<3>, target: &Tensor<3>) -> f32 {
    let p = prompts(WINDOWS);
    let y = model.predict(imu.clone(), &p, 1, 0).unwrap();
    (y - target.clone().without_autodiff())
        .abs()
        .mean()
        .into_scalar::<f32>()
}

fn fit(config: PdConfig, steps: usize) -> (f64, f64, f32, f32) {
    let _rng = own_global_rng();
    let device = Device::flex().autodiff();
    device.seed(0);
    let (imu, target) = windows(WINDOWS, 1, &device);
    let p = prompts(WINDOWS);
    let mut rng = StdRng::seed_from_u64(0);
    let mut model = PedestrianDiffusion::new(&config, &device).unwrap();
    let error_before = mean_abs_error(&model, &imu, &target);
    let mut optim = AdamWConfig::new().init();
    let start = Instant::now();
    let mut first = None;
    let mut last = 0.0;
    for step in 0..steps {
        let out = model
            .training_loss(imu.clone(), target.clone(), &p, &mut rng)
            .unwrap();
        last = raw(&out);
        first.get_or_insert(last);
        if step % 25 == 0 {
            eprintln!(
                "{} step {step}: raw loss {last:.4} ({:?})",
                config.name,
                start.elapsed()
            );
        }
        let grads = GradientsParams::from_grads(out.total.backward(), &model);
        model = optim.step(LEARNING_RATE, model, grads);
    }
    let error_after = mean_abs_error(&model, &imu, &target);
    eprintln!(
        "{}: raw loss {:.4} -> {last:.4}, |error| {error_before:.4} -> {error_after:.4} in {:?}",
        config.name,
        first.unwrap(),
        start.elapsed()
    );
    (first.unwrap(), last, error_before, error_after)
}

#[test]
fn tiny_model_overfits_a_handful_of_windows_with_the_paper_objective() {
    // Diffusion with t uniform over all 1000 timesteps, evaluated at one step (t = 999).
    let (first, last, before, after) = fit(PdConfig::tiny(), 125);
    assert!(last < first / 10.0, "raw loss {first} -> {last}");
    assert!(after < before / 5.0, "mean |error| {before} -> {after}");
}
