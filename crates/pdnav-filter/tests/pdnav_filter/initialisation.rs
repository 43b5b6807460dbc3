//! The three ways to start: TLIO's reset from a reference at the first update, and its
//! initialisation from gravity with the position and velocity reset at the first update.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pdnav_filter::{
    run, EkfConfig, ImuSample, Initialization, LocalWindow, Measurement, MeasurementSource,
    ReferenceTrajectory, Result, UpdateOutcome,
};

use pdnav_core::trajectory::yaw;

use crate::support::{at_heading, constant_imu, gravity_in_body, TruthSource, G};

#[test]
fn a_reference_start_is_reset_from_the_reference_at_the_first_update() {
    // Constant velocity, but the reference's first sample says "at rest": the filter starts at
    // rest and stands still for the first second; the reset at the first update (t = 1 s) puts
    // every clone and the state back on the reference, which the updates then keep.
    let q = UnitQuaternion::from_euler_angles(0.05, 0.1, -0.4);
    let v = Vector3::new(0.9, 0.3, 0.0);
    let samples = constant_imu(8.0, 100.0, Vector3::zeros(), gravity_in_body(&q));
    let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
    let mut velocity = vec![v; t.len()];
    velocity[0] = Vector3::zeros();
    let reference = ReferenceTrajectory::new(
        t.clone(),
        vec![q; t.len()],
        t.iter().map(|&t| v * t).collect(),
        velocity,
    )
    .unwrap();
    let init = Initialization::Reference {
        reference,
        gyro_bias: Vector3::zeros(),
        accel_bias: Vector3::zeros(),
    };
    let mut source = TruthSource::new(at_heading(yaw(&q), |t| v * t), 0.01, 100.0);
    let track = run(&samples, &init, &EkfConfig::default(), &mut source).unwrap();
    let before = &track.points[99];
    assert!((before.t - 0.99).abs() < 1e-12);
    assert!(before.position.norm() < 1e-12 && before.velocity.norm() < 1e-12);
    for p in &track.points[100..] {
        assert!(
            (p.position - v * p.t).norm() < 1e-9,
            "t {}: {:?}",
            p.t,
            p.position
        );
        assert!(
            (p.velocity - v).norm() < 1e-9,
            "t {}: {:?}",
            p.t,
            p.velocity
        );
    }
}

/// Skips the first window, then says "1 m/s along the heading of clone i".
struct FirstSkipped {
    calls: usize,
}

impl MeasurementSource for FirstSkipped {
    fn window_seconds(&self) -> f64 {
        1.0
    }
    fn sample_rate_hz(&self) -> f64 {
        100.0
    }
    fn measure(&mut self, _: &LocalWindow) -> Result<Option<Measurement>> {
        self.calls += 1;
        Ok((self.calls > 1).then(|| Measurement {
            displacement: Vector3::x(),
            covariance: Matrix3::identity() * 1e-4,
        }))
    }
}

#[test]
fn a_gravity_start_levels_the_imu_and_zeroes_position_and_velocity_at_the_first_update() {
    // A tilted device at rest at t = 0 that then accelerates at 0.5 m/s² along world x for 1 s
    // and moves on at constant velocity.
    let q = UnitQuaternion::from_euler_angles(0.25, -0.15, 2.0);
    let a = Vector3::new(0.5, 0.0, 0.0);
    let samples: Vec<ImuSample> = (0..=300)
        .map(|k| ImuSample {
            t: k as f64 / 100.0,
            gyro: Vector3::zeros(),
            acc: q.inverse()
                * (Vector3::new(0.0, 0.0, G)
                    + if (1..=100).contains(&k) {
                        a
                    } else {
                        Vector3::zeros()
                    }),
        })
        .collect();
    let init = Initialization::Gravity {
        gyro_bias: Vector3::zeros(),
        accel_bias: Vector3::zeros(),
    };
    let mut source = FirstSkipped { calls: 0 };
    let track = run(&samples, &init, &EkfConfig::default(), &mut source).unwrap();
    // The start maps the resting accelerometer onto +z: the true tilt, an arbitrary yaw.
    let first = &track.points[0];
    let up = first.orientation * samples[0].acc.normalize();
    assert!((up - Vector3::z()).norm() < 1e-12, "{up:?}");
    let tilt_err = (first.orientation.inverse() * Vector3::z() - q.inverse() * Vector3::z()).norm();
    assert!(tilt_err < 1e-12);
    // Before the first update the filter integrates the push: ½ a t² at 0.99 s, level.
    let before = &track.points[99];
    assert!(
        (before.position.norm() - 0.5 * 0.5 * 0.99 * 0.99).abs() < 1e-9,
        "{:?}",
        before.position
    );
    assert!(before.position.z.abs() < 1e-9);
    // At t = 1 s the first update resets p and v (it has no measurement, so nothing else moves).
    assert_eq!(track.updates[0].outcome, UpdateOutcome::NoMeasurement);
    let reset = &track.points[100];
    assert!((reset.t - 1.0).abs() < 1e-12);
    assert_eq!(
        (reset.position, reset.velocity),
        (Vector3::zeros(), Vector3::zeros())
    );
    // Clones every 50 ms from 1.05 s to 3 s are all measured.
    assert_eq!(track.counters().applied, 40);
}
