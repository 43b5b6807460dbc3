//! The dual-domain loss against a torch golden (three configurations), closed-form cases, the
//! Kendall log-variance gradient, and gradient flow from the loss back through the iSTFT.

use burn::module::{Module, Param};
use burn::prelude::*;
use pdnav_model::loss::terms::{cosine_dissimilarity, huber};
use pdnav_model::loss::{DualDomainLoss, LossConfig};
use pdnav_model::spectra::SpectralCodec;
use serde_json::Value;

use crate::golden_support::{floats, golden, scalar, tensor, values};

/// The torch dual-domain loss goldens (tests/fixtures/loss).
const GOLDEN: &str = "loss/dual_domain_golden.json";

fn config_of(v: &Value) -> LossConfig {
    let f = |k: &str| v[k].as_f64().unwrap();
    LossConfig {
        scale: f("scale"),
        delta: f("delta"),
        time_factor: f("time_factor"),
        similarity_factor: f("similarity_factor"),
        dt: f("dt"),
    }
}

struct Inputs {
    pred_spec: Tensor<5>,
    target_spec: Tensor<5>,
    pred_time: Tensor<3>,
    target_time: Tensor<3>,
}

fn inputs(g: &Value, device: &Device) -> Inputs {
    Inputs {
        pred_spec: tensor(&floats(g, "pred_spec"), [2, 6, 16, 8, 2], device),
        target_spec: tensor(&floats(g, "target_spec"), [2, 6, 16, 8, 2], device),
        pred_time: tensor(&floats(g, "pred_time"), [2, 6, 100], device),
        target_time: tensor(&floats(g, "target_time"), [2, 6, 100], device),
    }
}

fn with_log_vars(mut loss: DualDomainLoss, log_vars: &[f64], device: &Device) -> DualDomainLoss {
    loss.log_vars = Param::from_tensor(tensor(log_vars, [2, 5], device));
    loss
}

#[test]
fn presets_differ_only_in_the_similarity_factor() {
    let (p, a) = (LossConfig::paper(), LossConfig::authors());
    assert_eq!(
        (p.scale, p.delta, p.time_factor, p.dt),
        (1e-3, 1e-3, 10.0, 0.01)
    );
    assert_eq!((p.similarity_factor, a.similarity_factor), (1.0, 10.0));
    assert_eq!(
        LossConfig {
            similarity_factor: 1.0,
            ..a
        },
        p
    );
}

#[test]
fn matches_torch_golden_for_all_configs() {
    let device = Device::flex();
    let g = golden(GOLDEN);
    let log_vars: Vec<f64> = g["log_vars"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|row| row.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
        .collect();
    for (name, case) in g["cases"].as_object().unwrap() {
        let config = config_of(&case["config"]);
        if name == "paper" {
            assert_eq!(config, LossConfig::paper());
        }
        if name == "authors" {
            assert_eq!(config, LossConfig::authors());
        }
        let loss = with_log_vars(config.init(&device), &log_vars, &device);
        let x = inputs(&g, &device);
        let out = loss
            .forward(x.pred_spec, x.target_spec, x.pred_time, x.target_time)
            .unwrap();
        let parts = out.parts();
        assert_eq!(parts.len(), 10);
        for (key, value) in parts {
            let want = case["parts"][&key]
                .as_f64()
                .unwrap_or_else(|| panic!("{name}: no golden for {key}"));
            let got = scalar(value);
            assert!(
                (got - want).abs() <= 1e-4 * want.abs().max(1e-2),
                "{name} {key}: got {got}, want {want}"
            );
        }
        let want = case["total"].as_f64().unwrap();
        let got = scalar(out.total);
        assert!(
            (got - want).abs() < 1e-4,
            "{name} total: got {got}, want {want}"
        );
    }
}

#[test]
fn perfect_prediction_leaves_only_the_log_variances() {
    // All Huber arguments vanish and every cosine is 1, so total = Σ s_mk.
    let device = Device::flex();
    let g = golden(GOLDEN);
    let log_vars: Vec<f64> = (0..10).map(|i| 0.1 * i as f64 - 0.3).collect();
    let loss = with_log_vars(LossConfig::authors().init(&device), &log_vars, &device);
    let x = inputs(&g, &device);
    let out = loss
        .forward(
            x.target_spec.clone(),
            x.target_spec,
            x.target_time.clone(),
            x.target_time,
        )
        .unwrap();
    for (key, value) in out.parts() {
        assert!(scalar(value).abs() < 1e-3, "{key}");
    }
    let want: f64 = log_vars.iter().sum();
    assert!((scalar(out.total) - want).abs() < 1e-3);
}

#[test]
fn zero_prediction_closed_form() {
    // ŷ = 0: cos = 0 (torch convention), S = 1, so ℓ4 = ℓ5 = H_δ(10/s) = δ(10/s − δ/2) = 10 − 5e-7 with
    // the authors' s = δ = 1e-3; ℓ1 = mean|y_f| − 5e-7 (all residuals ≫ s²); ℓ3 = 10·mean|y_t| − 5e-7.
    let device = Device::flex();
    let loss = LossConfig::authors().init(&device);
    let target_spec = Tensor::<5>::full([1, 6, 16, 8, 2], 0.5, &device);
    let target_time = Tensor::<3>::full([1, 6, 100], -2.0, &device);
    let out = loss
        .forward(
            target_spec.zeros_like(),
            target_spec,
            target_time.zeros_like(),
            target_time,
        )
        .unwrap();
    let v = &out.velocity;
    assert!((scalar(v.spectrum.clone()) - 0.5).abs() < 1e-5);
    // Σ y Δt = 100·(−2)·0.01 = −2 per axis.
    assert!((scalar(v.integral.clone()) - 2.0).abs() < 1e-5);
    assert!((scalar(v.time.clone()) - 20.0).abs() < 1e-4);
    assert!((scalar(v.time_cosine.clone()) - 10.0).abs() < 1e-4);
    assert!((scalar(v.spectrum_cosine.clone()) - 10.0).abs() < 1e-4);
    // log-variances 0: total = sum of the ten parts.
    let sum: f64 = out.parts().into_iter().map(|(_, t)| scalar(t)).sum();
    assert!((scalar(out.total) - sum).abs() < 1e-3);
    assert!((sum - 2.0 * (0.5 + 2.0 + 20.0 + 10.0 + 10.0)).abs() < 1e-3);
}

#[test]
fn huber_and_cosine_terms_closed_form() {
    let device = Device::flex();
    let a = tensor(&[0.0, 0.0, 0.0, 0.0], [4], &device);
    let b = tensor(&[0.1, -0.5, 2.0, -3.0], [4], &device);
    // δ = 1: ½·0.1², ½·0.5², 2 − ½, 3 − ½, mean (0.005 + 0.125 + 1.5 + 2.5) / 4.
    assert!((scalar(huber(a, b, 1.0)) - 4.13 / 4.0).abs() < 1e-6);
    // cos([1,0],[1,1]) = 1/√2; cos([1,2],[−2,1]) = 0; zero vector → 0.
    let x = tensor(&[1.0, 0.0, 1.0, 2.0, 0.0, 0.0], [1, 3, 2], &device);
    let y = tensor(&[1.0, 1.0, -2.0, 1.0, 3.0, 4.0], [1, 3, 2], &device);
    let want = ((1.0 - 0.5f64.sqrt()) + 1.0 + 1.0) / 3.0;
    assert!((scalar(cosine_dissimilarity(x, y)) - want).abs() < 1e-6);
}

#[test]
fn log_variance_gradient_is_one_minus_the_weighted_term() {
    // ∂/∂s [exp(−s)·ℓ + s] = 1 − exp(−s)·ℓ.
    let device = Device::flex().autodiff();
    let g = golden(GOLDEN);
    let log_vars: Vec<f64> = (0..10).map(|i| 0.05 * i as f64).collect();
    let loss = with_log_vars(LossConfig::authors().init(&device), &log_vars, &device);
    let x = inputs(&g, &device);
    let out = loss
        .forward(x.pred_spec, x.target_spec, x.pred_time, x.target_time)
        .unwrap();
    let grads = out.total.backward();
    let grad = values(loss.log_vars.val().grad(&grads).expect("log-var gradient"));
    for (i, (key, term)) in out.parts().into_iter().enumerate() {
        let want = 1.0 - (-log_vars[i]).exp() * scalar(term);
        assert!(
            (grad[i] as f64 - want).abs() < 1e-4 * want.abs().max(1.0),
            "{key}"
        );
    }
}

#[test]
fn gradients_flow_from_the_loss_through_the_istft_to_the_spectrum() {
    let device = Device::flex().autodiff();
    let codec = SpectralCodec::paper(&device).unwrap();
    let loss = LossConfig::authors().init(&device);
    let target_time = Tensor::<3>::random(
        [2, 6, 100],
        burn::tensor::Distribution::Normal(0.0, 1.0),
        &device,
    );
    let target_spec = codec.target_spectrum(target_time.clone()).unwrap();
    // A zero prediction (a zero-initialised output layer) must still give finite gradients.
    for pred in [
        Tensor::<5>::random(
            [2, 6, 16, 8, 2],
            burn::tensor::Distribution::Normal(0.0, 0.1),
            &device,
        ),
        Tensor::<5>::zeros([2, 6, 16, 8, 2], &device),
    ] {
        let pred = pred.require_grad();
        let pred_time = codec.target_time(pred.clone()).unwrap();
        let out = loss
            .forward(
                pred.clone(),
                target_spec.clone(),
                pred_time,
                target_time.clone(),
            )
            .unwrap();
        let grads = out.total.backward();
        let grad = values(
            pred.grad(&grads)
                .expect("gradient reaches the predicted spectrum"),
        );
        assert!(grad.iter().all(|g| g.is_finite()));
        assert!(grad.iter().any(|&g| g != 0.0));
    }
    assert_eq!(loss.num_params(), 10);
}

#[test]
fn mismatched_shapes_are_errors() {
    let device = Device::flex();
    let loss = LossConfig::paper().init(&device);
    let spec = Tensor::<5>::zeros([2, 6, 16, 8, 2], &device);
    let time = Tensor::<3>::zeros([2, 6, 100], &device);
    let short = Tensor::<3>::zeros([2, 6, 99], &device);
    assert!(loss
        .forward(spec.clone(), spec.clone(), time.clone(), short)
        .is_err());
    let other_batch = Tensor::<3>::zeros([3, 6, 100], &device);
    assert!(loss
        .forward(spec.clone(), spec, other_batch.clone(), other_batch)
        .is_err());
}
