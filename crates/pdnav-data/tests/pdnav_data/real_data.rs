//! What the real-data tests share: the OxIOD recordings, a median, and the gravity check.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

/// Every OxIOD `imuN.csv` with its `viN.csv` under `shared/oxiod`, in sorted path order.
pub fn oxiod_imu_files(shared: &Path) -> Vec<PathBuf> {
    pdnav_data::sources::oxiod_pairs_below(&shared.join("oxiod")).unwrap()
}

pub fn median(mut x: Vec<f64>) -> f64 {
    let mid = x.len() / 2;
    *x.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Each axis of a mean world-frame specific force within `tolerance` of (0, 0, 9.81) m/s².
pub fn assert_gravity_up(f: &Vector3<f64>, tolerance: f64, name: &str) {
    for axis in 0..3 {
        let want = [0.0, 0.0, 9.81][axis];
        assert!(
            (f[axis] - want).abs() <= tolerance,
            "{name}: mean world specific force {f:?}"
        );
    }
}
