//! Bridging long ground-truth dropouts (a motion-capture system losing its rigid body for a
//! second or more) with the IMU, on the recording's grid.
//!
//! Interpolation between the poses either side of a dropout is fine for a fraction of a second,
//! but a hand-held rig turns and sways within one: slerp holds the rate constant and the chord
//! cuts the corners. Over each run of flagged samples, between the good samples `a − 1` and `b`:
//!
//! * **orientations** are propagated with the gyro from the good pose before and the remaining
//!   mismatch with the good pose after is spread linearly over the run (`glitch::bridge`, as
//!   for OxIOD's marker swaps). The gyro bias is the median of `ω_gt − ω_gyro` over the good
//!   samples (the ground truth is the IMU's own pose, so no rotation is fitted);
//! * **positions** follow the world-frame acceleration `R f − ḡ` (`ḡ`: the mean world-frame
//!   specific force of the good samples, gravity plus any constant bias) integrated twice from
//!   the good samples before, plus the cubic in time fitted (least squares) to the difference
//!   between the ground truth and that integral over [`FIT_SAMPLES`] good samples on each side:
//!   position and velocity meet the ground truth at both ends, and a constant or linearly
//!   drifting acceleration error is removed. What the cubic leaves at the two end samples (the
//!   motion capture's noise, millimetres) is spread linearly over the dropout, so the ends meet
//!   exactly. Fitting the difference, not the positions alone, lets the IMU carry the steps'
//!   accelerations through the fit windows too.
//!
//! The bridged poses are ground truth no more: the loader reports them (a
//! `ground-truth-dropout` repair) and docs/DATA.md gives their measured accuracy.

use nalgebra::{Matrix4, UnitQuaternion, Vector3, Vector4};

use super::glitch;
use super::imu_to_body::body_rate;
use super::repair::flagged_runs;

/// Good samples on each side of a dropout that the position correction is fitted to (0.2 s at
/// 100 Hz: the position and velocity there, with the motion capture's noise averaged).
pub(crate) const FIT_SAMPLES: usize = 20;
/// Fewest good samples on each side for the cubic fit; with fewer the correction is the straight
/// line through the two ends.
pub(crate) const MIN_FIT_SIDE: usize = 3;

/// Replaces the flagged orientations and positions (device -> world, on times `t`) by the
/// IMU-aided bridge of the module docs, from the device-frame specific force `accel` and
/// angular rate `gyro` on the same times. Runs touching either end are left as they are (the
/// loader starts and ends the recording on good samples). Returns the gyro bias used (rad/s).
pub(crate) fn bridge(
    t: &[f64],
    position: &mut [Vector3<f64>],
    orientation: &mut [UnitQuaternion<f64>],
    accel: &[Vector3<f64>],
    gyro: &[Vector3<f64>],
    flagged: &[bool],
) -> pdnav_core::Result<Vector3<f64>> {
    let n = t.len();
    if [
        position.len(),
        orientation.len(),
        accel.len(),
        gyro.len(),
        flagged.len(),
    ]
    .iter()
    .any(|&len| len != n)
    {
        return Err(pdnav_core::Error::invalid(
            "dropout bridge: times, poses, IMU samples and flags differ in length",
        ));
    }
    if !flagged.contains(&true) {
        return Ok(Vector3::zeros());
    }
    let bias = gyro_bias(t, orientation, gyro, flagged)?;
    let predicted: Vec<Vector3<f64>> = gyro.iter().map(|w| w + bias).collect();
    glitch::bridge(t, orientation, flagged, &predicted);

    let world: Vec<Vector3<f64>> = orientation.iter().zip(accel).map(|(q, f)| q * f).collect();
    let good: Vec<&Vector3<f64>> = world
        .iter()
        .zip(flagged)
        .filter(|(_, f)| !**f)
        .map(|(w, _)| w)
        .collect();
    let gravity: Vector3<f64> = good.iter().copied().sum::<Vector3<f64>>() / good.len() as f64;
    let acc: Vec<Vector3<f64>> = world.iter().map(|f| f - gravity).collect();
    for run in flagged_runs(flagged) {
        if run.start == 0 || run.end == n {
            continue;
        }
        bridge_positions(t, position, &acc, flagged, run.start - 1, run.end);
    }
    Ok(bias)
}

/// The median, per axis, of the ground truth's body rate minus the gyro over the samples whose
/// central difference touches no flagged sample.
fn gyro_bias(
    t: &[f64],
    orientation: &[UnitQuaternion<f64>],
    gyro: &[Vector3<f64>],
    flagged: &[bool],
) -> pdnav_core::Result<Vector3<f64>> {
    let rate = body_rate(orientation, t)?;
    let n = t.len();
    let clean = |k: usize| !flagged[k.saturating_sub(1)..(k + 2).min(n)].contains(&true);
    let diffs: Vec<Vector3<f64>> = (0..n)
        .filter(|&k| clean(k))
        .map(|k| rate[k] - gyro[k])
        .collect();
    if diffs.is_empty() {
        return Ok(Vector3::zeros());
    }
    Ok(Vector3::from_fn(|axis, _| {
        median(diffs.iter().map(|d| d[axis]).collect())
    }))
}

fn median(mut x: Vec<f64>) -> f64 {
    let mid = x.len() / 2;
    *x.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Bridges the positions strictly between the good samples `i0` and `b`: the acceleration
/// integrated twice over the dropout and [`FIT_SAMPLES`] good samples either side, plus the
/// cubic in time fitted (least squares) to the difference between the good positions and that
/// integral on both sides, plus the linear correction that makes the ends meet exactly.
fn bridge_positions(
    t: &[f64],
    p: &mut [Vector3<f64>],
    acc: &[Vector3<f64>],
    flagged: &[bool],
    i0: usize,
    b: usize,
) {
    let side = |range: &mut dyn Iterator<Item = usize>| -> Vec<usize> {
        range
            .take_while(|&k| !flagged[k])
            .take(FIT_SAMPLES)
            .collect()
    };
    let before = side(&mut (0..=i0).rev());
    let after = side(&mut (b..t.len()));
    let (lo, hi) = (
        before.last().copied().unwrap_or(i0),
        after.last().copied().unwrap_or(b),
    );
    // Twice-integrated acceleration from rest at `lo` (trapezoids).
    let mut integrated = Vec::with_capacity(hi - lo + 1);
    let (mut pos, mut vel) = (Vector3::zeros(), Vector3::zeros());
    integrated.push(pos);
    for k in lo..hi {
        let dt = t[k + 1] - t[k];
        let next = vel + 0.5 * (acc[k] + acc[k + 1]) * dt;
        pos += 0.5 * (vel + next) * dt;
        vel = next;
        integrated.push(pos);
    }
    let inertial = |k: usize| integrated[k - lo];
    let span = t[b] - t[i0];
    let s = |k: usize| (t[k] - t[i0]) / span;
    let correction = fit_cubic(
        before
            .iter()
            .chain(&after)
            .map(|&k| (s(k), p[k] - inertial(k))),
        before.len().min(after.len()) >= MIN_FIT_SIDE,
    )
    .unwrap_or_else(|| {
        // Too few good samples either side for the cubic: the straight line through the ends.
        let (y0, y1) = (p[i0] - inertial(i0), p[b] - inertial(b));
        [y0, y1 - y0, Vector3::zeros(), Vector3::zeros()]
    });
    let model = |k: usize| {
        let x = s(k);
        inertial(k)
            + correction[0]
            + correction[1] * x
            + correction[2] * x * x
            + correction[3] * x * x * x
    };
    let (r0, r1) = (p[i0] - model(i0), p[b] - model(b));
    for (k, pk) in p.iter_mut().enumerate().take(b).skip(i0 + 1) {
        *pk = model(k) + r0 + (r1 - r0) * s(k);
    }
}

/// The cubic `c0 + c1 x + c2 x² + c3 x³` (per axis) fitting `(x, y)` by least squares, or `None`
/// when `enough` is false or the points do not determine it.
fn fit_cubic(
    points: impl Iterator<Item = (f64, Vector3<f64>)>,
    enough: bool,
) -> Option<[Vector3<f64>; 4]> {
    if !enough {
        return None;
    }
    let mut normal = Matrix4::zeros();
    let mut rhs = [Vector3::zeros(); 4];
    for (x, y) in points {
        let basis = Vector4::new(1.0, x, x * x, x * x * x);
        normal += basis * basis.transpose();
        for (j, r) in rhs.iter_mut().enumerate() {
            *r += basis[j] * y;
        }
    }
    let inverse = normal.try_inverse()?;
    Some(std::array::from_fn(|i| {
        (0..4).map(|j| inverse[(i, j)] * rhs[j]).sum()
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use pdnav_core::geometry::{integrate_angular_velocity, AngularVelocityFrame};

    /// A swaying, turning walk: positions, device -> world orientations, and the IMU that sees
    /// them (specific force = R⁻¹ (a + g ẑ), gyro = body rate).
    #[allow(clippy::type_complexity)]
    fn walk(
        t: &[f64],
    ) -> (
        Vec<Vector3<f64>>,
        Vec<UnitQuaternion<f64>>,
        Vec<Vector3<f64>>,
        Vec<Vector3<f64>>,
    ) {
        let w = 2.0 * std::f64::consts::PI * 1.8;
        let pos = |s: f64| {
            Vector3::new(
                1.2 * s + 0.05 * (w * s).sin(),
                0.8 * (0.4 * s).sin(),
                1.2 + 0.03 * (2.0 * w * s).cos(),
            )
        };
        let acc = |s: f64| {
            Vector3::new(
                -0.05 * w * w * (w * s).sin(),
                -0.8 * 0.16 * (0.4 * s).sin(),
                -0.03 * 4.0 * w * w * (2.0 * w * s).cos(),
            )
        };
        let body = |s: f64| {
            Vector3::new(
                0.6 * (w * s).sin(),
                0.4 * (0.5 * w * s + 0.3).cos(),
                0.5 + 0.3 * (0.7 * s).sin(),
            )
        };
        let dt = t[1] - t[0];
        // Rates integrated at the midpoints, so that the samples' central differences agree.
        let mid: Vec<_> = t.iter().map(|&s| body(s + 0.5 * dt)).collect();
        let q = integrate_angular_velocity(
            &mid,
            dt,
            UnitQuaternion::identity(),
            AngularVelocityFrame::Body,
        );
        let p: Vec<_> = t.iter().map(|&s| pos(s)).collect();
        let f: Vec<_> = t
            .iter()
            .zip(&q)
            .map(|(&s, q)| q.inverse_transform_vector(&(acc(s) + Vector3::new(0.0, 0.0, 9.81))))
            .collect();
        let g: Vec<_> = t.iter().map(|&s| body(s)).collect();
        (p, q, f, g)
    }

    #[test]
    fn a_two_second_dropout_is_bridged_far_better_than_by_interpolation() {
        let dt = 0.01;
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * dt).collect();
        let (truth_p, truth_q, f, mut gyro) = walk(&t);
        // A gyro bias the bridge must estimate, and an accelerometer bias the cubic removes.
        let bias = Vector3::new(0.01, -0.02, 0.015);
        gyro.iter_mut().for_each(|w| *w -= bias);
        let f: Vec<_> = f
            .iter()
            .map(|v| v + Vector3::new(0.05, -0.03, 0.02))
            .collect();
        let mut flagged = vec![false; t.len()];
        flagged[400..600].fill(true);
        let (mut p, mut q) = (truth_p.clone(), truth_q.clone());
        crate::loaders::repair::fill_vec3(&t, &mut p, &flagged).unwrap();
        crate::loaders::repair::fill_quat(&t, &mut q, &flagged).unwrap();
        let (linear_p, slerp_q) = (p.clone(), q.clone());
        let found = bridge(&t, &mut p, &mut q, &f, &gyro, &flagged).unwrap();
        assert!((found - bias).norm() < 2e-3, "{found}");
        let worst = |a: &[Vector3<f64>]| {
            (400..600)
                .map(|k| (a[k] - truth_p[k]).norm())
                .fold(0.0, f64::max)
        };
        let worst_q = |a: &[UnitQuaternion<f64>]| {
            (400..600)
                .map(|k| a[k].angle_to(&truth_q[k]))
                .fold(0.0, f64::max)
        };
        assert!(worst(&p) < 0.005, "bridged {} m", worst(&p));
        assert!(worst(&linear_p) > 0.05, "linear {} m", worst(&linear_p));
        assert!(worst_q(&q) < 0.002, "bridged {} rad", worst_q(&q));
        assert!(worst_q(&slerp_q) > 0.1, "slerp {} rad", worst_q(&slerp_q));
        // Outside the dropout nothing changes.
        assert!((0..400)
            .chain(600..1000)
            .all(|k| p[k] == truth_p[k] && q[k] == truth_q[k]));
    }

    #[test]
    fn nothing_flagged_changes_nothing_and_lengths_must_agree() {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.01).collect();
        let (mut p, mut q, f, g) = walk(&t);
        let (p0, q0) = (p.clone(), q.clone());
        let b = bridge(&t, &mut p, &mut q, &f, &g, &[false; 50]).unwrap();
        assert_eq!((b, p, q), (Vector3::zeros(), p0, q0));
        let (mut p, mut q, f, g) = walk(&t);
        assert!(bridge(&t, &mut p, &mut q, &f, &g, &[false; 49]).is_err());
    }

    #[test]
    fn the_cubic_fit_is_exact_on_a_cubic_and_refuses_too_few_points() {
        let c = [
            Vector3::new(1.0, -2.0, 0.5),
            Vector3::new(0.3, 0.0, -1.0),
            Vector3::new(-0.7, 2.0, 0.0),
            Vector3::new(0.2, 0.1, 3.0),
        ];
        let y = |x: f64| c[0] + c[1] * x + c[2] * x * x + c[3] * x * x * x;
        let xs = [-0.2, -0.1, 0.0, 1.0, 1.1, 1.2];
        let fit = fit_cubic(xs.iter().map(|&x| (x, y(x))), true).unwrap();
        for (a, b) in fit.iter().zip(&c) {
            assert!((a - b).norm() < 1e-9, "{a} vs {b}");
        }
        assert!(fit_cubic(xs.iter().map(|&x| (x, y(x))), false).is_none());
        assert!(fit_cubic([(0.0, y(0.0)), (1.0, y(1.0))].into_iter(), true).is_none());
    }
}
