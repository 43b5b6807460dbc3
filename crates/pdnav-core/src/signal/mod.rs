//! Signal processing: the paper's STFT front end, resampling and decimation.
//!
//! Recordings arrive at irregular times or at 200 Hz; [`resample_linear`] / [`resample_slerp`] on a
//! [`uniform_grid`] and [`decimate`] bring them to [`SAMPLE_RATE_HZ`], and [`Stft`] turns each
//! [`WINDOW_SAMPLES`] window into the 16 x 8 complex [`Spectrum`] the network sees (and back).

mod config;
mod decimate;
mod resample;
mod spectrum;
mod stft;

pub use config::{
    DECIMATION_CUTOFF_FRACTION, DECIMATION_KAISER_BETA, DECIMATION_TAPS_PER_FACTOR, HOP_LENGTH,
    N_BINS, N_FFT, N_FRAMES, SAMPLE_RATE_HZ, STFT_PAD, WINDOW_SAMPLES, WIN_LENGTH,
};
pub use decimate::{anti_alias_taps, decimate, decimate_vec3};
pub use realfft::num_complex::Complex;
pub use resample::{resample_linear, resample_slerp, uniform_grid};
pub use spectrum::Spectrum;
pub use stft::Stft;
