//! Inference covers every sample of a recording whose length is no multiple of the window:
//! the stitched series equals the windows predicted one by one, the tail taken from the final
//! end-aligned window. The regression objective makes the prediction independent of the noise
//! seed, so single windows can be compared with the batched run.

use std::path::Path;

use burn::prelude::*;
use pdnav_data::prompt::PromptTemplate;
use pdnav_data::rest::RestDetector;
use pdnav_data::simulator::{simulate_dataset, SimulationConfig};
use pdnav_data::windows::{
    rotate_triplets, rotate_yaw, Window, WindowConfig, WindowFrame, CHANNELS,
};
use pdnav_data::Recording;
use pdnav_eval::estimators::PdEstimator;
use pdnav_eval::inference::{infer, load_recording, InferOptions};
use pdnav_eval::integration::integrate;
use pdnav_eval::{DenseMotion, MotionEstimator, PredictRequest, PromptChoice};
use pdnav_model::model_folder::TrainingInfo;
use pdnav_model::pedestrian_diffusion::{save_pd, PdConfig, PedestrianDiffusion};

/// A simulated recording cut to 1234 samples, which leaves a partial last window (the baseline
/// tests' too).
pub fn recording(dir: &Path) -> Recording {
    let sim = SimulationConfig {
        minutes: 0.5,
        sequence_minutes: 0.5,
        ..SimulationConfig::default()
    };
    let report = simulate_dataset(&sim, &dir.join("sim"), &mut |_| {}).unwrap();
    let name = &report.manifest.sequences[0].spec.name;
    let path = pdnav_data::simulator::writer::sequence_dir(&dir.join("sim"), name);
    let mut recording = load_recording(&path, None, None).unwrap();
    let n = 1234.min(recording.len() - 1);
    assert!(n % 100 != 0);
    recording.t.truncate(n);
    recording.specific_force_world.truncate(n);
    recording.angular_rate_world.truncate(n);
    recording.specific_force_device.truncate(n);
    recording.angular_rate_device.truncate(n);
    recording.orientation.truncate(n);
    if let Some(gt) = &mut recording.ground_truth {
        gt.position.truncate(n);
        gt.orientation.truncate(n);
        gt.velocity.truncate(n);
        gt.angular_velocity.truncate(n);
    }
    recording
}

/// A tiny regression model with random weights saved in `folder`.
fn save_model(folder: &Path) {
    let cfg = PdConfig::tiny().regression();
    let model = PedestrianDiffusion::new(&cfg, &Device::flex()).unwrap();
    save_pd(folder, &model, &cfg).unwrap();
}

/// The model in `folder`, recorded as trained on windows in `frame`.
fn predictor(folder: &Path, frame: WindowFrame) -> PdEstimator {
    let info = TrainingInfo {
        datasets: vec!["Simulated".into()],
        orientation: None,
        prompt_template: PromptTemplate::default(),
        training_prompts: Vec::new(),
        frame,
    };
    info.write(folder).unwrap();
    PdEstimator::load(folder).unwrap()
}

/// One window through the network alone: turned into `frame`, predicted, turned back.
fn predict_window(predictor: &PdEstimator, recording: &Recording, w: &Window) -> Vec<f32> {
    let frame = predictor.info().frame;
    let yaw = frame.yaw(recording, w.start, w.length);
    let mut turned = w.clone();
    rotate_yaw(&mut turned, yaw);
    let prompt = vec![predictor.prompt_text(recording, &PromptChoice::Recording)];
    let imu = Tensor::<3>::from_data(
        TensorData::new(turned.x, [1, CHANNELS, 100]),
        &Device::flex(),
    );
    let mut out: Vec<f32> = predictor
        .model
        .predict(imu, &prompt, 1, 0)
        .unwrap()
        .into_data()
        .try_to_vec::<f32>()
        .unwrap();
    rotate_triplets(&mut out, 100, -yaw);
    out
}

/// The stitched series equals the windows predicted one by one (new samples of each window).
fn assert_matches_windows(predictor: &PdEstimator, recording: &Recording, dense: &DenseMotion) {
    let windows = Window::from_recording(recording, 0, &WindowConfig::test()).unwrap();
    for w in &windows {
        let out = predict_window(predictor, recording, w);
        for k in w.overlap..100 {
            let i = w.start + k;
            for axis in 0..3 {
                let v = f64::from(out[axis * 100 + k]);
                let wv = f64::from(out[(3 + axis) * 100 + k]);
                assert!(
                    (dense.velocity[i][axis] - v).abs() < 1e-4,
                    "sample {i} axis {axis}"
                );
                assert!(
                    (dense.angular_velocity.as_ref().unwrap()[i][axis] - wv).abs() < 1e-4,
                    "sample {i}"
                );
            }
        }
    }
    // The last window is end-aligned and only its new samples are used.
    let n = recording.len();
    let last = windows.last().unwrap();
    assert_eq!(last.start + 100, n);
    assert_eq!(last.overlap, 100 - n % 100);
}

#[test]
fn stitched_prediction_covers_every_sample_in_order() {
    let d = tempfile::tempdir().unwrap();
    save_model(&d.path().join("model"));
    let predictor = predictor(&d.path().join("model"), WindowFrame::World);
    let recording = recording(d.path());
    let n = recording.len();

    let options = InferOptions {
        request: PredictRequest {
            batch: 4,
            ..PredictRequest::default()
        },
        ..InferOptions::default()
    };
    let inferred = infer(&predictor, &recording, &options).unwrap();
    let dense = inferred.motion;
    assert_eq!(dense.velocity.len(), n);
    assert_eq!(inferred.prediction.windows, n.div_ceil(100));

    assert_matches_windows(&predictor, &recording, &dense);

    let traj = integrate(&dense, &recording).unwrap();
    let gt = recording.ground_truth.as_ref().unwrap();
    assert_eq!(traj.len(), n);
    assert!((traj.p[0] - gt.position[0]).norm() < 1e-12);
    assert!(traj.q.as_ref().unwrap()[0].angle_to(&gt.orientation[0]) < 1e-12);
}

/// In the heading frame each window is turned by the device's heading before the network and
/// its prediction turned back: the stitched series equals that, and differs from the same
/// weights run in the world frame (the simulated device turns while walking).
#[test]
fn heading_frame_predictions_are_turned_back_to_the_world_frame() {
    let d = tempfile::tempdir().unwrap();
    let recording = recording(d.path());
    let options = InferOptions::default();
    let folder = d.path().join("model");
    save_model(&folder);
    let heading = predictor(&folder, WindowFrame::Heading);
    let dense = infer(&heading, &recording, &options).unwrap().motion;
    assert_matches_windows(&heading, &recording, &dense);

    let world = predictor(&folder, WindowFrame::World);
    let plain = infer(&world, &recording, &options).unwrap().motion;
    let largest = dense
        .velocity
        .iter()
        .zip(&plain.velocity)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!(
        largest > 1e-3,
        "heading and world frames agree to {largest}"
    );
}

/// With the zero-velocity update, the samples whose second around them is at rest (here the
/// first 3 s, made still) get zero velocity and angular velocity; the others keep the network's.
#[test]
fn zero_velocity_update_zeroes_the_samples_at_rest_only() {
    let d = tempfile::tempdir().unwrap();
    let mut recording = recording(d.path());
    for k in 0..300 {
        recording.specific_force_world[k] = nalgebra::Vector3::new(0.0, 0.0, 9.81);
        recording.angular_rate_world[k] = nalgebra::Vector3::zeros();
    }
    save_model(&d.path().join("model"));
    let predictor = predictor(&d.path().join("model"), WindowFrame::World);
    let plain = infer(&predictor, &recording, &InferOptions::default())
        .unwrap()
        .motion;
    let options = InferOptions {
        zero_velocity: Some(RestDetector::default()),
        ..InferOptions::default()
    };
    let updated = infer(&predictor, &recording, &options).unwrap().motion;
    let rest = RestDetector::default().mask(&recording);
    assert!(
        rest[50..250].iter().all(|&r| r),
        "the still seconds are at rest"
    );
    assert!(
        rest[400..].iter().filter(|&&r| !r).count() > 400,
        "the walk is not"
    );
    for (i, &at_rest) in rest.iter().enumerate() {
        if at_rest {
            assert_eq!(updated.velocity[i].norm(), 0.0, "sample {i}");
            assert_eq!(
                updated.angular_velocity.as_ref().unwrap()[i].norm(),
                0.0,
                "sample {i}"
            );
        } else {
            assert_eq!(updated.velocity[i], plain.velocity[i], "sample {i}");
        }
    }
}
