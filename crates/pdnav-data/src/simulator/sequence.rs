//! One simulated sequence: everything that defines it ([`SequenceSpec`], what `simulation.json`
//! stores) and the signals it produces ([`SimulatedSequence`]).
//!
//! Per sample at [`SIMULATION_RATE_HZ`]: the path and gait give the body, the placement gives the
//! device's exact kinematics; the ideal sensors are `f = Rᵀ(a + g ẑ)`, `ω = Rᵀ ω_world` and
//! `m = Rᵀ B`; the device's error model turns them into measurements, and the orientation filter
//! runs on the measurements. All motion is below 40 Hz (the pass band of the 200 → 100 Hz
//! decimation), so the analytic values are sampled directly.

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::make_sign_continuous;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use super::gait::Gait;
use super::path::{PathSampler, Scenario};
use super::people::Person;
use super::placement::{DeviceMotion, Placement};
use super::sensor::{ImuErrors, SensorProcess};
use crate::attitude::{AttitudeConfig, AttitudeFilter, ImuSample};
use crate::{Error, Result};

/// The rate of the simulated streams: RIDI's 200 Hz.
pub const SIMULATION_RATE_HZ: f64 = 200.0;
/// Sample period in nanoseconds (exact at 200 Hz).
pub const SAMPLE_PERIOD_NS: i64 = 5_000_000;
/// Gravity (m/s²): the 9.81 that the loaders' and the authors' unit conversions use (OxIOD's
/// `× 9.81`), rather than the standard 9.80665; the 0.003 m/s² difference is far below the
/// accelerometers' biases.
pub const GRAVITY_M_S2: f64 = 9.81;
/// Highest motion frequency the sampling without anti-alias filter is valid for (Hz).
pub const MAX_MOTION_FREQUENCY_HZ: f64 = 40.0;

/// Everything that defines one simulated sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceSpec {
    /// RIDI-style name `<person>_<placement><trial>`.
    pub name: String,
    /// Seed of the sequence's own random draws (motion details, sensor noise).
    pub seed: u64,
    pub samples: usize,
    pub person: Person,
    pub placement: Placement,
    pub imu: ImuErrors,
    pub scenario: Scenario,
    /// Earth's magnetic field in the ground-truth world frame (µT).
    pub magnetic_field_ut: [f64; 3],
    /// Heading of the game-rotation-vector world frame relative to the ground-truth world (rad).
    pub rv_heading_offset_rad: f64,
    /// Timestamp of the first sample (ns), like a phone's time since boot.
    pub start_time_ns: i64,
}

impl SequenceSpec {
    pub fn duration_s(&self) -> f64 {
        self.samples.saturating_sub(1) as f64 / SIMULATION_RATE_HZ
    }

    pub fn validate(&self) -> Result<()> {
        self.scenario.validate()?;
        self.imu.validate()?;
        if self.samples < 2 {
            return Err(Error::invalid(format!(
                "sequence {}: needs at least 2 samples",
                self.name
            )));
        }
        if self.duration_s() > self.scenario.duration_s + 1e-9 {
            return Err(Error::invalid(format!(
                "sequence {}: {} samples last longer than its {} s scenario",
                self.name, self.samples, self.scenario.duration_s
            )));
        }
        let finite = self.magnetic_field_ut.iter().all(|v| v.is_finite())
            && self.rv_heading_offset_rad.is_finite();
        if !finite {
            return Err(Error::invalid(format!(
                "sequence {}: non-finite field or offset",
                self.name
            )));
        }
        Ok(())
    }
}

/// The streams of one sequence at [`SIMULATION_RATE_HZ`] (device frame unless said otherwise).
#[derive(Debug, Clone, PartialEq)]
pub struct SimulatedSequence {
    pub time_ns: Vec<i64>,
    /// Ground-truth device position in the world frame (m).
    pub position: Vec<Vector3<f64>>,
    /// Ground-truth device → world orientation.
    pub orientation: Vec<UnitQuaternion<f64>>,
    /// Measured angular rate (rad/s).
    pub gyro: Vec<Vector3<f64>>,
    /// Measured specific force, gravity included (m/s²).
    pub acce: Vec<Vector3<f64>>,
    /// `acce − grav`.
    pub linacce: Vec<Vector3<f64>>,
    /// The filter's gravity estimate (m/s²).
    pub grav: Vec<Vector3<f64>>,
    /// Measured magnetic field (µT).
    pub magnet: Vec<Vector3<f64>>,
    /// The device's orientation estimate, device → its own world frame (game rotation vector).
    pub rv: Vec<UnitQuaternion<f64>>,
    /// Error-free angular rate and specific force, for checking the error model.
    pub ideal_gyro: Vec<Vector3<f64>>,
    pub ideal_acce: Vec<Vector3<f64>>,
}

impl SimulatedSequence {
    pub fn len(&self) -> usize {
        self.time_ns.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time_ns.is_empty()
    }
}

/// Simulates `spec` (deterministic: the same spec gives the same numbers).
pub fn simulate_sequence(spec: &SequenceSpec) -> Result<SimulatedSequence> {
    spec.validate()?;
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(spec.seed);
    let dt = 1.0 / SIMULATION_RATE_HZ;
    let mut path = PathSampler::new(&spec.scenario, dt, &mut rng);
    let gait = Gait::new(&spec.person);
    let motion = DeviceMotion::new(spec.placement, &spec.person, &mut rng);
    let mut gyro_sensor = SensorProcess::new(&spec.imu.gyro, SIMULATION_RATE_HZ, &mut rng);
    let mut accel_sensor = SensorProcess::new(&spec.imu.accel, SIMULATION_RATE_HZ, &mut rng);
    let mut magnet_sensor = SensorProcess::new(&spec.imu.magnet, SIMULATION_RATE_HZ, &mut rng);
    let field = Vector3::from(spec.magnetic_field_ut);
    let rv_offset = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), spec.rv_heading_offset_rad);

    let n = spec.samples;
    let mut out = SimulatedSequence {
        time_ns: Vec::with_capacity(n),
        position: Vec::with_capacity(n),
        orientation: Vec::with_capacity(n),
        gyro: Vec::with_capacity(n),
        acce: Vec::with_capacity(n),
        linacce: Vec::with_capacity(n),
        grav: Vec::with_capacity(n),
        magnet: Vec::with_capacity(n),
        rv: Vec::with_capacity(n),
        ideal_gyro: Vec::with_capacity(n),
        ideal_acce: Vec::with_capacity(n),
    };
    let mut filter: Option<AttitudeFilter> = None;
    for k in 0..n {
        let t = k as f64 * dt;
        let state = path.next_state();
        let body = state.frame.then(&gait.body(&state));
        let device = motion.device(t, &state, &body);
        let ideal_gyro = device.body_angular_velocity();
        let ideal_acce = device.specific_force(GRAVITY_M_S2);
        let gyro = gyro_sensor.measure(&ideal_gyro, &mut rng);
        let acce = accel_sensor.measure(&ideal_acce, &mut rng);
        let magnet = magnet_sensor.measure(
            &device.orientation.inverse_transform_vector(&field),
            &mut rng,
        );
        let filter = match &mut filter {
            Some(f) => {
                f.update(
                    &ImuSample {
                        gyro,
                        specific_force: acce,
                        magnetic_field: None,
                        at_rest: false,
                    },
                    dt,
                );
                f
            }
            // The phone's fusion has settled before the recording starts: true tilt, own heading.
            None => filter.insert(AttitudeFilter::new(
                AttitudeConfig::game_rotation_vector(GRAVITY_M_S2),
                rv_offset * device.orientation,
            )),
        };
        let grav = filter.gravity();
        out.time_ns
            .push(spec.start_time_ns + k as i64 * SAMPLE_PERIOD_NS);
        out.position.push(device.position);
        out.orientation.push(device.orientation);
        out.gyro.push(gyro);
        out.acce.push(acce);
        out.linacce.push(acce - grav);
        out.grav.push(grav);
        out.magnet.push(magnet);
        out.rv.push(filter.orientation());
        out.ideal_gyro.push(ideal_gyro);
        out.ideal_acce.push(ideal_acce);
    }
    make_sign_continuous(&mut out.orientation);
    make_sign_continuous(&mut out.rv);
    if let Some(i) = out
        .position
        .iter()
        .position(|p| !p.iter().all(|v| v.is_finite()))
    {
        return Err(Error::invalid(format!(
            "sequence {}: non-finite position at sample {i}",
            spec.name
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    //! The placements' tests: here rather than in `placement`, because they use this module's
    //! constants and this module uses `placement`.

    use super::*;
    use crate::simulator::path::Segment;
    use strum::VariantArray;

    /// The device frame's specific force, standing still (gait 0) at time 0.
    fn at_rest(placement: Placement, seed: u64) -> (Vector3<f64>, DeviceMotion) {
        let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed);
        let person = Person::random("sim01".into(), &mut rng);
        let scenario = Scenario::new(0.0, 0.0, vec![Segment::stand(&person, 5.0)], vec![]).unwrap();
        let mut path = PathSampler::new(&scenario, 0.005, &mut rng);
        let state = path.next_state();
        let body = state.frame.then(&Gait::new(&person).body(&state));
        let motion = DeviceMotion::new(placement, &person, &mut rng);
        let device = motion.device(0.0, &state, &body);
        (device.specific_force(GRAVITY_M_S2) / GRAVITY_M_S2, motion)
    }

    #[test]
    fn devices_sit_the_way_they_are_carried() {
        for seed in 0..5 {
            // Screen up, tilted toward the face: gravity on +z and +y.
            let (f, _) = at_rest(Placement::Handheld, seed);
            assert!(f.z > 0.5 && f.y > 0.2, "handheld {f}");
            // Upright (either way up) in the pocket, screen toward the thigh.
            let (f, _) = at_rest(Placement::Pocket, seed);
            assert!(f.y.abs() > 0.9, "pocket {f}");
            // Chest: upright, screen out. Head: upright.
            for p in [Placement::Body, Placement::Head] {
                let (f, _) = at_rest(p, seed);
                assert!(f.y > 0.9, "{p} {f}");
            }
            // Trolley: lying flat, screen up. Swinging hand: top forward, x up.
            let (f, _) = at_rest(Placement::Trolley, seed);
            assert!(f.z > 0.95, "trolley {f}");
            let (f, _) = at_rest(Placement::HandheldFast, seed);
            assert!(f.x > 0.95, "handheld fast {f}");
        }
    }

    #[test]
    fn placement_motion_stays_under_the_decimation_pass_band_and_names_round_trip() {
        for &p in Placement::VARIANTS {
            let (_, motion) = at_rest(p, 1);
            assert!(motion.max_frequency_hz() < MAX_MOTION_FREQUENCY_HZ, "{p}");
            assert_eq!(p.name().parse::<Placement>().unwrap(), p);
            assert_eq!(p.ridi_name().parse::<Placement>().unwrap(), p);
            assert!(!p.ridi_name().ends_with(|c: char| c.is_ascii_digit()));
        }
        assert!("sofa".parse::<Placement>().is_err());
    }
}
