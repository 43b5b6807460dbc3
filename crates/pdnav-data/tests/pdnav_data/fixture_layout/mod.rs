//! The synthetic OxIOD and EuRoC fixtures are stored under neutral names, so that nothing in the
//! repository looks like a copy of those data sets; the tests lay them out once per test binary,
//! in Cargo's scratch folder, with the data sets' own names, on which format detection keys.
// Each test binary that includes this module uses only some of its functions.
#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// pdnav-data's fixtures, from any crate of the workspace (this module is shared by path).
fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../pdnav-data/tests/fixtures")
}

/// Copies `(stored, laid_out)` pairs under a folder of this test binary's own, once.
fn lay_out(cell: &'static OnceLock<PathBuf>, name: &str, files: &[(&str, &str)]) -> PathBuf {
    cell.get_or_init(|| {
        let root = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join("fixture_layout")
            .join(env!("CARGO_CRATE_NAME"))
            .join(name);
        for (stored, laid_out) in files {
            let to = root.join(laid_out);
            fs::create_dir_all(to.parent().unwrap()).unwrap();
            let part = to.with_extension("part");
            fs::copy(fixtures().join(stored), &part).unwrap();
            fs::rename(&part, &to).unwrap();
        }
        root
    })
    .clone()
}

/// The synthetic OxIOD pair as `handheld/data1/syn/{imu1,vi1}.csv`; returns the IMU file.
pub fn oxiod_imu() -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    let root = lay_out(
        &DIR,
        "oxiod",
        &[
            ("oxiod/synthetic_imu.csv", "handheld/data1/syn/imu1.csv"),
            ("oxiod/synthetic_vicon.csv", "handheld/data1/syn/vi1.csv"),
        ],
    );
    root.join("handheld/data1/syn/imu1.csv")
}

/// The synthetic EuRoC sequence as `V9_01_synthetic/mav0/...`; returns the sequence folder.
pub fn euroc_sequence() -> PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    let root = lay_out(
        &DIR,
        "euroc",
        &[
            (
                "euroc/synthetic_imu.csv",
                "V9_01_synthetic/mav0/imu0/data.csv",
            ),
            (
                "euroc/synthetic_groundtruth.csv",
                "V9_01_synthetic/mav0/state_groundtruth_estimate0/data.csv",
            ),
        ],
    );
    root.join("V9_01_synthetic")
}
