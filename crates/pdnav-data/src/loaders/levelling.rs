//! Levelling a ground-truth world: the rotation that turns the mean world-frame specific force
//! of a recording onto +z.
//!
//! A motion-capture world whose z axis is not exactly gravity's turns part of gravity into a
//! constant horizontal specific force in every window rotated with the ground truth (OxIOD's
//! Vicon world: about 0.7°, −0.12 m/s² on x in every recording), which no phone's own attitude
//! has. Over a whole recording the kinematic acceleration averages to (v_end − v_start) / T ≈ 0,
//! so the mean world specific force is gravity in the ground truth's world, and the rotation
//! that carries it onto +z levels that world.

use nalgebra::{UnitQuaternion, Vector3};

/// The levelling rotation for specific force `f_device` rotated by `device_to_world`, and the
/// angle it turns (rad). The identity for an empty or degenerate series.
pub fn levelling(
    device_to_world: &[UnitQuaternion<f64>],
    f_device: &[Vector3<f64>],
) -> UnitQuaternion<f64> {
    let sum: Vector3<f64> = device_to_world
        .iter()
        .zip(f_device)
        .map(|(q, f)| q * f)
        .sum();
    if sum.norm() == 0.0 {
        return UnitQuaternion::identity();
    }
    UnitQuaternion::rotation_between(&sum, &Vector3::z()).unwrap_or_else(UnitQuaternion::identity)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tilted_world_is_levelled_and_a_level_one_left_alone() {
        // Gravity seen in a world tilted by 0.7° about y, by a device turning about z.
        let tilt = UnitQuaternion::from_euler_angles(0.0, 0.7f64.to_radians(), 0.0);
        let n = 360;
        let qs: Vec<UnitQuaternion<f64>> = (0..n)
            .map(|k| tilt * UnitQuaternion::from_euler_angles(0.0, 0.0, (k as f64).to_radians()))
            .collect();
        let f: Vec<Vector3<f64>> = qs
            .iter()
            .map(|q| q.inverse() * (tilt * Vector3::new(0.0, 0.0, 9.81)))
            .collect();
        let l = levelling(&qs, &f);
        assert!((l.angle().to_degrees() - 0.7).abs() < 1e-9);
        for (q, f) in qs.iter().zip(&f) {
            let w = l * q * f;
            assert!(w.x.abs() < 1e-9 && w.y.abs() < 1e-9, "{w:?}");
        }
        let level: Vec<UnitQuaternion<f64>> = vec![UnitQuaternion::identity(); 3];
        let g = vec![Vector3::new(0.0, 0.0, 9.81); 3];
        assert!(levelling(&level, &g).angle() < 1e-12);
        assert_eq!(levelling(&[], &[]), UnitQuaternion::identity());
    }
}
