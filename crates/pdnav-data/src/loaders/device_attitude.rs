//! The `device` orientation of an input that records none (a phone log without quaternions, a
//! Sensor Logger or phyphox export): pdnav's attitude filter, with the input's magnetometer
//! correcting the heading where it has one, and a note saying what was used and why.
//!
//! The field goes to [`estimate_attitude`] on the recording's 100 Hz times (linearly
//! interpolated: the filter corrects the heading at 0.1 /s, far below any magnetometer's rate),
//! which removes a hard-iron offset where the device turned enough and ignores a field whose
//! magnitude is not the Earth's (docs/DATA.md, "The attitude filter").

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::signal::resample_linear;

use crate::attitude::{estimate_attitude, AttitudeConfig, MagnetometerConfig};
use crate::error::InFile;
use crate::recording::RECORDING_RATE_HZ;
use crate::Result;

/// Largest stretch (s) at either end of the recording that the magnetometer may leave
/// uncovered (its value at its end is held there).
pub const FIELD_END_MARGIN_S: f64 = 0.5;

/// A magnetometer's samples on their own clock (µT, the IMU's axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Magnetometer {
    /// The file it came from (named in notes and errors).
    pub file: PathBuf,
    pub t: Vec<f64>,
    pub field: Vec<Vector3<f64>>,
}

impl Magnetometer {
    /// The field at times `t`, or why it cannot be put there.
    fn at(&self, t: &[f64]) -> Result<std::result::Result<Vec<Vector3<f64>>, String>> {
        let (Some(&first), Some(&last)) = (self.t.first(), self.t.last()) else {
            return Ok(Err("it holds no sample".into()));
        };
        let (Some(&t0), Some(&t1)) = (t.first(), t.last()) else {
            return Ok(Ok(Vec::new()));
        };
        if first > t0 + FIELD_END_MARGIN_S || last < t1 - FIELD_END_MARGIN_S {
            return Ok(Err(format!(
                "it covers {first:.2}-{last:.2} s of the IMU's {t0:.2}-{t1:.2} s"
            )));
        }
        let clamped: Vec<f64> = t.iter().map(|x| x.clamp(first, last)).collect();
        Ok(Ok(
            resample_linear(&self.t, &self.field, &clamped).in_file(&self.file)?
        ))
    }
}

/// Device -> world orientations of the device-frame IMU (`specific_force` m/s², `gyro` rad/s at
/// the recording's times `t`) by pdnav's attitude filter, the magnetometer correcting the
/// heading where one is given; what was used is appended to `notes`.
pub fn filter_attitude(
    t: &[f64],
    specific_force: &[Vector3<f64>],
    gyro: &[Vector3<f64>],
    magnetometer: Option<&Magnetometer>,
    notes: &mut Vec<String>,
) -> Result<Vec<UnitQuaternion<f64>>> {
    let config = AttitudeConfig::default();
    let field = match magnetometer {
        Some(m) => match m.at(t)? {
            Ok(field) => Some(field),
            Err(why) => {
                notes.push(format!(
                    "{}: magnetometer not used ({why}); the heading drifts with the gyro bias",
                    m.file.display()
                ));
                None
            }
        },
        None => None,
    };
    let estimate = estimate_attitude(
        &config,
        specific_force,
        gyro,
        field.as_deref(),
        1.0 / RECORDING_RATE_HZ,
    );
    notes.push(match (magnetometer, &field) {
        (Some(m), Some(field)) => magnetometer_note(
            &m.file,
            field,
            estimate.magnetometer_samples,
            estimate.hard_iron_offset,
            config.magnetometer.unwrap_or_default(),
        ),
        _ => "no orientation recorded: the device orientation is pdnav's attitude filter \
              (gravity-aligned; heading from the gyro alone, so it drifts with its bias)"
            .into(),
    });
    Ok(estimate.orientation)
}

/// What the magnetometer did: how many samples corrected the heading, or why none did.
fn magnetometer_note(
    file: &Path,
    field: &[Vector3<f64>],
    used: usize,
    hard_iron: Option<Vector3<f64>>,
    config: MagnetometerConfig,
) -> String {
    let offset = hard_iron.unwrap_or_else(Vector3::zeros);
    let mut magnitudes: Vec<f64> = field.iter().map(|m| (m - offset).norm()).collect();
    magnitudes.sort_by(f64::total_cmp);
    let median = magnitudes
        .get(magnitudes.len() / 2)
        .copied()
        .unwrap_or(f64::NAN);
    let fitted = match hard_iron {
        Some(o) => format!(
            "; a hard-iron offset of ({:.1}, {:.1}, {:.1}) µT removed",
            o.x, o.y, o.z
        ),
        None => String::new(),
    };
    let (lo, hi) = config.plausible_magnitude_ut;
    if used > 0 {
        format!(
            "no orientation recorded: the device orientation is pdnav's attitude filter, its \
             heading corrected by the magnetometer ({}) on {used} of {} samples ({:.0} %; median \
             field {median:.1} µT{fitted})",
            file.display(),
            field.len(),
            100.0 * used as f64 / field.len().max(1) as f64
        )
    } else if !(lo..=hi).contains(&median) {
        format!(
            "{}: magnetometer not used: its median field is {median:.1} µT{fitted}, not the \
             Earth's {lo:.0}-{hi:.0} µT (uncalibrated or shielded); the heading drifts with the \
             gyro bias",
            file.display()
        )
    } else {
        format!(
            "{}: magnetometer not used: its field never stayed within {:.0} % in magnitude and \
             {:.0}° in dip of its first {:.0} s for {:.0} s (disturbed); the heading drifts with \
             the gyro bias",
            file.display(),
            100.0 * config.magnitude_tolerance,
            config.dip_tolerance_rad.to_degrees(),
            config.reference_s,
            config.stable_s
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1.0 / RECORDING_RATE_HZ;
    const G: f64 = 9.81;

    /// Times, specific force, gyro and magnetometer of one test motion.
    type Motion = (Vec<f64>, Vec<Vector3<f64>>, Vec<Vector3<f64>>, Magnetometer);

    /// A device lying flat and turning about the vertical at `rate` rad/s for `seconds`, its
    /// gyro reading `bias` too much about z, and the Earth's field (`ut` µT north, 30° dip)
    /// as its magnetometer sees it.
    fn turning(seconds: f64, rate: f64, bias: f64, ut: f64) -> Motion {
        let n = (seconds / DT) as usize;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * DT).collect();
        let f = vec![Vector3::new(0.0, 0.0, G); n];
        let w = vec![Vector3::new(0.0, 0.0, rate + bias); n];
        let dip = 30f64.to_radians();
        let world = Vector3::new(ut * dip.cos(), 0.0, -ut * dip.sin());
        let field = t
            .iter()
            .map(|&s| {
                let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rate * s);
                yaw.inverse() * world
            })
            .collect();
        let m = Magnetometer {
            file: "Magnetometer.csv".into(),
            t: t.clone(),
            field,
        };
        (t, f, w, m)
    }

    fn final_yaw_error(q: &[UnitQuaternion<f64>], rate: f64, t_end: f64) -> f64 {
        let truth = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rate * t_end);
        let e = truth.inverse() * q[q.len() - 1];
        e.euler_angles().2.abs().to_degrees()
    }

    #[test]
    fn the_magnetometer_holds_the_heading_that_a_gyro_bias_turns() {
        // 0.01 rad/s of bias about the vertical: 0.6 rad/min of heading from the gyro alone.
        let (t, f, w, m) = turning(120.0, 0.2, 0.01, 50.0);
        let mut plain = Vec::new();
        let alone = filter_attitude(&t, &f, &w, None, &mut plain).unwrap();
        let mut notes = Vec::new();
        let with_field = filter_attitude(&t, &f, &w, Some(&m), &mut notes).unwrap();
        let t_end = t[t.len() - 1];
        let (e_alone, e_field) = (
            final_yaw_error(&alone, 0.2, t_end),
            final_yaw_error(&with_field, 0.2, t_end),
        );
        assert!(e_alone > 50.0, "gyro alone: {e_alone}°");
        assert!(e_field < 5.0, "with the magnetometer: {e_field}°");
        assert!(
            plain[0].contains("heading from the gyro alone"),
            "{plain:?}"
        );
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(
            notes[0].contains("corrected by the magnetometer (Magnetometer.csv)"),
            "{notes:?}"
        );
    }

    #[test]
    fn an_implausible_or_short_field_is_not_used_and_said_so() {
        // 600 µT: a raw field dominated by the device's own magnet, which turns with it.
        let (t, f, w, mut m) = turning(30.0, 0.0, 0.0, 600.0);
        let mut notes = Vec::new();
        filter_attitude(&t, &f, &w, Some(&m), &mut notes).unwrap();
        assert!(
            notes[0].contains("magnetometer not used") && notes[0].contains("600.0 µT"),
            "{notes:?}"
        );
        // A magnetometer that stopped 10 s before the IMU.
        let keep = m.t.len() - 1000;
        m.t.truncate(keep);
        m.field.truncate(keep);
        let mut notes = Vec::new();
        filter_attitude(&t, &f, &w, Some(&m), &mut notes).unwrap();
        assert!(notes[0].contains("covers 0.00-19.99 s"), "{notes:?}");
        assert!(
            notes[1].contains("heading from the gyro alone"),
            "{notes:?}"
        );
    }
}
