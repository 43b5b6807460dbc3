//! Wall-clock timing of one forward pass of a baseline, for `pdnav bench`: windows of the
//! preset's length and channels (random normal, so no data loading or resampling is timed),
//! burn's Flex CPU backend without autodiff, the output read back to host memory (which ends
//! the timed section). The dense presets (RoNIN LSTM and TCN) are timed on their training
//! window.

use std::time::{Duration, Instant};

use burn::prelude::*;
use burn::tensor::Distribution;
use pdnav_model::pedestrian_diffusion::PassTimings;

use crate::config::BaselineConfig;
use crate::model::Baseline;
use crate::output::BaselineOutput;
use crate::{invalid, Result, IMU_CHANNELS};

/// Times `iterations` forward passes of `cfg`'s network at `batch` windows after `warmup`
/// untimed ones (the first also draws the lazily created weights, so use ≥ 1).
pub fn time_forward_pass(
    name: &str,
    cfg: &BaselineConfig,
    batch: usize,
    warmup: usize,
    iterations: usize,
) -> Result<PassTimings> {
    if batch == 0 || iterations == 0 {
        return Err(invalid(format!(
            "bench: batch and iterations must be positive, got {batch} and {iterations}"
        )));
    }
    cfg.validate()?;
    let device = Device::flex();
    let model = Baseline::new(cfg, &device)?;
    let x = Tensor::<3>::random(
        [batch, IMU_CHANNELS, cfg.input.window],
        Distribution::Normal(0.0, 1.0),
        &device,
    );
    let pass = || -> Result<Duration> {
        let start = Instant::now();
        read_back(model.forward(x.clone())?);
        Ok(start.elapsed())
    };
    PassTimings::measure(name, batch, warmup, iterations, pass)
}

/// Forces every tensor of `output` to be computed and copied to the host.
fn read_back(output: BaselineOutput) {
    match output {
        BaselineOutput::Window { value, log_std } => {
            value.into_data();
            if let Some(s) = log_std {
                s.into_data();
            }
        }
        BaselineOutput::Pose {
            displacement,
            rotation,
        } => {
            displacement.into_data();
            rotation.into_data();
        }
        BaselineOutput::Dense(y) => {
            y.into_data();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::BaselinePreset;

    #[test]
    fn times_every_timed_iteration_per_window() {
        let t = time_forward_pass(
            "ronin-tcn-pd",
            &BaselinePreset::RoninTcnPd.config(),
            2,
            1,
            3,
        )
        .unwrap();
        assert_eq!(t.per_window_ms.len(), 3);
        assert!(t.per_window_ms.iter().all(|ms| ms.is_finite() && *ms > 0.0));
        assert_eq!((t.batch, t.warmup), (2, 1));
    }

    #[test]
    fn a_zero_batch_is_refused() {
        let err = time_forward_pass("tlio", &BaselinePreset::Tlio.config(), 0, 1, 1).unwrap_err();
        assert!(err.to_string().contains("batch"), "{err}");
    }
}
