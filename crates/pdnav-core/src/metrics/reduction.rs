//! Turning per-sample errors into one number, as a [`Reduction`] prescribes.

use nalgebra::Vector3;

use super::protocol::Reduction;

impl Reduction {
    /// One number from error vectors. `axes` is the divisor of a component-wise mean (2 or 3);
    /// the other reductions ignore it. An empty slice gives NaN, so callers check lengths first.
    pub fn reduce(self, errors: &[Vector3<f64>], axes: usize) -> f64 {
        let n = errors.len() as f64;
        match self {
            Reduction::EuclideanRmse => {
                (errors.iter().map(|e| e.norm_squared()).sum::<f64>() / n).sqrt()
            }
            Reduction::ComponentRmse => {
                (errors.iter().map(|e| e.norm_squared()).sum::<f64>() / (n * axes as f64)).sqrt()
            }
            Reduction::MeanNorm => errors.iter().map(|e| e.norm()).sum::<f64>() / n,
        }
    }

    /// One number from angle errors (rad): the mean for [`Reduction::MeanNorm`], otherwise the RMS
    /// (a scalar has one component, so both RMSE variants agree).
    pub fn reduce_angles(self, angles: &[f64]) -> f64 {
        let n = angles.len() as f64;
        match self {
            Reduction::MeanNorm => angles.iter().map(|a| a.abs()).sum::<f64>() / n,
            Reduction::EuclideanRmse | Reduction::ComponentRmse => {
                (angles.iter().map(|a| a * a).sum::<f64>() / n).sqrt()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn reductions_of_a_constant_error() {
        let e = vec![Vector3::new(3.0, 4.0, 0.0); 5];
        assert_relative_eq!(Reduction::EuclideanRmse.reduce(&e, 3), 5.0, epsilon = 1e-12);
        assert_relative_eq!(
            Reduction::ComponentRmse.reduce(&e, 2),
            5.0 / 2f64.sqrt(),
            epsilon = 1e-12
        );
        assert_relative_eq!(
            Reduction::ComponentRmse.reduce(&e, 3),
            5.0 / 3f64.sqrt(),
            epsilon = 1e-12
        );
        assert_relative_eq!(Reduction::MeanNorm.reduce(&e, 3), 5.0, epsilon = 1e-12);
    }

    #[test]
    fn rms_and_mean_differ() {
        let e = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(3.0, 0.0, 0.0)];
        assert_relative_eq!(
            Reduction::EuclideanRmse.reduce(&e, 3),
            5f64.sqrt(),
            epsilon = 1e-12
        );
        assert_relative_eq!(Reduction::MeanNorm.reduce(&e, 3), 2.0, epsilon = 1e-12);
        assert_relative_eq!(
            Reduction::MeanNorm.reduce_angles(&[-1.0, 3.0]),
            2.0,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            Reduction::ComponentRmse.reduce_angles(&[1.0, 3.0]),
            5f64.sqrt(),
            epsilon = 1e-12
        );
    }
}
