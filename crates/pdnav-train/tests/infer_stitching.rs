//! Inference covers every sample of a recording whose length is no multiple of the window:
//! the stitched series equals the windows predicted one by one, the tail taken from the final
//! end-aligned window. The regression objective makes the prediction independent of the noise
//! seed, so single windows can be compared with the batched run.

use burn::prelude::*;
use pdnav_data::simulator::{simulate_dataset, SimulationConfig};
use pdnav_data::windows::{Window, WindowConfig, CHANNELS};
use pdnav_model::pedestrian_diffusion::{save_pd, PdConfig, PedestrianDiffusion};
use pdnav_train::inference::{integrate, InferOptions, Predictor};

#[test]
fn stitched_prediction_covers_every_sample_in_order() {
    let d = tempfile::tempdir().unwrap();
    let cfg = PdConfig::tiny().regression();
    let device = Device::flex();
    let model = PedestrianDiffusion::new(&cfg, &device).unwrap();
    save_pd(&d.path().join("model"), &model, &cfg).unwrap();
    let predictor = Predictor::load(&d.path().join("model")).unwrap();

    let sim = SimulationConfig {
        minutes: 0.5,
        sequence_minutes: 0.5,
        ..SimulationConfig::default()
    };
    let report = simulate_dataset(&sim, &d.path().join("sim"), &mut |_| {}).unwrap();
    let name = &report.manifest.sequences[0].spec.name;
    let path = pdnav_data::simulator::writer::sequence_dir(&d.path().join("sim"), name);
    let mut recording = pdnav_train::inference::load_recording(&path, None, None).unwrap();
    // Cut to a length that leaves a partial last window.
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

    let options = InferOptions {
        batch: 4,
        ..InferOptions::default()
    };
    let dense = predictor.predict(&recording, &options).unwrap();
    assert_eq!(dense.velocity.len(), n);
    assert_eq!(dense.windows, n.div_ceil(100));

    let windows = Window::from_recording(&recording, 0, &WindowConfig::test()).unwrap();
    let prompt = vec![predictor.prompt_text(&recording, &options.prompt)];
    for w in &windows {
        let imu = Tensor::<3>::from_data(TensorData::new(w.x.clone(), [1, CHANNELS, 100]), &device);
        let out: Vec<f32> = predictor
            .model
            .predict(imu, &prompt, 1, 0)
            .unwrap()
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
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
                    (dense.angular_velocity[i][axis] - wv).abs() < 1e-4,
                    "sample {i}"
                );
            }
        }
    }
    // The last window is end-aligned and only its new samples are used.
    let last = windows.last().unwrap();
    assert_eq!(last.start + 100, n);
    assert_eq!(last.overlap, 100 - n % 100);

    let traj = integrate(&dense, &recording).unwrap();
    let gt = recording.ground_truth.as_ref().unwrap();
    assert_eq!(traj.len(), n);
    assert!((traj.p[0] - gt.position[0]).norm() < 1e-12);
    assert!(traj.q.as_ref().unwrap()[0].angle_to(&gt.orientation[0]) < 1e-12);
}
