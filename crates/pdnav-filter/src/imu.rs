//! The raw IMU stream the filter runs on: checks, and its resampling to the network's rate.

use nalgebra::Vector3;

use crate::config::{ImuInterpolation, TIME_TOLERANCE_S};
use crate::{Error, Result};

/// One raw IMU sample in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Time (s).
    pub t: f64,
    /// Angular rate (rad/s).
    pub gyro: Vector3<f64>,
    /// Specific force (m/s²), gravity included: about +9.81 along body-up at rest.
    pub acc: Vector3<f64>,
}

/// Checks a stream: finite, strictly increasing times, finite samples, and no interval longer
/// than the network's sample period (TLIO makes at most one network sample per raw sample, so a
/// sparser stream would leave holes in its windows).
pub(crate) fn validate(samples: &[ImuSample], network_period: f64) -> Result<()> {
    if samples.len() < 2 {
        return Err(Error::imu(
            samples.len(),
            format!("{} samples: the filter needs at least 2", samples.len()),
        ));
    }
    for (i, s) in samples.iter().enumerate() {
        if !s.t.is_finite() {
            return Err(Error::imu(i, format!("time {} is not finite", s.t)));
        }
        if !s.gyro.iter().chain(s.acc.iter()).all(|c| c.is_finite()) {
            return Err(Error::imu(
                i,
                format!("gyro {:?} or acc {:?} is not finite", s.gyro, s.acc),
            ));
        }
        if i > 0 {
            let dt = s.t - samples[i - 1].t;
            if dt <= 0.0 {
                return Err(Error::imu(
                    i,
                    format!(
                        "time {} s does not follow {} s: times must increase strictly",
                        s.t,
                        samples[i - 1].t
                    ),
                ));
            }
            if dt > network_period + TIME_TOLERANCE_S {
                return Err(Error::imu(
                    i,
                    format!(
                        "gap of {dt} s after the previous sample: the raw rate must not fall \
                         below the network's {} Hz",
                        1.0 / network_period
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The gyro and accelerometer at time `t` from the stream `samples` (whose first sample is the
/// filter's start), as `mode` says.
pub(crate) fn sample_at(
    samples: &[ImuSample],
    t: f64,
    mode: ImuInterpolation,
) -> (Vector3<f64>, Vector3<f64>) {
    // First sample at or after t (the raw sample at which TLIO's tracker makes this one).
    let next = samples.partition_point(|s| s.t < t).min(samples.len() - 1);
    let after = &samples[next];
    let before = match mode {
        _ if next == 0 => return (after.gyro, after.acc),
        ImuInterpolation::Linear => &samples[next - 1],
        ImuInterpolation::TlioAnchor => &samples[0],
    };
    let w = ((t - before.t) / (after.t - before.t)).clamp(0.0, 1.0);
    (
        before.gyro.lerp(&after.gyro, w),
        before.acc.lerp(&after.acc, w),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stream(t: &[f64]) -> Vec<ImuSample> {
        t.iter()
            .map(|&t| ImuSample {
                t,
                gyro: Vector3::new(t, 0.0, 0.0),
                acc: Vector3::new(0.0, 0.0, 10.0 * t),
            })
            .collect()
    }

    #[test]
    fn linear_interpolation_is_exact_on_a_linear_signal() {
        let s = stream(&[0.0, 0.003, 0.004, 0.009, 0.01]);
        for t in [0.0, 0.001, 0.0035, 0.0095, 0.01] {
            let (g, a) = sample_at(&s, t, ImuInterpolation::Linear);
            assert!(
                (g.x - t).abs() < 1e-15 && (a.z - 10.0 * t).abs() < 1e-14,
                "t {t}"
            );
        }
    }

    #[test]
    fn tlio_anchor_blends_the_first_and_the_next_sample() {
        // Samples whose value is not linear in time show the difference: with the anchor at
        // t = 0 (value 0), t = 0.5 between samples at 0.4 (value 1) and 0.6 (value 5) blends the
        // anchor and the later sample: 0 + (5 − 0)·0.5/0.6.
        let mut s = stream(&[0.0, 0.4, 0.6]);
        s[1].gyro.x = 1.0;
        s[2].gyro.x = 5.0;
        let (g, _) = sample_at(&s, 0.5, ImuInterpolation::TlioAnchor);
        assert!((g.x - 5.0 * 0.5 / 0.6).abs() < 1e-14);
        let (g, _) = sample_at(&s, 0.5, ImuInterpolation::Linear);
        assert!((g.x - 3.0).abs() < 1e-14);
        // On a raw sample both give that sample.
        for mode in [ImuInterpolation::Linear, ImuInterpolation::TlioAnchor] {
            assert_eq!(sample_at(&s, 0.4, mode).0.x, 1.0);
        }
    }

    #[test]
    fn bad_streams_name_the_sample() {
        let period = 0.01;
        let cases: Vec<(Vec<ImuSample>, usize, &str)> = vec![
            (stream(&[0.0, 0.01, 0.005]), 2, "increase"),
            (stream(&[0.0, f64::NAN, 0.02]), 1, "time"),
            (stream(&[0.0, 0.01, 0.03]), 2, "gap"),
            (stream(&[0.0]), 1, "at least 2"),
            (
                {
                    let mut s = stream(&[0.0, 0.01, 0.02]);
                    s[1].acc.y = f64::INFINITY;
                    s
                },
                1,
                "not finite",
            ),
        ];
        for (s, index, needle) in cases {
            match validate(&s, period) {
                Err(Error::Imu { index: i, msg }) => {
                    assert_eq!(i, index, "{msg}");
                    assert!(msg.contains(needle), "{msg}");
                }
                other => panic!("{needle}: {other:?}"),
            }
        }
        validate(&stream(&[0.0, 0.01, 0.015]), period).unwrap();
    }
}
