//! Every network learns: a shrunk copy of a preset (same code path, test-sized) is fitted with
//! Adam on a fixed set of simulated windows until the quantity it is trained on has fallen
//! below half its initial value.

use std::time::Instant;

use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use pdnav_baselines::{Baseline, BaselineConfig, BaselinePreset, LossOutput, Net};

use crate::support::{scalar, seeded, shrunk, simulated, values};

/// What a test watches: the loss itself, or a part of it that cannot go negative.
fn total(out: &LossOutput) -> f64 {
    scalar(out.total.clone())
}

fn part(name: &'static str) -> impl Fn(&LossOutput) -> f64 {
    move |out| {
        out.parts
            .iter()
            .filter(|(n, _)| *n == name)
            .map(|(_, v)| scalar(v.clone()))
            .sum()
    }
}

/// `steps` Adam steps at `lr` from `model` on the fixture, the loss at `epoch`; returns the
/// model and the watched value before the first and after the last step.
fn fit(
    cfg: &BaselineConfig,
    model: Baseline,
    steps: usize,
    lr: f64,
    epoch: usize,
    watch: &dyn Fn(&LossOutput) -> f64,
) -> (Baseline, f64, f64) {
    let device = Device::flex().autodiff();
    let data = simulated();
    let x = data.inputs(cfg.input.channels, &device);
    let target = cfg
        .build_target(data.velocity(&device), Some(data.angular_velocity(&device)))
        .unwrap();
    let mut optim = AdamConfig::new().init();
    let mut model = model;
    let start = Instant::now();
    let mut first = None;
    for _ in 0..steps {
        let out = model
            .loss(&model.forward(x.clone()).unwrap(), &target, epoch)
            .unwrap();
        first.get_or_insert_with(|| watch(&out));
        let grads = GradientsParams::from_grads(out.total.backward(), &model);
        model = optim.step(lr, model, grads);
    }
    let out = model
        .loss(&model.forward(x).unwrap(), &target, epoch)
        .unwrap();
    let (first, last) = (first.unwrap(), watch(&out));
    eprintln!(
        "{}: {first:.5} -> {last:.5} in {steps} steps, {:?}",
        cfg.name,
        start.elapsed()
    );
    (model, first, last)
}

/// Fits a shrunk `preset` from fresh weights and checks the watched value halves.
fn learns(preset: BaselinePreset, steps: usize, lr: f64, watch: &dyn Fn(&LossOutput) -> f64) {
    let _rng = seeded(10);
    let cfg = shrunk(preset);
    let model = Baseline::new(&cfg, &Device::flex().autodiff()).unwrap();
    let (_, first, last) = fit(&cfg, model, steps, lr, 0, watch);
    assert!(last < 0.5 * first, "{}: {first} -> {last}", cfg.name);
}

#[test]
fn ronin_resnet_learns_the_mean_horizontal_velocity() {
    learns(BaselinePreset::RoninResnet, 40, 3e-3, &total);
}

#[test]
fn ronin_lstm_learns_dense_velocity() {
    learns(BaselinePreset::RoninLstmPd, 40, 1e-2, &total);
}

#[test]
fn ronin_tcn_learns_position_changes() {
    // Upstream's GlobalPosLoss "part", with a 20-frame history at this size.
    learns(BaselinePreset::RoninTcn, 40, 1e-2, &total);
}

#[test]
fn ionet_learns_the_polar_vector() {
    learns(BaselinePreset::Ionet, 40, 1e-2, &total);
}

#[test]
fn ionet_6dof_learns_displacement_and_rotation() {
    let raw = |out: &LossOutput| part("mae")(out) + part("qme")(out);
    learns(BaselinePreset::IonetPd, 40, 1e-2, &raw);
}

#[test]
fn llio_learns_the_displacement() {
    learns(BaselinePreset::Llio, 40, 3e-3, &part("mse"));
}

/// The last weight of TLIO's log-σ head.
fn log_std_weights(model: &Baseline) -> Vec<f32> {
    match &model.network.net {
        Net::Tlio(t) => values(t.log_std_head.fc3.weight.val()),
        other => panic!("not TLIO: {other:?}"),
    }
}

#[test]
fn tlio_learns_the_displacement_with_sigma_detached_then_trains_sigma() {
    let _rng = seeded(11);
    let cfg = shrunk(BaselinePreset::TlioPd);
    let model = Baseline::new(&cfg, &Device::flex().autodiff()).unwrap();
    let initial = log_std_weights(&model);
    // Epochs 0-9: the NLL with log σ detached leaves the σ head untouched.
    let (model, first, mid) = fit(&cfg, model, 20, 3e-3, 0, &part("mse"));
    assert_eq!(log_std_weights(&model), initial);
    // From epoch 10 the σ head trains too.
    let (model, _, last) = fit(&cfg, model, 20, 3e-3, 10, &part("mse"));
    assert_ne!(log_std_weights(&model), initial);
    assert!(last < 0.5 * first, "mse {first} -> {mid} -> {last}");
}
