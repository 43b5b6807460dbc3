//! Spectra in the graph: differentiable STFT/iSTFT and the UNet input/target layout.
//!
//! The network works on normalised complex STFT spectra in the authors' `(B, 6, 16 bins, 8 frames, 2 =
//! [re, im])` layout. [`Stft`] moves a batch of 100-sample windows into that layout and back inside the
//! autodiff graph, [`Standardization`] scales it by the paper's constants, [`SpectralCodec`] chains the two,
//! and [`layout`] folds spectra into the 3D UNet's `(B, 2C, 8 frames, 4, 4)` volumes.

mod codec;
pub mod layout;
pub(crate) mod shape;
mod standardization;
mod stft;

pub use codec::SpectralCodec;
pub use layout::{
    fold_spectrum, from_unet_output, split_unet_input, to_unet_input, to_unet_output,
    unfold_spectrum, FREQ_GRID, SPECTRUM_CHANNELS, UNET_INPUT_CHANNELS, UNET_OUTPUT_CHANNELS,
};
pub use standardization::Standardization;
pub use stft::{Stft, StftConfig, COMPLEX_PARTS};
