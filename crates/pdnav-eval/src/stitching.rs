//! Stitching: an estimator's [`Motion`] as one velocity per sample, the form integration takes.
//! How window displacements are spread over their samples is the harness's named choice, not
//! each model's.

use nalgebra::Vector3;
use pdnav_data::RECORDING_RATE_HZ;

use crate::estimator::{DenseMotion, Motion, WindowDisplacement};
use crate::{Error, Result};

/// How window displacements become per-sample velocities.
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    strum::EnumString,
    strum::IntoStaticStr,
    strum::VariantArray,
)]
#[strum(serialize_all = "kebab-case")]
pub enum Stitching {
    /// Each window's displacement spread evenly over its samples (overlapping windows averaged);
    /// dense motion is kept as it is.
    #[default]
    Dense,
    /// The PD authors' construction for their baselines: each window's whole displacement as one
    /// impulse at its last sample, so the integrated positions are a staircase. Windows must not
    /// overlap.
    Impulse,
}

impl Stitching {
    pub fn name(self) -> &'static str {
        self.into()
    }
}

/// `motion` as one velocity (and, where predicted, angular velocity) per sample.
pub fn stitch(motion: &Motion, stitching: Stitching) -> Result<DenseMotion> {
    match motion {
        Motion::Dense(dense) => match stitching {
            Stitching::Dense => Ok(dense.clone()),
            Stitching::Impulse => Err(Error::invalid(
                "impulse stitching turns window displacements into a staircase; this estimator \
                 predicts dense motion (use dense stitching)",
            )),
        },
        Motion::Displacements {
            t,
            windows,
            angular_velocity,
        } => {
            let velocity = match stitching {
                Stitching::Dense => spread(t.len(), windows)?,
                Stitching::Impulse => impulses(t.len(), windows)?,
            };
            Ok(DenseMotion {
                t: t.clone(),
                velocity,
                angular_velocity: angular_velocity.clone(),
            })
        }
    }
}

fn check(n: usize, w: &WindowDisplacement) -> Result<()> {
    if w.start >= w.end || w.end > n {
        return Err(Error::invalid(format!(
            "a window displacement over samples {}..{} does not fit a recording of {n}",
            w.start, w.end
        )));
    }
    if !w.displacement.iter().all(|v| v.is_finite()) {
        return Err(Error::invalid(format!(
            "the displacement of the window at samples {}..{} is not finite",
            w.start, w.end
        )));
    }
    Ok(())
}

fn spread(n: usize, windows: &[WindowDisplacement]) -> Result<Vec<Vector3<f64>>> {
    let mut sum = vec![Vector3::zeros(); n];
    let mut count = vec![0usize; n];
    for w in windows {
        check(n, w)?;
        let v = w.displacement * RECORDING_RATE_HZ / (w.end - w.start) as f64;
        for i in w.start..w.end {
            sum[i] += v;
            count[i] += 1;
        }
    }
    Ok(sum
        .into_iter()
        .zip(count)
        .map(|(s, c)| if c == 0 { s } else { s / c as f64 })
        .collect())
}

fn impulses(n: usize, windows: &[WindowDisplacement]) -> Result<Vec<Vector3<f64>>> {
    let mut velocity = vec![Vector3::zeros(); n];
    let mut order: Vec<&WindowDisplacement> = windows.iter().collect();
    order.sort_by_key(|w| w.start);
    for pair in order.windows(2) {
        if pair[1].start < pair[0].end {
            return Err(Error::invalid(format!(
                "impulse stitching needs windows that do not overlap: {}..{} and {}..{}",
                pair[0].start, pair[0].end, pair[1].start, pair[1].end
            )));
        }
    }
    for w in order {
        check(n, w)?;
        velocity[w.end - 1] += w.displacement * RECORDING_RATE_HZ;
    }
    Ok(velocity)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(start: usize, end: usize, d: [f64; 3]) -> WindowDisplacement {
        WindowDisplacement {
            start,
            end,
            displacement: Vector3::from(d),
            covariance: None,
        }
    }

    fn displacements(windows: Vec<WindowDisplacement>, n: usize) -> Motion {
        Motion::Displacements {
            t: (0..n).map(|i| i as f64 / RECORDING_RATE_HZ).collect(),
            windows,
            angular_velocity: None,
        }
    }

    #[test]
    fn dense_spreads_evenly_and_averages_overlaps() {
        let m = displacements(
            vec![
                window(0, 100, [1.0, 0.0, 0.0]),
                window(50, 150, [0.0, 2.0, 0.0]),
            ],
            200,
        );
        let d = stitch(&m, Stitching::Dense).unwrap();
        // 1 m over 1 s, then the overlap averages (1, 0) and (0, 2) m/s, then (0, 2) alone.
        assert!((d.velocity[10] - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((d.velocity[70] - Vector3::new(0.5, 1.0, 0.0)).norm() < 1e-12);
        assert!((d.velocity[120] - Vector3::new(0.0, 2.0, 0.0)).norm() < 1e-12);
        assert_eq!(d.velocity[180], Vector3::zeros());
        assert!(d.angular_velocity.is_none());
    }

    #[test]
    fn impulse_puts_each_displacement_at_the_window_end() {
        let m = displacements(
            vec![
                window(0, 100, [1.0, 0.0, 0.0]),
                window(100, 200, [0.0, -1.0, 0.0]),
            ],
            200,
        );
        let d = stitch(&m, Stitching::Impulse).unwrap();
        let total: Vector3<f64> = d.velocity.iter().sum::<Vector3<f64>>() / RECORDING_RATE_HZ;
        assert!((total - Vector3::new(1.0, -1.0, 0.0)).norm() < 1e-12);
        assert_eq!(d.velocity.iter().filter(|v| v.norm() > 0.0).count(), 2);
        assert!(d.velocity[99].x > 0.0 && d.velocity[199].y < 0.0);

        let overlapping = displacements(
            vec![
                window(0, 100, [1.0, 0.0, 0.0]),
                window(50, 150, [1.0, 0.0, 0.0]),
            ],
            200,
        );
        let e = stitch(&overlapping, Stitching::Impulse)
            .unwrap_err()
            .to_string();
        assert!(e.contains("overlap"), "{e}");
        let outside = displacements(vec![window(150, 250, [1.0, 0.0, 0.0])], 200);
        assert!(stitch(&outside, Stitching::Dense).is_err());
        assert_eq!("impulse".parse::<Stitching>().unwrap(), Stitching::Impulse);
    }
}
