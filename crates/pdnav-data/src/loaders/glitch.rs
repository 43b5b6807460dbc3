//! Finding motion-capture glitches: ground-truth samples that the gyro says cannot be right.
//!
//! Vicon loses or swaps markers now and then; the pose then jumps (often by half a turn) for 1 to
//! ~80 samples and jumps back. Both jumps are steps faster than any pedestrian turns, but the
//! samples in between look smooth, so a rate threshold alone finds only the edges. Here a tracked
//! orientation is propagated with the calibrated gyro and pulled gently towards each ground-truth
//! sample that agrees with it; a sample more than [`GLITCH_ANGLE_RAD`] away from the tracked
//! orientation, or whose position implies a speed above [`MAX_SPEED_M_S`] since the last good
//! sample, is a glitch and does not pull. The gentle pull (gain [`TRACKING_GAIN`] per sample)
//! removes gyro drift without letting a glitch that starts small capture the tracker.
//!
//! [`bridge`] repairs flagged orientations with the same calibrated gyro: across a run, the
//! orientation is propagated from the good sample before it and the remaining mismatch with the
//! good sample after it is spread linearly over the run. Slerp would instead hold the rate
//! constant across the run and lose the sway of the walk (≈1 rad/s in a 0.2 s run).

use nalgebra::{UnitQuaternion, Vector3};

/// Disagreement with the gyro-propagated orientation beyond which a sample is a glitch (rad):
/// between the smallest jumps of OxIOD's glitches and the largest disagreement of its good
/// samples.
pub(crate) const GLITCH_ANGLE_RAD: f64 = 0.1;

/// Fraction of the disagreement removed at each good sample (drift correction, ~0.2 s at 100 Hz).
pub(crate) const TRACKING_GAIN: f64 = 0.05;

/// Speed since the last good position above which a position is a glitch (m/s): far above a
/// running pedestrian, far below a marker swap (~100 m/s for a 1 m jump at 100 Hz).
pub(crate) const MAX_SPEED_M_S: f64 = 10.0;

/// Flags the glitched samples of ground-truth orientations `q` (body -> world) and positions `p`
/// at times `t`, given the body rate predicted from the gyro (`R ω_imu + b`). Tracking starts at
/// `start` (a sample known to be good); earlier samples are flagged.
pub(crate) fn detect(
    t: &[f64],
    q: &[UnitQuaternion<f64>],
    p: &[Vector3<f64>],
    predicted_body_rate: &[Vector3<f64>],
    start: usize,
) -> Vec<bool> {
    let n = q.len();
    let mut glitch = vec![true; n];
    if start >= n {
        return glitch;
    }
    glitch[start] = false;
    let mut tracked = q[start];
    let (mut last_p, mut last_t) = (p[start], t[start]);
    for k in start + 1..n {
        let step = 0.5 * (predicted_body_rate[k - 1] + predicted_body_rate[k]) * (t[k] - t[k - 1]);
        tracked *= UnitQuaternion::from_scaled_axis(step);
        let offset = (tracked.inverse() * q[k]).scaled_axis();
        let speed = (p[k] - last_p).norm() / (t[k] - last_t);
        let good = offset.norm() <= GLITCH_ANGLE_RAD && speed <= MAX_SPEED_M_S;
        glitch[k] = !good;
        if good {
            tracked *= UnitQuaternion::from_scaled_axis(offset * TRACKING_GAIN);
            last_p = p[k];
            last_t = t[k];
        }
    }
    glitch
}

/// Replaces the flagged orientations of `q` (body -> world) by gyro propagation between their good
/// neighbours (see the module docs). Runs at either end are propagated from their one good
/// neighbour. Returns `false` (and changes nothing) when no sample is good.
pub(crate) fn bridge(
    t: &[f64],
    q: &mut [UnitQuaternion<f64>],
    flagged: &[bool],
    predicted_body_rate: &[Vector3<f64>],
) -> bool {
    if !flagged.contains(&false) {
        return false;
    }
    let step = |k: usize| {
        let w = 0.5 * (predicted_body_rate[k] + predicted_body_rate[k + 1]);
        UnitQuaternion::from_scaled_axis(w * (t[k + 1] - t[k]))
    };
    for run in super::repair::flagged_runs(flagged) {
        let (a, b) = (run.start, run.end);
        if a == 0 {
            // Leading run: propagate backwards from the first good sample.
            for k in (0..b).rev() {
                q[k] = q[k + 1] * step(k).inverse();
            }
            continue;
        }
        for k in a..b {
            q[k] = q[k - 1] * step(k - 1);
        }
        if b < q.len() {
            // Spread the mismatch with the next good sample over the run.
            let arrival = q[b - 1] * step(b - 1);
            let mismatch = (arrival.inverse() * q[b]).scaled_axis();
            let span = (b - a + 1) as f64;
            for (j, k) in (a..b).enumerate() {
                q[k] *= UnitQuaternion::from_scaled_axis(mismatch * ((j + 1) as f64 / span));
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use pdnav_core::geometry::{integrate_angular_velocity, AngularVelocityFrame};

    #[test]
    fn finds_a_flip_and_a_position_jump_and_nothing_else() {
        let dt = 0.01;
        let n = 1000;
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let w: Vec<_> = t
            .iter()
            .map(|&s| Vector3::new((2.0 * s).sin(), 0.5, (1.3 * s).cos()))
            .collect();
        let mut q = integrate_angular_velocity(
            &w,
            dt,
            UnitQuaternion::identity(),
            AngularVelocityFrame::Body,
        );
        let mut p: Vec<_> = t.iter().map(|&s| Vector3::new(s, 0.0, 1.0)).collect();
        // The gyro has a small bias the tracker must absorb.
        let gyro: Vec<_> = w
            .iter()
            .map(|w| w + Vector3::new(0.01, -0.01, 0.02))
            .collect();
        let flip = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 3.1));
        for qi in &mut q[300..335] {
            *qi = flip * *qi;
        }
        // A glitch that starts small: 0.06 rad then 0.3 rad.
        let small = UnitQuaternion::from_scaled_axis(Vector3::new(0.06, 0.0, 0.0));
        let big = UnitQuaternion::from_scaled_axis(Vector3::new(0.3, 0.0, 0.0));
        q[600] = small * q[600];
        q[601] = big * q[601];
        p[800] += Vector3::new(0.5, 0.0, 0.0);
        let g = detect(&t, &q, &p, &gyro, 0);
        let flagged: Vec<usize> = (0..n).filter(|&i| g[i]).collect();
        let mut expected: Vec<usize> = (300..335).collect();
        expected.extend([601, 800]);
        assert_eq!(flagged, expected);
    }

    #[test]
    fn bridging_follows_the_gyro_and_meets_both_ends() {
        let dt = 0.01;
        let t: Vec<f64> = (0..200).map(|i| i as f64 * dt).collect();
        let w: Vec<_> = t
            .iter()
            .map(|&s| Vector3::new(3.0 * (9.0 * s).sin(), 0.4, -0.2))
            .collect();
        let truth = integrate_angular_velocity(
            &w,
            dt,
            UnitQuaternion::identity(),
            AngularVelocityFrame::Body,
        );
        let mut q = truth.clone();
        let mut flagged = vec![false; t.len()];
        for i in (0..5).chain(80..110).chain(195..200) {
            flagged[i] = true;
            q[i] = UnitQuaternion::identity();
        }
        // A gyro with a small bias: the far-end correction removes what it accumulates.
        let gyro: Vec<_> = w.iter().map(|w| w + Vector3::new(0.02, 0.0, 0.0)).collect();
        let mut slerped = q.clone();
        assert!(bridge(&t, &mut q, &flagged, &gyro));
        // (The truth holds each rate for a step, the bridge averages neighbours: ~0.01 rad.)
        for i in 0..t.len() {
            assert!(
                q[i].angle_to(&truth[i]) < 0.02,
                "sample {i}: {}",
                q[i].angle_to(&truth[i])
            );
        }
        // Slerp across the same 0.3 s run misses the oscillation.
        crate::loaders::repair::fill_quat(&t, &mut slerped, &flagged).unwrap();
        assert!(slerped[95].angle_to(&truth[95]) > 0.1);
        assert!(!bridge(&t, &mut q, &vec![true; t.len()], &gyro));
    }

    #[test]
    fn samples_before_the_start_are_flagged() {
        let t = [0.0, 0.01, 0.02];
        let q = [UnitQuaternion::identity(); 3];
        let p = [Vector3::zeros(); 3];
        let g = detect(&t, &q, &p, &[Vector3::zeros(); 3], 1);
        assert_eq!(g, vec![true, false, false]);
    }
}
