//! Closed-form checks of every protocol's ATE, RTE, RPE, TLR and MCS, of aggregation and of
//! timestamp association.

use approx::assert_relative_eq;
use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::metrics::{
    aggregate, associate, evaluate, Dims, MetricsConfig, Protocol, ProtocolName, RpeDelta,
    RteWindow, SequenceMetrics, ShortSequence,
};
use pdnav_core::trajectory::Trajectory;
use strum::VariantArray;

const RATE_HZ: f64 = 10.0;

/// A curved 3D walk sampled at 10 Hz, with orientations turning along it.
fn walk(n: usize) -> Trajectory {
    let t: Vec<f64> = (0..n).map(|i| i as f64 / RATE_HZ).collect();
    let p = t
        .iter()
        .map(|&s| Vector3::new(1.2 * s, 3.0 * (0.2 * s).sin(), 0.3 * (0.1 * s).cos()))
        .collect();
    let q = t
        .iter()
        .map(|&s| UnitQuaternion::from_euler_angles(0.05 * s.sin(), 0.1 * (0.3 * s).cos(), 0.2 * s))
        .collect();
    Trajectory::new(t, p, Some(q)).unwrap()
}

fn shifted(tr: &Trajectory, f: impl Fn(usize, f64) -> Vector3<f64>) -> Trajectory {
    let mut out = tr.clone();
    for (i, p) in out.p.iter_mut().enumerate() {
        *p += f(i, tr.t[i]);
    }
    out
}

fn config(name: ProtocolName, dims: Dims) -> MetricsConfig {
    MetricsConfig {
        protocol: Protocol::by_name(name),
        dims,
        ..MetricsConfig::default()
    }
}

fn eval(gt: &Trajectory, est: &Trajectory, name: ProtocolName, dims: Dims) -> SequenceMetrics {
    evaluate(gt, est, &config(name, dims)).unwrap()
}

#[test]
fn constant_offset_ate_under_each_protocol() {
    let d = 0.7;
    let gt = walk(300);
    // 3D: offset of norm d along a generic direction.
    let dir = Vector3::new(1.0, -2.0, 2.0).normalize();
    let est = shifted(&gt, |_, _| d * dir);
    let cases3 = [
        (ProtocolName::Euclidean, d),
        (ProtocolName::Ronin, d / 3f64.sqrt()),
        (ProtocolName::PdCode, d / 3f64.sqrt()),
        (ProtocolName::Paper, d),
    ];
    for (name, want) in cases3 {
        let m = eval(&gt, &est, name, Dims::Xyz);
        assert_relative_eq!(m.position.ate, want, epsilon = 1e-12);
        assert!(
            m.position.rte.abs() < 1e-12,
            "{name}: a constant offset has no drift"
        );
        assert_relative_eq!(m.position.tlr.unwrap(), 1.0, epsilon = 1e-12);
        assert_relative_eq!(m.position.mcs, 1.0, epsilon = 1e-12);
    }
    // 2D: offset of norm d in the plane; a z offset on top is dropped by the projection.
    let est = shifted(&gt, |_, _| Vector3::new(0.6 * d, 0.8 * d, 5.0));
    let cases2 = [
        (ProtocolName::Euclidean, d),
        (ProtocolName::Ronin, d / 2f64.sqrt()),
        (ProtocolName::PdCode, d / 3f64.sqrt()),
        (ProtocolName::Paper, d),
    ];
    for (name, want) in cases2 {
        let m = eval(&gt, &est, name, Dims::Xy);
        assert_relative_eq!(m.position.ate, want, epsilon = 1e-12);
    }
}

#[test]
fn tlr_of_a_scaled_path_is_the_scale_and_mcs_of_identical_is_one() {
    let gt = walk(120);
    let mut est = gt.clone();
    for p in &mut est.p {
        *p *= 1.3;
    }
    for &name in ProtocolName::VARIANTS {
        for dims in [Dims::Xy, Dims::Xyz] {
            let m = eval(&gt, &est, name, dims);
            assert_relative_eq!(m.position.tlr.unwrap(), 1.3, epsilon = 1e-12);
            assert_relative_eq!(m.position.mcs, 1.0, epsilon = 1e-12);
            let same = eval(&gt, &gt, name, dims);
            assert_relative_eq!(same.position.mcs, 1.0, epsilon = 1e-12);
            assert!(same.position.ate == 0.0 && same.position.rte == 0.0);
            let o = same.orientation.unwrap();
            assert!(o.ate < 1e-7 && o.rte < 1e-7);
            assert_relative_eq!(o.tlr.unwrap(), 1.0, epsilon = 1e-12);
            assert_relative_eq!(o.mcs, 1.0, epsilon = 1e-9);
        }
    }
}

#[test]
fn mcs_reversed_is_minus_one_and_a_resting_ground_truth_counts_zero() {
    let gt = walk(50);
    let mut rev = gt.clone();
    for p in &mut rev.p {
        *p = -*p;
    }
    let m = eval(&gt, &rev, ProtocolName::Paper, Dims::Xyz);
    assert_relative_eq!(m.position.mcs, -1.0, epsilon = 1e-12);
    // Ground truth rests for the first 10 of 49 steps: those steps give cosine 0.
    let mut resting = gt.clone();
    for i in 0..=10 {
        resting.p[i] = gt.p[0];
    }
    let est = shifted(&resting, |i, _| Vector3::new(0.0, 0.0, 0.01 * i as f64));
    let m = eval(&resting, &est, ProtocolName::PdCode, Dims::Xyz);
    assert_eq!(m.position.cosines.len(), 49);
    assert!(m.position.cosines[..10].iter().all(|&c| c == 0.0));
    assert!(m.position.cosines[10..].iter().all(|&c| c > 0.9));
}

/// A linear drift of speed `v` (m/s) along x.
fn drifting(gt: &Trajectory, v: f64) -> Trajectory {
    shifted(gt, |_, t| Vector3::new(v, 0.0, 0.0) * t)
}

#[test]
fn rte_windows_and_ronin_short_sequence_scaling() {
    let v = 0.02;
    let dt = 1.0 / RATE_HZ;
    let window = (60.0 * RATE_HZ) as usize; // 600 frames
                                            // Short: 20 s < 60 s, n = 200.
    let n = 200;
    let gt = walk(n);
    let est = drifting(&gt, v);
    let drift_whole = v * (n - 1) as f64 * dt;
    let ronin = eval(&gt, &est, ProtocolName::Ronin, Dims::Xyz);
    assert_relative_eq!(
        ronin.position.rte,
        drift_whole / 3f64.sqrt() * window as f64 / n as f64,
        epsilon = 1e-12
    );
    let ronin2 = eval(&gt, &est, ProtocolName::Ronin, Dims::Xy);
    assert_relative_eq!(
        ronin2.position.rte,
        drift_whole / 2f64.sqrt() * window as f64 / n as f64,
        epsilon = 1e-12
    );
    let pd = eval(&gt, &est, ProtocolName::PdCode, Dims::Xy);
    assert_relative_eq!(pd.position.rte, drift_whole / 3f64.sqrt(), epsilon = 1e-12);
    let eu = eval(&gt, &est, ProtocolName::Euclidean, Dims::Xyz);
    assert_relative_eq!(eu.position.rte, drift_whole, epsilon = 1e-12);
    let paper = eval(&gt, &est, ProtocolName::Paper, Dims::Xyz);
    assert_relative_eq!(paper.position.rte, v * dt, epsilon = 1e-12);
    // Long: 90 s > 60 s: every protocol with a window uses exactly 60 s, unscaled.
    let gt = walk(900);
    let est = drifting(&gt, v);
    let drift_min = v * window as f64 * dt;
    assert_relative_eq!(
        eval(&gt, &est, ProtocolName::Ronin, Dims::Xyz).position.rte,
        drift_min / 3f64.sqrt(),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        eval(&gt, &est, ProtocolName::PdCode, Dims::Xyz)
            .position
            .rte,
        drift_min / 3f64.sqrt(),
        epsilon = 1e-12
    );
    assert_relative_eq!(
        eval(&gt, &est, ProtocolName::Euclidean, Dims::Xyz)
            .position
            .rte,
        drift_min,
        epsilon = 1e-12
    );
}

#[test]
fn orientation_metrics_closed_forms() {
    let gt = walk(200);
    // A fixed world-frame rotation of all orientations: ATE = its angle, no drift.
    let off = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
    let mut est = gt.clone();
    est.q = Some(gt.q.as_ref().unwrap().iter().map(|q| off * q).collect());
    for &name in ProtocolName::VARIANTS {
        let o = eval(&gt, &est, name, Dims::Xyz).orientation.unwrap();
        assert_relative_eq!(o.ate, off.angle(), epsilon = 1e-9);
        assert!(o.rte < 1e-9, "{name}: {}", o.rte);
        assert_relative_eq!(o.tlr.unwrap(), 1.0, epsilon = 1e-9);
    }
    // In 2D only the yaw offset counts.
    let yaw_off = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.25);
    let roll_off = UnitQuaternion::from_euler_angles(0.4, 0.0, 0.0);
    let mut est = gt.clone();
    est.q = Some(
        gt.q.as_ref()
            .unwrap()
            .iter()
            .map(|q| yaw_off * q * roll_off)
            .collect(),
    );
    let o = eval(&gt, &est, ProtocolName::Euclidean, Dims::Xy)
        .orientation
        .unwrap();
    assert_relative_eq!(o.ate, 0.25, epsilon = 1e-9);
}

#[test]
fn pd_code_orientation_rte_uses_blocks() {
    // Heading drifting at w rad/s about the world z axis; 1-s windows (10 frames) on 25 samples:
    // blocks [0, 9], [10, 19], [20, 24] span 9, 9 and 4 steps.
    let w = 0.05;
    let gt = walk(25);
    let mut est = gt.clone();
    est.q = Some(
        gt.q.as_ref()
            .unwrap()
            .iter()
            .zip(&gt.t)
            .map(|(q, &t)| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), w * t) * q)
            .collect(),
    );
    let mut protocol = Protocol::pd_code();
    protocol.rte_window = RteWindow::Sliding {
        seconds: 1.0,
        short: ShortSequence::WholeSequence,
    };
    let cfg = MetricsConfig {
        protocol,
        ..MetricsConfig::default()
    };
    let o = evaluate(&gt, &est, &cfg).unwrap().orientation.unwrap();
    let dt = 1.0 / RATE_HZ;
    assert_relative_eq!(o.rte, w * dt * (9.0 + 9.0 + 4.0) / 3.0, epsilon = 1e-9);
    // The sliding (euclidean) version: every 10-step window drifts by 10·w·dt.
    protocol.orientation_rte = pdnav_core::metrics::OrientationRte::LikePosition;
    let cfg = MetricsConfig {
        protocol,
        ..MetricsConfig::default()
    };
    let o = evaluate(&gt, &est, &cfg).unwrap().orientation.unwrap();
    assert_relative_eq!(o.rte, 10.0 * w * dt, epsilon = 1e-9);
}

#[test]
fn rpe_pairs_units_and_invariance() {
    let n = 21;
    let gt = walk(n);
    let v = 0.1;
    let mut est = drifting(&gt, v);
    est.q = None;
    let dt = 1.0 / RATE_HZ;
    let mut cfg = MetricsConfig {
        rpe_deltas: vec![RpeDelta::Frames(5), RpeDelta::Seconds(0.5)],
        ..MetricsConfig::default()
    };
    let m = evaluate(&gt, &est, &cfg).unwrap();
    assert_eq!(m.position.rpe[0].pairs, 4);
    assert_eq!(m.position.rpe[1].pairs, 4);
    for r in &m.position.rpe {
        assert_relative_eq!(r.value, 5.0 * v * dt, epsilon = 1e-12);
    }
    assert!(m.orientation.is_none());
    cfg.rpe_all_pairs = true;
    let m = evaluate(&gt, &est, &cfg).unwrap();
    assert_eq!(m.position.rpe[0].pairs, 16);
    assert_eq!(m.position.rpe[1].pairs, 16);
    // With orientations, RPE is invariant to a global rigid motion of the estimate; the
    // world-frame RTE is not.
    let rot = UnitQuaternion::from_euler_angles(0.2, 0.1, 1.0);
    let moved = Trajectory {
        t: gt.t.clone(),
        p: gt
            .p
            .iter()
            .map(|p| rot * p + Vector3::new(1.0, 2.0, 3.0))
            .collect(),
        q: Some(gt.q.as_ref().unwrap().iter().map(|q| rot * q).collect()),
    };
    let m = evaluate(&gt, &moved, &MetricsConfig::default()).unwrap();
    assert!(m.position.rpe[0].value < 1e-12);
    assert!(m.orientation.unwrap().rpe[0].value < 1e-7);
    assert!(m.position.rte > 0.1);
    // A delta longer than the trajectory is an error, not a silent NaN.
    cfg.rpe_deltas = vec![RpeDelta::Frames(50)];
    assert!(evaluate(&gt, &est, &cfg)
        .unwrap_err()
        .to_string()
        .contains("no pose pair"));
}

#[test]
fn aggregation_per_sequence_and_pooled() {
    let gt = walk(30);
    let a = eval(
        &gt,
        &shifted(&gt, |_, _| Vector3::new(1.0, 0.0, 0.0)),
        ProtocolName::Euclidean,
        Dims::Xyz,
    );
    let b = eval(
        &gt,
        &shifted(&gt, |_, _| Vector3::new(0.0, 3.0, 0.0)),
        ProtocolName::Euclidean,
        Dims::Xyz,
    );
    let agg = aggregate(&Protocol::euclidean(), &[a.clone(), b]).unwrap();
    assert_eq!(agg.sequences, 2);
    assert_relative_eq!(agg.position.ate.mean, 2.0, epsilon = 1e-12);
    assert_relative_eq!(agg.position.ate.std, 1.0, epsilon = 1e-12);
    assert_eq!(agg.position.rpe.len(), 1);

    // pd-code pools the per-step cosines: 29 steps of +1 and 9 steps of −1.
    let short = walk(10);
    let mut rev = short.clone();
    for p in &mut rev.p {
        *p = -*p;
    }
    let pd = Protocol::pd_code();
    let cfg = MetricsConfig {
        protocol: pd,
        ..MetricsConfig::default()
    };
    let s1 = evaluate(&gt, &gt, &cfg).unwrap();
    let s2 = evaluate(&short, &rev, &cfg).unwrap();
    let pooled = aggregate(&pd, &[s1.clone(), s2.clone()])
        .unwrap()
        .position
        .mcs;
    let (n1, n2) = (29.0_f64, 9.0_f64);
    let mean = (n1 - n2) / (n1 + n2);
    let var = (n1 * (1.0 - mean).powi(2) + n2 * (1.0 + mean).powi(2)) / (n1 + n2 - 1.0);
    assert_relative_eq!(pooled.mean, mean, epsilon = 1e-12);
    assert_relative_eq!(pooled.std, var.sqrt(), epsilon = 1e-12);
    assert_eq!(pooled.n, 38);
    // Per sequence (the paper): mean of +1 and −1.
    let per_seq = aggregate(&Protocol::paper(), &[s1, s2])
        .unwrap()
        .position
        .mcs;
    assert_relative_eq!(per_seq.mean, 0.0, epsilon = 1e-12);
    assert_relative_eq!(per_seq.std, 1.0, epsilon = 1e-12);
}

#[test]
fn evaluate_rejects_unmatched_or_tiny_input() {
    let gt = walk(10);
    assert!(evaluate(&gt, &gt.select(&[0, 1, 2]), &MetricsConfig::default()).is_err());
    let one = gt.select(&[0]);
    assert!(evaluate(&one, &one, &MetricsConfig::default()).is_err());
    let mut still = gt.clone();
    still.p = vec![Vector3::zeros(); 10];
    let m = evaluate(&still, &gt, &MetricsConfig::default()).unwrap();
    assert_eq!(
        m.position.tlr, None,
        "TLR is undefined when the ground truth does not move"
    );
}

#[test]
fn association_is_nearest_one_to_one_and_reports_no_overlap() {
    let gt = walk(100);
    // Estimate at 5 Hz, 0.4 ms late, over the middle of the 10 Hz ground truth.
    let t: Vec<f64> = (5..25).map(|i| i as f64 * 0.2 + 4e-4).collect();
    let est = Trajectory::new(t.clone(), vec![Vector3::zeros(); t.len()], None).unwrap();
    let m = associate(&gt, &est, 1e-3).unwrap();
    assert_eq!(m.gt.len(), 20);
    assert_eq!(m.gt_indices[0], 10);
    assert!(m.gt_indices.windows(2).all(|w| w[1] == w[0] + 2));
    assert_relative_eq!(m.max_abs_dt, 4e-4, epsilon = 1e-9);
    assert!(associate(&gt, &est, 1e-4).is_err());
    // Two estimated poses near one ground-truth pose: only the closer one is kept.
    let est2 = Trajectory::new(vec![0.0995, 0.1002], vec![Vector3::zeros(); 2], None).unwrap();
    let m = associate(&gt, &est2, 1e-3).unwrap();
    assert_eq!(m.est_indices, vec![1]);
    assert_eq!(m.gt_indices, vec![1]);
    // Disjoint time ranges.
    let late = Trajectory::new(vec![100.0, 101.0], vec![Vector3::zeros(); 2], None).unwrap();
    let err = associate(&gt, &late, 1e-3).unwrap_err().to_string();
    assert!(
        err.contains("no estimated pose") && err.contains("spans"),
        "{err}"
    );
    assert!(associate(&gt, &late, f64::NAN).is_err());
}
