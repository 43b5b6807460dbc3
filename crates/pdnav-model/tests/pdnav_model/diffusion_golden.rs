//! The diffusion schedule, forward process and DPM-Solver++ against diffusers'
//! `DPMSolverMultistepScheduler` with the authors' settings (fixture README for provenance).

use std::path::PathBuf;

use burn::prelude::*;
use pdnav_model::diffusion::{
    add_noise, DpmSolverConfig, DpmSolverPlusPlus, NoiseSchedule, SolverOrder, TrainingTimesteps,
    MAX_INFERENCE_STEPS, NUM_TRAIN_TIMESTEPS, TERMINAL_ALPHA_CUMPROD,
};
use rand::rngs::StdRng;
use rand::SeedableRng;
use serde::Deserialize;

/// The tolerance for everything compared against diffusers.
const TOL: f64 = 1e-5;

#[derive(Deserialize)]
struct Golden {
    betas: Vec<f64>,
    alphas_cumprod: Vec<f64>,
    sigmas_train: Vec<f64>,
    shape: Vec<usize>,
    #[serde(rename = "x_T")]
    x_t: Vec<f32>,
    x0: Vec<f32>,
    noise: Vec<f32>,
    add_noise: Vec<AddNoise>,
    authors_quirk_t0: Vec<f32>,
    sampling: Vec<Sampling>,
    timesteps_by_steps: std::collections::BTreeMap<String, Vec<usize>>,
}

#[derive(Deserialize)]
struct AddNoise {
    timesteps: Vec<usize>,
    noisy: Vec<f32>,
}

#[derive(Deserialize)]
struct Sampling {
    steps: usize,
    overrides: serde_json::Map<String, serde_json::Value>,
    timesteps: Vec<usize>,
    sigmas: Vec<f64>,
    output: Vec<f32>,
}

impl Sampling {
    fn order(&self) -> SolverOrder {
        match self.overrides.get("solver_order").and_then(|v| v.as_u64()) {
            Some(1) => SolverOrder::First,
            None | Some(2) => SolverOrder::Second,
            Some(other) => panic!("fixture uses unsupported solver_order {other}"),
        }
    }
}

fn golden() -> Golden {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/diffusion/diffusers_dpmsolver.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn tensor3(values: &[f32], shape: &[usize]) -> Tensor<3> {
    let shape: [usize; 3] = shape.try_into().expect("fixture tensors are rank 3");
    Tensor::from_data(TensorData::new(values.to_vec(), shape), &Device::flex())
}

fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().expect("f32 tensor")
}

fn max_abs_diff(a: &[f32], b: &[f32]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (f64::from(*x) - f64::from(*y)).abs())
        .fold(0.0, f64::max)
}

/// The fixed stand-in x0 model, identical to the generator's: tanh(x)·(1 − t/2000) + 0.1·t/1000.
fn stand_in<const D: usize>(x: &Tensor<D>, t: usize) -> Tensor<D> {
    let tf = t as f64 / 1000.0;
    x.clone()
        .tanh()
        .mul_scalar((1.0 - 0.5 * tf) as f32)
        .add_scalar((0.1 * tf) as f32)
}

/// (α, σ) from σ/α, the quantities that enter the solver; f32 rounding of (1 − ᾱ) near t = 0
/// makes diffusers' σ/α itself off by up to 5e-4 relative there, while α and σ stay within 3e-6.
fn vp(ratio: f64) -> (f64, f64) {
    let a = 1.0 / (ratio * ratio + 1.0).sqrt();
    (a, ratio * a)
}

#[test]
fn betas_and_alphas_cumprod_match_diffusers() {
    let g = golden();
    let s = NoiseSchedule::paper();
    assert_eq!(s.num_train_timesteps(), NUM_TRAIN_TIMESTEPS);
    assert_eq!(g.betas.len(), NUM_TRAIN_TIMESTEPS);
    for t in 0..NUM_TRAIN_TIMESTEPS {
        assert!((s.betas()[t] - g.betas[t]).abs() <= TOL, "beta[{t}]");
        assert!(
            (s.alphas_cumprod()[t] - g.alphas_cumprod[t]).abs() <= TOL,
            "alphas_cumprod[{t}]"
        );
        let (a, sg) = vp(g.sigmas_train[t]);
        assert!((s.alpha(t).unwrap() - a).abs() <= TOL, "alpha_t[{t}]");
        assert!((s.sigma(t).unwrap() - sg).abs() <= TOL, "sigma_t[{t}]");
    }
    // The last timestep: beta exactly 1 after the rescale, alphas_cumprod replaced by 2^-24.
    assert_eq!(s.betas()[NUM_TRAIN_TIMESTEPS - 1], 1.0);
    assert_eq!(
        s.alphas_cumprod()[NUM_TRAIN_TIMESTEPS - 1],
        TERMINAL_ALPHA_CUMPROD
    );
    // (serde_json's float parser is not correctly rounded, hence the relative check.)
    assert!(
        (g.alphas_cumprod[NUM_TRAIN_TIMESTEPS - 1] / TERMINAL_ALPHA_CUMPROD - 1.0).abs() < 1e-12
    );
    assert!((s.noise_to_signal(999).unwrap() - (16_777_215f64).sqrt()).abs() < 1e-9);
    // Spot values quoted in docs/MODEL.md, authors' code §9.
    assert!((s.alphas_cumprod()[0] - 0.99996).abs() < 5e-6);
    assert!((s.alphas_cumprod()[500] - 0.492).abs() < 5e-4);
}

#[test]
fn schedule_closed_form_properties() {
    let s = NoiseSchedule::paper();
    for t in 0..NUM_TRAIN_TIMESTEPS {
        let (a, sg) = (s.alpha(t).unwrap(), s.sigma(t).unwrap());
        assert!(
            (a * a + sg * sg - 1.0).abs() < 1e-12,
            "variance preserving at {t}"
        );
        assert!((s.lambda(t).unwrap() - (a / sg).ln()).abs() < 1e-9);
        if t > 0 {
            assert!(
                s.alphas_cumprod()[t] < s.alphas_cumprod()[t - 1],
                "ᾱ decreasing at {t}"
            );
        }
    }
    // The rescale keeps the first step: ᾱ₀ = 1 − β₀ of the plain squared-cosine schedule.
    let f = |t: f64| {
        ((t + 0.008) / 1.008 * std::f64::consts::FRAC_PI_2)
            .cos()
            .powi(2)
    };
    assert!((s.alphas_cumprod()[0] - f(0.001) / f(0.0)).abs() < 1e-12);
    assert!(NoiseSchedule::squared_cosine_zero_snr(1).is_err());
    assert!(s.alpha(NUM_TRAIN_TIMESTEPS).is_err());
}

#[test]
fn timesteps_and_sigmas_match_diffusers() {
    let g = golden();
    let solver = DpmSolverPlusPlus::paper();
    assert_eq!(g.timesteps_by_steps.len(), MAX_INFERENCE_STEPS);
    for (n, expected) in &g.timesteps_by_steps {
        let n: usize = n.parse().unwrap();
        let plan = solver.set_timesteps(n).unwrap();
        assert_eq!(&plan.timesteps, expected, "timesteps for {n} steps");
        assert_eq!(plan.sigmas.len(), n + 1);
        assert_eq!(plan.sigmas[n], 0.0);
    }
    assert_eq!(solver.set_timesteps(1).unwrap().timesteps, vec![999]);
    assert_eq!(
        solver.set_timesteps(5).unwrap().timesteps,
        vec![999, 799, 599, 400, 200]
    );
    for run in &g.sampling {
        let plan = solver.set_timesteps(run.steps).unwrap();
        assert_eq!(plan.timesteps, run.timesteps);
        for (ours, theirs) in plan.sigmas.iter().zip(&run.sigmas) {
            let ((a, s), (ga, gs)) = (vp(*ours), vp(*theirs));
            assert!(
                (a - ga).abs() <= TOL && (s - gs).abs() <= TOL,
                "{} steps",
                run.steps
            );
            // σ/α itself, relative: diffusers rounds (1 − ᾱ) to f32 (≤ 2.4e-5 at t ≥ 19).
            assert!(
                (ours - theirs).abs() <= 5e-5 * theirs.max(1e-30),
                "{ours} vs {theirs}"
            );
        }
    }
    assert!(solver.set_timesteps(0).is_err());
    assert!(solver.set_timesteps(MAX_INFERENCE_STEPS + 1).is_err());
}

#[test]
fn sampling_loops_match_diffusers() {
    let g = golden();
    for run in &g.sampling {
        let solver = DpmSolverPlusPlus::new(
            NoiseSchedule::paper(),
            DpmSolverConfig { order: run.order() },
        );
        let mut seen = Vec::new();
        let out = solver
            .sample(
                |x: &Tensor<3>, t| {
                    seen.push(t);
                    stand_in(x, t)
                },
                tensor3(&g.x_t, &g.shape),
                run.steps,
            )
            .unwrap();
        assert_eq!(
            seen, run.timesteps,
            "model called at the inference timesteps"
        );
        let err = max_abs_diff(&values(out), &run.output);
        assert!(
            err <= TOL,
            "{} steps {:?}: max abs error {err:e}",
            run.steps,
            run.overrides
        );
    }
}

#[test]
fn one_step_returns_the_model_x0_exactly() {
    let g = golden();
    let x_t = tensor3(&g.x_t, &g.shape);
    let out = DpmSolverPlusPlus::paper()
        .sample(stand_in, x_t.clone(), 1)
        .unwrap();
    assert_eq!(values(out), values(stand_in(&x_t, 999)));
}

#[test]
fn second_order_differs_from_first_order() {
    let g = golden();
    let x_t = tensor3(&g.x_t, &g.shape);
    let second = DpmSolverPlusPlus::paper()
        .sample(stand_in, x_t.clone(), 5)
        .unwrap();
    let first = DpmSolverPlusPlus::new(
        NoiseSchedule::paper(),
        DpmSolverConfig {
            order: SolverOrder::First,
        },
    )
    .sample(stand_in, x_t, 5)
    .unwrap();
    assert!(max_abs_diff(&values(second), &values(first)) > 1e-3);
}

#[test]
fn sampler_is_rank_generic_and_batch_independent() {
    let device = Device::flex();
    let shape = [2, 24, 8, 4, 4];
    let n: usize = shape.iter().product();
    let data: Vec<f32> = (0..n)
        .map(|i| ((i * 37 % 101) as f32 / 50.0) - 1.0)
        .collect();
    let x5 = Tensor::<5>::from_data(TensorData::new(data.clone(), shape), &device);
    let solver = DpmSolverPlusPlus::paper();
    let out5 = values(solver.sample(stand_in, x5, 4).unwrap());
    let x2 = Tensor::<2>::from_data(TensorData::new(data.clone(), [2, n / 2]), &device);
    let out2 = values(solver.sample(stand_in, x2, 4).unwrap());
    assert_eq!(out5, out2);
    // Each batch row on its own gives the same result as in the batch.
    let row = Tensor::<2>::from_data(TensorData::new(data[n / 2..].to_vec(), [1, n / 2]), &device);
    let out_row = values(solver.sample(stand_in, row, 4).unwrap());
    assert_eq!(&out2[n / 2..], &out_row[..]);
}

#[test]
fn step_api_rejects_misuse() {
    let device = Device::flex();
    let solver = DpmSolverPlusPlus::paper();
    let mut run = solver.start::<2>(1).unwrap();
    let x = Tensor::<2>::zeros([2, 3], &device);
    assert!(run.step(Tensor::zeros([2, 4], &device), x.clone()).is_err());
    assert_eq!(run.timestep(), Some(999));
    run.step(x.clone(), x.clone()).unwrap();
    assert_eq!(run.timestep(), None);
    assert!(run.step(x.clone(), x).is_err());
    let bad_model = solver.sample(
        |_: &Tensor<2>, _| Tensor::zeros([1, 1], &device),
        Tensor::zeros([2, 3], &device),
        2,
    );
    assert!(bad_model.is_err());
}

#[test]
fn add_noise_matches_diffusers() {
    let g = golden();
    let s = NoiseSchedule::paper();
    for case in &g.add_noise {
        let noisy = add_noise(
            &s,
            tensor3(&g.x0, &g.shape),
            tensor3(&g.noise, &g.shape),
            &case.timesteps,
        )
        .unwrap();
        let err = max_abs_diff(&values(noisy), &case.noisy);
        assert!(
            err <= TOL,
            "timesteps {:?}: max abs error {err:e}",
            case.timesteps
        );
    }
    let x0 = tensor3(&g.x0, &g.shape);
    let noise = tensor3(&g.noise, &g.shape);
    assert!(add_noise(&s, x0.clone(), noise.clone(), &[0]).is_err());
    assert!(add_noise(&s, x0.clone(), noise, &[0, NUM_TRAIN_TIMESTEPS]).is_err());
    assert!(add_noise(
        &s,
        x0.clone(),
        Tensor::zeros([2, 3, 5], &Device::flex()),
        &[0, 0]
    )
    .is_err());
}

#[test]
fn training_timesteps_variants() {
    let g = golden();
    let s = NoiseSchedule::paper();
    let mut rng = StdRng::seed_from_u64(7);

    // The authors' quirk: the embedding sees t = 0, the target is noised at the largest level,
    // exactly what diffusers' add_noise(t = 0) before set_timesteps produced in their training.
    let quirk = TrainingTimesteps::AuthorsQuirk.draw(&s, 2, &mut rng);
    assert_eq!(quirk.model, vec![0, 0]);
    let noisy = add_noise(
        &s,
        tensor3(&g.x0, &g.shape),
        tensor3(&g.noise, &g.shape),
        &quirk.noise_level,
    )
    .unwrap();
    assert!(max_abs_diff(&values(noisy), &g.authors_quirk_t0) <= TOL);

    let zero = TrainingTimesteps::Zero.draw(&s, 3, &mut rng);
    assert_eq!((zero.model, zero.noise_level), (vec![0; 3], vec![0; 3]));

    let draws = 20_000;
    let uniform = TrainingTimesteps::Uniform.draw(&s, draws, &mut rng);
    assert_eq!(uniform.model, uniform.noise_level);
    let mut counts = vec![0usize; NUM_TRAIN_TIMESTEPS];
    for &t in &uniform.model {
        counts[t] += 1;
    }
    // All 1000 timesteps, each about 20 times (binomial: P(count < 2) is negligible).
    assert!(
        counts.iter().all(|&c| c >= 2),
        "min count {}",
        counts.iter().min().unwrap()
    );
    let mean = uniform.model.iter().sum::<usize>() as f64 / draws as f64;
    assert!((mean - 499.5).abs() < 10.0, "mean {mean}"); // sd of the mean ≈ 2.04
                                                         // Same seed, same draw.
    let again = TrainingTimesteps::Uniform.draw(&s, 5, &mut StdRng::seed_from_u64(11));
    assert_eq!(
        again,
        TrainingTimesteps::Uniform.draw(&s, 5, &mut StdRng::seed_from_u64(11))
    );

    // Terminal mix: a share at t = 999, the rest uniform (so 999 also gets its uniform 1/1000).
    let mix = TrainingTimesteps::TerminalMix {
        terminal_share: 0.25,
    };
    let drawn = mix.draw(&s, draws, &mut rng);
    assert_eq!(drawn.model, drawn.noise_level);
    let terminal = drawn.model.iter().filter(|&&t| t == 999).count() as f64 / draws as f64;
    let expected = 0.25 + 0.75 / 1000.0;
    assert!(
        (terminal - expected).abs() < 0.015,
        "terminal share {terminal}"
    ); // sd ≈ 0.003
    let rest: Vec<usize> = drawn.model.iter().copied().filter(|&t| t != 999).collect();
    let rest_mean = rest.iter().sum::<usize>() as f64 / rest.len() as f64;
    assert!(
        (rest_mean - 499.0).abs() < 12.0,
        "mean of the rest {rest_mean}"
    );
    let only = TrainingTimesteps::TerminalMix {
        terminal_share: 1.0,
    }
    .draw(&s, 50, &mut rng);
    assert_eq!(only.model, vec![999; 50]);

    for v in [
        TrainingTimesteps::Uniform,
        TrainingTimesteps::Zero,
        TrainingTimesteps::AuthorsQuirk,
        mix,
    ] {
        assert_eq!(v.to_string().parse::<TrainingTimesteps>().unwrap(), v);
    }
    // The text form and the serde form (config.json, run TOML) name the variants alike.
    for (v, text) in [
        (TrainingTimesteps::Uniform, "uniform"),
        (TrainingTimesteps::Zero, "zero"),
        (TrainingTimesteps::AuthorsQuirk, "authors-quirk"),
    ] {
        assert_eq!(v.to_string(), text);
        assert_eq!(serde_json::to_string(&v).unwrap(), format!("\"{text}\""));
    }
    let mix_json = serde_json::to_value(mix).unwrap();
    assert_eq!(mix_json["terminal-mix"]["terminal_share"], 0.25);
    assert_eq!(mix.name(), "terminal-mix");
    assert_eq!(mix.to_string(), "terminal-mix:0.25");
    assert!("t0".parse::<TrainingTimesteps>().is_err());
    let unknown = "t0".parse::<TrainingTimesteps>().unwrap_err().to_string();
    assert!(
        unknown.contains("uniform, zero, authors-quirk or terminal-mix:SHARE"),
        "{unknown}"
    );
    assert!("uniform:0.5".parse::<TrainingTimesteps>().is_err());
    assert!("terminal-mix".parse::<TrainingTimesteps>().is_err());
    assert!("terminal-mix:half".parse::<TrainingTimesteps>().is_err());
    let out_of_range = "terminal-mix:1.5".parse::<TrainingTimesteps>().unwrap_err();
    assert!(
        out_of_range.to_string().contains("[0, 1]"),
        "{out_of_range}"
    );
}
