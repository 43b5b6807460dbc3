//! Every preset at batch 2: the output's shape, a target of the same shape built from labels,
//! and a finite loss; wrong inputs are refused with the expected shape named.

use burn::prelude::*;
use burn::tensor::Distribution;
use pdnav_baselines::{
    Baseline, BaselineOutput, BaselinePreset, Error, Target, TargetKind, IMU_CHANNELS,
};
use strum::VariantArray;

use crate::support::{error, scalar, seeded};

const BATCH: usize = 2;

fn random(shape: [usize; 3], device: &Device) -> Tensor<3> {
    Tensor::random(shape, Distribution::Normal(0.0, 1.0), device)
}

#[test]
fn every_preset_maps_a_batch_to_its_documented_shape() {
    let _rng = seeded(1);
    let device = Device::flex();
    for &preset in BaselinePreset::VARIANTS {
        let cfg = preset.config();
        let t = cfg.input.window;
        let model = Baseline::new(&cfg, &device).unwrap();
        let output = model
            .forward(random([BATCH, IMU_CHANNELS, t], &device))
            .unwrap();
        let shapes = match &output {
            BaselineOutput::Window { value, log_std } => {
                vec![
                    value.dims().to_vec(),
                    log_std.as_ref().map_or(vec![], |u| u.dims().to_vec()),
                ]
            }
            BaselineOutput::Pose {
                displacement,
                rotation,
            } => vec![displacement.dims().to_vec(), rotation.dims().to_vec()],
            BaselineOutput::Dense(y) => vec![y.dims().to_vec()],
        };
        let expected: Vec<Vec<usize>> = match cfg.target {
            TargetKind::MeanHorizontalVelocity | TargetKind::Polar { .. } => {
                vec![vec![BATCH, 2], vec![]]
            }
            TargetKind::Displacement if matches!(preset, BaselinePreset::RoninResnetPd) => {
                vec![vec![BATCH, 3], vec![]]
            }
            TargetKind::Displacement => vec![vec![BATCH, 3], vec![BATCH, 3]],
            TargetKind::DenseVelocity { dims } => vec![vec![BATCH, dims, t]],
            TargetKind::DisplacementRotation { .. } => vec![vec![BATCH, 3], vec![BATCH, 4]],
        };
        assert_eq!(shapes, expected, "{preset}");

        let velocity = random([BATCH, 3, t], &device);
        let omega = random([BATCH, 3, t], &device) * 0.5;
        let target = cfg.build_target(velocity, Some(omega)).unwrap();
        let target_shapes = match &target {
            Target::Window(v) => vec![v.dims().to_vec()],
            Target::Pose {
                displacement,
                rotation,
            } => vec![displacement.dims().to_vec(), rotation.dims().to_vec()],
            Target::Dense(v) => vec![v.dims().to_vec()],
        };
        assert_eq!(target_shapes[0], expected[0], "{preset} target");
        let loss = scalar(model.loss(&output, &target, 0).unwrap().total);
        assert!(loss.is_finite(), "{preset}: loss {loss}");
    }
}

#[test]
fn dense_networks_run_on_any_length_and_window_networks_on_theirs() {
    let _rng = seeded(2);
    let device = Device::flex();
    let lstm = Baseline::new(&BaselinePreset::RoninLstmPd.config(), &device).unwrap();
    let BaselineOutput::Dense(y) = lstm.forward(random([1, 6, 37], &device)).unwrap() else {
        panic!("the LSTM is dense");
    };
    assert_eq!(y.dims(), [1, 3, 37]);

    let tlio = Baseline::new(&BaselinePreset::TlioPd.config(), &device).unwrap();
    for shape in [[2, 6, 99], [2, 5, 100], [0, 6, 100]] {
        let e = tlio
            .forward(random(shape, &device))
            .map(|_| ())
            .unwrap_err();
        assert!(matches!(e, Error::ShapeMismatch { .. }), "{e}");
        let text = e.to_string();
        assert!(
            text.contains("baseline input")
                && text.contains("(B ≥ 1, 6, 100)")
                && text.contains(&format!("{shape:?}")),
            "{text}"
        );
    }
    let text = error(lstm.forward(random([1, 6, 0], &device)));
    assert!(text.contains("(B ≥ 1, 6, T ≥ 1)"), "{text}");
}
