//! A new estimator plugs in by implementing `MotionEstimator` and nothing else: a toy that walks
//! at a constant velocity, and one that predicts a displacement per window, each get a full
//! `pdnav eval` report (HTML, Markdown, JSON) next to the reference runs.

use nalgebra::Vector3;
use pdnav_data::sources::{RunSplit, SourceConfig, SourceKind};
use pdnav_data::windows::WindowFrame;
use pdnav_data::Recording;
use pdnav_eval::evaluation::{load_eval_data, run_eval, Entry, EvalOptions};
use pdnav_eval::{
    DenseMotion, EstimatorInfo, Motion, MotionEstimator, PredictRequest, Prediction, Result,
    WindowDisplacement,
};
use pdnav_report::read_report;

/// Walks east at 1 m/s and never turns.
#[derive(Debug)]
struct ConstantVelocity(EstimatorInfo);

impl MotionEstimator for ConstantVelocity {
    fn info(&self) -> &EstimatorInfo {
        &self.0
    }

    fn predict(&self, r: &Recording, _: &PredictRequest) -> Result<Prediction> {
        Ok(Prediction::plain(Motion::Dense(DenseMotion {
            t: r.t.clone(),
            velocity: vec![Vector3::new(1.0, 0.0, 0.0); r.len()],
            angular_velocity: Some(vec![Vector3::zeros(); r.len()]),
        })))
    }
}

/// One-second displacements of the ground truth, halved: a displacement-per-window model.
#[derive(Debug)]
struct HalfDisplacements(EstimatorInfo);

impl MotionEstimator for HalfDisplacements {
    fn info(&self) -> &EstimatorInfo {
        &self.0
    }

    fn predict(&self, r: &Recording, _: &PredictRequest) -> Result<Prediction> {
        let p = &r.ground_truth.as_ref().unwrap().position;
        let windows = (0..r.len() / 100)
            .map(|k| WindowDisplacement {
                start: k * 100,
                end: k * 100 + 100,
                displacement: 0.5 * (p[k * 100 + 99] - p[k * 100]) * 100.0 / 99.0,
                covariance: None,
            })
            .collect();
        Ok(Prediction::plain(Motion::Displacements {
            t: r.t.clone(),
            windows,
            angular_velocity: None,
        }))
    }
}

fn learned(name: &str) -> EstimatorInfo {
    EstimatorInfo {
        reference: false,
        frame: WindowFrame::World,
        ..EstimatorInfo::reference(name)
    }
}

#[test]
fn a_toy_estimator_gets_a_full_report() {
    let d = tempfile::tempdir().unwrap();
    // The simulator source is simulated into its root as the data are loaded.
    let config = d.path().join("data.toml");
    let source = SourceConfig::new(SourceKind::Simulator, d.path().join("sim"));
    let text = format!(
        "[data]\n[[data.sources]]\nkind = \"{}\"\nroot = {:?}\nminutes = 1.0\n",
        source.kind.name(),
        source.root
    );
    std::fs::write(&config, text).unwrap();
    let data = load_eval_data(&[config], RunSplit::Test, None).unwrap();
    assert!(!data.is_empty());

    let entries = vec![
        Entry::new(Box::new(ConstantVelocity(learned("constant velocity")))),
        Entry::new(Box::new(HalfDisplacements(learned("half displacements")))),
    ];
    let options = EvalOptions {
        title: "toys".into(),
        ..EvalOptions::default()
    };
    let out = d.path().join("report");
    let (report, files) = run_eval(entries, &data, &options, &out).unwrap();
    let labels: Vec<&str> = report.runs.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "constant velocity",
            "half displacements",
            "Ground-truth velocity through the orientation source",
            "Standing still"
        ]
    );
    // No sampler, no prompt, no network: no sweep, ablation, computation or embedding.
    assert!(report.steps_sweep.is_none() && report.prompt_ablation.is_none());
    assert!(report.computation.is_empty() && report.embeddings.is_empty());
    // Half the displacements walk half the distance; the labels walk all of it.
    let tlr = |i: usize| report.runs[i].total.summary_3d.position.tlr.unwrap().mean;
    assert!((tlr(1) - 0.5).abs() < 0.05, "TLR {}", tlr(1));
    assert!((tlr(2) - 1.0).abs() < 0.02, "TLR {}", tlr(2));
    // A displacement model has no orientation to score; the constant-velocity one does.
    let first = &report.runs[1].sequences[0].metrics_3d;
    assert!(first.orientation.is_none());
    assert!(report.runs[0].sequences[0].metrics_3d.orientation.is_some());
    let html = std::fs::read_to_string(&files.html).unwrap();
    assert!(html.contains("constant velocity") && html.contains("<svg"));
    assert_eq!(read_report(&files.json).unwrap(), report);
}
