//! Bad input is an error that names the problem, never a panic.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pdnav_filter::{
    run, EkfConfig, Error, ImuSample, Initialization, LocalWindow, Measurement, MeasurementSource,
    NavState, ReferenceTrajectory, Result,
};

use crate::support::{constant_imu, TruthSource, G};

fn still(seconds: f64, rate_hz: f64) -> Vec<ImuSample> {
    constant_imu(
        seconds,
        rate_hz,
        Vector3::zeros(),
        Vector3::new(0.0, 0.0, G),
    )
}

fn at_rest() -> Initialization {
    Initialization::State(NavState::at_rest(UnitQuaternion::identity()))
}

fn run_still(samples: &[ImuSample]) -> Result<pdnav_filter::Track> {
    let mut source = TruthSource::new(|_, _| Vector3::zeros(), 0.01, 100.0);
    run(samples, &at_rest(), &EkfConfig::default(), &mut source)
}

fn assert_imu_error(result: Result<pdnav_filter::Track>, index: usize, needle: &str) {
    match result {
        Err(Error::Imu { index: i, msg }) => {
            assert_eq!(i, index, "{msg}");
            assert!(msg.contains(needle), "{msg}");
        }
        other => panic!("expected an IMU error about {needle:?}, got {other:?}"),
    }
}

#[test]
fn bad_imu_streams_name_the_sample() {
    let mut s = still(2.0, 100.0);
    s[51].t = s[50].t;
    assert_imu_error(run_still(&s), 51, "increase");
    let mut s = still(2.0, 100.0);
    s[70].t = f64::NAN;
    assert_imu_error(run_still(&s), 70, "not finite");
    let mut s = still(2.0, 100.0);
    s[80].gyro.y = f64::NAN;
    assert_imu_error(run_still(&s), 80, "not finite");
    // 50 Hz is too sparse for a 100 Hz network.
    assert_imu_error(run_still(&still(2.0, 50.0)), 1, "below the network");
    // Shorter than one window: never updated.
    assert_imu_error(run_still(&still(0.5, 100.0)), 50, "never be updated");
}

/// Returns one fixed covariance for every window.
struct FixedCovariance(Matrix3<f64>);

impl MeasurementSource for FixedCovariance {
    fn window_seconds(&self) -> f64 {
        1.0
    }
    fn sample_rate_hz(&self) -> f64 {
        100.0
    }
    fn measure(&mut self, _: &LocalWindow) -> Result<Option<Measurement>> {
        Ok(Some(Measurement {
            displacement: Vector3::zeros(),
            covariance: self.0,
        }))
    }
}

#[test]
fn a_covariance_that_is_not_positive_definite_names_the_window() {
    let s = still(2.0, 100.0);
    let singular = Matrix3::from_diagonal(&Vector3::new(1e-4, 1e-4, 0.0));
    let err = run(
        &s,
        &at_rest(),
        &EkfConfig::default(),
        &mut FixedCovariance(singular),
    )
    .unwrap_err();
    let text = err.to_string();
    assert!(
        matches!(
            err,
            Error::Measurement {
                t_i: 0.0,
                t_j: 1.0,
                ..
            }
        ),
        "{text}"
    );
    assert!(
        text.contains("positive definite") && text.contains("[0, 1]"),
        "{text}"
    );
}

/// A source that fails, or whose window does not fit the clones.
struct Broken {
    window_s: f64,
}

impl MeasurementSource for Broken {
    fn window_seconds(&self) -> f64 {
        self.window_s
    }
    fn sample_rate_hz(&self) -> f64 {
        100.0
    }
    fn measure(&mut self, _: &LocalWindow) -> Result<Option<Measurement>> {
        Err(Error::measurement_source("network weights not loaded"))
    }
}

#[test]
fn source_and_config_errors_are_reported() {
    let s = still(2.0, 100.0);
    let config = EkfConfig::default();
    let err = run(&s, &at_rest(), &config, &mut Broken { window_s: 1.0 }).unwrap_err();
    assert!(
        matches!(&err, Error::Source(m) if m.contains("weights")),
        "{err}"
    );
    let err = run(&s, &at_rest(), &config, &mut Broken { window_s: 0.97 }).unwrap_err();
    assert!(
        matches!(&err, Error::Config(m) if m.contains("clone periods")),
        "{err}"
    );
    let bad = EkfConfig {
        meascov_scale: 0.0,
        ..config
    };
    let err = run(&s, &at_rest(), &bad, &mut Broken { window_s: 1.0 }).unwrap_err();
    assert!(
        matches!(&err, Error::Config(m) if m.contains("meascov_scale")),
        "{err}"
    );
}

#[test]
fn a_reference_that_ends_before_the_first_update_is_an_initialisation_error() {
    let s = still(2.0, 100.0);
    let t: Vec<f64> = (0..50).map(|k| k as f64 / 100.0).collect();
    let reference = ReferenceTrajectory::new(
        t.clone(),
        vec![UnitQuaternion::identity(); t.len()],
        vec![Vector3::zeros(); t.len()],
        vec![Vector3::zeros(); t.len()],
    )
    .unwrap();
    let init = Initialization::Reference {
        reference,
        gyro_bias: Vector3::zeros(),
        accel_bias: Vector3::zeros(),
    };
    let mut source = TruthSource::new(|_, _| Vector3::zeros(), 0.01, 100.0);
    let err = run(&s, &init, &EkfConfig::default(), &mut source).unwrap_err();
    assert!(
        matches!(&err, Error::Init(m) if m.contains("reference covers")),
        "{err}"
    );
}
