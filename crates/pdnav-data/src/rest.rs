//! Rest detection from the IMU alone: the samples at which the phone lies still.
//!
//! Inference can replace the network's velocity and angular velocity there by zero before
//! integration (a zero-velocity update, the oldest trick of inertial navigation). A learned model
//! has seen few seconds at rest (docs/DATA.md, "Windows at rest") and a wrong speed there is
//! integrated for as long as the phone lies still, while rest is unambiguous in the signal: over
//! one second the specific force of a phone lying still varies by less than a hand's tremor and
//! the gyro reads no more than its bias. A phone in a smoothly moving lift or vehicle passes the
//! test too; pedestrian navigation accepts that.

use crate::Recording;

/// Thresholds of the rest test, over a window centred on each sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestDetector {
    /// Samples of the centred window (100 = 1 s at the recording rate).
    pub window: usize,
    /// Largest standard deviation of the specific-force vector over the window (m/s²).
    pub max_specific_force_std: f64,
    /// Largest mean angular-rate magnitude over the window (rad/s).
    pub max_angular_rate: f64,
}

impl Default for RestDetector {
    /// 1 s, 0.1 m/s², 0.05 rad/s: loose enough for a phone lying still, tight enough that no
    /// walking passes (`oxiod_real.rs` checks both on the real recordings).
    fn default() -> Self {
        RestDetector {
            window: 100,
            max_specific_force_std: 0.1,
            max_angular_rate: 0.05,
        }
    }
}

impl RestDetector {
    /// One flag per sample of `recording`: true where the window around it is at rest.
    pub fn mask(&self, recording: &Recording) -> Vec<bool> {
        self.mask_series(
            &recording.specific_force_world,
            &recording.angular_rate_world,
        )
    }

    /// One flag per sample of the series (in any one frame: at rest the device frame's and the
    /// world frame's statistics agree; their common length is used).
    pub fn mask_series(
        &self,
        f: &[nalgebra::Vector3<f64>],
        w: &[nalgebra::Vector3<f64>],
    ) -> Vec<bool> {
        let n = f.len().min(w.len());
        // Prefix sums of f, |f|² and |ω|, so each window costs O(1).
        let mut sum_f = vec![nalgebra::Vector3::zeros(); n + 1];
        let mut sum_f2 = vec![0.0; n + 1];
        let mut sum_w = vec![0.0; n + 1];
        for i in 0..n {
            sum_f[i + 1] = sum_f[i] + f[i];
            sum_f2[i + 1] = sum_f2[i] + f[i].norm_squared();
            sum_w[i + 1] = sum_w[i] + w[i].norm();
        }
        let half = self.window / 2;
        (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(half), (i + self.window - half).min(n));
                let count = (b - a) as f64;
                let mean = (sum_f[b] - sum_f[a]) / count;
                let variance = (sum_f2[b] - sum_f2[a]) / count - mean.norm_squared();
                let rate = (sum_w[b] - sum_w[a]) / count;
                variance.max(0.0).sqrt() < self.max_specific_force_std
                    && rate < self.max_angular_rate
            })
            .collect()
    }
}
