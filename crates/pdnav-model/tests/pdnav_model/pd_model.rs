//! PedestrianDiffusion's forward passes: inference against the same pipeline assembled from the
//! public parts (codec, VAE encoder, text context, UNet, DPM-Solver++), determinism, the
//! regression objective, frozen parts and input errors.

use burn::module::Module;
use burn::optim::GradientsParams;
use burn::prelude::*;
use pdnav_model::diffusion::{DpmSolverPlusPlus, TrainingTimesteps};
use pdnav_model::pedestrian_diffusion::{Objective, PdConfig, PedestrianDiffusion};
use pdnav_model::spectra::{from_unet_output, to_unet_input};
use pdnav_model::text::conditioning_context;
use pdnav_model::vae::LatentMode;
use rand::rngs::StdRng;
use rand::SeedableRng;

use crate::pd_support::{max_abs_diff, prompts, windows};

fn tiny(device: &Device) -> PedestrianDiffusion {
    PedestrianDiffusion::new(&PdConfig::tiny(), device).unwrap()
}

/// The UNet's x0 prediction as a function of (x_t, t), built from the public parts.
fn manual_x0(
    model: &PedestrianDiffusion,
    imu: &Tensor<3>,
    prompts: &[String],
) -> impl Fn(&Tensor<5>, usize) -> Tensor<5> {
    let device = imu.device();
    let x = model.codec.imu_spectrum(imu.clone()).unwrap();
    let latent = model
        .vae_encoder
        .encode(x.clone(), LatentMode::Mean)
        .unwrap();
    let text = model.text_context(prompts, &device).unwrap();
    let context = conditioning_context(latent, text).unwrap();
    let model = model.clone();
    move |x_t: &Tensor<5>, t: usize| {
        let input = to_unet_input(x_t.clone(), x.clone()).unwrap();
        let t = Tensor::<1>::from_floats([t as f32], &device);
        from_unet_output(model.unet.forward(input, t, context.clone())).unwrap()
    }
}

#[test]
fn one_step_is_the_x0_prediction_at_the_last_timestep() {
    let device = Device::flex();
    let model = tiny(&device);
    let (imu, _) = windows(3, 1, &device);
    let prompts = prompts(3);
    let y = model.predict(imu.clone(), &prompts, 1, 7).unwrap();
    assert_eq!(y.dims(), [3, 6, 100]);
    assert!(y.clone().is_finite().all().into_scalar::<bool>());

    let eval = model.valid();
    let x0 = manual_x0(&eval, &imu, &prompts);
    let noise = PedestrianDiffusion::initial_noise(3, 7, &device);
    let expected = eval.codec.target_time(x0(&noise, 999)).unwrap();
    assert!(max_abs_diff(y, expected) < 1e-5);
}

#[test]
fn several_steps_follow_dpm_solver_over_the_unet() {
    let device = Device::flex();
    let model = tiny(&device);
    let (imu, _) = windows(2, 2, &device);
    let prompts = prompts(2);
    let y = model.predict(imu.clone(), &prompts, 3, 11).unwrap();

    let eval = model.valid();
    let x0 = manual_x0(&eval, &imu, &prompts);
    let noise = PedestrianDiffusion::initial_noise(2, 11, &device);
    let spectrum = DpmSolverPlusPlus::paper()
        .sample(|x_t, t| x0(x_t, t), noise, 3)
        .unwrap();
    let expected = eval.codec.target_time(spectrum).unwrap();
    assert!(max_abs_diff(y.clone(), expected) < 1e-5);
    let one = model.predict(imu, &prompts, 1, 11).unwrap();
    assert!(max_abs_diff(y, one) > 1e-6, "3 steps should differ from 1");
}

#[test]
fn predictions_are_deterministic_for_a_seed() {
    let device = Device::flex();
    let model = tiny(&device);
    let (imu, _) = windows(2, 3, &device);
    let prompts = prompts(2);
    let a = model.predict(imu.clone(), &prompts, 2, 5).unwrap();
    let b = model.predict(imu.clone(), &prompts, 2, 5).unwrap();
    let c = model.predict(imu, &prompts, 2, 6).unwrap();
    assert_eq!(max_abs_diff(a.clone(), b), 0.0);
    assert!(max_abs_diff(a, c) > 1e-6, "another seed, other noise");
}

#[test]
fn sampled_latents_are_seeded_too() {
    let device = Device::flex();
    let mut config = PdConfig::tiny();
    config.latent_mode = LatentMode::Sample;
    let sampled = PedestrianDiffusion::new(&config, &device).unwrap();
    let (imu, _) = windows(2, 4, &device);
    let prompts = prompts(2);
    let a = sampled.predict(imu.clone(), &prompts, 1, 9).unwrap();
    let b = sampled.predict(imu, &prompts, 1, 9).unwrap();
    assert_eq!(max_abs_diff(a, b), 0.0);
}

#[test]
fn regression_is_one_deterministic_pass_from_a_zero_target() {
    let device = Device::flex();
    let model = PedestrianDiffusion::new(&PdConfig::tiny().regression(), &device).unwrap();
    assert_eq!(model.objective(), Objective::Regression);
    let (imu, _) = windows(2, 5, &device);
    let prompts = prompts(2);
    let a = model.predict(imu.clone(), &prompts, 1, 1).unwrap();
    let b = model.predict(imu.clone(), &prompts, 1, 2).unwrap();
    let c = model.predict(imu.clone(), &prompts, 4, 3).unwrap();
    assert_eq!(max_abs_diff(a.clone(), b), 0.0);
    assert_eq!(max_abs_diff(a.clone(), c), 0.0);

    let eval = model.valid();
    let x0 = manual_x0(&eval, &imu, &prompts);
    let zeros = Tensor::<5>::zeros([2, 6, 16, 8, 2], &device);
    let expected = eval.codec.target_time(x0(&zeros, 999)).unwrap();
    assert!(max_abs_diff(a, expected) < 1e-5);
}

#[test]
fn repeated_prompts_are_encoded_once_with_the_same_result() {
    let device = Device::flex();
    let model = tiny(&device);
    let p = prompts(2);
    let batch = vec![p[0].clone(), p[1].clone(), p[0].clone()];
    let together = model.text_context(&batch, &device).unwrap();
    assert_eq!(together.dims(), [3, 77, 32]);
    for (row, prompt) in batch.iter().enumerate() {
        let alone = model
            .text_context(std::slice::from_ref(prompt), &device)
            .unwrap();
        assert!(max_abs_diff(together.clone().narrow(0, row, 1), alone) < 1e-6);
    }
    // The two profiles give different contexts, so the prompt reaches the UNet.
    let diff = max_abs_diff(together.clone().narrow(0, 0, 1), together.narrow(0, 1, 1));
    assert!(diff > 1e-4, "{diff}");
}

#[test]
fn training_loss_reports_its_parts_and_trains_only_the_unfrozen_parts() {
    let device = Device::flex().autodiff();
    let model = tiny(&device);
    let (imu, target) = windows(2, 6, &device);
    let mut rng = StdRng::seed_from_u64(0);
    let out = model
        .training_loss(imu, target, &prompts(2), &mut rng)
        .unwrap();
    assert_eq!(out.parts.len(), 20);
    assert_eq!(out.parts[0].0, "velocity/spectrum");
    assert_eq!(out.parts[9].0, "angular_velocity/spectrum_cosine");
    assert_eq!(out.parts[10].0, "log_var/velocity/spectrum");
    // log-variances start at 0, so the total is the sum of the raw terms.
    let raw: f64 = out.parts[..10].iter().map(|(_, v)| v).sum();
    let total = f64::from(out.total.clone().into_scalar::<f32>());
    assert!((total - raw).abs() < 1e-3 * raw, "{total} vs {raw}");
    assert!(out.parts[10..].iter().all(|(_, v)| *v == 0.0));

    let mut grads = out.total.backward();
    let vae = GradientsParams::from_module(&mut grads, &model.vae_encoder).len();
    let unet = GradientsParams::from_module(&mut grads, &model.unet).len();
    let text = GradientsParams::from_module(&mut grads, &model.text).len();
    let loss = GradientsParams::from_module(&mut grads, &model.loss).len();
    assert_eq!(vae, 0, "the VAE encoder is frozen");
    assert!(unet > 100, "{unet}");
    assert!(text > 0, "the embedded text encoder trains");
    assert_eq!(loss, 1, "the log-variances train");
}

#[test]
fn every_training_objective_gives_a_finite_loss() {
    let device = Device::flex().autodiff();
    let (imu, target) = windows(2, 7, &device);
    for timesteps in [
        TrainingTimesteps::Uniform,
        TrainingTimesteps::Zero,
        TrainingTimesteps::AuthorsQuirk,
    ] {
        let mut config = PdConfig::tiny();
        config.objective = Objective::Diffusion {
            training_timesteps: timesteps,
        };
        for config in [config.clone(), config.regression()] {
            let model = PedestrianDiffusion::new(&config, &device).unwrap();
            let out = model
                .training_loss(
                    imu.clone(),
                    target.clone(),
                    &prompts(1),
                    &mut StdRng::seed_from_u64(1),
                )
                .unwrap();
            let total = out.total.into_scalar::<f32>();
            assert!(total.is_finite() && total > 0.0, "{timesteps} {total}");
        }
    }
}

#[test]
fn bad_inputs_are_reported() {
    let device = Device::flex();
    let model = tiny(&device);
    let (imu, target) = windows(2, 8, &device);
    let p = prompts(2);
    let err = |r: pdnav_model::Result<Tensor<3>>| r.unwrap_err().to_string();
    assert!(err(model.predict(imu.clone(), &p, 0, 0)).contains("1 to 50 steps"));
    assert!(err(model.predict(imu.clone(), &p, 51, 0)).contains("got 51"));
    assert!(err(model.predict(imu.clone().narrow(2, 0, 50), &p, 1, 0)).contains("[2, 6, 50]"));
    assert!(err(model.predict(imu.clone(), &[], 1, 0)).contains("no prompts"));
    let long = vec!["walking ".repeat(80)];
    assert!(err(model.predict(imu.clone(), &long, 1, 0)).contains("75 tokens"));
    let three = prompts(3);
    let mut rng = StdRng::seed_from_u64(0);
    let e = model
        .training_loss(imu.clone(), target.clone(), &three, &mut rng)
        .unwrap_err()
        .to_string();
    assert!(e.contains("3 prompts for a batch of 2"), "{e}");
    let e = model
        .training_loss(imu, target.narrow(0, 0, 1), &p, &mut rng)
        .unwrap_err()
        .to_string();
    assert!(e.contains("differs"), "{e}");
}
