//! Bringing a timestamped IMU stream to the recording rate (100 Hz).
//!
//! The stream is first interpolated onto an exact grid at its nominal rate (an integer multiple
//! of 100 Hz, e.g. EuRoC's 200 Hz), which absorbs clock jitter and bridges short gaps, then
//! decimated with pdnav-core's zero-phase anti-alias filter. The authors instead keep every
//! second sample (`[i::2]`), which aliases everything above 50 Hz into the band.

use std::path::Path;

use nalgebra::Vector3;
use pdnav_core::signal::{decimate_vec3, resample_linear, uniform_grid};

use crate::error::InFile;
use crate::recording::{Repair, RepairKind, RECORDING_RATE_HZ};
use crate::{Error, Result};

/// A sample interval longer than this many nominal periods is a gap (reported when bridged).
pub(crate) const GAP_PERIODS: f64 = 1.5;

/// Relative deviation of the measured rate from a multiple of 100 Hz that is still accepted.
pub const RATE_TOLERANCE: f64 = 0.02;

/// The native rates an IMU or motion-capture stream can have (Hz). A rate outside them means
/// the timestamps are not in the unit the file's header or format states: seconds read as
/// milliseconds give 1000 times the rate, and resampling would keep one sample in a thousand.
pub const PLAUSIBLE_RATE_HZ: (f64, f64) = (5.0, 2000.0);

/// Time units a time column may be in, and their length in seconds.
pub(crate) const TIME_UNITS: [(&str, f64); 4] = [
    ("seconds", 1.0),
    ("milliseconds", 1e-3),
    ("microseconds", 1e-6),
    ("nanoseconds", 1e-9),
];

/// A rate no IMU has, implied by timestamps and the unit they were read in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ImplausibleRate {
    /// The rate implied (Hz).
    pub rate_hz: f64,
    /// The unit the values were read in (s).
    pub unit_s: f64,
    /// The unit of [`TIME_UNITS`] (name, seconds) that gives a plausible rate, if one does.
    pub likely_unit: Option<(&'static str, f64)>,
}

impl ImplausibleRate {
    /// "implies a native rate of 100000 Hz, but an IMU samples at 5-2000 Hz; read as
    /// seconds, it would be 100 Hz".
    pub fn describe(&self) -> String {
        let (lo, hi) = PLAUSIBLE_RATE_HZ;
        let mut text = format!(
            "implies a native rate of {} Hz, but an IMU samples at {lo}-{hi} Hz",
            short(self.rate_hz)
        );
        if let Some((unit, _)) = self.likely_unit {
            text += &format!(
                "; read as {unit}, it would be {} Hz",
                short(self.likely_rate())
            );
        }
        text
    }

    /// The rate under the likely unit (Hz).
    fn likely_rate(&self) -> f64 {
        self.likely_unit
            .map_or(self.rate_hz, |(_, s)| self.rate_hz * self.unit_s / s)
    }
}

/// The name of the time unit of `seconds` in [`TIME_UNITS`] ("seconds" if none matches).
pub(crate) fn unit_name(seconds: f64) -> &'static str {
    TIME_UNITS
        .iter()
        .find(|(_, s)| *s == seconds)
        .map_or("seconds", |(name, _)| name)
}

/// A rate to three significant digits (`200000` for 199998.4, `23.4`, `0.000000150`): the
/// clock jitter in the last digits says nothing.
pub(crate) fn short(hz: f64) -> String {
    if !(hz.is_finite() && hz > 0.0) {
        return format!("{hz}");
    }
    let exponent = hz.log10().floor() as i32;
    let scale = 10f64.powi(exponent - 2);
    format!(
        "{:.*}",
        (2 - exponent).max(0) as usize,
        (hz / scale).round() * scale
    )
}

/// The implausible rate of times `t` (s) read from values in `unit_s` seconds, or `None` when
/// the rate is plausible or cannot be told yet (fewer than two finite times, a median step that
/// is not positive: the order checks report those).
pub(crate) fn implausible_rate(t: &[f64], unit_s: f64) -> Option<ImplausibleRate> {
    let finite: Vec<f64> = t.iter().copied().filter(|v| v.is_finite()).collect();
    let dt = median_interval(&finite).filter(|dt| *dt > 0.0)?;
    let rate_hz = 1.0 / dt;
    let plausible = |hz: f64| (PLAUSIBLE_RATE_HZ.0..=PLAUSIBLE_RATE_HZ.1).contains(&hz);
    if plausible(rate_hz) {
        return None;
    }
    let likely_unit = TIME_UNITS
        .into_iter()
        .find(|&(_, s)| s != unit_s && plausible(rate_hz * unit_s / s));
    Some(ImplausibleRate {
        rate_hz,
        unit_s,
        likely_unit,
    })
}

/// The median sample interval of strictly increasing times (s).
pub(crate) fn median_interval(t: &[f64]) -> Option<f64> {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.is_empty() {
        return None;
    }
    let mid = dt.len() / 2;
    let (_, m, _) = dt.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

/// Errors at the first timestamp that does not increase strictly, naming its line.
pub(crate) fn check_increasing(file: &Path, t: &[f64], lines: &[usize]) -> Result<()> {
    if let Some(i) = t.windows(2).position(|w| w[1] <= w[0]) {
        let kind = if t[i + 1] == t[i] {
            "duplicate"
        } else {
            "unsorted"
        };
        return Err(Error::parse(
            file,
            lines[i + 1],
            format!(
                "{kind} timestamp: {} s is not after {} s on line {}",
                t[i + 1],
                t[i],
                lines[i]
            ),
        ));
    }
    Ok(())
}

/// The nominal rate of a stream (an integer multiple of 100 Hz) and its decimation factor.
pub(crate) fn nominal_rate(file: &Path, t: &[f64]) -> Result<(f64, usize)> {
    let dt =
        median_interval(t).ok_or_else(|| Error::file(file, "fewer than two samples, no rate"))?;
    let measured = 1.0 / dt;
    let factor = (measured / RECORDING_RATE_HZ).round() as usize;
    let nominal = factor as f64 * RECORDING_RATE_HZ;
    if factor == 0 || ((measured - nominal) / measured).abs() > RATE_TOLERANCE {
        return Err(Error::file(
            file,
            format!(
                "sample rate {measured:.2} Hz is not a multiple of {RECORDING_RATE_HZ} Hz; \
                 resampling from it is not supported"
            ),
        ));
    }
    Ok((nominal, factor))
}

/// Errors at a gap longer than `max_gap_s`; reports the shorter gaps, which resampling bridges.
pub(crate) fn check_gaps(
    file: &Path,
    t: &[f64],
    lines: &[usize],
    nominal_hz: f64,
    max_gap_s: f64,
) -> Result<Option<Repair>> {
    let limit = GAP_PERIODS / nominal_hz;
    let mut bridged = 0;
    let mut longest = 0;
    for (i, w) in t.windows(2).enumerate() {
        let gap = w[1] - w[0];
        if gap > max_gap_s {
            return Err(Error::parse(
                file,
                lines[i + 1],
                format!(
                    "gap of {gap:.3} s after line {}; at most {max_gap_s} s can be bridged",
                    lines[i]
                ),
            ));
        }
        if gap > limit {
            let missing = (gap * nominal_hz).round() as usize - 1;
            bridged += missing;
            longest = longest.max(missing);
        }
    }
    Ok((bridged > 0).then(|| Repair {
        kind: RepairKind::TimestampGap,
        file: file.to_path_buf(),
        samples: bridged,
        longest_run: longest,
    }))
}

/// Series at the recording rate: the 100 Hz times and one vector series per input.
pub(crate) type AtRecordingRate = (Vec<f64>, Vec<Vec<Vector3<f64>>>);

/// Interpolates the `series` (all sampled at `t`) onto an exact grid at `nominal_hz` and
/// decimates them by `factor` to the recording rate.
pub(crate) fn to_recording_rate(
    file: &Path,
    t: &[f64],
    series: &[&[Vector3<f64>]],
    nominal_hz: f64,
    factor: usize,
) -> Result<AtRecordingRate> {
    let (Some(&t0), Some(&t1)) = (t.first(), t.last()) else {
        return Err(Error::file(file, "no samples"));
    };
    let grid = uniform_grid(t0, t1, nominal_hz);
    let out = series
        .iter()
        .map(|x| {
            let native = resample_linear(t, x, &grid).in_file(file)?;
            decimate_vec3(&native, factor).in_file(file)
        })
        .collect::<Result<Vec<_>>>()?;
    let times = grid.iter().step_by(factor).copied().collect();
    Ok((times, out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rate_gaps_and_order() {
        let p = Path::new("imu.csv");
        let mut t: Vec<f64> = (0..400).map(|i| i as f64 * 0.005).collect();
        assert_eq!(nominal_rate(p, &t).unwrap(), (200.0, 2));
        let lines: Vec<usize> = (0..t.len()).map(|i| i + 2).collect();
        assert!(check_gaps(p, &t, &lines, 200.0, 0.1).unwrap().is_none());
        // Remove 3 samples: a bridged gap of 3.
        t.drain(100..103);
        let r = check_gaps(p, &t, &lines, 200.0, 0.1).unwrap().unwrap();
        assert_eq!((r.samples, r.longest_run), (3, 3));
        let e = check_gaps(p, &t, &lines, 200.0, 0.01)
            .unwrap_err()
            .to_string();
        assert!(e.contains("imu.csv:102:"), "{e}");
        let mut u = t.clone();
        u.swap(10, 11);
        let e = check_increasing(p, &u, &lines).unwrap_err().to_string();
        assert!(e.contains("unsorted") && e.contains(":13:"), "{e}");
        let t150: Vec<f64> = (0..100).map(|i| i as f64 / 150.0).collect();
        assert!(nominal_rate(p, &t150).is_err());
    }

    #[test]
    fn a_slow_sine_survives_decimation() {
        // 200 Hz with jitter, a 2 Hz sine: after 200 -> 100 Hz it is unchanged away from the ends.
        let t: Vec<f64> = (0..2000)
            .map(|i| i as f64 * 0.005 + 1e-4 * ((i * 7) % 5) as f64)
            .collect();
        let w = 2.0 * std::f64::consts::PI * 2.0;
        let x: Vec<_> = t
            .iter()
            .map(|&s| Vector3::new((w * s).sin(), 1.0, s))
            .collect();
        let (t100, out) = to_recording_rate(Path::new("x"), &t, &[&x], 200.0, 2).unwrap();
        assert_relative_eq!(t100[1] - t100[0], 0.01, epsilon = 1e-12);
        for (k, s) in t100.iter().enumerate().skip(30).take(t100.len() - 60) {
            assert_relative_eq!(out[0][k].x, (w * s).sin(), epsilon = 2e-3);
            assert_relative_eq!(out[0][k].z, *s, epsilon = 1e-9);
        }
    }
}
