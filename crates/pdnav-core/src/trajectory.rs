//! A timed sequence of positions with optional orientations.
//!
//! Positions are in metres in a world frame; orientations (when present) map body -> world, as in
//! TUM files and evo. Every metric assumes strictly increasing, finite timestamps and finite
//! positions, so [`Trajectory::new`] checks them once and the metrics can rely on it.

use nalgebra::{UnitQuaternion, Vector3};

use crate::{Error, Result};

#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Timestamps in seconds, strictly increasing.
    pub t: Vec<f64>,
    /// Positions (m), one per timestamp.
    pub p: Vec<Vector3<f64>>,
    /// Orientations body -> world, one per timestamp, if the source has them.
    pub q: Option<Vec<UnitQuaternion<f64>>>,
}

impl Trajectory {
    /// A checked trajectory: equal lengths, finite values, strictly increasing timestamps.
    pub fn new(
        t: Vec<f64>,
        p: Vec<Vector3<f64>>,
        q: Option<Vec<UnitQuaternion<f64>>>,
    ) -> Result<Self> {
        let traj = Trajectory { t, p, q };
        traj.validate()?;
        Ok(traj)
    }

    /// Checks the invariants [`Trajectory::new`] establishes (for values built field by field).
    pub fn validate(&self) -> Result<()> {
        if self.p.len() != self.t.len() {
            return Err(Error::invalid(format!(
                "trajectory has {} timestamps but {} positions",
                self.t.len(),
                self.p.len()
            )));
        }
        if let Some(q) = &self.q {
            if q.len() != self.t.len() {
                return Err(Error::invalid(format!(
                    "trajectory has {} timestamps but {} orientations",
                    self.t.len(),
                    q.len()
                )));
            }
            if let Some(i) = q
                .iter()
                .position(|q| !q.coords.iter().all(|c| c.is_finite()))
            {
                return Err(Error::invalid(format!(
                    "orientation {i} of the trajectory is not finite"
                )));
            }
        }
        if let Some(i) = self.t.iter().position(|t| !t.is_finite()) {
            return Err(Error::invalid(format!(
                "timestamp {i} of the trajectory is not finite"
            )));
        }
        if let Some(i) = self.p.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(Error::invalid(format!(
                "position {i} of the trajectory is not finite"
            )));
        }
        if let Some(i) = self.t.windows(2).position(|w| w[1] <= w[0]) {
            return Err(Error::invalid(format!(
                "timestamps must increase strictly: t[{}] = {} follows t[{i}] = {}",
                i + 1,
                self.t[i + 1],
                self.t[i]
            )));
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    pub fn has_orientation(&self) -> bool {
        self.q.is_some()
    }

    /// The poses at the given indices, in that order.
    pub fn select(&self, indices: &[usize]) -> Trajectory {
        Trajectory {
            t: indices.iter().map(|&i| self.t[i]).collect(),
            p: indices.iter().map(|&i| self.p[i]).collect(),
            q: self
                .q
                .as_ref()
                .map(|q| indices.iter().map(|&i| q[i]).collect()),
        }
    }

    /// Sum of the distances between consecutive positions (m).
    pub fn path_length(&self) -> f64 {
        self.p.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
    }

    /// Median time between consecutive samples (s); `None` for fewer than two samples.
    ///
    /// The median rather than the mean, so that a gap in the recording does not change the window
    /// length that a "60 s" metric converts to frames.
    pub fn median_dt(&self) -> Option<f64> {
        median_interval(&self.t)
    }

    /// The trajectory projected onto the xy plane: z = 0 and each orientation reduced to its yaw
    /// (the rotation about z), as evo's `--project_to_plane xy` does for 2D evaluation.
    pub fn projected_xy(&self) -> Trajectory {
        Trajectory {
            t: self.t.clone(),
            p: self.p.iter().map(|p| Vector3::new(p.x, p.y, 0.0)).collect(),
            q: self.q.as_ref().map(|q| {
                q.iter()
                    .map(|q| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw(q)))
                    .collect()
            }),
        }
    }
}

/// Median of the differences of consecutive timestamps; `None` for fewer than two.
pub fn median_interval(t: &[f64]) -> Option<f64> {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if dt.is_empty() {
        return None;
    }
    dt.sort_by(f64::total_cmp);
    let m = dt.len() / 2;
    Some(if dt.len() % 2 == 1 {
        dt[m]
    } else {
        0.5 * (dt[m - 1] + dt[m])
    })
}

/// Yaw of a body -> world orientation: the z angle of its static-frame x-y-z Euler decomposition
/// R = Rz(yaw)·Ry(pitch)·Rx(roll), i.e. the heading of the body x axis in the world xy plane.
pub fn yaw(q: &UnitQuaternion<f64>) -> f64 {
    let r = q.to_rotation_matrix();
    r[(1, 0)].atan2(r[(0, 0)])
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn line(n: usize) -> Trajectory {
        Trajectory::new(
            (0..n).map(|i| i as f64 * 0.1).collect(),
            (0..n).map(|i| Vector3::new(i as f64, 0.0, 1.0)).collect(),
            None,
        )
        .unwrap()
    }

    #[test]
    fn new_rejects_inconsistent_input() {
        let p = vec![Vector3::zeros(); 3];
        assert!(Trajectory::new(vec![0.0, 1.0], p.clone(), None).is_err());
        assert!(Trajectory::new(vec![0.0, 1.0, 1.0], p.clone(), None).is_err());
        assert!(Trajectory::new(vec![0.0, 2.0, 1.0], p.clone(), None).is_err());
        assert!(Trajectory::new(vec![0.0, f64::NAN, 1.0], p.clone(), None).is_err());
        let mut bad = p.clone();
        bad[1].y = f64::INFINITY;
        assert!(Trajectory::new(vec![0.0, 1.0, 2.0], bad, None).is_err());
        let q = Some(vec![UnitQuaternion::identity(); 2]);
        assert!(Trajectory::new(vec![0.0, 1.0, 2.0], p, q).is_err());
    }

    #[test]
    fn path_length_and_median_dt() {
        let tr = line(11);
        assert_relative_eq!(tr.path_length(), 10.0, epsilon = 1e-12);
        assert_relative_eq!(tr.median_dt().unwrap(), 0.1, epsilon = 1e-12);
        assert_eq!(line(1).median_dt(), None);
        let sel = tr.select(&[2, 5]);
        assert_eq!(sel.t, vec![tr.t[2], tr.t[5]]);
        assert_eq!(sel.p[1], tr.p[5]);
    }

    #[test]
    fn projection_keeps_only_yaw() {
        let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        let tr =
            Trajectory::new(vec![0.0], vec![Vector3::new(1.0, 2.0, 3.0)], Some(vec![q])).unwrap();
        let pr = tr.projected_xy();
        assert_eq!(pr.p[0], Vector3::new(1.0, 2.0, 0.0));
        let (roll, pitch, yaw_out) = pr.q.unwrap()[0].euler_angles();
        assert_relative_eq!(roll, 0.0, epsilon = 1e-12);
        assert_relative_eq!(pitch, 0.0, epsilon = 1e-12);
        assert_relative_eq!(yaw_out, 1.1, epsilon = 1e-12);
        assert_relative_eq!(yaw(&q), 1.1, epsilon = 1e-12);
    }
}
