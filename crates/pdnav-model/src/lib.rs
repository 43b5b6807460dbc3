//! pdnav-model: the PedestrianDiffusion network in burn: spectra in the graph, the VAE spectral
//! encoder, text conditioning (CLIP), the conditional 3D UNet, the diffusion schedule and solver,
//! and the dual-domain loss.

pub mod diffusion;
mod error;
pub mod loss;
pub mod model_folder;
pub mod pedestrian_diffusion;
mod safetensors_file;
pub mod spectra;
pub mod text;
pub mod unet;
pub mod vae;

pub use error::{Error, Result};
