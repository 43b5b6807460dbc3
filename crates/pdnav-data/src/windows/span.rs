//! [`WindowSpan`]: a training window cut with a margin, so that a random start offset and a
//! gait-speed time stretch can be drawn from it at batch time.
//!
//! Playing a walk `k` times faster scales its velocity and angular velocity by `k` and its
//! kinematic acceleration by `k²`; gravity stays what it is, so the gravity-aligned specific force
//! becomes `k²(f − g ẑ) + g ẑ` (so a stretch needs a gravity-aligned frame, not
//! [`WindowFrame::Body`]). A faster gait is not exactly a sped-up slower one (stride length and
//! cadence change together), which is why the stretch is a few tens of percent at most.
//!
//! The span is kept in the world frame with each sample's frame yaw beside it, and the window's
//! frame is applied after the draw, at the drawn window's own middle sample: exactly what inference
//! does with that window. With no offset and no stretch the draw is the window
//! [`Window::from_recording`] and [`WindowFrame::apply`] would have cut, bit for bit (but for its
//! `overlap`: a training window is never stitched).

use std::sync::Arc;

use super::frame::WindowFrame;
use super::rotation::rotate_yaw;
use super::window::{channels, Window, AXES, CHANNELS};
use crate::attitude::STANDARD_GRAVITY_M_S2;
use crate::{Error, Recording, Result};

/// Largest relative time stretch: beyond it a stretched walk stops looking like a walk.
pub const MAX_TIME_STRETCH: f64 = 0.5;

/// A training window's samples and the margin after them, in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowSpan {
    /// The span as a window of `samples` samples (inputs, labels, metadata, `start`).
    span: Window,
    /// The window frame's yaw (rad) for a window whose middle sample is each span sample.
    yaw: Vec<f64>,
    /// Samples of the window drawn from the span.
    length: usize,
}

impl WindowSpan {
    /// The spans of `recording` starting at `starts`: each the window of `length` samples and up
    /// to `margin` samples after it (fewer at the end of the recording).
    pub fn cut_all(
        recording: &Recording,
        sequence: usize,
        starts: &[usize],
        length: usize,
        margin: usize,
        frame: WindowFrame,
    ) -> Result<Vec<WindowSpan>> {
        recording.validate()?;
        let n = recording.len();
        let metadata = Arc::new(recording.metadata.clone());
        let labels = recording.labels_in_input_frame();
        let [force, rate] = frame.input_series(recording);
        let yaw: Vec<f64> = (0..n).map(|k| frame.yaw_at(recording, k)).collect();
        starts
            .iter()
            .map(|&start| {
                if length == 0 || start + length > n {
                    return Err(Error::invalid(format!(
                        "recording {}: a {length}-sample window at sample {start} does not fit \
                         its {n} samples",
                        recording.metadata.sequence
                    )));
                }
                let range = start..(start + length + margin).min(n);
                Ok(WindowSpan {
                    span: Window {
                        sequence,
                        start,
                        overlap: 0,
                        length: range.len(),
                        x: channels(&force[range.clone()], &rate[range.clone()]),
                        y: labels.as_ref().map(|l| {
                            channels(
                                &l.velocity[range.clone()],
                                &l.angular_velocity[range.clone()],
                            )
                        }),
                        metadata: Arc::clone(&metadata),
                    },
                    yaw: yaw[range].to_vec(),
                    length,
                })
            })
            .collect()
    }

    /// Samples of the window drawn from the span.
    pub fn length(&self) -> usize {
        self.length
    }

    /// The window with no offset and no stretch, in its frame.
    pub fn nominal(&self) -> Window {
        self.draw(0.0, 1.0)
    }

    /// The window that starts `offset` ∈ [0, 1] of the way into the span's free margin and plays
    /// the recording `speed` times as fast (1: as recorded), in its frame. A speed whose window
    /// would not fit the span (at the end of a recording) is reduced until it fits.
    pub fn draw(&self, offset: f64, speed: f64) -> Window {
        let samples = self.span.length;
        let last = (samples - 1) as f64;
        let reach = (self.length - 1) as f64;
        let speed = if reach > 0.0 {
            speed.min(last / reach)
        } else {
            speed
        };
        let first = (offset.clamp(0.0, 1.0) * (last - speed * reach)).round();
        let positions: Vec<f64> = (0..self.length).map(|i| first + speed * i as f64).collect();
        let resample = |data: &[f32]| -> Vec<f32> {
            let mut out = Vec::with_capacity(CHANNELS * self.length);
            for channel in data.chunks_exact(samples) {
                out.extend(positions.iter().map(|&p| interpolate(channel, p)));
            }
            out
        };
        let mut x = resample(&self.span.x);
        let mut y = self.span.y.as_deref().map(resample);
        if speed != 1.0 {
            stretch_motion(&mut x, y.as_deref_mut(), self.length, speed);
        }
        let middle = positions[self.length / 2].round() as usize;
        let mut window = Window {
            sequence: self.span.sequence,
            start: self.span.start + first as usize,
            overlap: 0,
            length: self.length,
            x,
            y,
            metadata: self.span.metadata.clone(),
        };
        let yaw = self.yaw[middle.min(samples - 1)];
        if yaw != 0.0 {
            rotate_yaw(&mut window, yaw);
        }
        window
    }
}

/// Linear interpolation of `series` at fractional index `p` (exact at integers).
fn interpolate(series: &[f32], p: f64) -> f32 {
    let i = p.floor() as usize;
    let frac = p - i as f64;
    if frac == 0.0 || i + 1 >= series.len() {
        return series[i.min(series.len() - 1)];
    }
    (f64::from(series[i]) * (1.0 - frac) + f64::from(series[i + 1]) * frac) as f32
}

/// Turns a window resampled at `speed` times the recorded rate into the motion played that fast:
/// rates and velocities × speed, the kinematic part of the specific force × speed².
fn stretch_motion(x: &mut [f32], y: Option<&mut [f32]>, length: usize, speed: f64) {
    let g = STANDARD_GRAVITY_M_S2;
    let (force, rate) = x.split_at_mut(AXES * length);
    for (axis, channel) in force.chunks_exact_mut(length).enumerate() {
        let up = if axis == 2 { g } else { 0.0 };
        for v in channel {
            *v = (speed * speed * (f64::from(*v) - up) + up) as f32;
        }
    }
    for v in rate.iter_mut().chain(y.into_iter().flatten()) {
        *v = (speed * f64::from(*v)) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{GroundTruth, Metadata, OrientationSource};
    use crate::windows::{Tiling, WindowConfig};
    use nalgebra::{UnitQuaternion, Vector3};

    /// 20 s of a walk on a circle of radius 5 m at 1.2 m/s with a bobbing, swaying, turning
    /// device held with a small tilt, labels from its poses.
    fn recording() -> Recording {
        let n = 2000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / 100.0).collect();
        let omega = 1.2 / 5.0;
        let position: Vec<Vector3<f64>> = t
            .iter()
            .map(|&t| {
                let a = omega * t;
                Vector3::new(5.0 * a.cos(), 5.0 * a.sin(), 0.03 * (11.0 * t).sin())
            })
            .collect();
        let orientation: Vec<UnitQuaternion<f64>> = t
            .iter()
            .map(|&t| {
                UnitQuaternion::from_euler_angles(0.05, 0.1 * (6.0 * t).sin(), omega * t + 1.6)
            })
            .collect();
        let gt = GroundTruth::from_poses(&t, position, orientation.clone()).unwrap();
        let force: Vec<Vector3<f64>> = t
            .iter()
            .zip(&orientation)
            .map(|(&t, q)| {
                let world = Vector3::new((3.0 * t).sin(), (5.0 * t).cos(), 9.81 + (11.0 * t).sin());
                q.inverse() * world
            })
            .collect();
        let rate: Vec<Vector3<f64>> = t
            .iter()
            .map(|&t| Vector3::new(0.2 * (7.0 * t).sin(), 0.1, omega + 0.3 * (2.0 * t).cos()))
            .collect();
        Recording::from_device_frame(
            t,
            force,
            rate,
            orientation,
            OrientationSource::GroundTruth,
            Some(gt),
            Metadata::default(),
            crate::recording::Provenance {
                files: Vec::new(),
                native_rate_hz: 100.0,
                calibration: crate::recording::Calibration::from_dataset(),
                repairs: Vec::new(),
                notes: Vec::new(),
            },
        )
        .unwrap()
    }

    fn span(r: &Recording, start: usize, margin: usize, frame: WindowFrame) -> WindowSpan {
        WindowSpan::cut_all(r, 0, &[start], 100, margin, frame)
            .unwrap()
            .remove(0)
    }

    #[test]
    fn without_offset_or_stretch_the_draw_is_the_cut_window() {
        let r = recording();
        for frame in [WindowFrame::World, WindowFrame::Heading] {
            let config = WindowConfig {
                length: 100,
                stride: 33,
                tiling: Tiling::Authors,
            };
            let mut windows = Window::from_recording(&r, 4, &config).unwrap();
            frame.apply(&mut windows, &r);
            let starts: Vec<usize> = windows.iter().map(|w| w.start).collect();
            let spans = WindowSpan::cut_all(&r, 4, &starts, 100, 60, frame).unwrap();
            for (w, s) in windows.iter_mut().zip(&spans) {
                // A training window is not stitched: its place in a tiling is not kept.
                w.overlap = 0;
                assert_eq!(&s.nominal(), w, "{frame} at {}", w.start);
            }
        }
    }

    #[test]
    fn body_frame_windows_are_the_device_frame_imu_with_world_labels() {
        let r = recording();
        let w = span(&r, 300, 0, WindowFrame::Body).nominal();
        let world = span(&r, 300, 0, WindowFrame::World).nominal();
        for a in 0..3 {
            assert_eq!(w.x[a * 100 + 7], r.specific_force_device[307][a] as f32);
            assert_eq!(w.x[(3 + a) * 100 + 7], r.angular_rate_device[307][a] as f32);
        }
        assert_eq!(w.y, world.y);
        let config = WindowConfig {
            length: 100,
            stride: 100,
            tiling: Tiling::Authors,
        };
        let mut cut = Window::from_recording(&r, 0, &config).unwrap();
        WindowFrame::Body.apply(&mut cut, &r);
        assert_eq!(cut[3], w);
    }

    #[test]
    fn an_offset_is_the_window_cut_further_on() {
        let r = recording();
        let drawn = span(&r, 200, 40, WindowFrame::Heading).draw(0.5, 1.0);
        assert_eq!(drawn.start, 220);
        assert_eq!(drawn, span(&r, 220, 0, WindowFrame::Heading).nominal());
    }

    #[test]
    fn a_faster_walk_scales_rates_and_velocity_and_the_kinematic_force() {
        let r = recording();
        let fast = span(&r, 300, 60, WindowFrame::World).draw(0.0, 1.5);
        let n = 100;
        // Sample 10 of the fast window is the recording at sample 300 + 15.
        let k = 315;
        let f = r.specific_force_world[k];
        let w = r.angular_rate_world[k];
        let g = STANDARD_GRAVITY_M_S2;
        let expect_f = [2.25 * f.x, 2.25 * f.y, 2.25 * (f.z - g) + g];
        let v = r.labels_in_input_frame().unwrap().velocity[k];
        let y = fast.y.as_ref().unwrap();
        for a in 0..3 {
            assert!((f64::from(fast.x[a * n + 10]) - expect_f[a]).abs() < 1e-4);
            assert!((f64::from(fast.x[(3 + a) * n + 10]) - 1.5 * w[a]).abs() < 1e-5);
            assert!((f64::from(y[a * n + 10]) - 1.5 * v[a]).abs() < 1e-5);
        }
        // Between samples it interpolates: sample 1 sits at 301.5.
        let mid = 0.5 * (r.angular_rate_world[301].z + r.angular_rate_world[302].z);
        assert!((f64::from(fast.x[5 * n + 1]) - 1.5 * mid).abs() < 1e-5);
    }

    #[test]
    fn at_the_end_of_a_recording_the_stretch_shrinks_to_fit() {
        let r = recording();
        let start = r.len() - 110;
        let w = span(&r, start, 60, WindowFrame::World).draw(1.0, 1.3);
        assert_eq!(w.length, 100);
        // Speed 109/99: the last drawn sample is the recording's last.
        let last = r.angular_rate_world[r.len() - 1].z * 109.0 / 99.0;
        assert!((f64::from(w.x[5 * 100 + 99]) - last).abs() < 1e-5);
        assert!(WindowSpan::cut_all(&r, 0, &[r.len() - 99], 100, 0, WindowFrame::World).is_err());
    }
}
