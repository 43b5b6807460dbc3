//! CLIP text transformer parity with Hugging Face `transformers` on a random-weight checkpoint in
//! `CLIPModel`'s `text_model.*` layout (tests/fixtures/clip/README.md), plus the loader's errors.

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::prelude::*;
use pdnav_model::text::{ClipTextConfig, ClipTokenizer, CONTEXT_LENGTH};
use safetensors::{tensor::TensorView, Dtype, SafeTensors};
use serde::Deserialize;

/// The largest |Rust − transformers| accepted.
const TOLERANCE: f32 = 1e-4;

#[derive(Deserialize)]
struct Expected {
    num_parameters: usize,
    prompts: Vec<String>,
    input_ids: Vec<Vec<i64>>,
    attention_mask: Vec<Vec<i64>>,
    last_hidden_state_masked: Vec<f32>,
    last_hidden_state_causal: Vec<f32>,
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/clip")
        .join(name)
}

fn expected() -> Expected {
    let text = std::fs::read_to_string(fixture("tiny_clip_text_expected.json")).expect("fixture");
    serde_json::from_str(&text).expect("fixture json")
}

fn int_tensor(rows: &[Vec<i64>], device: &Device) -> Tensor<2, Int> {
    let flat: Vec<i64> = rows.iter().flatten().copied().collect();
    Tensor::from_data(TensorData::new(flat, [rows.len(), rows[0].len()]), device)
}

fn max_abs_diff(a: Tensor<3>, b: &[f32]) -> f32 {
    let a: Vec<f32> = a.into_data().try_to_vec().unwrap();
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn last_hidden_state_matches_transformers() {
    let device = Device::flex();
    let exp = expected();
    let model = ClipTextConfig::tiny()
        .load(&fixture("tiny_clip_text.safetensors"), &device)
        .expect("load");
    assert_eq!(model.num_params(), exp.num_parameters);
    assert_eq!(model.width(), 8);
    let ids = int_tensor(&exp.input_ids, &device);
    let mask = int_tensor(&exp.attention_mask, &device);

    let masked = model.forward(ids.clone(), Some(mask));
    assert_eq!(masked.dims(), [exp.input_ids.len(), CONTEXT_LENGTH, 8]);
    let err_masked = max_abs_diff(masked, &exp.last_hidden_state_masked);
    let err_causal = max_abs_diff(model.forward(ids, None), &exp.last_hidden_state_causal);
    println!("max abs error: with attention mask {err_masked:e}, causal only {err_causal:e}");
    assert!(err_masked <= TOLERANCE, "masked: {err_masked}");
    assert!(err_causal <= TOLERANCE, "causal: {err_causal}");
}

#[test]
fn rust_tokenizer_gives_the_fixture_ids() {
    let exp = expected();
    let t = ClipTokenizer::new().tokenize(&exp.prompts);
    let ids: Vec<i64> = t.ids.iter().map(|&v| i64::from(v)).collect();
    let mask: Vec<i64> = t.attention_mask.iter().map(|&v| i64::from(v)).collect();
    assert_eq!(ids, exp.input_ids.concat());
    assert_eq!(mask, exp.attention_mask.concat());
}

#[test]
fn vit_b_32_has_the_transformers_parameter_count() {
    // transformers CLIPTextModel(CLIPTextConfig(49408, 512, 2048, 12 layers, 8 heads, 77)): 63,165,952.
    let model = ClipTextConfig::vit_b_32()
        .init(&Device::flex())
        .expect("init");
    assert_eq!(model.num_params(), 63_165_952);
    assert_eq!(model.width(), 512);
}

fn fixture_bytes() -> Vec<u8> {
    std::fs::read(fixture("tiny_clip_text.safetensors")).unwrap()
}

/// Writes `tensors` as `edited.safetensors` in `dir`.
fn write(dir: &tempfile::TempDir, tensors: Vec<(String, TensorView<'_>)>) -> PathBuf {
    let out = dir.path().join("edited.safetensors");
    std::fs::write(&out, safetensors::serialize(tensors, None).unwrap()).unwrap();
    out
}

/// The fixture's tensors with the one called `name` replaced by `view`.
fn replaced<'a>(
    st: &SafeTensors<'a>,
    name: &str,
    view: TensorView<'a>,
) -> Vec<(String, TensorView<'a>)> {
    let mut tensors = st.tensors();
    let slot = tensors
        .iter_mut()
        .find(|(n, _)| n == name)
        .expect("tensor in fixture");
    slot.1 = view;
    tensors
}

fn load_error(path: &Path, config: &ClipTextConfig) -> String {
    config
        .load(path, &Device::flex())
        .expect_err("loading must fail")
        .to_string()
}

#[test]
fn missing_file_is_named() {
    let msg = load_error(
        Path::new("/nonexistent/model.safetensors"),
        &ClipTextConfig::tiny(),
    );
    assert!(msg.contains("/nonexistent/model.safetensors"), "{msg}");
}

#[test]
fn garbage_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("model.safetensors");
    std::fs::write(&path, b"not a checkpoint").unwrap();
    let msg = load_error(&path, &ClipTextConfig::tiny());
    assert!(
        msg.contains("model.safetensors") && msg.contains("not a safetensors file"),
        "{msg}"
    );
}

#[test]
fn missing_tensor_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let name = "text_model.encoder.layers.1.mlp.fc2.bias";
    let bytes = fixture_bytes();
    let mut tensors = SafeTensors::deserialize(&bytes).unwrap().tensors();
    tensors.retain(|(n, _)| n != name);
    let path = write(&dir, tensors);
    let msg = load_error(&path, &ClipTextConfig::tiny());
    assert!(
        msg.contains("edited.safetensors") && msg.contains(name) && msg.contains("missing"),
        "{msg}"
    );
}

#[test]
fn file_without_clip_text_tensors_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = fixture_bytes();
    let mut tensors = SafeTensors::deserialize(&bytes).unwrap().tensors();
    tensors.retain(|(n, _)| !n.contains("token_embedding"));
    let path = write(&dir, tensors);
    let msg = load_error(&path, &ClipTextConfig::tiny());
    assert!(
        msg.contains("text_model.embeddings.token_embedding.weight"),
        "{msg}"
    );
}

#[test]
fn mismatched_shape_names_tensor_and_both_shapes() {
    // The ViT-B/32 config against the width-8 file: the first tensor read disagrees.
    let msg = load_error(
        &fixture("tiny_clip_text.safetensors"),
        &ClipTextConfig::vit_b_32(),
    );
    assert!(
        msg.contains("text_model.embeddings.token_embedding.weight"),
        "{msg}"
    );
    assert!(
        msg.contains("[49408, 8]") && msg.contains("[49408, 512]"),
        "{msg}"
    );

    // One wrong tensor deep inside the file.
    let dir = tempfile::tempdir().unwrap();
    let name = "text_model.encoder.layers.0.self_attn.v_proj.weight";
    let zeros = vec![0u8; 8 * 7 * 4];
    let bytes = fixture_bytes();
    let st = SafeTensors::deserialize(&bytes).unwrap();
    let view = TensorView::new(Dtype::F32, vec![8, 7], &zeros).unwrap();
    let path = write(&dir, replaced(&st, name, view));
    let msg = load_error(&path, &ClipTextConfig::tiny());
    assert!(
        msg.contains(name) && msg.contains("[8, 7]") && msg.contains("[8, 8]"),
        "{msg}"
    );
}

#[test]
fn extra_layers_in_the_file_are_an_error() {
    let config = ClipTextConfig {
        num_hidden_layers: 1,
        ..ClipTextConfig::tiny()
    };
    let msg = load_error(&fixture("tiny_clip_text.safetensors"), &config);
    assert!(
        msg.contains("text_model.encoder.layers.1.layer_norm1.weight"),
        "{msg}"
    );
}

#[test]
fn unsupported_dtype_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let name = "text_model.final_layer_norm.bias";
    let ints = vec![0u8; 8 * 8];
    let bytes = fixture_bytes();
    let st = SafeTensors::deserialize(&bytes).unwrap();
    let view = TensorView::new(Dtype::I64, vec![8], &ints).unwrap();
    let path = write(&dir, replaced(&st, name, view));
    let msg = load_error(&path, &ClipTextConfig::tiny());
    assert!(msg.contains(name) && msg.contains("I64"), "{msg}");
}

#[test]
fn bare_clip_text_model_layout_loads_the_same_weights() {
    // transformers 5's CLIPTextModel.save_pretrained writes the names without `text_model.`.
    let dir = tempfile::tempdir().unwrap();
    let bytes = fixture_bytes();
    let mut tensors = SafeTensors::deserialize(&bytes).unwrap().tensors();
    for (n, _) in tensors.iter_mut() {
        *n = n.trim_start_matches("text_model.").to_string();
    }
    let path = write(&dir, tensors);
    let device = Device::flex();
    let exp = expected();
    let model = ClipTextConfig::tiny().load(&path, &device).expect("load");
    let ids = int_tensor(&exp.input_ids, &device);
    let err = max_abs_diff(model.forward(ids, None), &exp.last_hidden_state_causal);
    assert!(err <= TOLERANCE, "{err}");
}
