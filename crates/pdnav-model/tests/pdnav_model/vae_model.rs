//! VAE encoder/decoder sizes and behaviour, the PI controller on a toy problem, and the ControlVAE loss
//! against a torch golden.

use burn::module::{Module, Param};
use burn::prelude::*;
use pdnav_model::vae::{
    kl_divergence, ControllerStep, KlController, KlControllerConfig, LatentMode, VaeConfig,
    VaeLossConfig, VaeLossInput,
};
use serde_json::Value;

use crate::golden_support::{floats, golden, scalar, tensor, values};

#[test]
fn paper_encoder_has_exactly_2_625_536_parameters() {
    // Conv3d 6·16·8·2·1024 + 1024, GroupNorm 2·1024, two Linear 1024·512 + 512.
    let encoder = VaeConfig::paper().init_encoder(&Device::flex()).unwrap();
    assert_eq!(encoder.num_params(), 2_625_536);
}

#[test]
fn paper_decoder_mirrors_the_encoder() {
    // Linear 512·1024 + 1024, GroupNorm 2·1024, ConvTranspose3d 1024·6·16·8·2 + 6.
    let decoder = VaeConfig::paper().init_decoder(&Device::flex()).unwrap();
    assert_eq!(decoder.num_params(), 525_312 + 2_048 + 1_572_870);
}

#[test]
fn encoder_and_decoder_shapes() {
    let device = Device::flex();
    let config = VaeConfig::tiny();
    let vae = config.init(&device).unwrap();
    let x = Tensor::<5>::random(
        [3, 6, 16, 8, 2],
        burn::tensor::Distribution::Default,
        &device,
    );
    let (mu, logvar) = vae.encoder.forward(x.clone()).unwrap();
    assert_eq!(mu.dims(), [3, config.latent]);
    assert_eq!(logvar.dims(), [3, config.latent]);
    let out = vae.forward(x, LatentMode::Mean).unwrap();
    assert_eq!(out.reconstruction.dims(), [3, 6, 16, 8, 2]);
    assert_eq!(values(out.z), values(out.mu));
}

#[test]
fn mean_mode_is_deterministic_and_sampling_is_not() {
    let device = Device::flex();
    let encoder = VaeConfig::tiny().init_encoder(&device).unwrap();
    let x = Tensor::<5>::random(
        [2, 6, 16, 8, 2],
        burn::tensor::Distribution::Default,
        &device,
    );
    let (mu, _) = encoder.forward(x.clone()).unwrap();
    let a = values(encoder.encode(x.clone(), LatentMode::Mean).unwrap());
    let b = values(encoder.encode(x.clone(), LatentMode::Mean).unwrap());
    assert_eq!(a, b);
    assert_eq!(a, values(mu));
    let s1 = values(encoder.encode(x.clone(), LatentMode::Sample).unwrap());
    let s2 = values(encoder.encode(x, LatentMode::Sample).unwrap());
    assert_ne!(s1, s2);
    assert_ne!(s1, a);
}

#[test]
fn sampling_follows_mu_and_sigma() {
    // Encoder with zero conv weights: the linear heads see a constant and give μ = bias_mu and
    // log σ² = bias_logvar for every input. Set them to 2 and log(0.25), then draw many samples.
    let device = Device::flex();
    let config = VaeConfig {
        latent: 4,
        ..VaeConfig::tiny()
    };
    let mut encoder = config.init_encoder(&device).unwrap();
    let zero_w = |p: &Param<Tensor<2>>| Param::from_tensor(p.val().zeros_like());
    encoder.fc_mu.weight = zero_w(&encoder.fc_mu.weight);
    encoder.fc_logvar.weight = zero_w(&encoder.fc_logvar.weight);
    encoder.fc_mu.bias = Some(Param::from_tensor(Tensor::full([4], 2.0, &device)));
    encoder.fc_logvar.bias = Some(Param::from_tensor(Tensor::full([4], 0.25f64.ln(), &device)));
    device.seed(7);
    let n = 4000;
    let x = Tensor::<5>::zeros([n, 6, 16, 8, 2], &device);
    let z = values(encoder.encode(x, LatentMode::Sample).unwrap());
    let mean = z.iter().map(|&v| v as f64).sum::<f64>() / z.len() as f64;
    let var = z.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / z.len() as f64;
    assert!((mean - 2.0).abs() < 0.02, "mean {mean}");
    assert!((var - 0.25).abs() < 0.02, "variance {var}");
}

#[test]
fn encoder_rejects_a_wrong_shape() {
    let device = Device::flex();
    let encoder = VaeConfig::tiny().init_encoder(&device).unwrap();
    let err = encoder
        .forward(Tensor::<5>::zeros([1, 6, 16, 7, 2], &device))
        .unwrap_err();
    assert!(err.to_string().contains("VAE encoder"), "{err}");
    let bad = VaeConfig {
        groups: 5,
        ..VaeConfig::tiny()
    };
    assert!(bad.init_encoder(&device).is_err());
}

#[test]
fn kl_divergence_closed_form() {
    // μ = 1, log σ² = 0 in every one of 8 dimensions: KL = ½·8·1 = 4 per sample, /8 = 0.5.
    let device = Device::flex();
    let mu = Tensor::<2>::ones([3, 8], &device);
    let logvar = Tensor::<2>::zeros([3, 8], &device);
    assert!((scalar(kl_divergence(mu, logvar, 8).unwrap()) - 0.5).abs() < 1e-6);
    // μ = 0, σ² = e: ½(e − 1 − 1) per dimension.
    let mu = Tensor::<2>::zeros([2, 8], &device);
    let logvar = Tensor::<2>::ones([2, 8], &device);
    let want = 0.5 * (std::f64::consts::E - 2.0);
    assert!((scalar(kl_divergence(mu, logvar, 8).unwrap()) - want).abs() < 1e-6);
}

#[test]
fn controller_raises_beta_above_target_and_lowers_it_below() {
    let mut c = KlControllerConfig::authors().init().unwrap();
    assert_eq!(c.beta(), 1.0);
    // KL 1.1 with target 0.1: error 1, integral 1, step 0.01 + 1e-4.
    let beta = c.update(1.1).unwrap();
    assert!((beta - (0.0101f64).exp()).abs() < 1e-12);
    assert!(c.update(1.1).unwrap() > beta);
    let mut c = KlControllerConfig::authors().init().unwrap();
    assert!(c.update(0.0).unwrap() < 1.0);
    // Huge errors are clamped to exp(±2) per step, and β to [1e-5, 1000].
    let mut c = KlControllerConfig::authors().init().unwrap();
    assert!((c.update(1e6).unwrap() - 2f64.exp()).abs() < 1e-9);
    for _ in 0..10 {
        c.update(1e6).unwrap();
    }
    assert_eq!(c.beta(), 1000.0);
    assert!(c.update(f64::NAN).is_err());
    assert_eq!(c.beta(), 1000.0);
}

#[test]
fn controller_drives_kl_to_the_target_on_a_toy_problem() {
    // One latent dimension, log σ² = 0: reconstruction (μ − 3)² plus β·KL with KL = ½μ². For a given β
    // the optimum is μ = 6 / (2 + β), so KL = 0.5 needs μ = 1, β = 4. Gradient descent on μ with the
    // authors' controller (target 0.5 here) must settle there from β = 1, where KL would be 2.
    let mut controller = KlController::new(KlControllerConfig {
        target_kl: 0.5,
        ..KlControllerConfig::authors()
    })
    .unwrap();
    let mut mu = 0.0f64;
    let lr = 0.05;
    let mut history = Vec::new();
    for _ in 0..20_000 {
        let kl = 0.5 * mu * mu;
        let beta = controller.update(kl).unwrap();
        mu -= lr * (2.0 * (mu - 3.0) + beta * mu);
        history.push((kl, beta));
    }
    let kl = 0.5 * mu * mu;
    assert!((kl - 0.5).abs() < 0.01, "KL {kl}");
    assert!(
        (controller.beta() - 4.0).abs() < 0.1,
        "beta {}",
        controller.beta()
    );
    // Early on the KL is above the target and β rises.
    let ((kl_20, beta_20), (kl_100, beta_100)) = (history[20], history[100]);
    assert!(kl_20 > 0.5 && kl_100 > 0.5);
    assert!(beta_100 > beta_20 && beta_20 > 1.0);
}

fn num(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} missing"))
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs().max(1e-3),
        "{what}: got {got}, want {want}"
    );
}

fn golden_input(g: &Value, device: &Device) -> VaeLossInput {
    let latent = g["latent"].as_u64().unwrap() as usize;
    VaeLossInput {
        recon_spec: tensor(&floats(g, "recon_spec"), [2, 6, 16, 8, 2], device),
        spec: tensor(&floats(g, "spec"), [2, 6, 16, 8, 2], device),
        recon_time: tensor(&floats(g, "recon_time"), [2, 6, 100], device),
        time: tensor(&floats(g, "time"), [2, 6, 100], device),
        mu: tensor(&floats(g, "mu"), [2, latent], device),
        logvar: tensor(&floats(g, "logvar"), [2, latent], device),
    }
}

#[test]
fn vae_loss_matches_torch_golden() {
    let device = Device::flex();
    let g = golden("vae/vae_loss_golden.json");
    let mut loss = VaeLossConfig {
        latent: g["latent"].as_u64().unwrap() as usize,
        ..VaeLossConfig::authors()
    }
    .init(&device);
    loss.log_vars = Param::from_tensor(tensor(&floats(&g, "log_vars"), [4], &device));

    let mut controller = KlControllerConfig::authors().init().unwrap();
    let out = loss
        .forward(
            golden_input(&g, &device),
            &mut controller,
            ControllerStep::Hold,
        )
        .unwrap();
    close(scalar(out.time_acc), num(&g, "time_acc"), 1e-4, "time acc");
    close(
        scalar(out.time_gyro),
        num(&g, "time_gyro"),
        1e-4,
        "time gyro",
    );
    close(
        scalar(out.spectrum_acc),
        num(&g, "spectrum_acc"),
        1e-4,
        "spectrum acc",
    );
    close(
        scalar(out.spectrum_gyro),
        num(&g, "spectrum_gyro"),
        1e-4,
        "spectrum gyro",
    );
    close(scalar(out.kl), num(&g, "kl"), 1e-5, "KL");
    assert_eq!(out.beta, 1.0);
    close(
        scalar(out.total),
        num(&g, "total_hold_beta1"),
        1e-5,
        "total (hold)",
    );
    assert_eq!(controller.beta(), 1.0, "Hold leaves the controller alone");

    let out = loss
        .forward(
            golden_input(&g, &device),
            &mut controller,
            ControllerStep::Update,
        )
        .unwrap();
    close(
        out.beta,
        num(&g, "beta_after_update"),
        1e-9,
        "beta after update",
    );
    close(
        scalar(out.total),
        num(&g, "total_update"),
        1e-5,
        "total (update)",
    );
}

#[test]
fn vae_pretraining_step_gets_gradients_everywhere() {
    use pdnav_model::spectra::SpectralCodec;
    let device = Device::flex().autodiff();
    let config = VaeConfig::tiny();
    let vae = config.init(&device).unwrap();
    let loss = VaeLossConfig {
        latent: config.latent,
        ..VaeLossConfig::authors()
    }
    .init(&device);
    let codec = SpectralCodec::paper(&device).unwrap();
    let imu = Tensor::<3>::random(
        [2, 6, 100],
        burn::tensor::Distribution::Normal(0.0, 3.0),
        &device,
    );
    let spec = codec.imu_spectrum(imu.clone()).unwrap();
    let out = vae.forward(spec.clone(), LatentMode::Sample).unwrap();
    let input = VaeLossInput {
        recon_time: codec.imu_time(out.reconstruction.clone()).unwrap(),
        recon_spec: out.reconstruction,
        spec,
        time: imu,
        mu: out.mu,
        logvar: out.logvar,
    };
    let mut controller = KlControllerConfig::authors().init().unwrap();
    let result = loss
        .forward(input, &mut controller, ControllerStep::Update)
        .unwrap();
    let grads = result.total.backward();
    let finite_nonzero = |g: Option<Tensor<5>>| {
        let v = values(g.expect("gradient"));
        v.iter().all(|x| x.is_finite()) && v.iter().any(|&x| x != 0.0)
    };
    assert!(finite_nonzero(vae.encoder.conv.weight.val().grad(&grads)));
    assert!(finite_nonzero(vae.decoder.deconv.weight.val().grad(&grads)));
    let lv = values(loss.log_vars.val().grad(&grads).expect("log-var gradient"));
    assert!(lv.iter().all(|x| x.is_finite()));
}
