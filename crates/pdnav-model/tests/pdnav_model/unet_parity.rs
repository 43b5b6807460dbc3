//! The burn UNet against diffusers' UNet3DConditionModel: a randomised "micro" checkpoint and its
//! torch outputs (tests/fixtures/unet/micro_*.safetensors), plus the loader's error messages.

use std::collections::HashMap;
use std::path::Path;

use burn::prelude::*;
use pdnav_model::unet::{Unet3d, Unet3dConfig};
use safetensors::{serialize_to_file, Dtype, SafeTensors, View};

use crate::unet_support::{fixture, io_tensor, max_abs_diff, micro_config, reference};

const TOLERANCE: f32 = 1e-4;

fn load_micro(device: &Device) -> Unet3d {
    Unet3d::load_diffusers(
        &micro_config(),
        &fixture("micro_weights.safetensors"),
        device,
    )
    .expect("fixture checkpoint loads")
}

fn run_case(model: &Unet3d, case: &str, device: &Device) -> (Tensor<5>, Tensor<5>) {
    let out = model
        .try_forward(
            io_tensor(&format!("{case}.sample"), device),
            io_tensor(&format!("{case}.timesteps"), device),
            io_tensor(&format!("{case}.context"), device),
        )
        .expect("shapes fit");
    (out, io_tensor(&format!("{case}.expected"), device))
}

#[test]
fn forward_matches_diffusers_on_a_batch_with_two_timesteps() {
    let device = Device::flex();
    let model = load_micro(&device);
    assert_eq!(
        model.num_params() as u64,
        reference()["configs"]["micro"]["num_params"]
            .as_u64()
            .unwrap()
    );
    let (out, expected) = run_case(&model, "batch", &device);
    assert_eq!(out.dims(), [2, 12, 8, 4, 4]);
    let err = max_abs_diff(out, expected);
    eprintln!("max abs error vs diffusers: {err:e}");
    assert!(err <= TOLERANCE, "max abs error {err}");
}

#[test]
fn forward_matches_diffusers_on_odd_sizes_with_a_shared_timestep() {
    // 3 frames of 5×3 pixels: the downsample gives 3×2 and the upsample must return to 5×3
    // (diffusers' forwarded upsample size); one timestep for the batch; 7 context tokens.
    let device = Device::flex();
    let model = load_micro(&device);
    let (out, expected) = run_case(&model, "odd", &device);
    assert_eq!(out.dims(), [1, 12, 3, 5, 3]);
    let err = max_abs_diff(out, expected);
    eprintln!("max abs error vs diffusers: {err:e}");
    assert!(err <= TOLERANCE, "max abs error {err}");
}

#[test]
fn dropout_acts_in_training_only() {
    let device = Device::flex().autodiff();
    let model = load_micro(&device);
    let (a, expected) = run_case(&model, "odd", &device);
    let (b, _) = run_case(&model, "odd", &device);
    assert!(
        max_abs_diff(a.clone(), b) > 1e-3,
        "training forwards should differ"
    );
    assert!(max_abs_diff(a, expected.clone()) > 1e-3);

    let eval = model.valid();
    let (c, _) = run_case(&eval, "odd", &device.inner());
    assert!(max_abs_diff(c, expected.inner()) <= TOLERANCE);
}

/// The checkpoint's tensors, editable, as (dtype, shape, bytes).
fn checkpoint() -> HashMap<String, (Dtype, Vec<usize>, Vec<u8>)> {
    let bytes = std::fs::read(fixture("micro_weights.safetensors")).unwrap();
    let file = SafeTensors::deserialize(&bytes).unwrap();
    file.tensors()
        .into_iter()
        .map(|(name, view)| {
            (
                name,
                (view.dtype(), view.shape().to_vec(), view.data().to_vec()),
            )
        })
        .collect()
}

struct Raw<'a>(&'a (Dtype, Vec<usize>, Vec<u8>));

impl View for Raw<'_> {
    fn dtype(&self) -> Dtype {
        self.0 .0
    }
    fn shape(&self) -> &[usize] {
        &self.0 .1
    }
    fn data(&self) -> std::borrow::Cow<'_, [u8]> {
        std::borrow::Cow::Borrowed(&self.0 .2)
    }
    fn data_len(&self) -> usize {
        self.0 .2.len()
    }
}

/// The loader's error for `path` (the model has no short `Debug`, so no `expect_err`).
fn load_error(config: &Unet3dConfig, path: &Path) -> String {
    match Unet3d::load_diffusers(config, path, &Device::flex()) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

fn load_edited(edit: impl FnOnce(&mut HashMap<String, (Dtype, Vec<usize>, Vec<u8>)>)) -> String {
    let mut tensors = checkpoint();
    edit(&mut tensors);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("edited.safetensors");
    serialize_to_file(
        tensors.iter().map(|(k, v)| (k.clone(), Raw(v))),
        None,
        &path,
    )
    .unwrap();
    load_error(&micro_config(), &path)
}

#[test]
fn loader_names_a_missing_tensor() {
    let key = "up_blocks.1.temp_convs.1.conv4.3.weight";
    let err = load_edited(|t| {
        t.remove(key);
    });
    assert!(err.contains(key) && err.contains("missing"), "{err}");
    assert!(err.contains("[8, 8, 3, 1, 1]"), "{err}");
}

#[test]
fn loader_names_the_tensor_and_both_shapes_on_a_mismatch() {
    let key = "down_blocks.0.attentions.0.transformer_blocks.0.attn2.to_k.weight";
    let err = load_edited(|t| {
        t.insert(
            key.to_string(),
            (Dtype::F32, vec![8, 16], vec![0; 8 * 16 * 4]),
        );
    });
    assert!(err.contains(key), "{err}");
    assert!(err.contains("[8, 16]") && err.contains("[8, 8]"), "{err}");
}

#[test]
fn loader_rejects_tensors_the_model_does_not_have() {
    let err = load_edited(|t| {
        t.insert(
            "class_embedding.weight".into(),
            (Dtype::F32, vec![2], vec![0; 8]),
        );
    });
    assert!(err.contains("class_embedding.weight"), "{err}");
}

#[test]
fn loader_rejects_a_checkpoint_of_another_configuration() {
    let config = micro_config().with_cross_attention_dim(16);
    let err = load_error(&config, &fixture("micro_weights.safetensors"));
    assert!(err.contains("micro_weights.safetensors"), "{err}");
    assert!(
        err.contains("attn2.to_k.weight") && err.contains("[8, 8]") && err.contains("[8, 16]"),
        "{err}"
    );
}

#[test]
fn loader_reports_an_unreadable_file() {
    let err = load_error(&micro_config(), &fixture("no_such.safetensors"));
    assert!(err.contains("no_such.safetensors"), "{err}");
    let err = load_error(&micro_config(), &fixture("reference_counts.json"));
    assert!(
        err.contains("reference_counts.json") && err.contains("safetensors"),
        "{err}"
    );
}
