//! From pdnav's windows to a preset's network input: pdnav cuts every recording at 100 Hz into
//! `(B, 6, n)` row-major windows of specific force then angular rate (and labels of velocity then
//! angular velocity); a preset may want another rate (RoNIN's and TLIO's 200 Hz) and the
//! gyroscope first. [`InputView`] says how many 100 Hz samples cover one network window and
//! resamples (linear interpolation, which is exact for the 100 Hz presets) and reorders them.

use burn::prelude::*;
use burn::tensor::TensorData;

use crate::config::{ChannelOrder, InputSpec};
use crate::{Error, Result, IMU_CHANNELS};

/// Components of one triplet.
const AXES: usize = 3;

/// The resampling from windows at `source_rate_hz` to a preset's [`InputSpec`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputView {
    pub source_rate_hz: f64,
    pub rate_hz: f64,
    /// Samples of a network window.
    pub window: usize,
    pub channels: ChannelOrder,
}

impl InputView {
    /// The view of `spec` from windows sampled at `source_rate_hz`.
    pub fn new(spec: &InputSpec, source_rate_hz: f64) -> Result<InputView> {
        if !(source_rate_hz.is_finite() && source_rate_hz > 0.0) {
            return Err(Error::InvalidInput(format!(
                "the windows' sample rate must be positive, got {source_rate_hz} Hz"
            )));
        }
        Ok(InputView {
            source_rate_hz,
            rate_hz: spec.rate_hz,
            window: spec.window,
            channels: spec.channels,
        })
    }

    /// Source samples that cover `samples` network samples: the last one at
    /// `(samples − 1) / rate_hz` s.
    pub fn source_samples_for(&self, samples: usize) -> usize {
        let span = samples.saturating_sub(1) as f64 * self.source_rate_hz / self.rate_hz;
        // The tolerance keeps an exact ratio (99.0 for 100 at 100 Hz) from rounding up.
        (span - 1e-9).ceil().max(0.0) as usize + 1
    }

    /// Source samples of one network window.
    pub fn source_window(&self) -> usize {
        self.source_samples_for(self.window)
    }

    /// Network samples in `source` samples at the source rate (the dense models' whole-sequence
    /// pass).
    pub fn samples_in(&self, source: usize) -> usize {
        (source.saturating_sub(1) as f64 * self.rate_hz / self.source_rate_hz + 1e-9).floor()
            as usize
            + 1
    }

    /// `(batch, 6, source)` windows of specific force then angular rate at the source rate as the
    /// network's `(batch, 6, samples)` input in its channel order.
    pub fn imu(
        &self,
        data: &[f32],
        batch: usize,
        source: usize,
        samples: usize,
        device: &Device,
    ) -> Result<Tensor<3>> {
        let resampled = self.resample(data, batch, source, samples, "IMU windows")?;
        let (gyro, acc) = self.channels.gyro_acc_offsets();
        let mut ordered = vec![0.0f32; resampled.len()];
        for b in 0..batch {
            let window = &resampled[b * IMU_CHANNELS * samples..(b + 1) * IMU_CHANNELS * samples];
            let out = &mut ordered[b * IMU_CHANNELS * samples..(b + 1) * IMU_CHANNELS * samples];
            // pdnav's windows hold acc at channels 0-2 and gyro at 3-5.
            for (from, to) in [(0, acc), (AXES, gyro)] {
                out[to * samples..(to + AXES) * samples]
                    .copy_from_slice(&window[from * samples..(from + AXES) * samples]);
            }
        }
        Ok(Tensor::from_data(
            TensorData::new(ordered, [batch, IMU_CHANNELS, samples]),
            device,
        ))
    }

    /// `(batch, 6, source)` labels of velocity then angular velocity as `(velocity, angular
    /// velocity)`, each `(batch, 3, samples)` at the network's rate.
    pub fn labels(
        &self,
        data: &[f32],
        batch: usize,
        source: usize,
        samples: usize,
        device: &Device,
    ) -> Result<(Tensor<3>, Tensor<3>)> {
        let resampled = self.resample(data, batch, source, samples, "label windows")?;
        let all = Tensor::<3>::from_data(
            TensorData::new(resampled, [batch, IMU_CHANNELS, samples]),
            device,
        );
        Ok((all.clone().narrow(1, 0, AXES), all.narrow(1, AXES, AXES)))
    }

    /// Linear interpolation of every channel at `k / rate_hz`, k < `samples`.
    fn resample(
        &self,
        data: &[f32],
        batch: usize,
        source: usize,
        samples: usize,
        what: &str,
    ) -> Result<Vec<f32>> {
        if data.len() != batch * IMU_CHANNELS * source {
            return Err(Error::ShapeMismatch {
                tensor: what.into(),
                expected: format!("({batch}, {IMU_CHANNELS}, {source}) values"),
                actual: vec![data.len()],
            });
        }
        if samples == 0 || self.source_samples_for(samples) > source {
            return Err(Error::InvalidInput(format!(
                "{what}: {source} samples at {} Hz do not cover {samples} samples at {} Hz",
                self.source_rate_hz, self.rate_hz
            )));
        }
        let ratio = self.source_rate_hz / self.rate_hz;
        let mut out = Vec::with_capacity(batch * IMU_CHANNELS * samples);
        for channel in data.chunks_exact(source) {
            for k in 0..samples {
                let p = k as f64 * ratio;
                let i = p.floor() as usize;
                let frac = p - i as f64;
                out.push(if frac < 1e-9 || i + 1 >= source {
                    channel[i.min(source - 1)]
                } else {
                    (f64::from(channel[i]) * (1.0 - frac) + f64::from(channel[i + 1]) * frac) as f32
                });
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::InputFrame;

    fn spec(rate_hz: f64, window: usize, channels: ChannelOrder) -> InputSpec {
        InputSpec {
            frame: InputFrame::World,
            rate_hz,
            window,
            train_stride: 10,
            test_stride: Some(10),
            channels,
        }
    }

    #[test]
    fn a_200_hz_second_needs_101_samples_at_100_hz_and_interpolates_between_them() {
        let view = InputView::new(&spec(200.0, 200, ChannelOrder::GyroAcc), 100.0).unwrap();
        assert_eq!(view.source_window(), 101);
        assert_eq!(
            InputView::new(&spec(100.0, 100, ChannelOrder::AccGyro), 100.0)
                .unwrap()
                .source_window(),
            100
        );
        // Channel c holds c·1000 + sample index: a ramp that linear interpolation keeps exactly.
        let n = 101;
        let data: Vec<f32> = (0..6)
            .flat_map(|c| (0..n).map(move |k| (c * 1000 + k) as f32))
            .collect();
        let x = view.imu(&data, 1, n, 200, &Device::flex()).unwrap();
        let x: Vec<f32> = x.into_data().try_to_vec().unwrap();
        // Gyro first: network channel 0 is pdnav's channel 3 (gyro x), sample 7 at 3.5.
        assert_eq!(x[7], 3003.5);
        assert_eq!(x[199], 3099.5);
        // Network channel 3 is acc x: pdnav's channel 0.
        assert_eq!(x[3 * 200 + 10], 5.0);
        assert_eq!(view.samples_in(1001), 2001);
    }

    #[test]
    fn labels_split_into_velocity_and_angular_velocity_at_the_network_rate() {
        let view = InputView::new(&spec(100.0, 4, ChannelOrder::AccGyro), 100.0).unwrap();
        let data: Vec<f32> = (0..24).map(|v| v as f32).collect();
        let (v, w) = view.labels(&data, 1, 4, 4, &Device::flex()).unwrap();
        assert_eq!(
            v.into_data().try_to_vec::<f32>().unwrap(),
            (0..12).map(|v| v as f32).collect::<Vec<_>>()
        );
        assert_eq!(w.into_data().try_to_vec::<f32>().unwrap()[0], 12.0);
    }

    #[test]
    fn too_few_samples_and_wrong_lengths_are_errors() {
        let view = InputView::new(&spec(200.0, 200, ChannelOrder::GyroAcc), 100.0).unwrap();
        let data = vec![0.0; 6 * 100];
        let e = view.imu(&data, 1, 100, 200, &Device::flex()).unwrap_err();
        assert!(e.to_string().contains("do not cover"), "{e}");
        let e = view.imu(&data, 2, 100, 200, &Device::flex()).unwrap_err();
        assert!(e.to_string().contains("IMU windows"), "{e}");
        assert!(InputView::new(&spec(200.0, 200, ChannelOrder::GyroAcc), 0.0).is_err());
    }
}
