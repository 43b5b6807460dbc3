//! [`EkfConfig`]: the filter's tuning, defaulting to TLIO's `main_filter.py` (baselines.md §6.5;
//! Q-T7: of TLIO's three sets of defaults, that script's are the ones its results used), and the
//! TLIO quirks of §9 as explicit switches.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// χ² with 3 degrees of freedom at 99 %, TLIO's gating threshold.
pub const CHI2_3DOF_99: f64 = 11.345;

/// Slack (s) when comparing timestamps with the clone and network grids: absolute times of about
/// 1e9 s carry ~1e-7 s of rounding.
pub(crate) const TIME_TOLERANCE_S: f64 = 1e-6;

/// What the gate does once measurements have failed it for longer than
/// [`EkfConfig::gate_fail_time_s`] (the filter, not the network, is then presumed wrong).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GateRecovery {
    /// What TLIO's `is_mahalanobis_activated` does: that one update passes ungated, then the gate
    /// is forced on for [`EkfConfig::gate_recovery_time_s`].
    Upstream,
    /// What baselines.md §6.5 says: the gate is off for [`EkfConfig::gate_recovery_time_s`].
    Disable,
}

/// How the network's fixed-rate samples are made from the raw IMU stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ImuInterpolation {
    /// Linear interpolation between the two raw samples around each network time.
    Linear,
    /// TLIO's behaviour (Q-T6): its interpolation anchor never advances, so each network sample
    /// is the blend of the very first raw sample and the first raw sample at or after the
    /// network time, weighted by time since the start (in effect the latter sample).
    TlioAnchor,
}

/// Which gyro sample rotates the network window over the step from sample `k − 1` to `k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WindowRotation {
    /// `ΔR_k = ΔR_{k−1} Exp((ω_k − b_g) dt)`: TLIO's choice (Q-T8).
    LaterSample,
    /// `ΔR_k = ΔR_{k−1} Exp((ω_{k−1} − b_g) dt)`.
    EarlierSample,
}

/// Tuning of the stochastic-cloning EKF. Noise densities are standard deviations; angles are in
/// radians. The defaults are TLIO's `main_filter.py`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EkfConfig {
    /// Clones (and measurement updates) per second (Hz).
    pub update_freq_hz: f64,
    /// Accelerometer white noise σ_na (m/s²), per sample: B already carries dt.
    pub sigma_na: f64,
    /// Gyro white noise σ_ng (rad/s), per sample.
    pub sigma_ng: f64,
    /// Accelerometer bias random walk η_ba (m/s²/√s).
    pub eta_ba: f64,
    /// Gyro bias random walk η_bg (rad/s/√s).
    pub eta_bg: f64,
    /// Initial σ of roll and pitch (rad).
    pub init_attitude_sigma: f64,
    /// Initial σ of yaw (rad).
    pub init_yaw_sigma: f64,
    /// Initial σ of velocity (m/s).
    pub init_vel_sigma: f64,
    /// Initial σ of position (m).
    pub init_pos_sigma: f64,
    /// Initial σ of the gyro bias (rad/s).
    pub init_bg_sigma: f64,
    /// Initial σ of the accelerometer bias (m/s²).
    pub init_ba_sigma: f64,
    /// Gravity magnitude (m/s²); the world's gravity is `(0, 0, −g_norm)`.
    pub g_norm: f64,
    /// Factor on every measurement covariance the source returns.
    pub meascov_scale: f64,
    /// Mahalanobis gate on `rᵀS⁻¹r`; `None` applies every measurement.
    pub chi2_threshold: Option<f64>,
    /// What a failed gate does: 0 skips the update; a positive value applies it with the
    /// measurement covariance multiplied by this factor.
    pub mahalanobis_fail_scale: f64,
    /// The gate is active once the oldest clone of an update is more than this after the last
    /// reset (s).
    pub converge_time_s: f64,
    /// Measurements failing the gate for longer than this (s) since the last pass trigger
    /// [`EkfConfig::gate_recovery`].
    pub gate_fail_time_s: f64,
    /// Duration (s) of the recovery, see [`GateRecovery`].
    pub gate_recovery_time_s: f64,
    pub gate_recovery: GateRecovery,
    pub imu_interpolation: ImuInterpolation,
    pub window_rotation: WindowRotation,
}

impl Default for EkfConfig {
    fn default() -> Self {
        EkfConfig {
            update_freq_hz: 20.0,
            sigma_na: 1e-3_f64.sqrt(),
            sigma_ng: 1e-4_f64.sqrt(),
            eta_ba: 1e-4,
            eta_bg: 1e-6,
            init_attitude_sigma: 1.0_f64.to_radians(),
            init_yaw_sigma: 0.1_f64.to_radians(),
            init_vel_sigma: 1.0,
            init_pos_sigma: 1e-3,
            init_bg_sigma: 1e-4,
            init_ba_sigma: 0.02,
            g_norm: 9.81,
            meascov_scale: 10.0,
            chi2_threshold: Some(CHI2_3DOF_99),
            mahalanobis_fail_scale: 0.0,
            converge_time_s: 10.0,
            gate_fail_time_s: 0.5,
            gate_recovery_time_s: 1.0,
            gate_recovery: GateRecovery::Upstream,
            imu_interpolation: ImuInterpolation::Linear,
            window_rotation: WindowRotation::LaterSample,
        }
    }
}

/// How a measurement source's window sits on the clone grid: TLIO's frequency conversions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Cadence {
    /// Time between clones (s).
    pub clone_period: f64,
    /// Clones from clone i to clone j: j − i.
    pub clones_per_window: usize,
    /// Network samples in a window, at `sample_period` from t_i.
    pub samples_per_window: usize,
    /// Time between network samples (s).
    pub sample_period: f64,
}

impl EkfConfig {
    /// Checks that every setting is finite and in range.
    pub fn validate(&self) -> Result<()> {
        let positive = [
            ("update_freq_hz", self.update_freq_hz),
            ("init_attitude_sigma", self.init_attitude_sigma),
            ("init_yaw_sigma", self.init_yaw_sigma),
            ("init_vel_sigma", self.init_vel_sigma),
            ("init_pos_sigma", self.init_pos_sigma),
            ("init_bg_sigma", self.init_bg_sigma),
            ("init_ba_sigma", self.init_ba_sigma),
            ("g_norm", self.g_norm),
            ("meascov_scale", self.meascov_scale),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::config(format!("{name} = {value} must be positive")));
            }
        }
        let non_negative = [
            ("sigma_na", self.sigma_na),
            ("sigma_ng", self.sigma_ng),
            ("eta_ba", self.eta_ba),
            ("eta_bg", self.eta_bg),
            ("mahalanobis_fail_scale", self.mahalanobis_fail_scale),
            ("converge_time_s", self.converge_time_s),
            ("gate_fail_time_s", self.gate_fail_time_s),
            ("gate_recovery_time_s", self.gate_recovery_time_s),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::config(format!("{name} = {value} must be >= 0")));
            }
        }
        if let Some(t) = self.chi2_threshold {
            if !(t.is_finite() && t > 0.0) {
                return Err(Error::config(format!(
                    "chi2_threshold = {t} must be positive"
                )));
            }
        }
        Ok(())
    }

    /// The cadence for a source with `window_s` windows sampled at `rate_hz`. As in TLIO, the
    /// window must hold a whole number of samples and of clone periods, and the network rate must
    /// be a multiple of the update rate, so that clones fall on network samples.
    pub(crate) fn cadence(&self, window_s: f64, rate_hz: f64) -> Result<Cadence> {
        self.validate()?;
        if !(window_s.is_finite() && window_s > 0.0 && rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(Error::config(format!(
                "measurement source: window {window_s} s at {rate_hz} Hz must both be positive"
            )));
        }
        let samples = window_s * rate_hz;
        let samples_per_window = whole(samples).filter(|&n| n >= 2).ok_or_else(|| {
            Error::config(format!(
                "measurement window of {window_s} s at {rate_hz} Hz holds {samples} samples; \
                 it needs a whole number, at least 2"
            ))
        })?;
        let clones = window_s * self.update_freq_hz;
        let clones_per_window = whole(clones).ok_or_else(|| {
            Error::config(format!(
                "measurement window of {window_s} s spans {clones} clone periods at {} Hz; it \
                 needs a whole number, at least 1",
                self.update_freq_hz
            ))
        })?;
        if whole(rate_hz / self.update_freq_hz).is_none() {
            return Err(Error::config(format!(
                "network rate {rate_hz} Hz is not a multiple of update_freq_hz {}",
                self.update_freq_hz
            )));
        }
        Ok(Cadence {
            clone_period: 1.0 / self.update_freq_hz,
            clones_per_window,
            samples_per_window,
            sample_period: 1.0 / rate_hz,
        })
    }
}

/// `x` as a positive whole number, if it is one to rounding.
fn whole(x: f64) -> Option<usize> {
    let r = x.round();
    ((x - r).abs() <= 1e-9 * x.abs().max(1.0) && r >= 1.0).then_some(r as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_main_filter_py() {
        let c = EkfConfig::default();
        c.validate().unwrap();
        assert_eq!(c.sigma_ng, 0.01);
        assert!((c.sigma_na - 0.031_622_776_601_683_79).abs() < 1e-15);
        assert!((c.init_attitude_sigma.to_degrees() - 1.0).abs() < 1e-12);
        assert!((c.init_yaw_sigma.to_degrees() - 0.1).abs() < 1e-12);
        assert_eq!((c.init_ba_sigma, c.meascov_scale), (0.02, 10.0));
        assert_eq!(c.chi2_threshold, Some(11.345));
    }

    #[test]
    fn config_round_trips_through_json_and_fills_defaults() {
        let c: EkfConfig = serde_json::from_str(r#"{"meascov_scale": 1.0}"#).unwrap();
        assert_eq!(c.meascov_scale, 1.0);
        assert_eq!(c.update_freq_hz, 20.0);
        let back: EkfConfig = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
        assert_eq!(back, c);
        assert!(serde_json::from_str::<EkfConfig>(r#"{"meascov": 1.0}"#).is_err());
    }

    #[test]
    fn bad_settings_are_named() {
        let c = EkfConfig {
            init_vel_sigma: f64::NAN,
            ..EkfConfig::default()
        };
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("init_vel_sigma"));
        let c = EkfConfig {
            chi2_threshold: Some(-1.0),
            ..EkfConfig::default()
        };
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("chi2_threshold"));
    }

    #[test]
    fn cadence_follows_tlio_frequency_conversions() {
        let c = EkfConfig::default();
        let cad = c.cadence(1.0, 200.0).unwrap();
        assert_eq!((cad.clones_per_window, cad.samples_per_window), (20, 200));
        let cad = c.cadence(1.0, 100.0).unwrap();
        assert_eq!((cad.clones_per_window, cad.samples_per_window), (20, 100));
        // 1.01 s is not a whole number of 50 ms clone periods; 30 Hz is not a multiple of 20 Hz;
        // a 5 ms window at 200 Hz holds one sample.
        for (w, r, needle) in [
            (1.01, 100.0, "clone periods"),
            (1.0, 30.0, "multiple"),
            (0.005, 200.0, "samples"),
        ] {
            let err = c.cadence(w, r).unwrap_err().to_string();
            assert!(err.contains(needle), "{w} s at {r} Hz: {err}");
        }
    }
}
