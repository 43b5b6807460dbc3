//! [`Batch`]: windows stacked into the flat `(B, 6, length)` arrays the model consumes.

use super::window::{Window, CHANNELS};
use crate::{Error, Result};

/// Stacked windows: `x` and `y` are `(size, CHANNELS, length)` row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    pub size: usize,
    pub length: usize,
    pub x: Vec<f32>,
    /// Labels, present when every window has them.
    pub y: Option<Vec<f32>>,
}

impl Batch {
    /// Stacks windows in the order given. They must share one length and either all carry
    /// labels or none.
    pub fn from_windows<'a>(windows: impl IntoIterator<Item = &'a Window>) -> Result<Batch> {
        let mut windows = windows.into_iter().peekable();
        let first = windows
            .peek()
            .ok_or_else(|| Error::invalid("a batch needs at least one window"))?;
        let (length, labelled) = (first.length, first.y.is_some());
        let mut x = Vec::new();
        let mut y = labelled.then(Vec::new);
        let mut size = 0;
        for window in windows {
            let place = || {
                format!(
                    "window {size} of the batch (sequence {}, start {})",
                    window.sequence, window.start
                )
            };
            if window.length != length {
                return Err(Error::invalid(format!(
                    "{} has {} samples, the first window {length}",
                    place(),
                    window.length
                )));
            }
            window
                .check_shape()
                .map_err(|e| Error::invalid(format!("{}: {e}", place())))?;
            match (&mut y, &window.y) {
                (Some(all), Some(labels)) => all.extend_from_slice(labels),
                (None, None) => {}
                _ => {
                    return Err(Error::invalid(format!(
                        "{} {} labels but the first window {}",
                        place(),
                        if window.y.is_some() { "has" } else { "has no" },
                        if labelled { "has" } else { "has none" }
                    )))
                }
            }
            x.extend_from_slice(&window.x);
            size += 1;
        }
        Ok(Batch { size, length, x, y })
    }

    /// The batch's array shape `[size, CHANNELS, length]`.
    pub fn shape(&self) -> [usize; 3] {
        [self.size, CHANNELS, self.length]
    }
}
