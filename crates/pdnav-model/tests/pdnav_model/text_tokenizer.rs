//! The CLIP tokenizer against Hugging Face's `CLIPTokenizer` (ids in tests/fixtures/clip/tokens.json)
//! and against the ids recorded in the team's reference notes.

use pdnav_model::text::{
    clean_prompt, ClipTokenizer, BOS_TOKEN, CONTEXT_LENGTH, EOS_TOKEN, PAD_TOKEN,
};
use serde::Deserialize;

#[derive(Deserialize)]
struct HfTokens {
    prompts: Vec<String>,
    cleaned: Vec<String>,
    input_ids: Vec<Vec<u32>>,
    attention_mask: Vec<Vec<u32>>,
    untruncated_len: Vec<usize>,
}

fn hf_tokens() -> HfTokens {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/clip/tokens.json"
    );
    serde_json::from_str(&std::fs::read_to_string(path).expect("fixture")).expect("fixture json")
}

#[test]
fn paper_prompt_matches_recorded_ids_with_hf_padding() {
    // datasets-and-oracles.md §4: identical in open_clip, clip's SimpleTokenizer and HF CLIPTokenizer.
    let expected: [u32; 25] = [
        49406, 589, 11980, 638, 8685, 14546, 1960, 3941, 593, 27269, 275, 8163, 17897, 525, 26812,
        530, 8685, 5501, 593, 516, 5000, 30411, 656, 269, 49407,
    ];
    let prompt = "This collected by unknown personnel doing walking with asus4 device mounted on handheld in unknown environment with ARCore annotation.";
    let t = ClipTokenizer::new().tokenize(&[prompt]);
    assert_eq!(t.batch_size(), 1);
    assert_eq!(t.ids.len(), CONTEXT_LENGTH);
    assert_eq!(&t.ids[..25], &expected);
    assert!(t.ids[25..]
        .iter()
        .all(|&id| id == PAD_TOKEN && id == EOS_TOKEN));
    assert_eq!(t.attention_mask.iter().sum::<u32>(), 25);
    assert!(t.attention_mask[..25].iter().all(|&m| m == 1));
    assert!(!t.truncated[0]);
}

#[test]
fn matches_hugging_face_on_every_fixture_prompt() {
    let hf = hf_tokens();
    let tok = ClipTokenizer::new();
    let t = tok.tokenize(&hf.prompts);
    for (i, prompt) in hf.prompts.iter().enumerate() {
        assert_eq!(
            clean_prompt(prompt),
            hf.cleaned[i],
            "cleaning of {prompt:?}"
        );
        let row = i * CONTEXT_LENGTH..(i + 1) * CONTEXT_LENGTH;
        assert_eq!(t.ids[row.clone()], hf.input_ids[i][..], "ids of {prompt:?}");
        assert_eq!(
            t.attention_mask[row],
            hf.attention_mask[i][..],
            "mask of {prompt:?}"
        );
        assert_eq!(
            t.truncated[i],
            hf.untruncated_len[i] > CONTEXT_LENGTH,
            "{prompt:?}"
        );
    }
    // The fixture holds two prompts that HF truncates and one of exactly 77 tokens, which it keeps.
    assert_eq!(t.truncated.iter().filter(|&&x| x).count(), 2);
    assert!(hf.untruncated_len.contains(&CONTEXT_LENGTH));
}

#[test]
fn truncation_keeps_bos_75_tokens_and_eos() {
    let long = vec!["walking"; 100].join(" ");
    let t = ClipTokenizer::new().tokenize(&[long]);
    assert!(t.truncated[0]);
    assert_eq!(t.ids[0], BOS_TOKEN);
    assert_eq!(t.ids[CONTEXT_LENGTH - 1], EOS_TOKEN);
    let walking = ClipTokenizer::new().encode("walking");
    assert_eq!(walking.len(), 1);
    assert!(t.ids[1..CONTEXT_LENGTH - 1]
        .iter()
        .all(|&id| id == walking[0]));
    assert!(t.attention_mask.iter().all(|&m| m == 1));
}

#[test]
fn empty_prompt_is_bos_eos_then_padding() {
    let t = ClipTokenizer::new().tokenize(&[""]);
    assert_eq!(&t.ids[..2], &[BOS_TOKEN, EOS_TOKEN]);
    assert_eq!(t.attention_mask.iter().sum::<u32>(), 2);
}

#[test]
fn authors_cleaning_splits_attribute_values() {
    assert_eq!(
        clean_prompt("handheld_speed1 multi-devices/pocket"),
        "handheld speed1 multi devices pocket"
    );
    let tok = ClipTokenizer::new();
    assert_eq!(
        tok.tokenize(&["hand_held"]).ids,
        tok.tokenize(&["hand held"]).ids
    );
}

#[test]
fn tensors_have_batch_by_77_shape() {
    let device = burn::prelude::Device::flex();
    let t = ClipTokenizer::new().tokenize(&["a", "b c"]);
    let ids = t.ids_tensor(&device);
    assert_eq!(ids.dims(), [2, CONTEXT_LENGTH]);
    let mask: Vec<i64> = t
        .mask_tensor(&device)
        .into_data()
        .convert::<i64>()
        .try_to_vec::<i64>()
        .unwrap();
    assert_eq!(mask.iter().sum::<i64>(), 3 + 4);
}
