//! The text encoders behind `TextEncoder`, the "unknown" condition, the (B, 78, 512) context and the
//! prompt sentences (built by `pdnav_data::prompt`).

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use pdnav_data::prompt::{Profile, PromptTemplate};
use pdnav_model::text::{
    conditioning_context, ClipActivation, ClipTextConfig, ClipTokenizer, EmbeddedTextConfig,
    TextEncoder, TextEncoderConfig, UnknownCondition, CONTEXT_DIM, CONTEXT_LENGTH,
};

fn tiny_checkpoint() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/clip/tiny_clip_text.safetensors")
}

fn tiny_clip() -> TextEncoder {
    TextEncoderConfig::Clip {
        weights: tiny_checkpoint(),
        config: ClipTextConfig::tiny(),
    }
    .init(&Device::flex())
    .expect("tiny CLIP")
}

/// A small embedded encoder so that the tests run fast.
fn small_embedded(context_dim: usize) -> EmbeddedTextConfig {
    EmbeddedTextConfig {
        transformer: ClipTextConfig {
            hidden_size: 8,
            intermediate_size: 16,
            num_hidden_layers: 1,
            num_attention_heads: 2,
            ..ClipTextConfig::vit_b_32()
        },
        context_dim,
    }
}

fn values(t: Tensor<3>) -> Vec<f32> {
    t.into_data().try_to_vec().unwrap()
}

fn max_abs_diff(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn default_embedded_encoder_gives_512_wide_context_and_its_parameter_count() {
    let device = Device::flex();
    let config = TextEncoderConfig::default();
    assert!(matches!(config, TextEncoderConfig::Embedded(_)));
    let encoder = config.init(&device).unwrap();
    // Closed form: tokens 49408*64 + positions 77*64 + 2 layers * (4*(64*64+64) + 2*2*64
    // + 64*256+256 + 256*64+64) + final norm 2*64 + projection 64*512+512.
    let expected = 49408 * 64
        + 77 * 64
        + 2 * (4 * (64 * 64 + 64) + 4 * 64 + 64 * 256 + 256 + 256 * 64 + 64)
        + 2 * 64
        + 64 * 512
        + 512;
    assert_eq!(encoder.num_params(), expected);
    assert_eq!(expected, 3_300_416);
    assert_eq!(encoder.context_dim(), CONTEXT_DIM);
    let tokens = ClipTokenizer::new().tokenize(&["walking with a phone", "unknown"]);
    let context = encoder.encode_prompts(&tokens, &device);
    assert_eq!(context.dims(), [2, CONTEXT_LENGTH, CONTEXT_DIM]);
    assert!(values(context).iter().all(|v| v.is_finite()));
}

#[test]
fn none_encoder_gives_zeros_of_the_same_shape() {
    let device = Device::flex();
    let encoder = TextEncoderConfig::none().init(&device).unwrap();
    assert_eq!(encoder.num_params(), 0);
    let tokens = ClipTokenizer::new().tokenize(&["a", "b", "c"]);
    let context = encoder.encode_prompts(&tokens, &device);
    assert_eq!(context.dims(), [3, CONTEXT_LENGTH, CONTEXT_DIM]);
    assert!(values(context).iter().all(|&v| v == 0.0));
}

#[test]
fn clip_encoder_is_the_masked_transformer_and_frozen() {
    let device = Device::flex().autodiff();
    let encoder = TextEncoderConfig::Clip {
        weights: tiny_checkpoint(),
        config: ClipTextConfig::tiny(),
    }
    .init(&device)
    .unwrap();
    let tokens = ClipTokenizer::new().tokenize(&["walking", "This collected by unknown person"]);
    let direct = ClipTextConfig::tiny()
        .load(&tiny_checkpoint(), &device)
        .unwrap()
        .forward(
            tokens.ids_tensor(&device),
            Some(tokens.mask_tensor(&device)),
        );
    let context = encoder.encode_prompts(&tokens, &device);
    assert_eq!(context.dims(), [2, CONTEXT_LENGTH, 8]);
    assert_eq!(max_abs_diff(&values(context.clone()), &values(direct)), 0.0);
    // Frozen: nothing in CLIP can receive a gradient.
    assert!(!context.is_require_grad());
    let TextEncoder::Clip(clip) = &encoder else {
        panic!("not CLIP")
    };
    let mut trainable = 0;
    clip.visit(&mut CountTrainable(&mut trainable));
    assert_eq!(trainable, 0);
}

struct CountTrainable<'a>(&'a mut usize);

impl burn::module::ModuleVisitor for CountTrainable<'_> {
    fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
        if param.val().is_require_grad() {
            *self.0 += 1;
        }
    }
}

#[test]
fn clip_config_with_missing_weights_names_the_file() {
    let err = TextEncoderConfig::clip_vit_b_32("/no/such/model.safetensors")
        .init(&Device::flex())
        .expect_err("no file");
    assert!(
        err.to_string().contains("/no/such/model.safetensors"),
        "{err}"
    );
}

#[test]
fn embedded_encoder_trains_with_the_model() {
    // Two prompts, targets +1 and -1: without telling the prompts apart (the projection bias alone)
    // the loss cannot go below 1, so a loss under 0.5 means the gradients reached the text path.
    let device = Device::flex().autodiff();
    let mut encoder = match TextEncoderConfig::Embedded(small_embedded(4))
        .init(&device)
        .unwrap()
    {
        TextEncoder::Embedded(e) => e,
        _ => panic!("not embedded"),
    };
    let tokens = ClipTokenizer::new().tokenize(&["walking handheld", "running pocket"]);
    let (ids, mask) = (tokens.ids_tensor(&device), tokens.mask_tensor(&device));
    let target = Tensor::<1>::from_floats([1.0, -1.0], &device)
        .reshape([2, 1, 1])
        .expand([2, CONTEXT_LENGTH, 4]);
    let mut optim = AdamWConfig::new().init();
    let loss_of = |e: &pdnav_model::text::EmbeddedTextEncoder| {
        (e.forward(ids.clone(), mask.clone()) - target.clone())
            .powi_scalar(2)
            .mean()
    };
    let first: f32 = loss_of(&encoder).into_scalar();
    for _ in 0..30 {
        let loss = loss_of(&encoder);
        let grads = GradientsParams::from_grads(loss.backward(), &encoder);
        encoder = optim.step(1e-2, encoder, grads);
    }
    let last: f32 = loss_of(&encoder).into_scalar();
    println!("loss {first} -> {last}");
    assert!(last < 0.5 && last < 0.5 * first, "loss {first} -> {last}");
}

#[test]
fn context_is_latent_token_then_text_tokens() {
    let device = Device::flex();
    let latent = Tensor::<2>::random(
        [3, CONTEXT_DIM],
        burn::tensor::Distribution::Normal(0.0, 1.0),
        &device,
    );
    let text = Tensor::<3>::random(
        [3, CONTEXT_LENGTH, CONTEXT_DIM],
        burn::tensor::Distribution::Normal(0.0, 1.0),
        &device,
    );
    let context = conditioning_context(latent.clone(), text.clone()).unwrap();
    assert_eq!(context.dims(), [3, 78, 512]);
    let first = context
        .clone()
        .slice([0..3, 0..1])
        .reshape([3, CONTEXT_DIM]);
    assert_eq!(first.into_data(), latent.clone().into_data());
    assert_eq!(context.slice([0..3, 1..78]).into_data(), text.into_data());

    // A batch-1 text context (the "unknown" condition) is shared by every row.
    let shared = Tensor::<3>::ones([1, CONTEXT_LENGTH, CONTEXT_DIM], &device);
    let context = conditioning_context(latent.clone(), shared).unwrap();
    assert_eq!(context.dims(), [3, 78, 512]);
    assert!(values(context.slice([0..3, 1..78]))
        .iter()
        .all(|&v| v == 1.0));

    let wrong_batch = Tensor::<3>::zeros([2, CONTEXT_LENGTH, CONTEXT_DIM], &device);
    let err = conditioning_context(latent.clone(), wrong_batch)
        .unwrap_err()
        .to_string();
    assert!(err.contains("batch 3") && err.contains("batch 2"), "{err}");
    let wrong_width = Tensor::<3>::zeros([3, CONTEXT_LENGTH, 8], &device);
    let err = conditioning_context(latent, wrong_width)
        .unwrap_err()
        .to_string();
    assert!(err.contains("512") && err.contains("8"), "{err}");
}

#[test]
fn literal_unknown_is_the_test_sentence_with_unknown_everywhere() {
    let device = Device::flex();
    let encoder = tiny_clip();
    let tok = ClipTokenizer::new();
    let literal = "This collected by unknown personnel doing unknown with unknown device mounted on unknown in unknown environment with unknown annotation.";
    let context = UnknownCondition::LiteralUnknown
        .context::<&str>(&encoder, &tok, &[], &device)
        .unwrap();
    assert_eq!(context.dims(), [1, CONTEXT_LENGTH, 8]);
    let direct = encoder.encode_prompts(&tok.tokenize(&[literal]), &device);
    assert_eq!(values(context), values(direct));
}

#[test]
fn average_embedding_is_the_mean_of_the_training_contexts() {
    let device = Device::flex();
    let encoder = tiny_clip();
    let tok = ClipTokenizer::new();
    let profile = Profile {
        person: "unknown".into(),
        action: "walking".into(),
        device: "asus4".into(),
        mounted: "handheld".into(),
        environment: "unknown".into(),
        annotation: "ARCore".into(),
    };
    // 16 variants, more than one chunk of the averaging loop when repeated.
    let prompts: Vec<String> = std::iter::repeat_n(profile.training_variants(), 3)
        .flatten()
        .map(|p| p.sentence(PromptTemplate::AuthorsTrain))
        .collect();
    assert_eq!(prompts.len(), 48);
    let avg = values(
        UnknownCondition::AverageEmbedding
            .context(&encoder, &tok, &prompts, &device)
            .unwrap(),
    );
    let mut mean = vec![0.0f64; CONTEXT_LENGTH * 8];
    for p in &prompts {
        let one = values(encoder.encode_prompts(&tok.tokenize(&[p]), &device));
        for (m, v) in mean.iter_mut().zip(one) {
            *m += f64::from(v) / prompts.len() as f64;
        }
    }
    let mean: Vec<f32> = mean.into_iter().map(|v| v as f32).collect();
    assert!(
        max_abs_diff(&avg, &mean) < 1e-5,
        "{}",
        max_abs_diff(&avg, &mean)
    );

    let err = UnknownCondition::AverageEmbedding
        .context::<String>(&encoder, &tok, &[], &device)
        .unwrap_err();
    assert!(err.to_string().contains("training prompt"), "{err}");
}

#[test]
fn activations_match_closed_forms() {
    let device = Device::flex();
    let x = Tensor::<1>::from_floats([-2.0, -0.5, 0.0, 1.0, 3.0], &device);
    let xs = [-2.0f64, -0.5, 0.0, 1.0, 3.0];
    let quick: Vec<f32> = ClipActivation::QuickGelu
        .apply(x.clone())
        .into_data()
        .try_to_vec()
        .unwrap();
    let gelu: Vec<f32> = ClipActivation::Gelu
        .apply(x)
        .into_data()
        .try_to_vec()
        .unwrap();
    // GELU(x) = x Φ(x); Φ at these points (standard normal CDF, tabulated).
    let phi = [
        0.022750131948179,
        0.308537538725987,
        0.5,
        0.841344746068543,
        0.998650101968370,
    ];
    for i in 0..xs.len() {
        let q = xs[i] / (1.0 + (-1.702 * xs[i]).exp());
        assert!(
            (f64::from(quick[i]) - q).abs() < 1e-6,
            "quick_gelu({})",
            xs[i]
        );
        assert!(
            (f64::from(gelu[i]) - xs[i] * phi[i]).abs() < 1e-6,
            "gelu({})",
            xs[i]
        );
    }
}
