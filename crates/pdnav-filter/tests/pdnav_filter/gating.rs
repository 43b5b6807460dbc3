//! The χ² gate: an outlier is rejected once the filter has converged, leaving the state exactly
//! as without it, and the same outlier is applied before convergence.

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_filter::{run, EkfConfig, Initialization, NavState, Track, UpdateOutcome};

use crate::support::{at_heading, constant_imu, gravity_in_body, TruthSource};

/// 20 s at constant velocity with exact displacements, but for `outlier` and `skip` (see
/// [`TruthSource`]).
fn walk(outlier: Option<(f64, Vector3<f64>)>, skip: Option<f64>) -> Track {
    walk_with(&EkfConfig::default(), outlier, skip)
}

fn walk_with(config: &EkfConfig, outlier: Option<(f64, Vector3<f64>)>, skip: Option<f64>) -> Track {
    let q = UnitQuaternion::from_euler_angles(0.0, 0.0, 1.2);
    let v = Vector3::new(0.8, 0.6, 0.0);
    let samples = constant_imu(20.0, 100.0, Vector3::zeros(), gravity_in_body(&q));
    let init = Initialization::State(NavState {
        velocity: v,
        ..NavState::at_rest(q)
    });
    let mut source = TruthSource::new(at_heading(1.2, |t| v * t), 0.01, 100.0);
    source.outlier = outlier;
    source.skip = skip;
    run(&samples, &init, config, &mut source).unwrap()
}

fn record_at(track: &Track, t_j: f64) -> pdnav_filter::UpdateRecord {
    *track
        .updates
        .iter()
        .find(|u| (u.t_j - t_j).abs() < 1e-9)
        .unwrap()
}

/// Index of the first point at or after `t`.
fn index_at(track: &Track, t: f64) -> usize {
    track.points.iter().position(|p| p.t >= t - 1e-9).unwrap()
}

#[test]
fn an_outlier_is_rejected_once_converged_and_changes_nothing() {
    // Converged once the oldest clone is more than 10 s past the start: windows ending after 11 s.
    let outlier = walk(Some((15.0, Vector3::new(3.0, 0.0, 0.0))), None);
    let r = record_at(&outlier, 15.0);
    assert_eq!(r.outcome, UpdateOutcome::Rejected);
    assert!(r.chi2.unwrap() > 1000.0, "χ² {:?}", r.chi2);
    assert_eq!(outlier.counters().rejected_by_gate, 1);
    // Exactly as if that window had had no measurement at all...
    let skipped = walk(None, Some(15.0));
    assert_eq!(
        record_at(&skipped, 15.0).outcome,
        UpdateOutcome::NoMeasurement
    );
    assert!(
        outlier.points == skipped.points,
        "a rejected update changed the state"
    );
    // ...and on the true trajectory, like the run without the outlier.
    let clean = walk(None, None);
    let worst = outlier
        .points
        .iter()
        .zip(&clean.points)
        .map(|(a, b)| (a.position - b.position).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst} m from the clean run");
}

#[test]
fn the_same_outlier_before_convergence_is_applied() {
    let clean = walk(None, None);
    let outlier = walk(Some((5.0, Vector3::new(3.0, 0.0, 0.0))), None);
    let r = record_at(&outlier, 5.0);
    assert_eq!(r.outcome, UpdateOutcome::Applied);
    assert!(r.chi2.unwrap() > 1000.0, "χ² {:?}", r.chi2);
    assert_eq!(outlier.counters().rejected_by_gate, 0);
    let k = index_at(&outlier, 5.0);
    assert!(outlier.points[k - 1] == clean.points[k - 1]);
    let jump = (outlier.points[k].position - clean.points[k].position).norm();
    assert!(
        jump > 0.1,
        "the outlier moved the position by only {jump} m"
    );
}

#[test]
fn with_a_fail_scale_the_outlier_is_applied_with_an_inflated_covariance() {
    let config = EkfConfig {
        mahalanobis_fail_scale: 100.0,
        ..EkfConfig::default()
    };
    let outlier = walk_with(&config, Some((15.0, Vector3::new(3.0, 0.0, 0.0))), None);
    assert_eq!(record_at(&outlier, 15.0).outcome, UpdateOutcome::Inflated);
    assert_eq!(outlier.counters().inflated, 1);
    // σ = 1 cm·√(10·100) ≈ 32 cm against a 3 m outlier: a nudge, far less than the outlier.
    let skipped = walk_with(&config, None, Some(15.0));
    let k = index_at(&outlier, 15.0);
    let nudge = (outlier.points[k].position - skipped.points[k].position).norm();
    assert!(nudge > 1e-4 && nudge < 0.3, "nudge {nudge} m");
}
