//! Motions with a closed-form answer, measured exactly: the filter must reproduce them to
//! rounding, and its covariance must stay symmetric positive definite and bounded.

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_filter::{run, Block, EkfConfig, Initialization, NavState};

use pdnav_core::trajectory::yaw;

use crate::support::{at_heading, constant_imu, gravity_in_body, TruthSource, G};

#[test]
fn constant_velocity_follows_p0_plus_vt() {
    // Tilted and turned, so that the local frame's yaw removal is exercised; 200 Hz raw IMU for
    // a 100 Hz source, so that its windows are interpolated.
    let q = UnitQuaternion::from_euler_angles(0.17, -0.09, 0.7);
    let (p0, v) = (Vector3::new(1.0, 2.0, 0.5), Vector3::new(1.2, -0.5, 0.1));
    let samples = constant_imu(30.0, 200.0, Vector3::zeros(), gravity_in_body(&q));
    let init = Initialization::State(NavState {
        position: p0,
        velocity: v,
        ..NavState::at_rest(q)
    });
    let mut source = TruthSource::new(at_heading(yaw(&q), |t| p0 + v * t), 0.01, 100.0);
    let track = run(&samples, &init, &EkfConfig::default(), &mut source).unwrap();

    assert_eq!(track.points.len(), samples.len());
    let mut max_p_err: f64 = 0.0;
    let mut max_v_err: f64 = 0.0;
    for p in &track.points {
        max_p_err = max_p_err.max((p.position - (p0 + v * p.t)).norm());
        max_v_err = max_v_err.max((p.velocity - v).norm());
        assert!(p.orientation.angle_to(&q) < 1e-12, "t {}", p.t);
        assert!(
            p.variance.iter().all(|s| s.is_finite() && *s > 0.0),
            "t {}",
            p.t
        );
    }
    assert!(max_p_err < 1e-10, "position error {max_p_err:e} m");
    assert!(max_v_err < 1e-11, "velocity error {max_v_err:e} m/s");

    // One update per clone from t = 1 s: 20 clones a second for 29 s, plus the one at 1 s.
    let c = track.counters();
    assert_eq!(
        (c.applied, c.rejected_by_gate, c.singular),
        (29 * 20 + 1, 0, 0)
    );
    assert!(track.updates.iter().all(|u| u.chi2.unwrap() < 1e-12));

    // The covariance: symmetric positive definite at the end, bounded all along. Velocity is
    // observed by the displacements and settles; absolute position is not, and random-walks by
    // about √(10)·1 cm per 1 s window.
    // The newest clone was taken at the last sample, so it *is* the evolving pose and the joint
    // covariance is singular along their difference: positive semi-definite, with the evolving
    // block and the clones on their own positive definite.
    let p = &track.final_covariance;
    assert_eq!(p.nrows(), 6 * 20 + 15);
    let asym = (p - p.transpose()).amax();
    assert!(asym <= 1e-12 * p.amax(), "asymmetry {asym:e}");
    let eigen = p.clone().symmetric_eigen().eigenvalues;
    assert!(
        eigen.min() > -1e-12 * eigen.max(),
        "eigenvalues down to {:e}",
        eigen.min()
    );
    let e = p.nrows() - 15;
    assert!(p.view((e, e), (15, 15)).clone_owned().cholesky().is_some());
    assert!(p.view((0, 0), (e, e)).clone_owned().cholesky().is_some());
    // After 5 s: velocity and tilt are observed and settle; yaw is not and only grows with the
    // gyro noise (the velocity's cross-track σ with it, |v|·σ_yaw).
    for p in track.points.iter().filter(|p| p.t > 5.0) {
        let (v_std, att_std) = (p.std(Block::Velocity), p.std(Block::Attitude));
        assert!(v_std.max() < 0.03, "t {}: velocity σ {v_std:?}", p.t);
        assert!(
            att_std.x.max(att_std.y) < 1.0_f64.to_radians(),
            "t {}: tilt σ {att_std:?}",
            p.t
        );
        assert!(
            att_std.z < 0.6_f64.to_radians(),
            "t {}: yaw σ {att_std:?}",
            p.t
        );
    }
    // Position: σ_v = 1 m/s until the first update at 1 s, then a slow random walk.
    let sigma_p = |from: f64| {
        track
            .points
            .iter()
            .filter(|p| p.t >= from)
            .map(|p| p.std(Block::Position).max())
            .fold(0.0, f64::max)
    };
    let (all, after) = (sigma_p(0.0), sigma_p(1.0));
    assert!(
        all < 1.0 && after < 0.2,
        "position σ reached {all} m, {after} m after 1 s"
    );
}

#[test]
fn a_pure_turn_about_z_matches_the_closed_form_rotation_and_stays_put() {
    // A rolled device turning about world z at 0.5 rad/s: R(t) = R_z(ωt) R_tilt, so the body
    // reads the constant rate R_tiltᵀ (0, 0, ω) and the constant specific force R_tiltᵀ (0, 0, g).
    let omega = 0.5;
    let tilt = UnitQuaternion::from_euler_angles(0.35, 0.0, 0.0);
    let p0 = Vector3::new(-3.0, 4.0, 1.5);
    let gyro = tilt.inverse() * Vector3::new(0.0, 0.0, omega);
    let samples = constant_imu(20.0, 100.0, gyro, gravity_in_body(&tilt));
    let init = Initialization::State(NavState {
        position: p0,
        ..NavState::at_rest(tilt)
    });
    let mut source = TruthSource::new(|_, _| Vector3::zeros(), 0.01, 100.0);
    let track = run(&samples, &init, &EkfConfig::default(), &mut source).unwrap();

    for p in &track.points {
        let want = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), omega * p.t) * tilt;
        assert!(
            p.orientation.angle_to(&want) < 1e-11,
            "t {}: {}",
            p.t,
            p.orientation.angle_to(&want)
        );
        assert!(
            (p.position - p0).norm() < 1e-11,
            "t {}: {:?}",
            p.t,
            p.position
        );
    }
    assert_eq!(track.counters().applied, 19 * 20 + 1);
    // In the local frame (gravity-aligned, yaw of clone i removed), the turning device shows
    // the rate on z and gravity on z, whatever its heading; the yaw removed is clone i's.
    for w in &source.windows {
        assert_eq!(w.len(), 100);
        let heading = omega * w.t_i;
        let yaw_err = (w.yaw_i - heading + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        assert!(yaw_err.abs() < 1e-9, "window at {}: yaw {}", w.t_i, w.yaw_i);
        for (g, a) in w.gyro.iter().zip(&w.acc) {
            assert!(
                (g - Vector3::new(0.0, 0.0, omega)).norm() < 1e-9,
                "gyro {g:?}"
            );
            assert!((a - Vector3::new(0.0, 0.0, G)).norm() < 1e-9, "acc {a:?}");
        }
    }
}
