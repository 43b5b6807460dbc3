//! pdnav's own attitude filter: a device -> world orientation from the IMU alone, the `device`
//! orientation source of every recording that carries none (a phone log without quaternions,
//! ADVIO, TUM-VI), and the simulator's stand-in for a phone's game rotation vector.
//!
//! A Mahony-type complementary filter. With the estimated up direction in the device frame
//! `v = q⁻¹ ẑ` and the measured one `â = f / |f|` (the specific force points up at rest), the
//! tilt error `e = w (â × v)` corrects the body rate, `ω = ω_gyro − b̂ + k_p e`, and teaches the
//! horizontal gyro bias, `ḃ̂ = −k_i e`, fast while the device is quiet and slowly while it moves. The accelerometer's weight
//! `w` falls to 0 as the recent mean of `| |f| − g |` or of the rotation rate grows, and is 0 for
//! a sample whose `| |f| − g |` alone is large, so that turning, swinging or accelerating devices
//! (whose specific force is not gravity) do not tilt the estimate. The correction axis is
//! horizontal, so the accelerometer never touches the heading.
//!
//! The heading is the gyro's, with two helps:
//!
//! * **Rest.** Where the IMU shows rest ([`RestConfig`]: [`RestDetector`] over the device-frame
//!   series, a still gyro, a second at least) the gyro reads its own bias on all three axes, the
//!   vertical one included (which no accelerometer can observe). [`estimate_attitude`] starts
//!   from the mean gyro over all samples at rest and keeps learning it at each rest
//!   ([`AttitudeConfig::rest_bias_time_s`]).
//! * **Magnetometer** (optional, [`AttitudeConfig::magnetometer`]). The measured field carried
//!   into the world by the current estimate (which compensates the tilt) is compared with a
//!   reference taken over the first seconds; its horizontal direction pulls the heading back at
//!   [`MagnetometerConfig::heading_gain_per_s`], but only once the field's magnitude and dip have
//!   stayed within tolerance of the reference for a while (steel and electronics indoors bend the
//!   field, and a bent field is a wrong heading); an integral term learns the vertical gyro bias
//!   from it, and [`estimate_attitude`] first removes a fitted hard-iron offset
//!   ([`hard_iron_offset`]).
//!
//! The start ([`estimate_attitude`]) is the tilt of the mean specific force over the first
//! [`AttitudeConfig::initial_tilt_s`] seconds (carried into the first sample's frame by the
//! gyro), with heading 0: the world is gravity-aligned and its heading is free, so loaders turn
//! it about z onto the ground truth's where there is one. A sustained horizontal acceleration
//! `a_h` (a tight turn) is indistinguishable from tilt and biases it by up to `a_h / g`.
//!
//! docs/DATA.md ("The attitude filter") has its tilt and heading errors on the real data sets.

use nalgebra::{UnitQuaternion, Vector3};

use crate::recording::RECORDING_RATE_HZ;
use crate::rest::RestDetector;

/// Standard gravity (m/s²).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.81;
/// Time constants of the recent means after which they count as settled (e^−3 of the start left).
const SETTLED_ACTIVITY_TIMES: f64 = 3.0;

/// The filter's gains and gates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeConfig {
    /// Tilt correction gain `k_p` (rad/s per rad of tilt error) at full accelerometer weight.
    pub tilt_gain_per_s: f64,
    /// Gyro bias learning gain `k_i` (rad/s² per rad of tilt error), applied while quiet (below).
    pub bias_gain_per_s2: f64,
    /// A sample whose `| |f| − g |` exceeds this (m/s²) does not correct the tilt at all.
    pub sample_accel_gate_m_s2: f64,
    /// The accelerometer's weight falls linearly to 0 as the recent mean of `| |f| − g |` reaches
    /// this (m/s²)...
    pub accel_gate_m_s2: f64,
    /// ... and as the recent mean rotation rate reaches this (rad/s): a turning or swinging
    /// device feels centripetal and tangential accelerations that are not gravity.
    pub rate_gate_rad_s: f64,
    /// Time constant of those recent means (s): longer than a stride, so that the weight does not
    /// follow the gait phase (which would bias the averaged tilt error).
    pub activity_time_s: f64,
    /// The tilt error teaches the bias only while the weight is above this, and the sample itself
    /// is within [`Self::quiet_accel_m_s2`] of g and turns slower than [`Self::quiet_rate_rad_s`].
    pub quiet_weight: f64,
    pub quiet_accel_m_s2: f64,
    pub quiet_rate_rad_s: f64,
    /// Gyro bias learning gain (rad/s² per rad of weighted tilt error) while the device moves:
    /// where it never rests or quiets down (a phone carried through a whole recording), a
    /// horizontal bias `b` would otherwise hold a tilt of `b / (k_p w)`.
    pub moving_bias_gain_per_s2: f64,
    /// Rest detection for [`estimate_attitude`]: the bias starts at the mean gyro over every
    /// sample at rest and follows the gyro at each rest. `None`: no rest, the bias starts at 0.
    pub rest: Option<RestConfig>,
    /// Time constant (s) with which the bias follows the gyro at rest.
    pub rest_bias_time_s: f64,
    /// Seconds of specific force averaged for the starting tilt.
    pub initial_tilt_s: f64,
    /// Heading correction from the magnetometer, where one is given; `None`: gyro heading only.
    pub magnetometer: Option<MagnetometerConfig>,
    /// Gravity (m/s²).
    pub gravity_m_s2: f64,
}

impl Default for AttitudeConfig {
    /// The values measured best on the real data sets (docs/DATA.md, "The attitude filter"):
    /// a 10 s tilt time constant at full weight, the bias learned at rest, the magnetometer
    /// used where one is given.
    fn default() -> Self {
        AttitudeConfig {
            tilt_gain_per_s: 0.1,
            bias_gain_per_s2: 0.002,
            sample_accel_gate_m_s2: 0.5 * STANDARD_GRAVITY_M_S2,
            accel_gate_m_s2: 3.0,
            rate_gate_rad_s: 2.0,
            activity_time_s: 1.5,
            quiet_weight: 0.8,
            quiet_accel_m_s2: 0.5,
            quiet_rate_rad_s: 0.2,
            moving_bias_gain_per_s2: 0.001,
            rest: Some(RestConfig::default()),
            rest_bias_time_s: 2.0,
            initial_tilt_s: 0.5,
            magnetometer: Some(MagnetometerConfig::default()),
            gravity_m_s2: STANDARD_GRAVITY_M_S2,
        }
    }
}

impl AttitudeConfig {
    /// A phone's own fusion as the simulator fakes it (the game rotation vector): the default
    /// gains, but the horizontal gyro bias learned through the integral term only (no rest
    /// detection, so the vertical bias drifts the heading as a consumer phone's does) and only
    /// while quiet, no per-sample gate and no magnetometer.
    pub fn game_rotation_vector(gravity_m_s2: f64) -> AttitudeConfig {
        AttitudeConfig {
            sample_accel_gate_m_s2: f64::INFINITY,
            moving_bias_gain_per_s2: 0.0,
            rest: None,
            magnetometer: None,
            gravity_m_s2,
            ..AttitudeConfig::default()
        }
    }
}

/// Where the gyro reads its bias: the samples of runs of [`RestDetector`] rest at least
/// `min_duration_s` long whose gyro also varies by less than `max_angular_rate_std` over the
/// detector's window.
///
/// Stricter than the zero-velocity update's rest: a phone held still in a hand passes the
/// detector's specific-force test while turning slowly (0.01-0.03 rad/s on OxIOD's handheld
/// recordings; taken for a bias, that changed the heading drift by 45-115°/min), but its gyro
/// wanders by more than 0.005 rad/s even after the moving average, which a phone lying still
/// (or EuRoC's MAV standing on the ground, its rotors vibrating) stays below.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestConfig {
    /// The rest test (its window in samples at the recording rate, scaled to the input's). Its
    /// mean-rate limit is above [`RestDetector::default`]'s 0.05 rad/s: here the gyro at rest
    /// *is* the bias (EuRoC's reads 0.085 rad/s).
    pub detector: RestDetector,
    /// Largest standard deviation of the (moving-averaged) gyro vector over the window (rad/s).
    pub max_angular_rate_std: f64,
    /// Shortest run of rest samples used (s).
    pub min_duration_s: f64,
    /// Length (s) of the centred moving average taken of both series before the tests, so that
    /// a vibration (a trolley's wheels, a MAV's rotors on the ground) does not hide a rest;
    /// 0: none.
    pub smoothing_s: f64,
}

impl Default for RestConfig {
    fn default() -> Self {
        RestConfig {
            detector: RestDetector {
                max_angular_rate: 0.15,
                ..RestDetector::default()
            },
            max_angular_rate_std: 0.005,
            min_duration_s: 1.0,
            smoothing_s: 0.25,
        }
    }
}

impl RestConfig {
    /// One flag per sample: the gyro reads its bias there.
    pub fn mask(
        &self,
        specific_force: &[Vector3<f64>],
        angular_rate: &[Vector3<f64>],
        dt_s: f64,
    ) -> Vec<bool> {
        let n = specific_force.len().min(angular_rate.len());
        let smooth = ((self.smoothing_s / dt_s).round() as usize).max(1);
        let (f, w) = (
            moving_average(&specific_force[..n], smooth),
            moving_average(&angular_rate[..n], smooth),
        );
        let w = &w[..];
        let scale = 1.0 / (RECORDING_RATE_HZ * dt_s);
        let window = ((self.detector.window as f64 * scale).round() as usize).max(1);
        let detector = RestDetector {
            window,
            ..self.detector
        };
        let mut mask = detector.mask_series(&f, w);
        // The gyro's spread over the same centred window, from prefix sums.
        let mut sum = vec![Vector3::zeros(); n + 1];
        let mut sum2 = vec![0.0; n + 1];
        for i in 0..n {
            sum[i + 1] = sum[i] + w[i];
            sum2[i + 1] = sum2[i] + w[i].norm_squared();
        }
        let half = window / 2;
        for (i, m) in mask.iter_mut().enumerate() {
            let (a, b) = (i.saturating_sub(half), (i + window - half).min(n));
            let count = (b - a) as f64;
            let mean = (sum[b] - sum[a]) / count;
            let variance = (sum2[b] - sum2[a]) / count - mean.norm_squared();
            *m &= variance.max(0.0).sqrt() < self.max_angular_rate_std;
        }
        // Runs shorter than the minimum are dropped.
        let min_run = (self.min_duration_s / dt_s).round() as usize;
        let mut start = 0;
        while start < n {
            if !mask[start] {
                start += 1;
                continue;
            }
            let end = (start..n).find(|&k| !mask[k]).unwrap_or(n);
            if end - start < min_run {
                mask[start..end].fill(false);
            }
            start = end;
        }
        mask
    }
}

/// The magnetometer's heading correction and its gates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagnetometerConfig {
    /// Heading correction gain (rad/s per rad of heading error).
    pub heading_gain_per_s: f64,
    /// Gyro bias learning gain (rad/s² per rad of heading error): the magnetometer's integral
    /// term, which learns the bias about the vertical (a proportional term alone leaves a
    /// heading error of bias / gain).
    pub bias_gain_per_s2: f64,
    /// Seconds of field (from the start) averaged for the reference: magnitude, dip and
    /// horizontal direction in the filter's world.
    pub reference_s: f64,
    /// Largest relative deviation of |m| from the reference magnitude.
    pub magnitude_tolerance: f64,
    /// Largest deviation of the field's dip (its angle below the horizontal) from the
    /// reference's (rad).
    pub dip_tolerance_rad: f64,
    /// Seconds the field must have passed both gates without a break before it corrects.
    pub stable_s: f64,
    /// [`estimate_attitude`] first removes a hard-iron offset fitted to the whole series
    /// ([`hard_iron_offset`]): an uncalibrated magnetometer (ADVIO's iPhone reads about 600 µT
    /// where the Earth's field is 50) sees the device's own field turn with it.
    pub hard_iron: bool,
    /// [`estimate_attitude`] uses the field (after the hard-iron offset, where one was fitted)
    /// only if its median magnitude lies in this range (µT: the Earth's field is 25-65 µT):
    /// a field far outside it is uncalibrated (ADVIO's raw iPhone field, when too little turning
    /// gives no fit) or shielded, and its direction is the device's own, not north.
    pub plausible_magnitude_ut: (f64, f64),
}

impl Default for MagnetometerConfig {
    fn default() -> Self {
        MagnetometerConfig {
            heading_gain_per_s: 0.1,
            bias_gain_per_s2: 0.0005,
            reference_s: 2.0,
            magnitude_tolerance: 0.15,
            dip_tolerance_rad: 10f64.to_radians(),
            stable_s: 1.0,
            hard_iron: true,
            plausible_magnitude_ut: (20.0, 70.0),
        }
    }
}

/// One IMU sample for [`AttitudeFilter::update`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Body rate over the step (rad/s), bias included.
    pub gyro: Vector3<f64>,
    /// Specific force (m/s², +g up at rest).
    pub specific_force: Vector3<f64>,
    /// Magnetic field, if measured (any unit: the running filter compares it only with its own
    /// reference; [`estimate_attitude`]'s plausibility range is in µT).
    pub magnetic_field: Option<Vector3<f64>>,
    /// The device is at rest: the gyro reads its bias.
    pub at_rest: bool,
}

/// The running filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeFilter {
    config: AttitudeConfig,
    q: UnitQuaternion<f64>,
    bias: Vector3<f64>,
    /// Recent means of `| |f| − g |` and of the rotation rate.
    acceleration: f64,
    rotation: f64,
    /// Seconds filtered so far: the recent means start at 0, so the weight is not trusted to
    /// teach the bias while moving until they have settled.
    elapsed_s: f64,
    magnet: MagnetState,
}

/// The magnetometer's reference and gate state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct MagnetState {
    /// Seconds of field seen, summed world-frame field and magnitude (while building the
    /// reference).
    seen_s: f64,
    sum: Vector3<f64>,
    sum_norm: f64,
    /// Reference magnitude, dip and horizontal direction (rad), once built.
    reference: Option<(f64, f64, f64)>,
    /// Seconds the field has passed the gates without a break.
    stable_s: f64,
    /// Samples that corrected the heading.
    used: usize,
}

impl AttitudeFilter {
    /// Starts at `initial` (device -> world) with a zero gyro bias.
    pub fn new(config: AttitudeConfig, initial: UnitQuaternion<f64>) -> AttitudeFilter {
        AttitudeFilter {
            config,
            q: initial,
            bias: Vector3::zeros(),
            acceleration: 0.0,
            rotation: 0.0,
            elapsed_s: 0.0,
            magnet: MagnetState::default(),
        }
    }

    /// The same, with the gyro bias estimate starting at `bias` (rad/s).
    pub fn with_gyro_bias(mut self, bias: Vector3<f64>) -> AttitudeFilter {
        self.bias = bias;
        self
    }

    pub fn config(&self) -> &AttitudeConfig {
        &self.config
    }

    /// Device -> world orientation.
    pub fn orientation(&self) -> UnitQuaternion<f64> {
        self.q
    }

    /// The gyro bias estimate (rad/s).
    pub fn gyro_bias(&self) -> Vector3<f64> {
        self.bias
    }

    /// The estimated gravity in the device frame (m/s², pointing up: what Android reports as
    /// `gravity`).
    pub fn gravity(&self) -> Vector3<f64> {
        self.q
            .inverse_transform_vector(&Vector3::new(0.0, 0.0, self.config.gravity_m_s2))
    }

    /// Samples whose magnetometer corrected the heading so far.
    pub fn magnetometer_samples_used(&self) -> usize {
        self.magnet.used
    }

    /// Advances by `dt_s` seconds with `sample`.
    pub fn update(&mut self, sample: &ImuSample, dt_s: f64) {
        let c = self.config;
        let f = sample.specific_force;
        let norm = f.norm();
        if sample.at_rest {
            self.bias += (sample.gyro - self.bias) * (dt_s / c.rest_bias_time_s).min(1.0);
        }
        let rate = sample.gyro - self.bias;
        let (deviation, spin) = ((norm - c.gravity_m_s2).abs(), rate.norm());
        // Predict with the gyro, then compare the prediction with this sample's measurements.
        self.q *= UnitQuaternion::from_scaled_axis(rate * dt_s);
        let smoothing = (dt_s / c.activity_time_s).min(1.0);
        self.elapsed_s += dt_s;
        self.acceleration += (deviation - self.acceleration) * smoothing;
        self.rotation += (spin - self.rotation) * smoothing;
        let weight = if deviation <= c.sample_accel_gate_m_s2 {
            (1.0 - self.acceleration / c.accel_gate_m_s2).max(0.0)
                * (1.0 - self.rotation / c.rate_gate_rad_s).max(0.0)
        } else {
            0.0
        };
        let up = self.q.inverse_transform_vector(&Vector3::z());
        let mut correction = Vector3::zeros();
        if weight > 0.0 && norm > 0.0 {
            let error = (f / norm).cross(&up) * weight;
            if !sample.at_rest
                && weight > c.quiet_weight
                && deviation < c.quiet_accel_m_s2
                && spin < c.quiet_rate_rad_s
            {
                self.bias -= error * (c.bias_gain_per_s2 * dt_s);
            } else if !sample.at_rest && self.elapsed_s > SETTLED_ACTIVITY_TIMES * c.activity_time_s
            {
                self.bias -= error * (c.moving_bias_gain_per_s2 * dt_s);
            }
            correction += error * c.tilt_gain_per_s;
        }
        if let (Some(m), Some(mc)) = (sample.magnetic_field, c.magnetometer) {
            if let Some(heading_error) = self.magnet.heading_error(self.q * m, &mc, dt_s) {
                // A body rate along `up` turns the estimate about world z.
                correction += up * (mc.heading_gain_per_s * heading_error);
                self.bias -= up * (mc.bias_gain_per_s2 * heading_error * dt_s);
            }
        }
        self.q *= UnitQuaternion::from_scaled_axis(correction * dt_s);
        self.q.renormalize_fast();
    }
}

impl MagnetState {
    /// The heading error (reference minus measured, rad) of the world-frame field `h`, when the
    /// field passes the gates; builds the reference first.
    fn heading_error(
        &mut self,
        h: Vector3<f64>,
        config: &MagnetometerConfig,
        dt_s: f64,
    ) -> Option<f64> {
        let norm = h.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            self.stable_s = 0.0;
            return None;
        }
        let dip = (-h.z / norm).clamp(-1.0, 1.0).asin();
        let Some((ref_norm, ref_dip, ref_heading)) = self.reference else {
            self.seen_s += dt_s;
            self.sum += h;
            self.sum_norm += norm;
            if self.seen_s >= config.reference_s {
                let mean = self.sum / self.sum.norm().max(f64::MIN_POSITIVE);
                self.reference = Some((
                    self.sum_norm * dt_s / self.seen_s,
                    (-mean.z).clamp(-1.0, 1.0).asin(),
                    mean.y.atan2(mean.x),
                ));
            }
            return None;
        };
        let good = ((norm - ref_norm) / ref_norm).abs() <= config.magnitude_tolerance
            && (dip - ref_dip).abs() <= config.dip_tolerance_rad
            && h.xy().norm() > 0.1 * norm;
        if !good {
            self.stable_s = 0.0;
            return None;
        }
        self.stable_s += dt_s;
        if self.stable_s < config.stable_s {
            return None;
        }
        self.used += 1;
        Some(wrap(ref_heading - h.y.atan2(h.x)))
    }
}

/// The median of `x` (`None` when empty).
fn median(mut x: Vec<f64>) -> Option<f64> {
    if x.is_empty() {
        return None;
    }
    let mid = x.len() / 2;
    Some(*x.select_nth_unstable_by(mid, f64::total_cmp).1)
}

/// The centred moving average of `x` over `len` samples (shorter at the ends).
fn moving_average(x: &[Vector3<f64>], len: usize) -> Vec<Vector3<f64>> {
    if len <= 1 {
        return x.to_vec();
    }
    let n = x.len();
    let mut sum = vec![Vector3::zeros(); n + 1];
    for i in 0..n {
        sum[i + 1] = sum[i] + x[i];
    }
    let half = len / 2;
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + len - half).min(n));
            (sum[b] - sum[a]) / (b - a) as f64
        })
        .collect()
}

/// `a` wrapped into (−π, π].
fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

/// What [`estimate_attitude`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct AttitudeEstimate {
    /// Device -> world orientation per sample (world z up, heading free).
    pub orientation: Vec<UnitQuaternion<f64>>,
    /// The gyro bias the estimate started from (rad/s: the mean gyro at rest, or 0).
    pub initial_gyro_bias: Vector3<f64>,
    /// The bias estimate at the last sample.
    pub final_gyro_bias: Vector3<f64>,
    /// Samples found at rest.
    pub rest_samples: usize,
    /// Samples whose magnetometer corrected the heading.
    pub magnetometer_samples: usize,
    /// The hard-iron offset removed from the field, if one was fitted.
    pub hard_iron_offset: Option<Vector3<f64>>,
}

/// Device -> world orientations for specific force `specific_force` (m/s²), body rate
/// `angular_rate` (rad/s) and optionally the magnetic field (µT), sampled every `dt_s` seconds
/// (the series' common length is used).
pub fn estimate_attitude(
    config: &AttitudeConfig,
    specific_force: &[Vector3<f64>],
    angular_rate: &[Vector3<f64>],
    magnetic_field: Option<&[Vector3<f64>]>,
    dt_s: f64,
) -> AttitudeEstimate {
    let mut n = specific_force.len().min(angular_rate.len());
    if let Some(m) = magnetic_field {
        n = n.min(m.len());
    }
    let (f, w) = (&specific_force[..n], &angular_rate[..n]);
    let rest = match config.rest {
        Some(rest) => rest.mask(f, w, dt_s),
        None => vec![false; n],
    };
    let rest_samples = rest.iter().filter(|r| **r).count();
    let bias = if rest_samples > 0 {
        w.iter()
            .zip(&rest)
            .filter(|(_, r)| **r)
            .map(|(w, _)| w)
            .sum::<Vector3<f64>>()
            / rest_samples as f64
    } else {
        Vector3::zeros()
    };
    if n == 0 {
        return AttitudeEstimate {
            orientation: Vec::new(),
            initial_gyro_bias: bias,
            final_gyro_bias: bias,
            rest_samples,
            magnetometer_samples: 0,
            hard_iron_offset: None,
        };
    }
    let up = initial_up(f, w, &bias, config.initial_tilt_s, dt_s);
    let q0 = UnitQuaternion::rotation_between(&up, &Vector3::z())
        // Exactly upside down has no unique smallest rotation: any half turn about a horizontal axis.
        .unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
    let hard_iron = match (magnetic_field, config.magnetometer) {
        (Some(m), Some(mc)) if mc.hard_iron => hard_iron_offset(m),
        _ => None,
    };
    let offset = hard_iron.unwrap_or_else(Vector3::zeros);
    let magnetic_field = match (magnetic_field, config.magnetometer) {
        (Some(m), Some(mc)) => {
            let norms: Vec<f64> = m
                .iter()
                .map(|v| (v - offset).norm())
                .filter(|v| v.is_finite())
                .collect();
            let (low, high) = mc.plausible_magnitude_ut;
            median(norms)
                .is_some_and(|x| (low..=high).contains(&x))
                .then_some(m)
        }
        (m, _) => m,
    };
    let mut filter = AttitudeFilter::new(*config, q0).with_gyro_bias(bias);
    let mut orientation = Vec::with_capacity(n);
    orientation.push(q0);
    for k in 1..n {
        filter.update(
            &ImuSample {
                gyro: 0.5 * (w[k - 1] + w[k]),
                specific_force: f[k],
                magnetic_field: magnetic_field.map(|m| m[k] - offset),
                at_rest: rest[k],
            },
            dt_s,
        );
        orientation.push(filter.orientation());
    }
    AttitudeEstimate {
        orientation,
        initial_gyro_bias: bias,
        final_gyro_bias: filter.gyro_bias(),
        rest_samples,
        magnetometer_samples: filter.magnetometer_samples_used(),
        hard_iron_offset: hard_iron,
    }
}

/// Largest RMS deviation of |m − c| from the fitted radius, relative to it, for which
/// [`hard_iron_offset`] accepts its fit.
pub const HARD_IRON_MAX_RESIDUAL: f64 = 0.1;
/// Smallest standard deviation of the field, relative to the fitted radius, in each of two
/// directions, for which [`hard_iron_offset`] accepts its fit.
pub const HARD_IRON_MIN_SPREAD: f64 = 0.2;

/// The hard-iron offset `c` of a magnetometer series: the centre of the sphere `|m − c| = r`
/// fitted by linear least squares (`2 m·c + (r² − |c|²) = |m|²`). A device that turns about one
/// axis only (a trolley about its vertical) draws a circle, not a sphere: where the field spreads
/// less than a fifth as much across its plane as along it, the circle is fitted in that plane and
/// the offset along its axis (which does not matter for the heading) is left at the mean field's.
/// `None` where the fit is poor ([`HARD_IRON_MAX_RESIDUAL`]), the device turned too little
/// ([`HARD_IRON_MIN_SPREAD`]) or there are fewer than 10 finite samples.
pub fn hard_iron_offset(m: &[Vector3<f64>]) -> Option<Vector3<f64>> {
    let finite: Vec<Vector3<f64>> = m
        .iter()
        .filter(|v| v.iter().all(|x| x.is_finite()))
        .copied()
        .collect();
    if finite.len() < 10 {
        return None;
    }
    let count = finite.len() as f64;
    let mean = finite.iter().sum::<Vector3<f64>>() / count;
    let covariance = finite
        .iter()
        .map(|v| (v - mean) * (v - mean).transpose())
        .sum::<nalgebra::Matrix3<f64>>()
        / count;
    let eigen = covariance.symmetric_eigen();
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
    let axes: Vec<Vector3<f64>> = order
        .iter()
        .map(|&i| eigen.eigenvectors.column(i).into_owned())
        .collect();
    let spread: Vec<f64> = order.iter().map(|&i| eigen.eigenvalues[i]).collect();
    let planar = spread[2] < (HARD_IRON_MIN_SPREAD * HARD_IRON_MIN_SPREAD) * spread[1];
    let dims = if planar { 2 } else { 3 };
    // Least squares in the principal axes, about the mean: rows (2 u, 1) · (c, d) = |u|².
    let coordinates = |v: &Vector3<f64>| {
        let d = v - mean;
        nalgebra::DVector::from_iterator(dims, axes[..dims].iter().map(|a| a.dot(&d)))
    };
    let mut ata = nalgebra::DMatrix::<f64>::zeros(dims + 1, dims + 1);
    let mut atb = nalgebra::DVector::<f64>::zeros(dims + 1);
    for v in &finite {
        let u = coordinates(v);
        let mut row = nalgebra::DVector::<f64>::from_element(dims + 1, 1.0);
        row.rows_mut(0, dims).copy_from(&(&u * 2.0));
        ata += &row * row.transpose();
        atb += &row * u.norm_squared();
    }
    let x = ata.lu().solve(&atb)?;
    let centre = x.rows(0, dims).into_owned();
    let radius = (x[dims] + centre.norm_squared()).max(0.0).sqrt();
    // The device must have turned enough to draw an arc: a spread of at least a fifth of the
    // radius in two directions.
    if !radius.is_finite() || radius <= 0.0 || spread[1] < (HARD_IRON_MIN_SPREAD * radius).powi(2) {
        return None;
    }
    let residual = (finite
        .iter()
        .map(|v| ((coordinates(v) - &centre).norm() - radius).powi(2))
        .sum::<f64>()
        / count)
        .sqrt();
    let offset = mean
        + axes[..dims]
            .iter()
            .zip(centre.iter())
            .map(|(a, c)| a * *c)
            .sum::<Vector3<f64>>();
    (residual <= HARD_IRON_MAX_RESIDUAL * radius).then_some(offset)
}

/// The up direction in the first sample's device frame: the specific force of the first
/// `seconds`, each sample carried back into the first sample's frame by the bias-corrected gyro,
/// averaged (a swinging phone's accelerations largely cancel over a step or two).
fn initial_up(
    f: &[Vector3<f64>],
    w: &[Vector3<f64>],
    bias: &Vector3<f64>,
    seconds: f64,
    dt_s: f64,
) -> Vector3<f64> {
    let n = ((seconds / dt_s).round() as usize).clamp(1, f.len());
    let mut first_from_k = UnitQuaternion::identity();
    let mut sum = f[0];
    for k in 1..n {
        first_from_k *= UnitQuaternion::from_scaled_axis((0.5 * (w[k - 1] + w[k]) - bias) * dt_s);
        sum += first_from_k * f[k];
    }
    if sum.norm() > 0.0 {
        sum
    } else {
        Vector3::z()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pdnav_core::trajectory::yaw;

    const G: f64 = STANDARD_GRAVITY_M_S2;
    const DT: f64 = 0.01;

    /// The angle between two orientations' up directions (atan2: exact near 0).
    fn up_error(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
        let up_a = a.inverse_transform_vector(&Vector3::z());
        let up_b = b.inverse_transform_vector(&Vector3::z());
        up_a.cross(&up_b).norm().atan2(up_a.dot(&up_b))
    }

    /// Device-frame specific force at rest for the orientation `q`.
    fn at_rest(q: &UnitQuaternion<f64>) -> Vector3<f64> {
        q.inverse_transform_vector(&Vector3::new(0.0, 0.0, G))
    }

    fn run(filter: &mut AttitudeFilter, sample: ImuSample, seconds: f64) {
        for _ in 0..(seconds / DT).round() as usize {
            filter.update(&sample, DT);
        }
    }

    fn sample(gyro: Vector3<f64>, specific_force: Vector3<f64>) -> ImuSample {
        ImuSample {
            gyro,
            specific_force,
            magnetic_field: None,
            at_rest: false,
        }
    }

    #[test]
    fn a_constant_rotation_rate_is_integrated_exactly() {
        // Turning at 0.5 rad/s about the device's x axis (horizontal, so gravity sweeps through
        // the device frame), then about the vertical: the estimate is the closed form
        // R(t) = Rx(ω t), and the accelerometer, agreeing with it, corrects nothing.
        let omega = 0.5;
        let n = 2000;
        let truth =
            |k: usize| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), omega * k as f64 * DT);
        let f: Vec<_> = (0..n).map(|k| at_rest(&truth(k))).collect();
        let w = vec![Vector3::new(omega, 0.0, 0.0); n];
        let est = estimate_attitude(&AttitudeConfig::default(), &f, &w, None, DT);
        assert_eq!(est.rest_samples, 0);
        for (k, q) in est.orientation.iter().enumerate() {
            assert!(
                q.angle_to(&truth(k)) < 1e-9,
                "{k}: {}",
                q.angle_to(&truth(k))
            );
        }
        let f = vec![Vector3::new(0.0, 0.0, G); n];
        let w = vec![Vector3::new(0.0, 0.0, omega); n];
        let est = estimate_attitude(&AttitudeConfig::default(), &f, &w, None, DT);
        let last = est.orientation[n - 1];
        let want = omega * (n - 1) as f64 * DT;
        assert!((wrap(yaw(&last) - want)).abs() < 1e-9, "{}", yaw(&last));
        assert!(up_error(&last, &UnitQuaternion::identity()) < 1e-9);
    }

    #[test]
    fn a_static_tilt_is_found_at_once_and_a_wrong_start_decays_at_the_tilt_gain() {
        let truth = UnitQuaternion::from_euler_angles(0.4, -0.7, 2.0);
        let n = 500;
        let f = vec![at_rest(&truth); n];
        let w = vec![Vector3::zeros(); n];
        let est = estimate_attitude(&AttitudeConfig::default(), &f, &w, None, DT);
        assert!(est.orientation.iter().all(|q| up_error(q, &truth) < 1e-12));
        // Started 0.3 rad off, without bias learning: the error angle e obeys
        // ė = −k_p sin e, so tan(e/2) = tan(e₀/2) exp(−k_p t).
        let config = AttitudeConfig {
            bias_gain_per_s2: 0.0,
            ..AttitudeConfig::default()
        };
        let e0 = 0.3;
        // Off about a horizontal world axis, so that the offset is all tilt.
        let start = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), e0) * truth;
        let mut filter = AttitudeFilter::new(config, start);
        for seconds in [2.0, 5.0, 10.0] {
            let mut filter = filter;
            run(
                &mut filter,
                sample(Vector3::zeros(), at_rest(&truth)),
                seconds,
            );
            let want = 2.0 * ((e0 / 2.0).tan() * (-config.tilt_gain_per_s * seconds).exp()).atan();
            let got = up_error(&filter.orientation(), &truth);
            assert!(
                (got - want).abs() < 2e-3 * e0,
                "{seconds} s: {got} vs {want}"
            );
        }
        // And the heading is untouched: the correction axis is horizontal in the world.
        let seconds = 20.0 / config.tilt_gain_per_s;
        run(
            &mut filter,
            sample(Vector3::zeros(), at_rest(&truth)),
            seconds,
        );
        let offset = filter.orientation() * truth.inverse();
        assert!(offset.angle() < 1e-4, "{}", offset.angle());
    }

    #[test]
    fn a_known_gyro_bias_is_learned_at_rest_and_removed_from_the_motion_after_it() {
        // 10 s lying still, then 60 s turning about the vertical at 0.3 rad/s, with a gyro
        // bias of (0.004, −0.006, 0.02) rad/s (the vertical part invisible to the accelerometer).
        let bias = Vector3::new(0.004, -0.006, 0.02);
        let (still, turning) = (1000, 6000);
        let n = still + turning;
        let omega = |k: usize| if k < still { 0.0 } else { 0.3 };
        let f = vec![Vector3::new(0.0, 0.0, G); n];
        let w: Vec<_> = (0..n)
            .map(|k| Vector3::new(0.0, 0.0, omega(k)) + bias)
            .collect();
        let heading: f64 = (1..n).map(|k| 0.5 * (omega(k - 1) + omega(k)) * DT).sum();
        let est = estimate_attitude(&AttitudeConfig::default(), &f, &w, None, DT);
        // The rest test finds the still part, up to the last few tenths of a second before the
        // turn (its windows reach into it); the bias is the gyro's mean there, exactly.
        assert!(
            est.rest_samples > still - 100 && est.rest_samples <= still,
            "{}",
            est.rest_samples
        );
        assert!((est.initial_gyro_bias - bias).norm() < 1e-12);
        let last = est.orientation[n - 1];
        assert!(wrap(yaw(&last) - heading).abs() < 1e-6, "{}", yaw(&last));
        assert!(up_error(&last, &UnitQuaternion::identity()) < 1e-6);
        // Without rest detection the vertical bias turns the heading by b_z t; the horizontal
        // bias is held off by the accelerometer and learned by the integral term.
        let config = AttitudeConfig {
            rest: None,
            ..AttitudeConfig::default()
        };
        let est = estimate_attitude(&config, &f, &w, None, DT);
        let drift = wrap(yaw(&est.orientation[n - 1]) - heading);
        assert!(
            (drift - bias.z * (n - 1) as f64 * DT).abs() < 5e-3,
            "{drift}"
        );
    }

    #[test]
    fn the_integral_term_learns_a_horizontal_bias_where_there_is_no_rest() {
        let config = AttitudeConfig {
            rest: None,
            ..AttitudeConfig::default()
        };
        let f = Vector3::new(0.0, 0.0, G);
        let mut filter = AttitudeFilter::new(config, UnitQuaternion::identity());
        let bias = Vector3::new(0.003, -0.002, 0.001);
        // The loop ė = b − b̂ − k_p e, b̂' = k_i e: its slow mode decays at
        // (k_p − √(k_p² − 4 k_i)) / 2; eight time constants of it.
        let (kp, ki) = (config.tilt_gain_per_s, config.bias_gain_per_s2);
        let seconds = (8.0 / ((kp - (kp * kp - 4.0 * ki).sqrt()) / 2.0)).round();
        run(&mut filter, sample(bias, f), seconds);
        // A proportional filter alone would keep a tilt of |b_xy| / k_p = 0.018 rad.
        let tilt = up_error(&filter.orientation(), &UnitQuaternion::identity());
        assert!(tilt < 1e-3, "{tilt}");
        assert!(
            (filter.gyro_bias().xy() - bias.xy()).norm() < 1e-4,
            "{}",
            filter.gyro_bias()
        );
        let heading = yaw(&filter.orientation());
        assert!((heading - bias.z * seconds).abs() < 0.01, "{heading}");
    }

    #[test]
    fn sustained_accelerations_and_rotations_are_not_taken_for_gravity() {
        // Accelerating at 10 m/s² forward: the specific force leans 45° from the vertical.
        let config = AttitudeConfig::default();
        let f = Vector3::new(10.0, 0.0, G);
        let mut filter = AttitudeFilter::new(config, UnitQuaternion::identity());
        run(&mut filter, sample(Vector3::zeros(), f), 10.0);
        let before = filter.orientation();
        run(&mut filter, sample(Vector3::zeros(), f), 1.0);
        assert!(before.angle_to(&filter.orientation()) < 1e-6);
        assert!(filter.gyro_bias().norm() < 1e-3, "{}", filter.gyro_bias());
        // Spinning fast, with a tilted specific force: no correction either.
        let mut filter = AttitudeFilter::new(config, UnitQuaternion::identity());
        let spin = Vector3::new(0.0, 0.0, 3.0);
        run(&mut filter, sample(spin, Vector3::new(1.0, 0.0, G)), 10.0);
        let up = filter.orientation() * Vector3::z();
        assert!(up.z > 0.02f64.cos(), "{up}");
    }

    /// True orientations, specific force and magnetic field.
    type Turn = (
        Vec<UnitQuaternion<f64>>,
        Vec<Vector3<f64>>,
        Vec<Vector3<f64>>,
    );

    /// A device tilted by `tilt` and turning at `omega` about the vertical, in a field of dip 60°
    /// pointing to world +x (the heading 0).
    fn tilted_turn(n: usize, tilt: UnitQuaternion<f64>, omega: f64) -> Turn {
        let field = Vector3::new(20.0, 0.0, -20.0 * 3f64.sqrt());
        let truth: Vec<_> = (0..n)
            .map(|k| {
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), omega * k as f64 * DT) * tilt
            })
            .collect();
        let f = truth.iter().map(at_rest).collect();
        let m = truth
            .iter()
            .map(|q| q.inverse_transform_vector(&field))
            .collect();
        (truth, f, m)
    }

    #[test]
    fn the_magnetometer_holds_a_biased_heading_and_its_integral_term_learns_the_bias() {
        // The loop and its gates, on a calibrated field (no hard-iron fit).
        let magnetometer = MagnetometerConfig {
            hard_iron: false,
            ..MagnetometerConfig::default()
        };
        let proportional = AttitudeConfig {
            rest: None,
            magnetometer: Some(MagnetometerConfig {
                bias_gain_per_s2: 0.0,
                ..magnetometer
            }),
            ..AttitudeConfig::default()
        };
        let (gain, reference_s) = (magnetometer.heading_gain_per_s, magnetometer.reference_s);
        let tilt = UnitQuaternion::from_euler_angles(0.5, -0.3, 0.0);
        let n = 200_000;
        let (truth, f, m) = tilted_turn(n, tilt, 0.1);
        // The gyro reads the truth's body rate plus a vertical-in-the-world bias of 0.005 rad/s.
        let b = 0.005;
        let w: Vec<_> = truth
            .iter()
            .map(|q| q.inverse_transform_vector(&Vector3::new(0.0, 0.0, 0.1 + b)))
            .collect();
        let heading_error = |est: &AttitudeEstimate| {
            let offset = truth[n - 1] * est.orientation[n - 1].inverse();
            wrap(yaw(&offset) - yaw(&(truth[0] * est.orientation[0].inverse())))
        };
        // The proportional loop ψ̇ = b − k_m (ψ − ψ_ref) settles at b / k_m from the reference,
        // itself the mean heading over its first seconds, b T / 2 after the start (the field is
        // tilt-compensated, so the tilt of the device does not enter).
        let est = estimate_attitude(&proportional, &f, &w, Some(&m), DT);
        assert!(
            est.magnetometer_samples > n - 500,
            "{}",
            est.magnetometer_samples
        );
        let want = -b * (1.0 / gain + reference_s / 2.0);
        let got = heading_error(&est);
        assert!((got - want).abs() < 2e-3, "{got} vs {want}");
        // With the integral term the offset from the reference vanishes and the bias is learned
        // about the device's vertical.
        let integral = AttitudeConfig {
            magnetometer: Some(magnetometer),
            ..proportional
        };
        let est = estimate_attitude(&integral, &f, &w, Some(&m), DT);
        let want = -b * reference_s / 2.0;
        let got = heading_error(&est);
        assert!((got - want).abs() < 2e-3, "{got} vs {want}");
        let up = tilt.inverse_transform_vector(&Vector3::z());
        assert!(
            (est.final_gyro_bias.dot(&up) - b).abs() < 1e-4,
            "{}",
            est.final_gyro_bias
        );
        // Without the magnetometer the heading drifts by b t.
        let plain = AttitudeConfig {
            magnetometer: None,
            ..proportional
        };
        let est = estimate_attitude(&plain, &f, &w, Some(&m), DT);
        let drift = wrap(-b * (n - 1) as f64 * DT);
        let got = heading_error(&est);
        assert!((got - drift).abs() < 2e-3, "{got} vs {drift}");
        // A field whose magnitude changes by a fifth once the reference is taken (a steel
        // pillar) is gated out: the heading drifts as without the magnetometer.
        let bent_from = ((reference_s + 0.5) / DT) as usize;
        let bent: Vec<_> = m
            .iter()
            .enumerate()
            .map(|(k, v)| if k < bent_from { *v } else { v * 1.2 })
            .collect();
        let est = estimate_attitude(&integral, &f, &w, Some(&bent), DT);
        assert_eq!(est.magnetometer_samples, 0);
        let got = heading_error(&est);
        assert!((got - drift).abs() < 2e-3, "{got} vs {drift}");
        // An uncalibrated field (a 600 µT offset, which a device that hardly turns cannot fit)
        // is not used at all: its direction is the device's own.
        let offset = Vector3::new(150.0, -80.0, 560.0);
        let (short, hard) = (600, AttitudeConfig::default());
        let raw: Vec<_> = m[..short].iter().map(|v| v + offset).collect();
        let est = estimate_attitude(&hard, &f[..short], &w[..short], Some(&raw), DT);
        assert_eq!((est.hard_iron_offset, est.magnetometer_samples), (None, 0));
    }

    #[test]
    fn the_hard_iron_offset_is_the_centre_of_the_sphere_or_of_the_circle() {
        // ADVIO-sized: a 50 µT field seen through a 600 µT offset.
        let field = Vector3::new(20.0, 0.0, -45.0);
        let offset = Vector3::new(150.0, -80.0, 560.0);
        // Tumbling through many orientations: the sphere's centre, exactly.
        let tumbling: Vec<_> = (0..3000)
            .map(|k| {
                let t = k as f64 * DT;
                let q = UnitQuaternion::from_euler_angles(1.3 * t, 0.7 * t, 0.4 * t);
                q.inverse_transform_vector(&field) + offset
            })
            .collect();
        let fit = hard_iron_offset(&tumbling).unwrap();
        assert!((fit - offset).norm() < 1e-6, "{fit}");
        // A tilted trolley turning about the vertical only: the circle's centre, right across
        // the circle's plane; along its axis the offset is unknown (and harmless).
        let tilt = UnitQuaternion::from_euler_angles(0.2, -0.1, 0.0);
        let (_, _, m) = tilted_turn(3000, tilt, 0.5);
        let circle: Vec<_> = m.iter().map(|v| v + offset).collect();
        let fit = hard_iron_offset(&circle).unwrap();
        let axis = tilt.inverse_transform_vector(&Vector3::z());
        assert!((fit - offset).cross(&axis).norm() < 1e-6, "{fit}");
        // After removing it, the field's horizontal part is the true one.
        let q = tilt;
        let h = q * (circle[0] - fit);
        let true_h = q * m[0];
        assert!((h.xy() - true_h.xy()).norm() < 1e-6, "{h} vs {true_h}");
        // A device that hardly turned (a 10° arc) gives no fit.
        let (_, _, m) = tilted_turn(100, tilt, 10f64.to_radians());
        assert_eq!(hard_iron_offset(&m), None);
    }

    #[test]
    fn a_swinging_phone_keeps_its_tilt_and_the_heading_only_follows_the_gyro() {
        // A phone swinging in pitch and roll while its carrier turns, with a 1 m/s² horizontal
        // sway in the specific force (what the old phone-log filter's test checked).
        let q = |t: f64| {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3 * t)
                * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.5 + 0.2 * (2.0 * t).sin())
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3 * (1.3 * t).cos())
        };
        let n = 12_000;
        let (mut truth, mut f, mut w) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            let t = i as f64 * DT;
            let h = 1e-5;
            let sway = Vector3::new((4.0 * t).sin(), (3.0 * t).cos(), 0.0);
            truth.push(q(t));
            f.push(q(t).inverse_transform_vector(&(sway + Vector3::new(0.0, 0.0, G))));
            w.push((q(t).inverse() * q(t + h)).scaled_axis() / h);
        }
        let est = estimate_attitude(&AttitudeConfig::default(), &f, &w, None, DT).orientation;
        // The start averages 0.5 s of a moving phone: off by several degrees, pulled in at
        // about k_p w (w ≈ 0.75 here) to the ~1° that the sway leaves.
        assert!(up_error(&est[0], &truth[0]) < 0.2);
        let settled = n / 2;
        let late = (settled..n)
            .map(|k| up_error(&est[k], &truth[k]))
            .fold(0.0, f64::max);
        assert!(late < 1.5f64.to_radians(), "{}", late.to_degrees());
        // With an exact gyro the heading offset to the truth stays put (the correction has no
        // vertical component).
        let offset = |k: usize| yaw(&(truth[k] * est[k].inverse()));
        let drift = (settled..n)
            .map(|k| (offset(k) - offset(settled)).sin().abs())
            .fold(0.0, f64::max);
        assert!(drift < 1f64.to_radians(), "{}", drift.to_degrees());
    }

    #[test]
    fn wrap_keeps_angles_in_one_turn() {
        for (a, want) in [
            (0.5, 0.5),
            (7.0, 7.0 - std::f64::consts::TAU),
            (-4.0, -4.0 + std::f64::consts::TAU),
        ] {
            assert!((wrap(a) - want).abs() < 1e-12);
        }
    }
}
