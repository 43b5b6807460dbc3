//! The harness's windows for windowed networks: a recording cut into non-overlapping test
//! windows in the network's frame, passed in batches, each output turned back to the world frame
//! and stitched in order. The tail is covered by one window aligned to the end, of which only
//! the new samples are kept (`pdnav_data::windows::stitch`).

use nalgebra::Vector3;
use pdnav_data::windows::{
    rotate_triplets, stitch, Tile, Window, WindowConfig, WindowFrame, CHANNELS,
};
use pdnav_data::Recording;

use crate::estimator::DenseMotion;
use crate::{Error, Result};

/// A windowed network: a batch of windows (in its frame) and the batch's index to
/// `CHANNELS × length` outputs per window (velocity xyz, angular velocity xyz).
pub type WindowNetwork<'a> = dyn FnMut(&[Window], usize) -> Result<Vec<f32>> + 'a;

/// Dense world-frame motion from `network` run on the windows in `frame`, with the number of
/// windows.
pub fn dense_from_windows(
    recording: &Recording,
    frame: WindowFrame,
    batch: usize,
    network: &mut WindowNetwork,
) -> Result<(DenseMotion, usize)> {
    let config = WindowConfig::test();
    let length = config.length;
    let mut windows = Window::from_recording(recording, 0, &config)?;
    frame.apply(&mut windows, recording);
    let tiles: Vec<Tile> = windows.iter().map(Window::tile).collect();
    let mut values = Vec::with_capacity(windows.len() * CHANNELS * length);
    for (k, chunk) in windows.chunks(batch.max(1)).enumerate() {
        let mut out = network(chunk, k)?;
        if out.len() != chunk.len() * CHANNELS * length {
            return Err(Error::invalid(format!(
                "the network gave {} values for {} windows of {CHANNELS} × {length}",
                out.len(),
                chunk.len()
            )));
        }
        for (w, o) in chunk.iter().zip(out.chunks_exact_mut(CHANNELS * length)) {
            rotate_triplets(o, length, -frame.yaw(recording, w.start, length));
        }
        values.extend(out);
    }
    let dense = stitch(&tiles, CHANNELS, length, &values)?;
    let n = recording.len();
    let covered = dense.len() / CHANNELS;
    if covered != n {
        return Err(Error::invalid(format!(
            "stitched {covered} samples for a recording of {n}"
        )));
    }
    let vector = |first: usize, i: usize| {
        Vector3::new(
            f64::from(dense[first * n + i]),
            f64::from(dense[(first + 1) * n + i]),
            f64::from(dense[(first + 2) * n + i]),
        )
    };
    Ok((
        DenseMotion {
            t: recording.t.clone(),
            velocity: (0..n).map(|i| vector(0, i)).collect(),
            angular_velocity: Some((0..n).map(|i| vector(3, i)).collect()),
        },
        windows.len(),
    ))
}
