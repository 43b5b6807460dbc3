//! Spectra in the graph: differentiable STFT/iSTFT and the UNet input/target layout.
