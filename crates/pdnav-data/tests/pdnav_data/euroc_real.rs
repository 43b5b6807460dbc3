//! The EuRoC loader on the real sequences in ../shared/data/euroc (skipped where absent).

use nalgebra::Vector3;
use pdnav_core::geometry::{integrate_velocity, Integrator};
use pdnav_core::io::shared_data::shared_data_or_skip;
use pdnav_data::loaders::euroc;
use pdnav_data::{Error, LoadOptions, OrientationSource, RECORDING_RATE_HZ};

use crate::real_data::{assert_gravity_up, median};

const SEQUENCES: [&str; 2] = ["V1_02_medium", "MH_04_difficult"];
const GRAVITY_TOLERANCE: f64 = 0.35;

#[test]
fn real_euroc_sequences_load_at_100_hz_with_consistent_labels() {
    let Some(root) =
        shared_data_or_skip("real_euroc_sequences_load_at_100_hz_with_consistent_labels")
    else {
        return;
    };
    for seq in SEQUENCES {
        let dir = root.join("euroc").join(seq);
        let rec =
            euroc::load(&dir, &LoadOptions::default()).unwrap_or_else(|e| panic!("{seq}: {e}"));
        assert_eq!(rec.metadata.sequence, seq);
        assert_eq!(rec.orientation_source, OrientationSource::GroundTruth);
        assert_eq!(rec.provenance.native_rate_hz, 200.0);
        let s = rec.summary();
        assert!(
            (s.rate_hz - RECORDING_RATE_HZ).abs() < 1e-3,
            "{seq}: {} Hz",
            s.rate_hz
        );
        // The ground truth covers ~83 s (V1_02) / ~99 s (MH_04) of the IMU's span.
        assert!(s.duration_s > 80.0, "{seq}: {} s", s.duration_s);

        let f = rec.mean_world_specific_force();
        assert_gravity_up(&f, GRAVITY_TOLERANCE, seq);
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
        let w_res: Vec<f64> = gt
            .angular_velocity
            .iter()
            .zip(&rec.angular_rate_world)
            .map(|(a, b)| (a - b).norm())
            .collect();
        let w_rms = (gt
            .angular_velocity
            .iter()
            .map(Vector3::norm_squared)
            .sum::<f64>()
            / gt.len() as f64)
            .sqrt();
        let med = median(w_res);
        eprintln!(
            "{seq}: n={} f=({:.3},{:.3},{:.3}) path={path:.2} int_path={int_path:.2} max_err={max_err:.4} \
             w_med_res={med:.3} w_rms={w_rms:.3}",
            rec.len(),
            f.x,
            f.y,
            f.z
        );
        assert!(max_err < 0.01 * path, "{seq}: {max_err} m of {path} m");
        assert!(
            (int_path - path).abs() < 0.01 * path,
            "{seq}: {int_path} vs {path}"
        );
        // The gyro carries a bias of a few 0.01 rad/s (EuRoC's own estimate), hence 0.15.
        assert!(
            med < 0.15 && med < 0.5 * w_rms,
            "{seq}: ω labels vs gyro {med} (rms {w_rms})"
        );
    }
}

#[test]
fn euroc_has_no_device_orientation() {
    let Some(root) = shared_data_or_skip("euroc_has_no_device_orientation") else {
        return;
    };
    let options = LoadOptions {
        orientation: Some(OrientationSource::Device),
    };
    let err = euroc::load(&root.join("euroc").join(SEQUENCES[0]), &options).unwrap_err();
    assert!(matches!(err, Error::Unsupported(_)), "{err}");
}
