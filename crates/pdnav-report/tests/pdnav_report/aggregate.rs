//! Aggregation over sequences against hand-computed values and against the core's own
//! `aggregate` (an independent implementation of the authors' pooling).

use std::path::Path;

use crate::support::{metrics, sequences};
use approx::assert_relative_eq;
use pdnav_core::geometry::align::Alignment;
use pdnav_core::io::tum::parse_tum;
use pdnav_core::metrics::{aggregate, evaluate, McsPooling, MetricsConfig, Protocol};
use pdnav_report::{
    summarize_by_dataset, Aggregation, ComputationRow, Latency, ModelRun, Moments, PoseMetrics,
    Prompt, PromptAblation, SequenceResult, StdConvention, StepsSweep, TrajectoryOverlay, TOTAL,
};

#[test]
fn sample_std_per_dataset_and_total_match_hand_values() {
    let (per, total) = summarize_by_dataset(&sequences(1.0), &Aggregation::default()).unwrap();
    assert_eq!(per.len(), 2);
    let (a, b) = (&per[0], &per[1]);
    assert_eq!(
        (a.dataset.as_str(), a.n_sequences, a.samples),
        ("A", 3, 3000)
    );
    // A: 1, 2, 3 -> mean 2, sample std 1. B: 4, 6 -> mean 5, sample std √2.
    let pa = &a.summary_3d.position.ate;
    assert_relative_eq!(pa.mean, 2.0, epsilon = 1e-15);
    assert_relative_eq!(pa.std, 1.0, epsilon = 1e-15);
    assert_eq!(pa.n, 3);
    let pb = &b.summary_3d.position.ate;
    assert_relative_eq!(pb.mean, 5.0, epsilon = 1e-15);
    assert_relative_eq!(pb.std, 2f64.sqrt(), epsilon = 1e-15);
    // Total: 1, 2, 3, 4, 6 -> mean 3.2, Σ(x − x̄)² = 14.8, sample std √(14.8 / 4).
    assert_eq!((total.dataset.as_str(), total.n_sequences), (TOTAL, 5));
    assert_relative_eq!(total.summary_3d.position.ate.mean, 3.2, epsilon = 1e-15);
    assert_relative_eq!(
        total.summary_3d.position.ate.std,
        (14.8f64 / 4.0).sqrt(),
        epsilon = 1e-14
    );
    // Orientation ATE is a tenth of position ATE; RTE half of it.
    let oa = &a.summary_3d.orientation.as_ref().unwrap().ate;
    assert_relative_eq!(oa.mean, 0.2, epsilon = 1e-15);
    assert_relative_eq!(oa.std, 0.1, epsilon = 1e-15);
    assert_relative_eq!(a.summary_3d.position.rte.std, 0.5, epsilon = 1e-15);
    // Constant metrics have zero spread.
    assert!(a.summary_3d.position.mcs.std < 1e-15);
    // 2D orientation TLR is undefined everywhere: no summary rather than a made-up number.
    let d2 = a.summary_2d.as_ref().unwrap();
    assert!(d2.orientation.as_ref().unwrap().tlr.is_none());
    assert_relative_eq!(d2.position.ate.mean, 1.8, epsilon = 1e-15);
}

#[test]
fn population_std_divides_by_n() {
    let agg = Aggregation {
        std: StdConvention::Population,
        mcs: McsPooling::PerSequence,
    };
    let (per, total) = summarize_by_dataset(&sequences(1.0), &agg).unwrap();
    assert_relative_eq!(
        per[0].summary_3d.position.ate.std,
        (2.0f64 / 3.0).sqrt(),
        epsilon = 1e-15
    );
    assert_relative_eq!(per[1].summary_3d.position.ate.std, 1.0, epsilon = 1e-15);
    assert_relative_eq!(
        total.summary_3d.position.ate.std,
        (14.8f64 / 5.0).sqrt(),
        epsilon = 1e-14
    );
}

#[test]
fn a_single_sequence_has_zero_sample_std() {
    let one = vec![sequences(1.0).remove(0)];
    let (per, _) = summarize_by_dataset(&one, &Aggregation::default()).unwrap();
    let s = per[0].summary_3d.position.ate;
    assert_eq!((s.mean, s.std, s.n), (1.0, 0.0, 1));
}

#[test]
fn tlr_is_summarised_over_the_sequences_that_define_it() {
    let mut seqs = sequences(1.0);
    seqs[0].metrics_3d.position.tlr = None;
    seqs[1].metrics_3d.position.tlr = Some(0.5);
    seqs[2].metrics_3d.position.tlr = Some(1.5);
    let (per, _) = summarize_by_dataset(&seqs, &Aggregation::default()).unwrap();
    let tlr = per[0].summary_3d.position.tlr.unwrap();
    assert_eq!(tlr.n, 2);
    assert_relative_eq!(tlr.mean, 1.0, epsilon = 1e-15);
    assert_relative_eq!(tlr.std, 0.5f64.sqrt(), epsilon = 1e-15);
}

#[test]
fn moments_merge_exactly() {
    let a = [0.3, -0.2, 0.9, 1.0];
    let b = [0.5, 0.25, -1.0];
    let all: Vec<f64> = a.iter().chain(&b).copied().collect();
    let merged = Moments::of(&a).unwrap().merge(Moments::of(&b).unwrap());
    let direct = Moments::of(&all).unwrap();
    assert_eq!(merged.count, 7);
    assert_relative_eq!(merged.mean, direct.mean, epsilon = 1e-15);
    assert_relative_eq!(merged.m2, direct.m2, epsilon = 1e-14);
    assert!(Moments::of(&[]).is_none());
}

#[test]
fn pooled_mcs_uses_every_timestep_with_sample_std() {
    // Sequence 1 cosines [1, 0], sequence 2 [0.5, 0.5, 0.5]: per-sequence means are both 0.5,
    // pooled values 1, 0, 0.5, 0.5, 0.5 -> mean 0.5, sample variance 0.5 / 4.
    let mut seqs: Vec<SequenceResult> = sequences(1.0).into_iter().take(2).collect();
    for (s, cos) in seqs.iter_mut().zip([vec![1.0, 0.0], vec![0.5, 0.5, 0.5]]) {
        s.metrics_3d.position.mcs = 0.5;
        s.metrics_3d.position.mcs_steps = Moments::of(&cos);
        s.metrics_3d.orientation = None;
        s.metrics_2d = None;
    }
    let pooled = Aggregation {
        std: StdConvention::Population,
        mcs: McsPooling::Timesteps,
    };
    let (per, _) = summarize_by_dataset(&seqs, &pooled).unwrap();
    let mcs = per[0].summary_3d.position.mcs;
    assert_eq!(mcs.n, 5);
    assert_relative_eq!(mcs.mean, 0.5, epsilon = 1e-15);
    assert_relative_eq!(mcs.std, 0.125f64.sqrt(), epsilon = 1e-15);
    let (per, _) = summarize_by_dataset(&seqs, &Aggregation::default()).unwrap();
    assert_eq!(per[0].summary_3d.position.mcs.n, 2);
    assert!(per[0].summary_3d.position.mcs.std < 1e-15);
}

#[test]
fn pooling_without_step_moments_is_an_error() {
    let agg = Aggregation {
        std: StdConvention::Sample,
        mcs: McsPooling::Timesteps,
    };
    let err = summarize_by_dataset(&sequences(1.0), &agg)
        .unwrap_err()
        .to_string();
    assert!(err.contains("mcs_steps") && err.contains('A'), "{err}");
}

#[test]
fn non_finite_metrics_are_rejected_with_the_sequence_named() {
    let mut seqs = sequences(1.0);
    seqs[1].metrics_3d.position.rte = f64::NAN;
    let err = ModelRun::new("PD", Some(1), Prompt::Known, seqs, &Aggregation::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("A/a2") && err.contains("RTE") && err.contains("'PD'"),
        "{err}"
    );
}

/// Two short synthetic trajectories, a constant offset and a scaled copy of a curve.
fn tum_pair(k: f64) -> (String, String) {
    let mut gt = String::new();
    let mut est = String::new();
    for i in 0..300 {
        let t = i as f64 * 0.01;
        let (x, y, z) = ((t * 2.0).sin() * 3.0, t * 1.5, 0.1 * t);
        let yaw = 0.3 * t;
        let (qz, qw) = ((yaw / 2.0).sin(), (yaw / 2.0).cos());
        gt.push_str(&format!("{t} {x} {y} {z} 0 0 {qz} {qw}\n"));
        let yaw_e = yaw * (1.0 + 0.1 * k);
        let (ez, ew) = ((yaw_e / 2.0).sin(), (yaw_e / 2.0).cos());
        est.push_str(&format!(
            "{t} {} {} {} 0 0 {ez} {ew}\n",
            x * (1.0 + 0.05 * k) + 0.2 * k,
            y + 0.1 * (t * 5.0 * k).sin(),
            z
        ));
    }
    (gt, est)
}

#[test]
fn pd_code_aggregation_reproduces_the_core_aggregate() {
    let protocol = Protocol::pd_code();
    let config = MetricsConfig {
        protocol,
        alignment: Alignment::None,
        ..MetricsConfig::default()
    };
    let core: Vec<_> = [1.0, 2.0, 3.5]
        .into_iter()
        .map(|k| {
            let (g, e) = tum_pair(k);
            let gt = parse_tum(&g, Path::new("gt.txt")).unwrap();
            let est = parse_tum(&e, Path::new("est.txt")).unwrap();
            evaluate(&gt, &est, &config).unwrap()
        })
        .collect();
    let expected = aggregate(&protocol, &core).unwrap();
    let seqs: Vec<SequenceResult> = core
        .iter()
        .enumerate()
        .map(|(i, m)| SequenceResult {
            dataset: "synthetic".into(),
            sequence: format!("s{i}"),
            samples: m.poses,
            metrics_3d: PoseMetrics::from_core(m),
            metrics_2d: None,
            overlay: None,
        })
        .collect();
    let (per, _) = summarize_by_dataset(&seqs, &Aggregation::for_protocol(&protocol)).unwrap();
    let got = &per[0].summary_3d;
    let pairs = [
        (&got.position, &expected.position),
        (
            got.orientation.as_ref().unwrap(),
            expected.orientation.as_ref().unwrap(),
        ),
    ];
    for (g, e) in pairs {
        for (gs, es) in [
            (g.ate, e.ate),
            (g.rte, e.rte),
            (g.mcs, e.mcs),
            (g.tlr.unwrap(), e.tlr.unwrap()),
        ] {
            assert_relative_eq!(gs.mean, es.mean, max_relative = 1e-12);
            assert_relative_eq!(gs.std, es.std, max_relative = 1e-9, epsilon = 1e-15);
            assert_eq!(gs.n, es.n);
        }
        assert_relative_eq!(g.rpe.unwrap().mean, e.rpe[0].mean, max_relative = 1e-12);
    }
    // The pooled MCS really is over timesteps (299 displacement steps per sequence).
    assert_eq!(got.position.mcs.n, 3 * 299);
}

#[test]
fn overlay_is_thinned_keeping_both_ends() {
    let text: String = (0..1000)
        .map(|i| format!("{} {} {} 0\n", i as f64 * 0.01, i, 2 * i))
        .collect();
    let traj = parse_tum(&text, Path::new("t.txt")).unwrap();
    let o = TrajectoryOverlay::from_trajectories(&traj, &traj, 100).unwrap();
    assert!(
        o.gt_xy.len() <= 100 && o.gt_xy.len() >= 50,
        "{}",
        o.gt_xy.len()
    );
    assert_eq!(o.gt_xy[0], [0.0, 0.0]);
    assert_eq!(*o.gt_xy.last().unwrap(), [999.0, 1998.0]);
    assert!(TrajectoryOverlay::from_trajectories(&traj, &traj, 1).is_err());
}

#[test]
fn sweep_and_ablation_check_their_runs() {
    let agg = Aggregation::default();
    let run =
        |t: Option<usize>, p: Prompt| ModelRun::new("PD", t, p, sequences(1.0), &agg).unwrap();
    let sweep = StepsSweep::new(vec![
        run(Some(10), Prompt::Known),
        run(Some(2), Prompt::Known),
    ])
    .unwrap();
    assert_eq!(
        sweep.runs.iter().map(|r| r.steps).collect::<Vec<_>>(),
        [Some(2), Some(10)]
    );
    assert_eq!(sweep.datasets(), ["A", "B"]);
    assert!(StepsSweep::new(vec![
        run(Some(2), Prompt::Known),
        run(Some(2), Prompt::Known)
    ])
    .is_err());
    assert!(StepsSweep::new(vec![run(None, Prompt::Known)]).is_err());
    assert!(
        PromptAblation::new(run(Some(1), Prompt::Unknown), run(Some(1), Prompt::Known)).is_err()
    );
}

#[test]
fn latency_per_sample_is_amortised_over_the_window() {
    let row = ComputationRow {
        model: "PD".into(),
        device: "gpu".into(),
        params: 1,
        flops_per_window: None,
        samples_per_window: 100,
        latency: vec![Latency {
            batch: 1,
            ms_per_window: 107.71,
        }],
        peak_memory_mb: None,
    };
    assert_relative_eq!(row.ms_per_sample(1).unwrap(), 1.0771, epsilon = 1e-12);
    assert!(row.ms_per_window(32).is_none());
    let _ = metrics(0.0, 0.0, None, 0.0);
}
