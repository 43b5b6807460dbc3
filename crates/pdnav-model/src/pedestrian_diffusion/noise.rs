//! Gaussian noise from a caller's random-number generator, so that training draws and inference
//! seeds are reproducible independently of the device's global RNG.

use std::f64::consts::TAU;

use burn::prelude::*;
use rand::{Rng, RngExt};

/// A tensor of independent N(0, 1) values drawn from `rng` (Box–Muller, f64 then rounded to f32).
pub(crate) fn standard_normal<const D: usize, R: Rng + ?Sized>(
    rng: &mut R,
    shape: [usize; D],
    device: &Device,
) -> Tensor<D> {
    let n: usize = shape.iter().product();
    let mut values = Vec::with_capacity(n + 1);
    while values.len() < n {
        // 1 - U is in (0, 1], so the logarithm is finite.
        let radius = (-2.0 * (1.0 - rng.random::<f64>()).ln()).sqrt();
        let angle = TAU * rng.random::<f64>();
        values.push((radius * angle.cos()) as f32);
        values.push((radius * angle.sin()) as f32);
    }
    values.truncate(n);
    Tensor::from_data(TensorData::new(values, shape), device)
}
