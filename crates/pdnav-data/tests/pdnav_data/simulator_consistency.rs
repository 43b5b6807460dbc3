//! The simulator's physics is self-consistent for every placement (the accelerometer is the
//! second derivative of the positions plus gravity, the gyroscope the rate of the orientations),
//! and its output passes the loaders' consistency tests through the RIDI loader: world-frame
//! gravity, velocity labels integrating back to the path, world-frame angular-velocity labels
//! agreeing with the rotated gyro.

use std::collections::HashSet;

use nalgebra::Vector3;
use pdnav_core::geometry::{integrate_velocity, Integrator};
use pdnav_data::loaders::split::{split_list, Split};
use pdnav_data::loaders::{load, Format, LoadOptions};
use pdnav_data::simulator::{
    plan, simulate_dataset, simulate_sequence, Placement, SimulationConfig, GRAVITY_M_S2,
    SIMULATION_RATE_HZ,
};
use pdnav_data::{OrientationSource, RECORDING_RATE_HZ};
use strum::VariantArray;

const GRAVITY_TOLERANCE: f64 = 0.35;

/// Seven 30 s sequences: one per placement.
fn config() -> SimulationConfig {
    SimulationConfig {
        minutes: 3.5,
        seed: 7,
        people: 7,
        sequence_minutes: 0.5,
    }
}

fn rms(x: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in x {
        s += v * v;
        n += 1;
    }
    (s / n as f64).sqrt()
}

fn median(mut x: Vec<f64>) -> f64 {
    let mid = x.len() / 2;
    *x.select_nth_unstable_by(mid, f64::total_cmp).1
}

#[test]
fn ideal_sensors_are_the_derivatives_of_the_true_motion_for_every_placement() {
    let manifest = plan(&config()).unwrap();
    let placements: HashSet<Placement> = manifest
        .sequences
        .iter()
        .map(|s| s.spec.placement)
        .collect();
    assert_eq!(placements.len(), Placement::VARIANTS.len());
    let dt = 1.0 / SIMULATION_RATE_HZ;
    for entry in &manifest.sequences {
        let spec = &entry.spec;
        let seq = simulate_sequence(spec).unwrap();
        let n = seq.len();
        assert_eq!(n, spec.samples);
        // World specific force minus gravity against the second derivative of the positions, and
        // the body rate against the rate of the orientations, both from fourth-order central
        // differences (Richardson-extrapolated), so that the residual is the simulator's and not
        // the differences' (hand tremor reaches 10 Hz).
        let interior = 2..n - 2;
        let acc_res = rms(interior.clone().map(|k| {
            let p = |j: usize| seq.position[j];
            let fd = (-p(k + 2) + 16.0 * p(k + 1) - 30.0 * p(k) + 16.0 * p(k - 1) - p(k - 2))
                / (12.0 * dt * dt);
            let f = seq.orientation[k] * seq.ideal_acce[k] - Vector3::new(0.0, 0.0, GRAVITY_M_S2);
            (f - fd).norm()
        }));
        let acc_rms = rms(seq
            .ideal_acce
            .iter()
            .zip(&seq.orientation)
            .map(|(f, q)| (q * f - Vector3::new(0.0, 0.0, GRAVITY_M_S2)).norm()));
        let gyro_res = rms(interior.map(|k| {
            let rate = |j: usize| {
                (seq.orientation[k - j].inverse() * seq.orientation[k + j]).scaled_axis()
                    / (2.0 * j as f64 * dt)
            };
            ((4.0 * rate(1) - rate(2)) / 3.0 - seq.ideal_gyro[k]).norm()
        }));
        let gyro_rms = rms(seq.ideal_gyro.iter().map(|w| w.norm()));
        eprintln!(
            "{}: acc residual {acc_res:.2e} of {acc_rms:.3} m/s², gyro residual {gyro_res:.2e} of {gyro_rms:.3} rad/s",
            spec.name
        );
        assert!(acc_res < 1e-3 * acc_rms, "{}: {acc_res} m/s²", spec.name);
        assert!(
            gyro_res < 1e-3 * gyro_rms,
            "{}: {gyro_res} rad/s",
            spec.name
        );
        // The measurements differ from the ideal values by the error model only.
        let noise = rms(seq
            .acce
            .iter()
            .zip(&seq.ideal_acce)
            .map(|(m, i)| (m - i).norm()));
        let want = spec.imu.accel.noise_density * SIMULATION_RATE_HZ.sqrt() * 3f64.sqrt();
        assert!(
            noise > 0.9 * want && noise < want + 0.3,
            "{}: {noise} vs {want}",
            spec.name
        );
    }
}

#[test]
fn simulated_data_passes_the_loader_consistency_checks() {
    let dir = tempfile::tempdir().unwrap();
    let report = simulate_dataset(&config(), dir.path(), &mut |_| {}).unwrap();
    let mut listed = Vec::new();
    for split in [Split::Train, Split::Val, Split::Test] {
        let list = split_list(Format::Ridi, dir.path(), split).unwrap();
        assert!(!list.sequences.is_empty(), "{split} is empty");
        listed.extend(list.require_all().unwrap());
    }
    assert_eq!(listed.len(), report.manifest.sequences.len());
    for entry in &report.manifest.sequences {
        let spec = &entry.spec;
        let seq_dir = dir.path().join("datasets/data_publish_v2").join(&spec.name);
        assert!(listed.contains(&seq_dir), "{} not listed", spec.name);
        let rec = load(&seq_dir, None, &LoadOptions::default()).unwrap();
        assert_eq!(rec.orientation_source, OrientationSource::Device);
        assert!((rec.provenance.native_rate_hz - SIMULATION_RATE_HZ).abs() < 0.01);
        assert!(
            (rec.duration_s() - spec.duration_s()).abs() < 0.02,
            "{}",
            spec.name
        );
        assert_eq!(
            rec.metadata.person.as_deref(),
            Some(spec.person.name.as_str())
        );
        // The loader keeps the mount word only: "handheld fast" reads as handheld.
        let placement = match spec.placement {
            Placement::HandheldFast => "handheld",
            other => other.name(),
        };
        assert_eq!(
            rec.metadata.placement.as_deref(),
            Some(placement),
            "{}",
            spec.name
        );

        let f = rec.mean_world_specific_force();
        for axis in 0..3 {
            let want = [0.0, 0.0, 9.81][axis];
            assert!(
                (f[axis] - want).abs() <= GRAVITY_TOLERANCE,
                "{}: {f:?}",
                spec.name
            );
        }
        let gt = rec.ground_truth.as_ref().unwrap();
        let p = integrate_velocity(
            &gt.velocity,
            1.0 / RECORDING_RATE_HZ,
            gt.position[0],
            Integrator::Trapezoid,
        );
        let path = gt.path_length_m();
        let max_err = p
            .iter()
            .zip(&gt.position)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        let int_path: f64 = p.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        assert!(path > 5.0, "{}: only {path} m walked", spec.name);
        assert!(
            max_err < 0.01 * path,
            "{}: {max_err} m of {path} m",
            spec.name
        );
        assert!(
            (int_path - path).abs() < 0.01 * path,
            "{}: {int_path} vs {path}",
            spec.name
        );

        let w_rms = rms(gt.angular_velocity.iter().map(|w| w.norm()));
        for &source in OrientationSource::VARIANTS {
            let rec = load(
                &seq_dir,
                None,
                &LoadOptions {
                    orientation: Some(source),
                },
            )
            .unwrap();
            let gt = rec.ground_truth.as_ref().unwrap();
            let res: Vec<f64> = gt
                .angular_velocity
                .iter()
                .zip(&rec.angular_rate_world)
                .map(|(a, b)| (a - b).norm())
                .collect();
            let med = median(res);
            eprintln!(
                "{} {source}: ω labels vs rotated gyro, median {med:.4} (rms {w_rms:.3}) rad/s",
                spec.name
            );
            // Ground truth: the gyro's noise, bias and scale errors (under 1 % of the rate).
            // Device: plus the estimate's tilt and heading errors of a few degrees.
            let limit = match source {
                OrientationSource::GroundTruth => 0.005 + 0.01 * w_rms,
                OrientationSource::Device => 0.01 + 0.03 * w_rms,
            };
            assert!(
                med < limit && med < 0.5 * w_rms,
                "{} {source}: {med} (rms {w_rms})",
                spec.name
            );
        }
    }
}
