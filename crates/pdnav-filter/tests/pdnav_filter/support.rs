//! What the tests share: simulated IMU streams with closed-form truth, and a measurement source
//! that reads the true displacement off a known trajectory.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pdnav_filter::{LocalWindow, Measurement, MeasurementSource, Result};

pub const G: f64 = 9.81;

/// `n + 1` samples at `rate_hz` from t = 0 with constant body-frame gyro and accelerometer.
pub fn constant_imu(
    seconds: f64,
    rate_hz: f64,
    gyro: Vector3<f64>,
    acc: Vector3<f64>,
) -> Vec<pdnav_filter::ImuSample> {
    let n = (seconds * rate_hz).round() as usize;
    (0..=n)
        .map(|k| pdnav_filter::ImuSample {
            t: k as f64 / rate_hz,
            gyro,
            acc,
        })
        .collect()
}

/// The specific force of a body at rest or at constant velocity with orientation `q`.
pub fn gravity_in_body(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q.inverse() * Vector3::new(0.0, 0.0, G)
}

/// `R_z(yaw)ᵀ v`: a world-frame vector in a local frame of heading `yaw`.
pub fn to_local(yaw: f64, v: &Vector3<f64>) -> Vector3<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -yaw) * v
}

/// A perfect network: the true displacement over each window in the *true* local frame of
/// clone i (what a network shown the local window would predict, whatever the filter's yaw),
/// `displacement(t_i, t_j)`, with covariance `sigma² I`; optionally off by `outlier.1` in the
/// window ending at `outlier.0`, or without a measurement for the window ending at `skip`.
pub struct TruthSource<F: Fn(f64, f64) -> Vector3<f64>> {
    pub displacement: F,
    pub sigma: f64,
    pub rate_hz: f64,
    pub outlier: Option<(f64, Vector3<f64>)>,
    pub skip: Option<f64>,
    /// Every window seen, for tests of what the source is shown.
    pub windows: Vec<LocalWindow>,
}

impl<F: Fn(f64, f64) -> Vector3<f64>> TruthSource<F> {
    pub fn new(displacement: F, sigma: f64, rate_hz: f64) -> Self {
        TruthSource {
            displacement,
            sigma,
            rate_hz,
            outlier: None,
            skip: None,
            windows: Vec::new(),
        }
    }
}

/// The local displacements of a motion at constant heading `yaw` along `position(t)`.
pub fn at_heading(
    yaw: f64,
    position: impl Fn(f64) -> Vector3<f64>,
) -> impl Fn(f64, f64) -> Vector3<f64> {
    move |t_i, t_j| to_local(yaw, &(position(t_j) - position(t_i)))
}

impl<F: Fn(f64, f64) -> Vector3<f64>> MeasurementSource for TruthSource<F> {
    fn window_seconds(&self) -> f64 {
        1.0
    }

    fn sample_rate_hz(&self) -> f64 {
        self.rate_hz
    }

    fn measure(&mut self, window: &LocalWindow) -> Result<Option<Measurement>> {
        self.windows.push(window.clone());
        let at = |t: f64| (window.t_j - t).abs() < 1e-6;
        if self.skip.is_some_and(at) {
            return Ok(None);
        }
        let mut displacement = (self.displacement)(window.t_i, window.t_j);
        if let Some((_, offset)) = self.outlier.filter(|(t, _)| at(*t)) {
            displacement += offset;
        }
        Ok(Some(Measurement {
            displacement,
            covariance: Matrix3::identity() * self.sigma * self.sigma,
        }))
    }
}
