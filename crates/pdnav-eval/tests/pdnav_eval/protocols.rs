//! The evaluation's trajectory construction and metrics, fed the ground-truth labels as a
//! "perfect" prediction: what is left is only the integration error, and under the `pd-code`
//! protocol the orientation error vanishes exactly (both sides integrate the same rates).

use pdnav_core::geometry::align::Alignment;
use pdnav_core::metrics::ProtocolName;
use pdnav_data::simulator::{simulate_dataset, SimulationConfig};
use pdnav_data::sources::SourcedRecording;
use pdnav_eval::inference::load_recording;
use pdnav_eval::scoring::Scorer;
use pdnav_eval::DenseMotion;

#[test]
fn perfect_predictions_score_near_zero_under_every_protocol() {
    let d = tempfile::tempdir().unwrap();
    let sim = SimulationConfig {
        minutes: 0.5,
        sequence_minutes: 0.5,
        ..SimulationConfig::default()
    };
    let report = simulate_dataset(&sim, &d.path().join("sim"), &mut |_| {}).unwrap();
    let name = &report.manifest.sequences[0].spec.name;
    let path = pdnav_data::simulator::writer::sequence_dir(&d.path().join("sim"), name);
    let recording = load_recording(&path, None, None).unwrap();
    let gt = recording.ground_truth.clone().unwrap();
    let path_length = gt.path_length_m();
    assert!(path_length > 5.0, "a walk of {path_length} m");
    let sourced = SourcedRecording {
        source: 0,
        dataset: "Simulated".into(),
        path,
        recording,
    };
    let perfect = DenseMotion {
        t: sourced.recording.t.clone(),
        velocity: gt.velocity.clone(),
        angular_velocity: Some(gt.angular_velocity.clone()),
    };
    let score_sequence =
        |r: &SourcedRecording, m: &DenseMotion, p, a| Scorer::new(p, a).score(r, m, false);

    let euclid =
        score_sequence(&sourced, &perfect, ProtocolName::Euclidean, Alignment::None).unwrap();
    let p = &euclid.metrics_3d.position;
    // Integrating finite-difference velocities back reproduces the positions to well under 1 %
    // of the distance walked.
    assert!(
        p.ate < 0.01 * path_length,
        "ATE {} m over {path_length} m",
        p.ate
    );
    assert!((p.tlr.unwrap() - 1.0).abs() < 0.01, "TLR {:?}", p.tlr);
    let o = euclid.metrics_3d.orientation.as_ref().unwrap();
    assert!(o.ate < 0.05, "orientation ATE {} rad", o.ate);

    let code = score_sequence(&sourced, &perfect, ProtocolName::PdCode, Alignment::None).unwrap();
    let o = code.metrics_3d.orientation.as_ref().unwrap();
    assert!(o.ate < 1e-9, "pseudo-orientations coincide: {}", o.ate);
    // The authors' rectangle rule lags the trapezoid by half a step; still a near-perfect track.
    let code_ate = code.metrics_3d.position.ate;
    assert!(code_ate < 0.01 * path_length, "pd-code ATE {code_ate} m");

    // A wrong prediction scores much worse than the perfect one.
    let mut wrong = perfect.clone();
    for v in &mut wrong.velocity {
        *v *= 0.5;
    }
    let bad = score_sequence(&sourced, &wrong, ProtocolName::Euclidean, Alignment::None).unwrap();
    assert!(bad.metrics_3d.position.ate > 10.0 * p.ate.max(1e-3));
    assert!((bad.metrics_3d.position.tlr.unwrap() - 0.5).abs() < 0.02);
}
