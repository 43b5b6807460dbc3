//! The paper's signal settings (the authors' `utils/transform.py` and data modules), in one place.

/// IMU and label rate after resampling; every window is sampled at this rate.
pub const SAMPLE_RATE_HZ: f64 = 100.0;
/// Samples per network window (1 s at [`SAMPLE_RATE_HZ`]).
pub const WINDOW_SAMPLES: usize = 100;
/// FFT length of the STFT.
pub const N_FFT: usize = 30;
/// Length of the periodic Hann window (equal to [`N_FFT`], as in the authors' call).
pub const WIN_LENGTH: usize = 30;
/// Hop between STFT frames, hard-coded by the authors.
pub const HOP_LENGTH: usize = 14;
/// Zeros added on each side by `center=True, pad_mode="constant"` (`N_FFT / 2`).
pub const STFT_PAD: usize = N_FFT / 2;
/// One-sided frequency bins (`N_FFT / 2 + 1`).
pub const N_BINS: usize = N_FFT / 2 + 1;
/// STFT frames of one [`WINDOW_SAMPLES`] window.
pub const N_FRAMES: usize = 1 + (WINDOW_SAMPLES + 2 * STFT_PAD - N_FFT) / HOP_LENGTH;

/// Anti-alias FIR length per decimation factor: `taps = DECIMATION_TAPS_PER_FACTOR * factor + 1`
/// (the length scipy's `decimate` uses), so the transition band scales with the new rate.
pub const DECIMATION_TAPS_PER_FACTOR: usize = 20;
/// Anti-alias cut-off as a fraction of the new Nyquist frequency: below 1 so the transition band
/// ends before the new Nyquist and nothing folds back.
pub const DECIMATION_CUTOFF_FRACTION: f64 = 0.8;
/// Kaiser window shape of the anti-alias FIR; 6 keeps the forward-backward pass-band error
/// below 0.12 % up to half the new Nyquist and the stop band (from the new Nyquist up) below -120 dB.
pub const DECIMATION_KAISER_BETA: f64 = 6.0;
