//! The integration tests of pdnav-model, one module per part, in one test binary so that burn is
//! linked once. Fixtures are in tests/fixtures (a README next to each); tests that seed burn's
//! process-global RNG and compare runs are in the `global_rng` binary instead.

mod clip_parity;
mod diffusion_golden;
mod golden_support;
mod loss_dual_domain;
mod pd_checkpoint;
mod pd_config;
mod pd_model;
mod pd_support;
mod spectra_transform;
mod text_encoder;
mod text_tokenizer;
mod unet_flops;
mod unet_forward;
mod unet_params;
mod unet_parity;
mod unet_support;
mod vae_model;
mod weights_digest;
