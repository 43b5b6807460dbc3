//! PedestrianDiffusion configurations: parameter counts per part (independent counts: the UNet's
//! from diffusers in torch, tests/fixtures/unet/reference_counts.json; the VAE encoder's and the
//! text encoders' from their layer shapes), FLOPs, names, serialisation and validation.

use pdnav_model::diffusion::TrainingTimesteps;
use pdnav_model::pedestrian_diffusion::{Objective, ParameterCounts, PdConfig};
use pdnav_model::vae::LatentMode;

/// A CLIP-layout text transformer: token table, positions, `layers` pre-norm blocks (4 biased
/// d×d projections, 2 layer norms, a d → 4d → d MLP), a final layer norm, then a projection to
/// `context` (0 = none).
fn clip_layout(vocab: usize, d: usize, mlp: usize, layers: usize, context: usize) -> usize {
    let block = 4 * (d * d + d) + 2 * 2 * d + (d * mlp + mlp) + (mlp * d + d);
    let projection = if context == 0 {
        0
    } else {
        d * context + context
    };
    vocab * d + 77 * d + layers * block + 2 * d + projection
}

/// Conv3d(6 → hidden, kernel 16×8×2) + GroupNorm(hidden) + two Linear(hidden → latent).
fn vae_encoder(hidden: usize, latent: usize) -> usize {
    (6 * 16 * 8 * 2 * hidden + hidden) + 2 * hidden + 2 * (hidden * latent + latent)
}

fn counts(unet: usize, vae: usize, text: usize) -> ParameterCounts {
    ParameterCounts {
        unet,
        vae_encoder: vae,
        text_encoder: text,
        loss_weights: 10,
        total: unet + vae + text + 10,
    }
}

#[test]
fn paper_counts_match_the_paper_and_the_authors_code() {
    let paper = PdConfig::paper().parameter_counts().unwrap();
    // docs/MODEL.md, authors' code §6, §8: 34,634,252 and 2,625,536, verified on the authors' model.
    assert_eq!(vae_encoder(1024, 512), 2_625_536);
    assert_eq!(clip_layout(49408, 64, 256, 2, 512), 3_300_416);
    assert_eq!(paper, counts(34_634_252, 2_625_536, 3_300_416));
    // CLIP ViT-B/32's text tower has no output projection here (last_hidden_state is used).
    assert_eq!(clip_layout(49408, 512, 2048, 12, 0), 63_165_952);
    let clip = PdConfig::paper().with_clip("/nonexistent/clip.safetensors");
    assert_eq!(
        clip.parameter_counts().unwrap(),
        counts(34_634_252, 2_625_536, 63_165_952)
    );
}

#[test]
fn small_fits_twenty_megabytes_and_tiny_is_a_test_model() {
    let small = PdConfig::small().parameter_counts().unwrap();
    assert_eq!(
        small,
        counts(
            3_275_660,
            vae_encoder(256, 256),
            clip_layout(49408, 16, 64, 1, 256)
        )
    );
    assert!(4 * small.total <= 20_000_000, "{}", small.total);
    let tiny = PdConfig::tiny().parameter_counts().unwrap();
    assert_eq!(
        tiny,
        counts(
            545_868,
            vae_encoder(32, 32),
            clip_layout(49408, 4, 16, 1, 32)
        )
    );
    assert!(tiny.total < 1_000_000);
}

#[test]
fn window_flops_are_the_unet_and_vae_encoder_passes() {
    let flops = PdConfig::paper().window_flops();
    // The torch FlopCounter count of the authors' UNet (reference_counts.json) and the VAE
    // encoder's Conv3d and two linear heads: 5.83 GFLOPs per window (docs/MODEL.md, authors' code §8).
    assert_eq!(flops.unet, 5_827_592_192);
    assert_eq!(flops.vae_encoder, 2 * 1536 * 1024 + 2 * 2 * 1024 * 512);
    assert_eq!(flops.total, flops.unet + flops.vae_encoder);
    assert_eq!(PdConfig::small().window_flops().unet, 740_728_832);
}

#[test]
fn presets_are_found_by_name_with_their_regression_ablation() {
    for name in ["paper", "small", "tiny"] {
        let config = PdConfig::by_name(name).unwrap();
        assert_eq!(config.name, name);
        assert_eq!(
            config.objective,
            Objective::Diffusion {
                training_timesteps: TrainingTimesteps::Uniform
            }
        );
        assert_eq!(config.latent_mode, LatentMode::Mean);
        assert_eq!(config.default_steps, 1);
        let regression = PdConfig::by_name(&format!("{name}-regression")).unwrap();
        assert_eq!(regression.objective, Objective::Regression);
        assert_eq!(regression.name, format!("{name}-regression"));
        // Same network: only the objective differs.
        assert_eq!(
            regression.parameter_counts().unwrap(),
            config.parameter_counts().unwrap()
        );
    }
    let err = PdConfig::by_name("huge").unwrap_err().to_string();
    assert!(
        err.contains("huge") && err.contains("paper, small or tiny"),
        "{err}"
    );
}

#[test]
fn config_json_round_trips_and_names_bad_fields() {
    let mut config = PdConfig::small().regression();
    config.latent_mode = LatentMode::Sample;
    let json = serde_json::to_string_pretty(&config).unwrap();
    assert!(json.contains("\"latent_mode\": \"sample\""), "{json}");
    assert!(json.contains("\"kind\": \"regression\""), "{json}");
    let back: PdConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(serde_json::to_string_pretty(&back).unwrap(), json);

    let typo = json.replace("\"default_steps\"", "\"default_stpes\"");
    let err = serde_json::from_str::<PdConfig>(&typo)
        .unwrap_err()
        .to_string();
    assert!(err.contains("default_stpes"), "{err}");
    // The terminal mix is stored as a tagged table with its share.
    let mut mix = PdConfig::tiny();
    mix.objective = Objective::Diffusion {
        training_timesteps: TrainingTimesteps::TerminalMix {
            terminal_share: 0.5,
        },
    };
    let mix_json = serde_json::to_string(&mix).unwrap();
    assert!(
        mix_json.contains(r#""training_timesteps":{"terminal-mix":{"terminal_share":0.5}}"#),
        "{mix_json}"
    );
    let back: PdConfig = serde_json::from_str(&mix_json).unwrap();
    assert_eq!(back.objective, mix.objective);

    let bad_mode = json.replace("\"sample\"", "\"median\"");
    let err = serde_json::from_str::<PdConfig>(&bad_mode)
        .unwrap_err()
        .to_string();
    assert!(err.contains("median") && err.contains("line"), "{err}");
}

#[test]
fn inconsistent_configs_are_rejected_with_the_field() {
    let mut wrong_width = PdConfig::small();
    wrong_width.vae.latent = 128;
    let err = wrong_width.validate().unwrap_err().to_string();
    assert!(
        err.contains("vae.latent 128") && err.contains("cross_attention_dim 256"),
        "{err}"
    );

    // CLIP's 512-wide context does not fit the small model's 256.
    let err = PdConfig::small()
        .with_clip("clip.safetensors")
        .validate()
        .unwrap_err()
        .to_string();
    assert!(err.contains("text context 512"), "{err}");

    let mut share = PdConfig::tiny();
    share.objective = Objective::Diffusion {
        training_timesteps: TrainingTimesteps::TerminalMix {
            terminal_share: -0.1,
        },
    };
    let err = share.validate().unwrap_err().to_string();
    assert!(
        err.contains("terminal_share") && err.contains("-0.1"),
        "{err}"
    );

    let mut steps = PdConfig::tiny();
    steps.default_steps = 0;
    assert!(steps
        .validate()
        .unwrap_err()
        .to_string()
        .contains("default_steps"));

    let mut scale = PdConfig::tiny();
    scale.standardization.vel = 0.0;
    assert!(scale
        .validate()
        .unwrap_err()
        .to_string()
        .contains("standardization.vel"));
}
