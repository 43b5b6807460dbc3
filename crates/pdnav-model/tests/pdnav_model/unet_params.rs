//! Parameter counts of the conditional 3D UNet against the authors' model and against
//! diffusers' `UNet3DConditionModel` built in torch (tests/fixtures/unet/reference_counts.json).

use burn::prelude::*;
use pdnav_model::unet::{Unet3d, Unet3dConfig};

use crate::unet_support::{config_from_reference, reference};

fn build(config: &Unet3dConfig) -> Unet3d {
    config.init(&Device::flex()).expect("valid config")
}

#[test]
fn paper_config_has_the_authors_parameter_count_per_block() {
    let model = build(&Unet3dConfig::paper());
    assert_eq!(model.num_params(), 34_634_252);
    // docs/MODEL.md, authors' code §8 (verified against the authors' code).
    let expected = [
        ("time_embedding", 328_704),
        ("conv_in", 27_776),
        ("transformer_in", 5_383_552),
        ("down_blocks.0", 1_531_648),
        ("down_blocks.1", 4_865_280),
        ("mid_block", 7_229_440),
        ("up_blocks.0", 11_960_320),
        ("up_blocks.1", 3_293_440),
        // GroupNorm(32, 128) and Conv2d(128 → 12, 3×3).
        ("conv_norm_out", 2 * 128),
        ("conv_out", 128 * 12 * 9 + 12),
    ];
    let breakdown = model.parameter_breakdown();
    let got: Vec<(&str, usize)> = breakdown.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    assert_eq!(got, expected);
    assert_eq!(got.iter().map(|(_, n)| n).sum::<usize>(), 34_634_252);
}

#[test]
fn every_reference_config_matches_diffusers_block_by_block() {
    let reference = reference();
    for (name, entry) in reference["configs"].as_object().expect("configs") {
        let model = build(&config_from_reference(entry));
        assert_eq!(
            model.num_params() as u64,
            entry["num_params"].as_u64().unwrap(),
            "{name}"
        );
        for (block, n) in model.parameter_breakdown() {
            assert_eq!(
                n as u64,
                entry["block_params"][&block].as_u64().unwrap(),
                "{name} {block}"
            );
        }
    }
}

#[test]
fn named_configs_are_the_documented_ones() {
    let reference = reference();
    for (name, config) in [
        ("paper", Unet3dConfig::paper()),
        ("small", Unet3dConfig::small()),
        ("tiny", Unet3dConfig::tiny()),
    ] {
        let entry = &reference["configs"][name];
        let expected = config_from_reference(entry);
        assert_eq!(
            config.block_out_channels, expected.block_out_channels,
            "{name}"
        );
        assert_eq!(config.norm_num_groups, expected.norm_num_groups, "{name}");
        assert_eq!(
            config.attention_head_dim, expected.attention_head_dim,
            "{name}"
        );
        assert_eq!(
            config.cross_attention_dim, expected.cross_attention_dim,
            "{name}"
        );
        assert_eq!(
            build(&config).num_params() as u64,
            entry["num_params"].as_u64().unwrap(),
            "{name}"
        );
    }
}

#[test]
fn invalid_configs_are_rejected_with_the_reason() {
    let cases = [
        (
            Unet3dConfig::tiny().with_block_out_channels(vec![]),
            "empty",
        ),
        (
            Unet3dConfig::tiny().with_block_out_channels(vec![36, 64]),
            "norm_num_groups",
        ),
        (
            Unet3dConfig::tiny().with_attention_head_dim(12),
            "attention_head_dim",
        ),
        (
            Unet3dConfig::tiny().with_layers_per_block(0),
            "layers_per_block",
        ),
        (Unet3dConfig::tiny().with_norm_eps(0.0), "norm_eps"),
    ];
    for (config, reason) in cases {
        let err = config.init(&Device::flex()).expect_err(reason).to_string();
        assert!(err.contains(reason), "{err}");
    }
}
