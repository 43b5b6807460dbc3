//! Seeds derived from the run's seed: one independent stream per use (window order, yaw,
//! prompts, diffusion noise, ...) and per index (epoch or step), so that any step's randomness can
//! be recreated on its own, which is what makes a resumed run identical to an uninterrupted one.

use pdnav_core::random::SplitMix64;

/// What a derived seed is used for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    WindowOrder = 1,
    Yaw = 2,
    Prompt = 3,
    /// Randomness inside the model's training loss (timesteps, noise, latent draws).
    Model = 4,
    /// The initial weights.
    Init = 5,
    /// Sampling noise of validation and inference predictions.
    Sampling = 6,
    /// Sensor-error augmentation of the training windows.
    Sensor = 7,
    /// Random window offsets and time stretch of the training windows.
    Excerpt = 8,
}

/// A seed for (`seed`, `stream`, `index`), mixed with SplitMix64 so that neighbouring indices
/// give unrelated streams.
pub fn derive_seed(seed: u64, stream: Stream, index: u64) -> u64 {
    let mix = SplitMix64::mix;
    mix(mix(seed ^ mix(stream as u64)) ^ index)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_and_indices_give_distinct_reproducible_seeds() {
        let a = derive_seed(42, Stream::Yaw, 0);
        assert_eq!(a, derive_seed(42, Stream::Yaw, 0));
        let all = [
            a,
            derive_seed(42, Stream::Yaw, 1),
            derive_seed(42, Stream::Prompt, 0),
            derive_seed(43, Stream::Yaw, 0),
        ];
        for i in 0..all.len() {
            for j in i + 1..all.len() {
                assert_ne!(all[i], all[j]);
            }
        }
    }
}
