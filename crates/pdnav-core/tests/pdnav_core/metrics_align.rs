//! Alignment: closed-form cases and evo's Umeyama on a reflection case.

use approx::assert_relative_eq;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use pdnav_core::geometry::align::{
    align_position_yaw, align_trajectory, umeyama, Alignment, Similarity,
};
use pdnav_core::trajectory::Trajectory;
use pdnav_core::Error;
use serde_json::Value;

/// A wiggly, non-planar 3D path with orientations.
fn path(n: usize) -> Trajectory {
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.1).collect();
    let p = t
        .iter()
        .map(|&s| {
            Vector3::new(
                s.cos() * 3.0 + 0.1 * s,
                (0.7 * s).sin() * 2.0,
                0.5 * (0.3 * s).sin() + 0.05 * s,
            )
        })
        .collect();
    let q = t
        .iter()
        .map(|&s| UnitQuaternion::from_euler_angles(0.1 * s.sin(), 0.2 * (0.5 * s).cos(), 0.4 * s))
        .collect();
    Trajectory::new(t, p, Some(q)).unwrap()
}

fn moved(tr: &Trajectory, sim: &Similarity) -> Trajectory {
    sim.apply(tr)
}

fn max_position_error(a: &Trajectory, b: &Trajectory) -> f64 {
    a.p.iter()
        .zip(&b.p)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
}

fn max_rotation_error(a: &Trajectory, b: &Trajectory) -> f64 {
    let (qa, qb) = (a.q.as_ref().unwrap(), b.q.as_ref().unwrap());
    qa.iter()
        .zip(qb)
        .map(|(x, y)| x.angle_to(y))
        .fold(0.0, f64::max)
}

fn rigid() -> Similarity {
    Similarity {
        rotation: UnitQuaternion::from_euler_angles(0.3, -0.5, 2.0),
        translation: Vector3::new(4.0, -1.0, 2.5),
        scale: 1.0,
    }
}

#[test]
fn se3_undoes_a_rigid_motion_exactly() {
    let gt = path(200);
    let est = moved(&gt, &rigid());
    let (aligned, sim) = align_trajectory(&gt, &est, Alignment::Se3).unwrap();
    assert!(max_position_error(&aligned, &gt) < 1e-10);
    assert!(max_rotation_error(&aligned, &gt) < 1e-10);
    assert_relative_eq!(sim.scale, 1.0);
    assert!(sim.rotation.angle_to(&rigid().rotation.inverse()) < 1e-10);
}

#[test]
fn sim3_recovers_a_scale() {
    let gt = path(200);
    let truth = Similarity {
        scale: 2.5,
        ..rigid()
    };
    let est = moved(&gt, &truth);
    let (aligned, sim) = align_trajectory(&gt, &est, Alignment::Sim3).unwrap();
    assert_relative_eq!(sim.scale, 1.0 / 2.5, epsilon = 1e-12);
    assert!(max_position_error(&aligned, &gt) < 1e-9);
    // SE(3) cannot absorb the scale.
    let (se3, _) = align_trajectory(&gt, &est, Alignment::Se3).unwrap();
    assert!(max_position_error(&se3, &gt) > 1.0);
}

#[test]
fn reflection_case_matches_evo_and_stays_a_rotation() {
    let fx: Value = serde_json::from_str(include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/metrics/umeyama_reflection.json"
    )))
    .unwrap();
    let pts = |k: &str| -> Vec<Vector3<f64>> {
        fx[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                Vector3::new(
                    p[0].as_f64().unwrap(),
                    p[1].as_f64().unwrap(),
                    p[2].as_f64().unwrap(),
                )
            })
            .collect()
    };
    let (gt, est) = (pts("gt"), pts("est"));
    for (key, with_scale) in [("se3", false), ("sim3", true)] {
        let want = &fx[key];
        let sim = umeyama(&est, &gt, with_scale).unwrap();
        let r = sim.rotation.to_rotation_matrix().into_inner();
        assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-12);
        let r_want = Matrix3::from_fn(|i, j| want["rotation"][i][j].as_f64().unwrap());
        assert!((r - r_want).abs().max() < 1e-10, "{key}: {r} vs {r_want}");
        let t_want = Vector3::from_fn(|i, _| want["translation"][i].as_f64().unwrap());
        assert!((sim.translation - t_want).norm() < 1e-10, "{key}");
        assert_relative_eq!(sim.scale, want["scale"].as_f64().unwrap(), epsilon = 1e-12);
        let rmse = (est
            .iter()
            .zip(&gt)
            .map(|(e, g)| (g - sim.transform_point(e)).norm_squared())
            .sum::<f64>()
            / gt.len() as f64)
            .sqrt();
        assert_relative_eq!(rmse, want["rmse"].as_f64().unwrap(), epsilon = 1e-10);
    }
}

#[test]
fn posyaw_recovers_a_yaw_and_translation() {
    let gt = path(150);
    let truth = Similarity {
        rotation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -2.4),
        translation: Vector3::new(-3.0, 7.0, 1.25),
        scale: 1.0,
    };
    let est = moved(&gt, &truth);
    let sim = align_position_yaw(&est.p, &gt.p).unwrap();
    assert!(sim.rotation.angle_to(&truth.rotation.inverse()) < 1e-12);
    let (aligned, _) = align_trajectory(&gt, &est, Alignment::PosYaw).unwrap();
    assert!(max_position_error(&aligned, &gt) < 1e-10);
    assert!(max_rotation_error(&aligned, &gt) < 1e-10);
    // A roll cannot be absorbed by a yaw-only alignment.
    let tilted = moved(
        &gt,
        &Similarity {
            rotation: UnitQuaternion::from_euler_angles(0.3, 0.0, 0.0),
            ..truth
        },
    );
    let (aligned, _) = align_trajectory(&gt, &tilted, Alignment::PosYaw).unwrap();
    assert!(max_position_error(&aligned, &gt) > 0.1);
}

#[test]
fn origin_alignments() {
    let gt = path(50);
    let est = moved(&gt, &rigid());
    let (o, sim) = align_trajectory(&gt, &est, Alignment::Origin).unwrap();
    assert!((o.p[0] - gt.p[0]).norm() < 1e-12);
    assert_eq!(sim.rotation, UnitQuaternion::identity());
    assert_eq!(o.q.as_ref().unwrap()[3], est.q.as_ref().unwrap()[3]);
    assert!(max_position_error(&o, &gt) > 1.0);
    // The full first pose undoes a rigid motion of the whole trajectory.
    let (op, _) = align_trajectory(&gt, &est, Alignment::OriginPose).unwrap();
    assert!(max_position_error(&op, &gt) < 1e-10);
    assert!(max_rotation_error(&op, &gt) < 1e-10);
    let none = align_trajectory(&gt, &est, Alignment::None).unwrap().0;
    assert_eq!(none, est);
}

#[test]
fn unusable_inputs_are_errors() {
    let gt = path(20);
    let mut no_q = gt.clone();
    no_q.q = None;
    let err = align_trajectory(&gt, &no_q, Alignment::OriginPose).unwrap_err();
    assert!(err.to_string().contains("orientations"), "{err}");
    let line: Vec<Vector3<f64>> = (0..10)
        .map(|i| Vector3::new(i as f64, 2.0 * i as f64, 0.0))
        .collect();
    assert!(matches!(
        umeyama(&line, &line, false),
        Err(Error::Invalid(_))
    ));
    let vertical: Vec<Vector3<f64>> = (0..10).map(|i| Vector3::new(1.0, 1.0, i as f64)).collect();
    assert!(align_position_yaw(&vertical, &vertical).is_err());
    assert!(umeyama(&line[..5], &line, true).is_err());
    assert!(align_trajectory(&gt, &gt.select(&[0, 1]), Alignment::Se3).is_err());
}
