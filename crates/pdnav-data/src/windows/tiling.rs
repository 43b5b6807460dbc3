//! Where the windows of a recording start, and how per-window outputs are stitched back into one
//! series.
//!
//! The authors count `(N − window + 1) // stride` windows starting at `k · stride`. That count
//! can drop whole windows that would still fit (N = 300, window = stride = 100 gives starts 0 and
//! 100 only) and always drops the tail after the last one: fine for training samples, wrong for
//! a test trajectory, which must cover every sample. [`Tiling::Cover`] therefore takes every
//! start that fits and, when the tail is still uncovered, one final window aligned to the end of
//! the recording. Each [`Tile`] records how many of its leading samples the previous tile
//! already covered, so that [`stitch`] keeps only the new ones.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// The paper's window length (1 s at 100 Hz).
pub const WINDOW_LENGTH: usize = pdnav_core::signal::WINDOW_SAMPLES;
/// The authors' training and validation stride (`config.stride`).
pub const TRAIN_STRIDE: usize = 33;
/// The authors' test stride: non-overlapping windows.
pub const TEST_STRIDE: usize = WINDOW_LENGTH;

/// How window starts are laid over a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Tiling {
    /// The authors' `(N − window + 1) // stride` windows at `k · stride`; the tail is dropped.
    Authors,
    /// Every start `k · stride` that fits, plus one window ending at the last sample if the
    /// tail is not covered yet: every sample is in some window (needs `stride <= window`).
    Cover,
}

/// One window's place in its recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Tile {
    /// Index of the window's first sample in the recording.
    pub start: usize,
    /// Leading samples of this window that the previous tile already covered (0 for the first
    /// tile and for non-overlapping ones).
    pub overlap: usize,
}

/// Window length, stride and tiling: `train()` and `test()` are the authors' settings (with
/// the tail covered at test time).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct WindowConfig {
    /// Samples per window.
    pub length: usize,
    /// Samples between consecutive window starts.
    pub stride: usize,
    pub tiling: Tiling,
}

impl WindowConfig {
    /// 100-sample windows every 33 samples, the authors' count.
    pub fn train() -> WindowConfig {
        WindowConfig {
            length: WINDOW_LENGTH,
            stride: TRAIN_STRIDE,
            tiling: Tiling::Authors,
        }
    }

    /// Non-overlapping 100-sample windows covering the whole recording (the last one aligned
    /// to its end).
    pub fn test() -> WindowConfig {
        WindowConfig {
            length: WINDOW_LENGTH,
            stride: TEST_STRIDE,
            tiling: Tiling::Cover,
        }
    }

    /// The tiles of a recording of `samples` samples, in increasing start order.
    ///
    /// `Authors` gives no tile for a recording shorter than a window; `Cover` refuses it, as
    /// it refuses a stride longer than the window (both would leave samples uncovered).
    pub fn tiles(&self, samples: usize) -> Result<Vec<Tile>> {
        self.check()?;
        let (length, stride) = (self.length, self.stride);
        let starts: Vec<usize> = match self.tiling {
            Tiling::Authors => {
                let count = (samples + 1).saturating_sub(length) / stride;
                (0..count).map(|k| k * stride).collect()
            }
            Tiling::Cover => {
                if stride > length {
                    return Err(Error::invalid(format!(
                        "a covering tiling needs stride <= window length, got stride {stride} \
                         and window {length}"
                    )));
                }
                if samples < length {
                    return Err(Error::invalid(format!(
                        "{samples} samples cannot be covered by {length}-sample windows"
                    )));
                }
                let mut starts: Vec<usize> = (0..=(samples - length) / stride)
                    .map(|k| k * stride)
                    .collect();
                if starts.last().is_some_and(|&s| s + length < samples) {
                    starts.push(samples - length);
                }
                starts
            }
        };
        let mut tiles = Vec::with_capacity(starts.len());
        let mut covered_to = 0usize;
        for start in starts {
            tiles.push(Tile {
                start,
                overlap: covered_to.saturating_sub(start).min(length),
            });
            covered_to = start + length;
        }
        Ok(tiles)
    }

    fn check(&self) -> Result<()> {
        if self.length == 0 || self.stride == 0 {
            return Err(Error::invalid(format!(
                "window length and stride must be at least 1, got length {} and stride {}",
                self.length, self.stride
            )));
        }
        Ok(())
    }
}

/// Joins per-window values into one series, keeping only each window's new samples.
///
/// `values` is `(tiles, channels, length)` row-major, the windows in the order of `tiles`; the
/// result is `(channels, covered)` row-major, where `covered` = last start + `length`. Tiles
/// that leave a gap (stride > length) cannot be stitched.
pub fn stitch(tiles: &[Tile], channels: usize, length: usize, values: &[f32]) -> Result<Vec<f32>> {
    let per_window = channels * length;
    if channels == 0 || length == 0 || values.len() != tiles.len() * per_window {
        return Err(Error::invalid(format!(
            "stitching {} windows of {channels} channels x {length} samples needs {} values \
             (channels and length at least 1), got {}",
            tiles.len(),
            tiles.len() * per_window,
            values.len()
        )));
    }
    let mut covered = 0;
    for (i, tile) in tiles.iter().enumerate() {
        if tile.overlap > length || tile.start + tile.overlap != covered {
            return Err(Error::invalid(format!(
                "tile {i} (start {}, overlap {}) does not continue the {covered} samples \
                 covered before it",
                tile.start, tile.overlap
            )));
        }
        covered = tile.start + length;
    }
    let mut out = vec![0.0f32; channels * covered];
    for (tile, window) in tiles.iter().zip(values.chunks_exact(per_window)) {
        for (c, row) in window.chunks_exact(length).enumerate() {
            let from = c * covered + tile.start + tile.overlap;
            out[from..c * covered + tile.start + length].copy_from_slice(&row[tile.overlap..]);
        }
    }
    Ok(out)
}
