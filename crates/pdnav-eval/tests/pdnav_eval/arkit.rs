//! ARKit's track on a real ADVIO sequence: after the 4-DoF alignment it follows the ground truth
//! to a few metres over a couple of hundred metres, far below standing still; it refuses other
//! data sets, and an evaluation scores it on the ADVIO sequences only.

use pdnav_core::geometry::align::Alignment;
use pdnav_core::io::shared_data::shared_data_or_skip;
use pdnav_core::metrics::ProtocolName;
use pdnav_data::sources::SourcedRecording;
use pdnav_eval::estimators::{ArkitTrack, StandingStill};
use pdnav_eval::evaluation::{evaluate, Entry, EvalOptions};
use pdnav_eval::inference::{infer, load_recording, InferOptions};
use pdnav_eval::scoring::Scorer;

#[test]
fn arkit_follows_the_ground_truth_after_the_4dof_alignment() {
    let Some(shared) =
        shared_data_or_skip("arkit_follows_the_ground_truth_after_the_4dof_alignment")
    else {
        return;
    };
    let path = shared.join("advio/advio-02");
    let recording = load_recording(&path, None, None).unwrap();
    let walked = recording.ground_truth.as_ref().unwrap().path_length_m();
    let sourced = SourcedRecording {
        source: 0,
        dataset: "ADVIO".into(),
        path,
        recording,
    };
    let scorer = Scorer::new(ProtocolName::Euclidean, Alignment::PosYaw);
    let ate = |e: &dyn pdnav_eval::MotionEstimator| {
        let m = infer(e, &sourced.recording, &InferOptions::default()).unwrap();
        scorer.score(&sourced, &m.motion, false).unwrap().metrics_3d
    };
    let arkit = ate(&ArkitTrack::default());
    let still = ate(&StandingStill::default());
    eprintln!(
        "advio-02: ARKit ATE {:.2} m (posyaw), standing still {:.2} m, walked {walked:.0} m",
        arkit.position.ate, still.position.ate
    );
    assert!(arkit.position.ate < 0.03 * walked, "{}", arkit.position.ate);
    assert!(arkit.position.ate < 0.3 * still.position.ate);
    let tlr = arkit.position.tlr.unwrap();
    assert!((0.9..1.1).contains(&tlr), "TLR {tlr}");
    assert!(arkit.orientation.is_none());

    let tum = shared.join("tumvi/dataset-room1_512");
    let other = load_recording(&tum, None, None).unwrap();
    let e = infer(&ArkitTrack::default(), &other, &InferOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("only for ADVIO"), "{e}");

    // In an evaluation of several data sets ARKit's run holds the ADVIO sequences only; with
    // none, `--arkit` is refused.
    let room = SourcedRecording {
        source: 1,
        dataset: "TUM-VI".into(),
        path: tum,
        recording: other,
    };
    let options = EvalOptions {
        arkit_reference: true,
        labels_reference: false,
        sweep: Vec::new(),
        prompt_ablation: false,
        computation: false,
        embedding: false,
        progress: false,
        ..EvalOptions::default()
    };
    let entries = || vec![Entry::new(Box::new(StandingStill::default()))];
    let report = evaluate(entries(), &[sourced, room.clone()], &options).unwrap();
    let count = |label: &str| {
        report
            .runs
            .iter()
            .find(|r| r.label.starts_with(label))
            .map(|r| r.sequences.len())
    };
    assert_eq!(count("ARKit"), Some(1));
    assert_eq!(count("Standing still"), Some(2));
    let e = evaluate(entries(), &[room], &options)
        .unwrap_err()
        .to_string();
    assert!(e.contains("--arkit") && e.contains("ADVIO"), "{e}");
}
