//! The diffusion schedule (squared cosine, zero terminal SNR), forward noising and the DPM-Solver++ sampler.
