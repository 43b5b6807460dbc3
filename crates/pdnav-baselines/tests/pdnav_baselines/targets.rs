//! Targets built from dense labels against values computed by hand.

use approx::assert_relative_eq;
use burn::prelude::*;
use burn::tensor::TensorData;
use pdnav_baselines::{integrate_rotation, polar_chords, Target, TargetKind};

use crate::support::{error, values};

/// (1, 3, T) labels from the x, y, z series.
fn labels(x: &[f32], y: &[f32], z: &[f32]) -> Tensor<3> {
    let data: Vec<f32> = [x, y, z].concat();
    Tensor::from_data(TensorData::new(data, [1, 3, x.len()]), &Device::flex())
}

fn constant(v: [f32; 3], t: usize) -> Tensor<3> {
    labels(&vec![v[0]; t], &vec![v[1]; t], &vec![v[2]; t])
}

fn window(target: Target) -> Vec<f32> {
    match target {
        Target::Window(v) => values(v),
        other => panic!("not a window target: {other:?}"),
    }
}

#[test]
fn window_targets_average_or_integrate_the_velocity() {
    let v = labels(&[1.0, 2.0, 3.0, 4.0], &[0.0, 0.0, 0.0, 4.0], &[9.0; 4]);
    let mean = TargetKind::MeanHorizontalVelocity
        .build(v.clone(), None, 2.0)
        .unwrap();
    assert_eq!(window(mean), [2.5, 1.0]);
    // Σ v·dt at 2 Hz: (10, 4, 36) · 0.5.
    let d = TargetKind::Displacement
        .build(v.clone(), None, 2.0)
        .unwrap();
    assert_eq!(window(d), [5.0, 2.0, 18.0]);
    let Target::Dense(dense) = TargetKind::DenseVelocity { dims: 2 }
        .build(v, None, 2.0)
        .unwrap()
    else {
        panic!("dense");
    };
    assert_eq!(values(dense), [1.0, 2.0, 3.0, 4.0, 0.0, 0.0, 0.0, 4.0]);
}

#[test]
fn the_polar_target_measures_the_central_chord_and_its_turn() {
    // T = 30, stride 10 at 10 Hz: chord over samples 10..20, the one before over 0..10.
    // East at 1 m/s, then north at 2 m/s: Δl = 2 m, Δψ = +90°.
    let mut x = vec![1.0; 10];
    x.extend([0.0; 20]);
    let mut y = vec![0.0; 10];
    y.extend([2.0; 20]);
    let polar = polar_chords(labels(&x, &y, &[0.0; 30]), 10, 10.0).unwrap();
    let p = values(polar);
    assert_relative_eq!(p[0], 2.0, epsilon = 1e-5);
    assert_relative_eq!(p[1], std::f32::consts::FRAC_PI_2, epsilon = 1e-5);
    // Heading 135° then −135°: the raw difference −270° wraps to +90°.
    let x = vec![-1.0; 30];
    let mut y = vec![1.0; 10];
    y.extend([-1.0; 20]);
    let p = values(polar_chords(labels(&x, &y, &[0.0; 30]), 10, 10.0).unwrap());
    assert_relative_eq!(p[0], 2f32.sqrt(), epsilon = 1e-5);
    assert_relative_eq!(p[1], std::f32::consts::FRAC_PI_2, epsilon = 1e-5);
    let e = error(polar_chords(constant([1.0, 0.0, 0.0], 25), 10, 10.0));
    assert!(e.contains("windows of 25 samples"), "{e}");
}

/// The rotation angle of a unit quaternion.
fn angle(q: &[f32]) -> f64 {
    2.0 * f64::from(q[0].abs()).min(1.0).acos()
}

#[test]
fn rotations_compose_world_increments_and_the_pd_bug_is_reproduced() {
    // ω_z = 0.1 rad/s for 1 s at 100 Hz: 0.1 rad about z.
    let omega = constant([0.0, 0.0, 0.1], 100);
    let q = values(integrate_rotation(omega.clone(), 100.0, false).unwrap());
    for (got, want) in q.iter().zip([0.05f32.cos(), 0.0, 0.0, 0.05f32.sin()]) {
        assert_relative_eq!(*got, want, epsilon = 1e-6);
    }
    // PD's integrator turns the same input into 2.57 rad (§2.3).
    let bugged = values(integrate_rotation(omega, 100.0, true).unwrap());
    assert!((angle(&bugged) - 2.57).abs() < 0.01, "{bugged:?}");
    assert_eq!((bugged[1], bugged[2]), (0.0, 0.0));

    // 90° about x, then 90° about z (1 Hz, 2 samples): world increments compose on the left,
    // q = q_z ⊗ q_x = (½, ½, ½, ½), not q_x ⊗ q_z = (½, ½, −½, ½).
    let half_turn = std::f32::consts::FRAC_PI_2;
    let omega = labels(&[half_turn, 0.0], &[0.0, 0.0], &[0.0, half_turn]);
    let q = values(integrate_rotation(omega, 1.0, false).unwrap());
    for (got, want) in q.iter().zip([0.5, 0.5, 0.5, 0.5]) {
        assert_relative_eq!(*got, want, epsilon = 1e-6);
    }
    // At rest: the identity.
    let rest = values(integrate_rotation(constant([0.0; 3], 10), 100.0, false).unwrap());
    assert_eq!(rest, [1.0, 0.0, 0.0, 0.0]);
}

#[test]
fn the_pose_target_needs_matching_angular_velocity() {
    let kind = TargetKind::DisplacementRotation { pd_quat_bug: false };
    let v = constant([1.0, 0.0, 0.0], 100);
    let e = error(kind.build(v.clone(), None, 100.0));
    assert!(e.contains("needs angular-velocity labels"), "{e}");
    let e = error(kind.build(v.clone(), Some(constant([0.0; 3], 50)), 100.0));
    assert!(
        e.contains("angular-velocity labels") && e.contains("[1, 3, 50]"),
        "{e}"
    );
    let Target::Pose {
        displacement,
        rotation,
    } = kind.build(v, Some(constant([0.0; 3], 100)), 100.0).unwrap()
    else {
        panic!("pose");
    };
    assert_eq!(values(displacement), [1.0, 0.0, 0.0]);
    assert_eq!(values(rotation), [1.0, 0.0, 0.0, 0.0]);
    let e = error(TargetKind::Displacement.build(
        Tensor::zeros([2, 6, 100], &Device::flex()),
        None,
        100.0,
    ));
    assert!(
        e.contains("(B ≥ 1, 3, T ≥ 1)") && e.contains("[2, 6, 100]"),
        "{e}"
    );
}
