//! The two layouts the UNet switches between: frames stacked on the batch axis
//! `(B·F, C, H, W)` for the per-frame 2D layers, and video volumes `(B, C, F, H, W)` for the
//! temporal layers. Batch index `b·F + f` holds frame `f` of sample `b`, as diffusers orders it.

use burn::prelude::*;

/// `(B, C, F, H, W)` → `(B·F, C, H, W)`.
pub(crate) fn volume_to_frames(x: Tensor<5>) -> Tensor<4> {
    let [b, c, f, h, w] = x.dims();
    x.permute([0, 2, 1, 3, 4]).reshape([b * f, c, h, w])
}

/// `(B·F, C, H, W)` → `(B, C, F, H, W)`.
pub(crate) fn frames_to_volume(x: Tensor<4>, frames: usize) -> Tensor<5> {
    let [bf, c, h, w] = x.dims();
    x.reshape([bf / frames, frames, c, h, w])
        .permute([0, 2, 1, 3, 4])
}

/// Repeats each batch row once per frame: `(B, …)` → `(B·F, …)` (torch `repeat_interleave`);
/// `D1` is `D + 1`, which stable Rust cannot compute.
pub(crate) fn repeat_per_frame<const D: usize, const D1: usize>(
    x: Tensor<D>,
    frames: usize,
) -> Tensor<D> {
    let mut dims = x.dims();
    dims[0] *= frames;
    x.unsqueeze_dim::<D1>(1).repeat_dim(1, frames).reshape(dims)
}
