//! Fixture access shared by the UNet tests (tests/fixtures/unet, see the README there).
// Each test binary that includes this module uses only part of it.
#![allow(dead_code)]

use std::path::PathBuf;

use burn::prelude::*;
use pdnav_model::unet::Unet3dConfig;
use safetensors::SafeTensors;
use serde_json::Value;

pub fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/unet")
        .join(name)
}

/// reference_counts.json: diffusers' parameter and FLOP counts per configuration.
pub fn reference() -> Value {
    let text = std::fs::read_to_string(fixture("reference_counts.json")).expect("fixture");
    serde_json::from_str(&text).expect("valid JSON")
}

/// A fixture entry's diffusers arguments as a config (all blocks are cross-attention blocks).
pub fn config_from_reference(entry: &Value) -> Unet3dConfig {
    let c = &entry["config"];
    let n = |k: &str| c[k].as_u64().expect("integer field") as usize;
    Unet3dConfig::new()
        .with_in_channels(n("in_channels"))
        .with_out_channels(n("out_channels"))
        .with_block_out_channels(
            c["block_out_channels"]
                .as_array()
                .expect("list")
                .iter()
                .map(|v| v.as_u64().expect("integer") as usize)
                .collect(),
        )
        .with_layers_per_block(n("layers_per_block"))
        .with_norm_num_groups(n("norm_num_groups"))
        .with_cross_attention_dim(n("cross_attention_dim"))
        .with_attention_head_dim(n("attention_head_dim"))
}

/// The parity checkpoint's configuration ("micro" in the fixture).
pub fn micro_config() -> Unet3dConfig {
    config_from_reference(&reference()["configs"]["micro"])
}

/// A float tensor of micro_io.safetensors.
pub fn io_tensor<const D: usize>(name: &str, device: &Device) -> Tensor<D> {
    let bytes = std::fs::read(fixture("micro_io.safetensors")).expect("fixture");
    let file = SafeTensors::deserialize(&bytes).expect("safetensors");
    let view = file.tensor(name).expect("tensor in fixture");
    let values: Vec<f32> = view
        .data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    let shape: [usize; D] = view.shape().try_into().expect("rank");
    Tensor::from_data(TensorData::new(values, shape), device)
}

pub fn max_abs_diff<const D: usize>(a: Tensor<D>, b: Tensor<D>) -> f32 {
    (a - b).abs().max().into_scalar::<f32>()
}
