//! Decimation by an integer factor behind a zero-phase anti-alias low-pass (e.g. 200 -> 100 Hz).
//!
//! The low-pass is a Kaiser-windowed sinc FIR run forward and backward (scipy's
//! `filtfilt(b, [1], x, padtype="odd", padlen=len(b) - 1)`), so it adds no delay. Edges: the
//! signal is extended by point reflection about each end sample (`2 x[0] - x[k]`), which keeps
//! constants and straight lines exact up to the ends; other signals see some edge distortion within
//! about `taps / 2` input samples of each end.

use nalgebra::Vector3;

use super::config::{
    DECIMATION_CUTOFF_FRACTION, DECIMATION_KAISER_BETA, DECIMATION_TAPS_PER_FACTOR,
};
use crate::{Error, Result};

/// Zeroth-order modified Bessel function of the first kind (power series; converges quickly for
/// the small arguments of a Kaiser window).
fn bessel_i0(x: f64) -> f64 {
    let quarter_x2 = 0.25 * x * x;
    let mut term = 1.0;
    let mut sum = 1.0;
    let mut k = 1.0;
    while term > 1e-17 * sum {
        term *= quarter_x2 / (k * k);
        sum += term;
        k += 1.0;
    }
    sum
}

/// Symmetric Kaiser window of `n` points (scipy `kaiser(n, beta, sym=True)`).
fn kaiser(n: usize, beta: f64) -> Vec<f64> {
    if n == 1 {
        return vec![1.0];
    }
    let denom = bessel_i0(beta);
    (0..n)
        .map(|k| {
            let r = 2.0 * k as f64 / (n - 1) as f64 - 1.0;
            bessel_i0(beta * (1.0 - r * r).max(0.0).sqrt()) / denom
        })
        .collect()
}

/// Anti-alias low-pass taps for decimation by `factor`: `20 factor + 1` taps, cut-off at
/// 0.8 x the new Nyquist, Kaiser window (beta 6), unit DC gain; equal to scipy
/// `firwin(20 q + 1, 0.8 / q, window=("kaiser", 6.0))`.
pub fn anti_alias_taps(factor: usize) -> Result<Vec<f64>> {
    if factor == 0 {
        return Err(Error::invalid(
            "decimation factor must be at least 1, got 0",
        ));
    }
    let n = DECIMATION_TAPS_PER_FACTOR * factor + 1;
    let centre = (n - 1) as f64 / 2.0;
    // Cut-off as a fraction of the input Nyquist frequency.
    let cutoff = DECIMATION_CUTOFF_FRACTION / factor as f64;
    let window = kaiser(n, DECIMATION_KAISER_BETA);
    let mut taps: Vec<f64> = window
        .iter()
        .enumerate()
        .map(|(k, w)| {
            let arg = std::f64::consts::PI * cutoff * (k as f64 - centre);
            let sinc = if arg == 0.0 { 1.0 } else { arg.sin() / arg };
            cutoff * sinc * w
        })
        .collect();
    let dc_gain: f64 = taps.iter().sum();
    taps.iter_mut().for_each(|t| *t /= dc_gain);
    Ok(taps)
}

/// Low-passes `x` (zero phase, see the module docs) and keeps every `factor`-th sample starting at
/// sample 0, giving `ceil(len / factor)` samples. `factor == 1` returns `x` unchanged. Needs at
/// least `20 factor + 1` samples (one filter length) for the edge extension.
pub fn decimate(x: &[f64], factor: usize) -> Result<Vec<f64>> {
    let taps = anti_alias_taps(factor)?;
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::invalid(format!(
            "decimate: sample {i} is not finite: {}",
            x[i]
        )));
    }
    if factor == 1 {
        return Ok(x.to_vec());
    }
    let n = x.len();
    if n < taps.len() {
        return Err(Error::invalid(format!(
            "decimate by {factor} needs at least {} samples (one anti-alias filter length), got {n}",
            taps.len()
        )));
    }
    // Forward then backward filtering equals one centred pass with the taps' autocorrelation.
    let kernel = autocorrelation(&taps);
    let pad = taps.len() - 1;
    let extended = odd_extension(x, pad);
    Ok((0..n)
        .step_by(factor)
        .map(|k| {
            kernel
                .iter()
                .zip(&extended[k..k + kernel.len()])
                .map(|(c, v)| c * v)
                .sum()
        })
        .collect())
}

/// [`decimate`] applied to each component.
pub fn decimate_vec3(x: &[Vector3<f64>], factor: usize) -> Result<Vec<Vector3<f64>>> {
    let component = |c: usize| -> Result<Vec<f64>> {
        let series: Vec<f64> = x.iter().map(|v| v[c]).collect();
        decimate(&series, factor).map_err(|e| Error::invalid(format!("component {c}: {e}")))
    };
    let (xs, ys, zs) = (component(0)?, component(1)?, component(2)?);
    Ok(xs
        .into_iter()
        .zip(ys)
        .zip(zs)
        .map(|((a, b), c)| Vector3::new(a, b, c))
        .collect())
}

/// `r[m] = sum_j b[j] b[j + m]` for `m = -(len-1) ..= len-1`.
fn autocorrelation(b: &[f64]) -> Vec<f64> {
    let len = b.len();
    (0..2 * len - 1)
        .map(|p| {
            let lag = p.abs_diff(len - 1);
            b.iter().zip(&b[lag..]).map(|(u, v)| u * v).sum()
        })
        .collect()
}

/// `x` with `pad` samples on each side, reflected through the end points (scipy `odd_ext`);
/// needs `x.len() > pad`.
fn odd_extension(x: &[f64], pad: usize) -> Vec<f64> {
    let n = x.len();
    let (first, last) = (x[0], x[n - 1]);
    let left = (1..=pad).rev().map(|k| 2.0 * first - x[k]);
    let right = (1..=pad).map(|k| 2.0 * last - x[n - 1 - k]);
    left.chain(x.iter().copied()).chain(right).collect()
}
