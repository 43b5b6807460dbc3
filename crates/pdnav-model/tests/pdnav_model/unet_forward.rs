//! Forward-pass shapes, input checks and initialisation of the conditional 3D UNet.

use std::time::Instant;

use burn::optim::GradientsParams;
use burn::prelude::*;
use burn::tensor::Distribution;
use pdnav_model::unet::{timestep_embedding, TemporalConvLayer, Unet3d, Unet3dConfig};

fn random<const D: usize>(shape: [usize; D], device: &Device) -> Tensor<D> {
    Tensor::random(shape, Distribution::Normal(0.0, 1.0), device)
}

fn inputs(
    batch: usize,
    config: &Unet3dConfig,
    device: &Device,
) -> (Tensor<5>, Tensor<1>, Tensor<3>) {
    (
        random([batch, config.in_channels, 8, 4, 4], device),
        Tensor::from_floats([999.0; 1], device).repeat_dim(0, batch),
        random([batch, 78, config.cross_attention_dim], device),
    )
}

#[test]
fn tiny_and_small_map_a_batch_of_windows_to_x0_spectra() {
    let device = Device::flex();
    for config in [Unet3dConfig::tiny(), Unet3dConfig::small()] {
        let model = config.init(&device).unwrap();
        let (x, t, ctx) = inputs(2, &config, &device);
        let y = model.forward(x, t, ctx);
        assert_eq!(y.dims(), [2, 12, 8, 4, 4]);
        assert!(y.is_finite().all().into_scalar::<bool>());
    }
}

#[test]
fn one_timestep_is_shared_by_the_batch() {
    let device = Device::flex();
    let config = Unet3dConfig::tiny();
    let model = config.init(&device).unwrap();
    let (x, t, ctx) = inputs(3, &config, &device);
    let shared = model.forward(
        x.clone(),
        Tensor::from_floats([999.0], &device),
        ctx.clone(),
    );
    let per_sample = model.forward(x, t, ctx);
    let diff: f32 = (shared - per_sample).abs().max().into_scalar();
    assert_eq!(diff, 0.0);
}

#[test]
fn samples_of_a_batch_do_not_interact() {
    // Every GroupNorm and attention acts within one sample, so a sample's output must not depend
    // on its batch neighbours (a wrong frame/batch reshape would mix them).
    let device = Device::flex();
    let config = Unet3dConfig::tiny().with_cross_attention_dim(16);
    let model = config.init(&device).unwrap();
    let (x, t, ctx) = inputs(2, &config, &device);
    let both = model.forward(x.clone(), t.clone(), ctx.clone());
    let first = model.forward(x.narrow(0, 0, 1), t.narrow(0, 0, 1), ctx.narrow(0, 0, 1));
    let diff: f32 = (both.narrow(0, 0, 1) - first).abs().max().into_scalar();
    assert!(diff < 1e-5, "{diff}");
}

#[test]
fn wrong_shapes_are_reported_not_run() {
    let device = Device::flex();
    let config = Unet3dConfig::tiny();
    let model = config.init(&device).unwrap();
    let (x, t, ctx) = inputs(2, &config, &device);
    let cases = [
        (
            random([2, 12, 8, 4, 4], &device),
            t.clone(),
            ctx.clone(),
            "12 channels",
        ),
        (
            x.clone(),
            Tensor::from_floats([1.0, 2.0, 3.0], &device),
            ctx.clone(),
            "3 timesteps",
        ),
        (
            x.clone(),
            t.clone(),
            random([2, 78, 16], &device),
            "context has shape [2, 78, 16]",
        ),
        (
            x.clone(),
            t.clone(),
            random([1, 78, 512], &device),
            "context has shape [1, 78, 512]",
        ),
    ];
    for (x, t, ctx, reason) in cases {
        let err = model
            .try_forward(x, t, ctx)
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(err.contains(reason), "{err}");
    }
}

#[test]
fn fresh_temporal_convolution_is_the_identity() {
    // diffusers zero-initialises the last convolution, so an untrained layer passes frames through.
    let device = Device::flex();
    let layer = TemporalConvLayer::new(16, 8, &device);
    let x = random([2 * 8, 16, 4, 4], &device);
    let diff: f32 = (layer.forward(x.clone(), 8) - x).abs().max().into_scalar();
    assert_eq!(diff, 0.0);
}

#[test]
fn timestep_embedding_is_cos_then_sin_of_geometric_frequencies() {
    let device = Device::flex();
    let emb = timestep_embedding(Tensor::from_floats([0.0, 10.0], &device), 8);
    let values: Vec<f32> = emb.into_data().try_to_vec::<f32>().unwrap();
    for (row, t) in [0.0f64, 10.0].into_iter().enumerate() {
        for k in 0..4 {
            let phase = t * (-(10_000f64).ln() * k as f64 / 4.0).exp();
            assert!((values[row * 8 + k] as f64 - phase.cos()).abs() < 1e-6);
            assert!((values[row * 8 + 4 + k] as f64 - phase.sin()).abs() < 1e-6);
        }
    }
}

#[test]
fn paper_config_runs_one_window() {
    let device = Device::flex();
    let config = Unet3dConfig::paper();
    let model: Unet3d = config.init(&device).unwrap();
    let (x, t, ctx) = inputs(1, &config, &device);
    let start = Instant::now();
    let y = model.forward(x, t, ctx);
    assert_eq!(y.dims(), [1, 12, 8, 4, 4]);
    assert!(y.is_finite().all().into_scalar::<bool>());
    eprintln!(
        "paper UNet, init + first forward at batch 1: {:?}",
        start.elapsed()
    );
}

#[test]
fn gradients_reach_every_parameter_tensor() {
    let device = Device::flex().autodiff();
    let config = Unet3dConfig::tiny()
        .with_block_out_channels(vec![8, 16])
        .with_norm_num_groups(4)
        .with_attention_head_dim(4)
        .with_cross_attention_dim(8);
    let model = config.init(&device).unwrap();
    // Odd sizes take the forced-size upsample path as well.
    let x = random([1, config.in_channels, 3, 5, 3], &device);
    let ctx = random([1, 7, 8], &device);
    let loss = model
        .forward(x, Tensor::from_floats([10.0], &device), ctx)
        .powi_scalar(2)
        .mean();
    let grads = GradientsParams::from_grads(loss.backward(), &model);
    // diffusers' state dict of this configuration has 622 tensors (micro_weights.safetensors).
    assert_eq!(grads.len(), 622);
}
