//! The filter on a real OxIOD recording (skipped where the shared data are absent): device-frame
//! IMU, started from the Vicon ground truth as TLIO's `--initialize_with_vio` (with the offline
//! gyro bias, as `--initialize_with_offline_calib`), with the ground truth's own window
//! displacements (σ = 2 cm) as the measurement source: a perfect network. The filter must stay
//! on the ground truth; what is left is its yaw drift (unobservable to TLIO: the measurement
//! turns with the filter's yaw), the IMU's noise, the ground truth's tilt error and the lever arm
//! between the Vicon markers and the IMU.

use nalgebra::Vector3;
use pdnav_core::io::shared_data::shared_data_or_skip;
use pdnav_core::metrics::ate::{orientation_ate, position_ate};
use pdnav_core::metrics::protocol::Reduction;
use pdnav_core::trajectory::yaw;
use pdnav_data::loaders::oxiod;
use pdnav_data::{CalibrationMethod, LoadOptions, OrientationSource};
use pdnav_filter::{run, Block, EkfConfig, ImuSample, Initialization, ReferenceTrajectory};

use crate::support::{to_local, TruthSource};

/// Seconds of the recording used: enough for the gate to converge and act, short enough to be fast.
const SECONDS: f64 = 90.0;

#[test]
fn ground_truth_displacements_keep_the_filter_on_an_oxiod_walk() {
    let Some(root) =
        shared_data_or_skip("ground_truth_displacements_keep_the_filter_on_an_oxiod_walk")
    else {
        return;
    };
    let pairs = pdnav_data::sources::oxiod_pairs_below(&root.join("oxiod")).unwrap();
    let imu_path = pairs
        .iter()
        .find(|p| p.to_string_lossy().contains("handheld"))
        .expect("no handheld OxIOD recording");
    let options = LoadOptions {
        orientation: Some(OrientationSource::GroundTruth),
    };
    let rec = oxiod::load(imu_path, &options).unwrap();
    let gt = rec.ground_truth.as_ref().unwrap();
    let n = ((SECONDS * pdnav_data::RECORDING_RATE_HZ) as usize + 1).min(rec.len());
    let samples: Vec<ImuSample> = (0..n)
        .map(|k| ImuSample {
            t: rec.t[k],
            gyro: rec.angular_rate_device[k],
            acc: rec.specific_force_device[k],
        })
        .collect();
    let reference = ReferenceTrajectory::new(
        rec.t[..n].to_vec(),
        gt.orientation[..n].to_vec(),
        gt.position[..n].to_vec(),
        gt.velocity[..n].to_vec(),
    )
    .unwrap();
    // TLIO's --initialize_with_offline_calib: this iPhone's gyro is ~0.01 rad/s off, far beyond
    // what the b_g prior (σ 1e-4 rad/s) can learn, so start from the bias the loader's
    // calibration fit saw. It fits ω_body ≈ R ω_gyro + b; the filter subtracts b_g from the gyro.
    let calibration = &rec.provenance.calibration;
    let CalibrationMethod::Estimated(fit) = &calibration.method else {
        panic!("OxIOD calibrations are estimated");
    };
    let init = Initialization::Reference {
        reference,
        gyro_bias: -(calibration.imu_to_body.inverse() * fit.gyro_bias_body),
        accel_bias: Vector3::zeros(),
    };
    // A perfect network: the ground truth's displacement in its own local frame at t_i (clone
    // times fall on the 100 Hz grid).
    let (t0, rate) = (rec.t[0], pdnav_data::RECORDING_RATE_HZ);
    let index = |t: f64| (((t - t0) * rate).round() as usize).min(n - 1);
    let displacement = |t_i: f64, t_j: f64| {
        let (i, j) = (index(t_i), index(t_j));
        to_local(yaw(&gt.orientation[i]), &(gt.position[j] - gt.position[i]))
    };
    let mut source = TruthSource::new(displacement, 0.02, rate);
    let track = run(&samples, &init, &EkfConfig::default(), &mut source).unwrap();

    // Scored by pdnav-core's metrics on the track's trajectory, sample by sample (no alignment:
    // the filter starts in the ground truth's frame).
    let est = track.trajectory();
    let rmse = position_ate(&gt.position[..n], &est.p, Reduction::EuclideanRmse, 3).unwrap();
    let max_err = est
        .p
        .iter()
        .zip(&gt.position)
        .map(|(p, g)| (p - g).norm())
        .fold(0.0, f64::max);
    let att_rmse = orientation_ate(&gt.orientation[..n], est.q.as_ref().unwrap())
        .unwrap()
        .to_degrees();
    let max_sigma = track
        .points
        .iter()
        .map(|p| p.std(Block::Position).max())
        .fold(0.0, f64::max);
    let late_sigma = track.points[200..]
        .iter()
        .map(|p| p.std(Block::Position).max())
        .fold(0.0, f64::max);
    let chi2: Vec<f64> = track.updates.iter().filter_map(|u| u.chi2).collect();
    let mean_chi2 = chi2.iter().sum::<f64>() / chi2.len() as f64;
    let c = track.counters();
    eprintln!(
        "{}: {:.0} s, {:.1} m walked; position error RMSE {rmse:.3} m, max {max_err:.3} m; \
         orientation RMSE {att_rmse:.2}°; position σ up to {max_sigma:.3} m, {late_sigma:.3} m \
         after 2 s; mean χ² {mean_chi2:.2}; {c:?}",
        rec.metadata.sequence,
        rec.t[n - 1] - t0,
        gt.position[..n]
            .windows(2)
            .map(|w| (w[1] - w[0]).norm())
            .sum::<f64>(),
    );
    assert!(track.points.iter().all(|p| p
        .position
        .iter()
        .chain(p.variance.iter())
        .all(|x| x.is_finite())));
    // σ_p starts near 1 m (σ_v = 1 m/s for the first second, before the reset), then grows only
    // slowly: displacements do not observe absolute position.
    assert!(
        max_sigma < 2.0 && late_sigma < 0.5,
        "position σ {max_sigma} m, after 2 s {late_sigma} m"
    );
    // Measured: RMSE 0.11 m, max 0.24 m, orientation RMSE 2.3° (mostly yaw drift; the gyro
    // alone, with the offline bias, drifts by up to 3.4° over these 90 s).
    assert!(
        rmse < 0.3 && max_err < 0.75,
        "RMSE {rmse} m, max {max_err} m"
    );
    assert!(att_rmse < 5.0, "orientation RMSE {att_rmse}°");
    // Its innovations are consistent: with a perfect source and meascov_scale = 10 the mean χ²
    // lies well below the 3 of a filter whose noise model is exact (measured 0.35); a wrong H
    // or covariance would predict the displacements badly and push it far above.
    assert!(mean_chi2 < 3.0, "mean χ² {mean_chi2}");
    assert!(c.applied > 20 * c.rejected_by_gate, "{c:?}");
}
