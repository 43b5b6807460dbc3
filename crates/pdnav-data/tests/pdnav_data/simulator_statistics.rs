//! The simulator's statistics against the parameters it was given: step frequency (the peak of
//! the vertical acceleration spectrum), walking speed, sensor noise and bias at rest, and the
//! device orientation estimate's drift.

use std::f64::consts::TAU;

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::trajectory::yaw;
use pdnav_data::simulator::{
    simulate_sequence, DeviceModel, Person, Placement, Scenario, Segment, SequenceSpec,
    SimulatedSequence, DEVICE_MODELS, GRAVITY_M_S2, SIMULATION_RATE_HZ,
};
use rand::SeedableRng;

const STILL_S: f64 = 10.0;
const WALK_S: f64 = 60.0;

fn rng(seed: u64) -> rand::rngs::Xoshiro256PlusPlus {
    rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed)
}

fn person() -> Person {
    Person::random("sim01".into(), &mut rng(11))
}

fn spec(
    placement: Placement,
    scenario: Scenario,
    person: Person,
    model: &DeviceModel,
) -> SequenceSpec {
    SequenceSpec {
        name: format!("sim01_{}1", placement.ridi_name()),
        seed: 1234,
        samples: (scenario.duration_s * SIMULATION_RATE_HZ) as usize,
        person,
        placement,
        imu: model.draw(&mut rng(99)),
        scenario,
        magnetic_field_ut: [20.0, 5.0, -40.0],
        rv_heading_offset_rad: 1.1,
        start_time_ns: 1_000_000_000_000,
    }
}

/// Samples of `seq` from `t0` to `t1` seconds.
fn span(t0: f64, t1: f64) -> std::ops::Range<usize> {
    (t0 * SIMULATION_RATE_HZ) as usize..(t1 * SIMULATION_RATE_HZ) as usize
}

/// Frequency (Hz) of the largest DFT magnitude of `x` between `lo` and `hi`, scanned finely.
fn spectral_peak(x: &[f64], lo: f64, hi: f64) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let power = |f: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, v) in x.iter().enumerate() {
            let (s, c) = (TAU * f * k as f64 / SIMULATION_RATE_HZ).sin_cos();
            re += (v - mean) * c;
            im -= (v - mean) * s;
        }
        re * re + im * im
    };
    let steps = ((hi - lo) / 0.002) as usize;
    (0..=steps)
        .map(|i| lo + i as f64 * 0.002)
        .max_by(|a, b| power(*a).total_cmp(&power(*b)))
        .unwrap()
}

#[test]
fn step_frequency_and_speed_are_the_configured_ones() {
    let p = person();
    for (placement, k) in [
        (Placement::Body, 1.0),
        (Placement::Handheld, 0.8),
        (Placement::Pocket, 1.25),
    ] {
        let walk = Segment::walk(&p, k, WALK_S);
        let scenario = Scenario::new(
            0.4,
            0.0,
            vec![
                Segment::stand(&p, STILL_S),
                walk,
                Segment::stand(&p, STILL_S),
            ],
            vec![],
        )
        .unwrap();
        let seq =
            simulate_sequence(&spec(placement, scenario, p.clone(), &DEVICE_MODELS[0])).unwrap();
        // Away from the start and stop transitions.
        let r = span(STILL_S + 5.0, STILL_S + WALK_S - 5.0);
        let vertical: Vec<f64> = r
            .clone()
            .map(|i| (seq.orientation[i] * seq.acce[i]).z - GRAVITY_M_S2)
            .collect();
        let peak = spectral_peak(&vertical, 0.5, 4.0);
        // 50 s of data resolve the peak to well under 0.02 Hz.
        assert!(
            (peak - walk.cadence_hz).abs() < 0.01,
            "{placement}: peak {peak} Hz, cadence {} Hz",
            walk.cadence_hz
        );
        // Straight walk: the net displacement over the span is the speed times the time.
        let d = seq.position[r.end - 1] - seq.position[r.start];
        let speed = d.xy().norm() / ((r.len() - 1) as f64 / SIMULATION_RATE_HZ);
        assert!(
            (speed / walk.speed_m_s - 1.0).abs() < 0.005,
            "{placement}: {speed} vs {}",
            walk.speed_m_s
        );
        assert!((walk.speed_m_s - k * p.speed_m_s).abs() < 1e-9);
        // The heading is the scenario's.
        assert!((d.y.atan2(d.x) - 0.4).abs() < 0.01, "{placement}");
    }
}

/// √(mean of squared first differences / 2) per axis, pooled: the white noise level, free of
/// the slow bias and of the (tiny) motion at rest.
fn difference_noise(x: &[Vector3<f64>]) -> f64 {
    let ss: f64 = x.windows(2).map(|w| (w[1] - w[0]).norm_squared()).sum();
    (ss / (3.0 * (x.len() - 1) as f64) / 2.0).sqrt()
}

fn still(
    seconds: f64,
    model: &DeviceModel,
    placement: Placement,
) -> (SequenceSpec, SimulatedSequence) {
    let p = person();
    let scenario = Scenario::new(0.0, 0.0, vec![Segment::stand(&p, seconds)], vec![]).unwrap();
    let spec = spec(placement, scenario, p, model);
    let seq = simulate_sequence(&spec).unwrap();
    (spec, seq)
}

#[test]
fn noise_levels_at_rest_match_the_device_densities() {
    for model in &DEVICE_MODELS {
        let (spec, seq) = still(40.0, model, Placement::Body);
        for (what, x, errors) in [
            ("gyro", &seq.gyro, &spec.imu.gyro),
            ("acce", &seq.acce, &spec.imu.accel),
            ("magnet", &seq.magnet, &spec.imu.magnet),
        ] {
            let got = difference_noise(x);
            let want = errors.noise_density * SIMULATION_RATE_HZ.sqrt();
            // 24 000 differences: about 0.5 % standard error.
            assert!(
                (got / want - 1.0).abs() < 0.03,
                "{} {what}: {got} vs {want}",
                model.name
            );
        }
        // The mean error at rest, beyond the scale and misalignment of the true values, is the
        // constant bias, give or take the slow bias terms and the noise.
        for (what, x, ideal, errors) in [
            ("gyro", &seq.gyro, &seq.ideal_gyro, &spec.imu.gyro),
            ("acce", &seq.acce, &seq.ideal_acce, &spec.imu.accel),
        ] {
            let n = x.len() as f64;
            let axes = errors.axis_matrix();
            let mean = x
                .iter()
                .zip(ideal.iter())
                .map(|(m, i)| m - axes * i)
                .sum::<Vector3<f64>>()
                / n;
            let seconds = n / SIMULATION_RATE_HZ;
            let slack = 4.0
                * (errors.bias_instability
                    + errors.bias_random_walk * seconds.sqrt()
                    + errors.white_noise_sd(SIMULATION_RATE_HZ) / n.sqrt());
            for axis in 0..3 {
                let off = (mean[axis] - errors.constant_bias[axis]).abs();
                assert!(
                    off < slack,
                    "{} {what}[{axis}]: mean error {} vs bias {} (slack {slack})",
                    model.name,
                    mean[axis],
                    errors.constant_bias[axis]
                );
            }
        }
    }
}

#[test]
fn device_orientation_keeps_the_tilt_and_drifts_in_heading() {
    let p = person();
    let mut segments = vec![Segment::stand(&p, 8.0)];
    for k in [1.0, 0.8, 1.2, 1.0] {
        segments.push(Segment::walk(&p, k, 30.0));
    }
    segments.push(Segment::stand(&p, 8.0));
    let turns = (0..6)
        .map(|i| pdnav_data::simulator::Turn {
            start_s: 15.0 + 17.0 * i as f64,
            duration_s: 1.5,
            angle_rad: if i % 2 == 0 { 1.6 } else { -2.4 },
        })
        .collect();
    let scenario = Scenario::new(0.0, 0.05, segments, turns).unwrap();
    let spec = spec(Placement::Handheld, scenario, p, &DEVICE_MODELS[2]);
    let seq = simulate_sequence(&spec).unwrap();
    // The game rotation vector's world differs from the truth's by the configured heading.
    let offset = seq.rv[0] * seq.orientation[0].inverse();
    assert!((yaw(&offset) - spec.rv_heading_offset_rad).abs() < 1e-9);
    let align: UnitQuaternion<f64> = offset.inverse();
    let (mut worst_tilt, mut last_yaw) = (0.0f64, 0.0);
    for (rv, truth) in seq.rv.iter().zip(&seq.orientation) {
        let error = align * rv * truth.inverse();
        let up = error * Vector3::z();
        worst_tilt = worst_tilt.max(up.z.clamp(-1.0, 1.0).acos());
        last_yaw = yaw(&error);
    }
    assert!(
        worst_tilt < 2f64.to_radians(),
        "tilt error up to {}°",
        worst_tilt.to_degrees()
    );
    // A heading drift of a consumer phone over ~2.5 minutes: visible, but degrees, not tens.
    let drift = last_yaw.abs().to_degrees();
    assert!(drift > 0.05 && drift < 10.0, "heading drift {drift}°");
}
