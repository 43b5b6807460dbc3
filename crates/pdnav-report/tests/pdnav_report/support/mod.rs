//! A small hand-made report shared by the report tests.
#![allow(dead_code)]

use std::collections::BTreeMap;

use pdnav_report::{
    Aggregation, ComputationRow, Embedding, EmbeddingMethod, EvalReport, Latency, MetricSet,
    ModelInfo, ModelRun, ParameterCount, PoseMetrics, Prompt, PromptAblation, SequenceResult,
    StepsSweep, TrajectoryOverlay,
};

pub fn metrics(ate: f64, rte: f64, tlr: Option<f64>, mcs: f64) -> MetricSet {
    MetricSet {
        ate,
        rte,
        tlr,
        mcs,
        rpe: None,
        mcs_steps: None,
    }
}

/// Data set A: position ATE 1, 2, 3; data set B: 4, 6. Orientation ATE = position ATE / 10.
pub fn sequences(scale: f64) -> Vec<SequenceResult> {
    [
        ("A", "a1", 1.0),
        ("A", "a2", 2.0),
        ("A", "a3", 3.0),
        ("B", "b1", 4.0),
        ("B", "b2", 6.0),
    ]
    .into_iter()
    .map(|(dataset, sequence, ate)| {
        let ate = ate * scale;
        SequenceResult {
            dataset: dataset.into(),
            sequence: sequence.into(),
            samples: 1000,
            metrics_3d: PoseMetrics {
                position: metrics(ate, ate / 2.0, Some(0.98), 0.8),
                orientation: Some(metrics(ate / 10.0, ate / 20.0, Some(0.99), 0.9)),
            },
            metrics_2d: Some(PoseMetrics {
                position: metrics(ate * 0.9, ate * 0.4, Some(0.97), 0.85),
                orientation: Some(metrics(ate / 11.0, ate / 22.0, None, 0.95)),
            }),
            overlay: Some(TrajectoryOverlay {
                gt_xy: (0..50)
                    .map(|i| {
                        let t = i as f64 / 49.0 * std::f64::consts::TAU;
                        [10.0 * t.cos(), 4.0 * t.sin()]
                    })
                    .collect(),
                est_xy: (0..50)
                    .map(|i| {
                        let t = i as f64 / 49.0 * std::f64::consts::TAU;
                        [10.5 * t.cos() + 0.3, 4.2 * t.sin()]
                    })
                    .collect(),
            }),
        }
    })
    .collect()
}

pub fn sample_report() -> EvalReport {
    let agg = Aggregation::default();
    let main = ModelRun::new(
        "PD (diffusion)",
        Some(1),
        Prompt::Known,
        sequences(1.0),
        &agg,
    )
    .unwrap();
    let regression = ModelRun::new(
        "PD regression <ablation>",
        None,
        Prompt::Known,
        sequences(1.5),
        &agg,
    )
    .unwrap();
    let sweep = StepsSweep::new(
        [5usize, 1, 2]
            .into_iter()
            .map(|t| {
                ModelRun::new(
                    "PD (diffusion)",
                    Some(t),
                    Prompt::Known,
                    sequences(1.0 + t as f64 / 10.0),
                    &agg,
                )
                .unwrap()
            })
            .collect(),
    )
    .unwrap();
    let ablation = PromptAblation::new(
        ModelRun::new(
            "PD (diffusion)",
            Some(1),
            Prompt::Known,
            sequences(1.0),
            &agg,
        )
        .unwrap(),
        ModelRun::new(
            "PD (diffusion)",
            Some(1),
            Prompt::Unknown,
            sequences(1.25),
            &agg,
        )
        .unwrap(),
    )
    .unwrap();
    EvalReport {
        title: "pdnav evaluation & test".into(),
        created: "2025-01-01T00:00:00Z".into(),
        model: ModelInfo {
            name: "PedestrianDiffusion".into(),
            config: BTreeMap::from([("checkpoint".to_string(), "runs/pd/best".to_string())]),
            parameters: vec![
                ParameterCount {
                    part: "VAE encoder".into(),
                    count: 2_625_536,
                },
                ParameterCount {
                    part: "UNet".into(),
                    count: 34_634_252,
                },
            ],
            flops_per_window: Some(5.83e9),
        },
        protocol: "euclidean".into(),
        protocol_source: "evo 1.38.1".into(),
        alignment: "se3".into(),
        orientation_source: "integrated predicted ω".into(),
        aggregation: agg,
        runs: vec![main, regression],
        steps_sweep: Some(sweep),
        prompt_ablation: Some(ablation),
        computation: vec![ComputationRow {
            model: "PD".into(),
            device: "NVIDIA H100 (fp32)".into(),
            params: 37_259_788,
            flops_per_window: Some(5.83e9),
            samples_per_window: 100,
            latency: vec![
                Latency {
                    batch: 1,
                    ms_per_window: 107.71,
                },
                Latency {
                    batch: 32,
                    ms_per_window: 12.5,
                },
            ],
            peak_memory_mb: Some(444.09),
        }],
        embeddings: vec![Embedding {
            title: "spectra by profile".into(),
            method: EmbeddingMethod::Tsne {
                perplexity: 1.0,
                iterations: 250,
                seed: 7,
                kl_divergence: 0.125,
            },
            points: vec![[0.0, 0.0], [1.0, 1.0], [5.0, 5.0], [6.0, 5.5]],
            labels: vec![
                "handheld".into(),
                "handheld".into(),
                "pocket".into(),
                "pocket".into(),
            ],
        }],
        notes: vec!["synthetic numbers".into()],
    }
}
