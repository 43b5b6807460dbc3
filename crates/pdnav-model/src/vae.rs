//! The VAE spectral encoder, its decoder and its pre-training objective.
