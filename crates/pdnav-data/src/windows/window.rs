//! [`Window`]: one network sample cut from a recording, in the authors' channel layout.

use std::sync::Arc;

use nalgebra::Vector3;

use super::tiling::{Tile, WindowConfig};
use crate::{Metadata, Recording, Result};

/// Channels of a window: two xyz triplets.
pub const CHANNELS: usize = 6;
/// Components of one triplet (x, y, z).
pub const AXES: usize = 3;
/// Mean label speed below which a window counts as at rest (m/s): a pedestrian's slowest
/// shuffle is several times faster, the labels' noise at rest several times slower.
pub const REST_SPEED_M_S: f64 = 0.1;

/// A window of a recording: `x` is the network's input, `y` its target.
///
/// Both are `(CHANNELS, length)` row-major f32 in the world frame of the input (see
/// [`Recording::labels_in_input_frame`]): `x` holds specific force xyz (m/s², gravity kept) then
/// angular rate xyz (rad/s); `y` holds velocity xyz (m/s) then angular velocity xyz (rad/s). Channel `c` occupies `c * length .. (c + 1) * length`.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    /// The caller's index of the recording the window comes from (groups windows for stitching).
    pub sequence: usize,
    /// Index of the first sample in the recording.
    pub start: usize,
    /// Leading samples already covered by the previous window of the tiling.
    pub overlap: usize,
    /// Samples per channel.
    pub length: usize,
    pub x: Vec<f32>,
    /// Labels, when the recording has ground truth.
    pub y: Option<Vec<f32>>,
    /// What the prompt is built from; shared by every window of a recording.
    pub metadata: Arc<Metadata>,
}

impl Window {
    /// The windows of `recording` laid out by `config` (index `sequence` is recorded in each).
    pub fn from_recording(
        recording: &Recording,
        sequence: usize,
        config: &WindowConfig,
    ) -> Result<Vec<Window>> {
        recording.validate()?;
        let metadata = Arc::new(recording.metadata.clone());
        let labels = recording.labels_in_input_frame();
        let tiles = config.tiles(recording.len()).map_err(|e| {
            crate::Error::invalid(format!("recording {}: {e}", recording.metadata.sequence))
        })?;
        Ok(tiles
            .into_iter()
            .map(|tile| {
                let range = tile.start..tile.start + config.length;
                Window {
                    sequence,
                    start: tile.start,
                    overlap: tile.overlap,
                    length: config.length,
                    x: channels(
                        &recording.specific_force_world[range.clone()],
                        &recording.angular_rate_world[range.clone()],
                    ),
                    y: labels.as_ref().map(|l| {
                        channels(
                            &l.velocity[range.clone()],
                            &l.angular_velocity[range.clone()],
                        )
                    }),
                    metadata: Arc::clone(&metadata),
                }
            })
            .collect())
    }

    /// The window's place in its tiling (what [`super::stitch`] needs).
    pub fn tile(&self) -> Tile {
        Tile {
            start: self.start,
            overlap: self.overlap,
        }
    }

    /// `x` (and `y`, if any) must hold `CHANNELS * length` values.
    pub fn check_shape(&self) -> Result<()> {
        let expected = CHANNELS * self.length;
        for (name, len) in
            std::iter::once(("x", self.x.len())).chain(self.y.as_ref().map(|y| ("y", y.len())))
        {
            if len != expected {
                return Err(crate::Error::invalid(format!(
                    "window {name} holds {len} values, {CHANNELS} channels x {} samples need \
                     {expected}",
                    self.length
                )));
            }
        }
        Ok(())
    }

    /// Whether the labels say the device is at rest: mean speed below [`REST_SPEED_M_S`]
    /// (false without labels).
    pub fn is_at_rest(&self) -> bool {
        let Some(y) = &self.y else {
            return false;
        };
        let n = self.length;
        let speed: f64 = (0..n)
            .map(|k| {
                (0..AXES)
                    .map(|a| f64::from(y[a * n + k]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .sum::<f64>()
            / n.max(1) as f64;
        speed < REST_SPEED_M_S
    }

    /// Input channel `c < CHANNELS` (0-2 specific force xyz, 3-5 angular rate xyz).
    pub fn x_channel(&self, c: usize) -> &[f32] {
        &self.x[c * self.length..(c + 1) * self.length]
    }

    /// Label channel `c < CHANNELS` (0-2 velocity xyz, 3-5 angular velocity xyz), if there are labels.
    pub fn y_channel(&self, c: usize) -> Option<&[f32]> {
        self.y
            .as_ref()
            .map(|y| &y[c * self.length..(c + 1) * self.length])
    }
}

/// Two vector series as `(6, n)` row-major f32: first's xyz, then second's xyz.
pub(super) fn channels(first: &[Vector3<f64>], second: &[Vector3<f64>]) -> Vec<f32> {
    [first, second]
        .into_iter()
        .flat_map(|series| (0..AXES).flat_map(move |a| series.iter().map(move |v| v[a] as f32)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2-sample window whose velocity labels are `v` at both samples.
    fn window(v: Option<[f32; 3]>) -> Window {
        Window {
            sequence: 0,
            start: 0,
            overlap: 0,
            length: 2,
            x: vec![0.0; CHANNELS * 2],
            y: v.map(|v| {
                let mut y = vec![0.0; CHANNELS * 2];
                for (a, value) in v.iter().enumerate() {
                    y[a * 2] = *value;
                    y[a * 2 + 1] = *value;
                }
                y
            }),
            metadata: Arc::new(Metadata::default()),
        }
    }

    #[test]
    fn rest_is_a_mean_speed_below_the_threshold() {
        // |(0.03, 0.04, 0)| = 0.05 m/s and |(0.09, 0.12, 0)| = 0.15 m/s about the 0.1 m/s threshold.
        assert!(window(Some([0.03, 0.04, 0.0])).is_at_rest());
        assert!(!window(Some([0.09, 0.12, 0.0])).is_at_rest());
        assert!(!window(Some([0.0, 0.0, -0.5])).is_at_rest());
        assert!(!window(None).is_at_rest());
    }
}
