//! RIDI (Robust IMU Double Integration): one Tango phone per sequence, its IMU and its Tango pose
//! in `<user>_<placement><n>/processed/data.csv`.
//!
//! The file is pandas' `to_csv` with its default index column: the header starts with an empty
//! name, then `time` (ns), `gyro_*` (rad/s), `acce_*` (m/s², gravity included), `linacce_*`,
//! `grav_*`, `magnet_*`, `pos_*` (m, Tango world), `ori_w,x,y,z` (Tango orientation) and
//! `rv_w,x,y,z` (game rotation vector), all interpolated onto the Tango pose times (~200 Hz).
//! Columns are read by name, quaternions as **w, x, y, z**.
//!
//! The IMU and the pose belong to the same phone, so the ground truth is the Tango pose itself
//! (no IMU-to-body rotation or lag). The `device` orientation (the default, as in the authors'
//! code) is the game rotation vector turned about z to the Tango heading of the first sample
//! (`heading`); `ground-truth` rotates by the Tango orientation. The IMU goes to 100 Hz
//! through the anti-alias decimation, the pose by interpolation.
//!
//! Unlike the authors' loader, nothing is trimmed from the start (they drop everything before the
//! first sample whose |acce| exceeds the sequence median, test sequences included), and the
//! placement is the mount word of the folder name without the trial digit.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::QuatOrder;

use super::heading::align_heading;
use super::lists::{list_file, read_list, Split, SplitList, TRAIN_VAL_TEST_LISTS};
use super::named_table::read_named_table;
use super::options::LoadOptions;
use super::synced::Stream;
use crate::error::InFile;
use crate::recording::{GroundTruth, Metadata, OrientationSource, Recording};
use crate::{Error, Result};

/// The columns read, by name (RIDI's `gen_dataset.py` writes these).
pub const TIME_COLUMN: &str = "time";
pub const GYRO_COLUMNS: [&str; 3] = ["gyro_x", "gyro_y", "gyro_z"];
pub const ACCE_COLUMNS: [&str; 3] = ["acce_x", "acce_y", "acce_z"];
pub const POS_COLUMNS: [&str; 3] = ["pos_x", "pos_y", "pos_z"];
/// Tango orientation, scalar first.
pub const ORI_COLUMNS: [&str; 4] = ["ori_w", "ori_x", "ori_y", "ori_z"];
/// Game rotation vector, scalar first.
pub const RV_COLUMNS: [&str; 4] = ["rv_w", "rv_x", "rv_y", "rv_z"];
/// Longest run of missing rows bridged by interpolation (s).
pub const MAX_GAP_S: f64 = 0.1;
/// The Tango phone RIDI was recorded with (RIDI paper).
pub const DEVICE: &str = "Lenovo Phab 2 Pro";
/// The mount words of RIDI-style folder names and the placement each means in prompts. RIDI's
/// own are handheld, bag, leg (the trouser pocket, "pocket" as in OxIOD) and body; trolley and
/// head appear in sequences written in RIDI's layout by pdnav's simulator.
pub const PLACEMENTS: [(&str, &str); 6] = [
    ("handheld", "handheld"),
    ("bag", "bag"),
    ("leg", "pocket"),
    ("body", "body"),
    ("trolley", "trolley"),
    ("head", "head"),
];

const NS_TO_S: f64 = 1e-9;
// Positions of each group in the selected columns.
const T: usize = 0;
const GYRO: usize = 1;
const ACCE: usize = 4;
const POS: usize = 7;
const ORI: usize = 10;
const RV: usize = 14;

/// Loads a RIDI sequence given as its folder, its `processed/` folder or its `data.csv`.
pub fn load(path: &Path, options: &LoadOptions) -> Result<Recording> {
    let csv = data_csv(path)?;
    let table = read_named_table(&csv, |h| {
        let names = std::iter::once(TIME_COLUMN)
            .chain(GYRO_COLUMNS)
            .chain(ACCE_COLUMNS)
            .chain(POS_COLUMNS)
            .chain(ORI_COLUMNS)
            .chain(RV_COLUMNS);
        names.map(|n| h.require(n)).collect()
    })?;
    let t: Vec<f64> = table.column(T).iter().map(|v| v * NS_TO_S).collect();
    let stream = Stream::from_table(&table, &t, MAX_GAP_S)?;

    let vectors = |at: usize| -> Vec<Vector3<f64>> {
        stream.kept.iter().map(|&i| table.vec3(i, at)).collect()
    };
    let quats = |at: usize, what: &str| -> Result<Vec<UnitQuaternion<f64>>> {
        stream
            .kept
            .iter()
            .map(|&i| table.quat(i, at, QuatOrder::Wxyz, what))
            .collect()
    };
    let imu = stream.device_imu(&vectors(ACCE), &vectors(GYRO))?;
    let tango = stream.orientations_at(&quats(ORI, "ori_w,x,y,z")?, &imu.t)?;
    let game_rv = stream.orientations_at(&quats(RV, "rv_w,x,y,z")?, &imu.t)?;
    let position = stream.positions_at(&vectors(POS), &imu.t)?;
    let ground_truth = GroundTruth::from_poses(&imu.t, position, tango).in_file(&csv)?;

    let source = options.orientation.unwrap_or(OrientationSource::Device);
    let orientation = match source {
        OrientationSource::GroundTruth => ground_truth.orientation.clone(),
        OrientationSource::Device => align_heading(
            &game_rv,
            &(ground_truth.orientation[0] * game_rv[0].inverse()),
        ),
    };
    let metadata = metadata(&sequence_name(&csv));
    stream.recording(
        imu,
        orientation,
        source,
        Some(ground_truth),
        metadata,
        vec![csv],
    )
}

/// The `processed/data.csv` of a sequence given as the sequence folder, `processed/` or the file.
pub fn data_csv(path: &Path) -> Result<PathBuf> {
    if path.is_file() {
        return Ok(path.to_path_buf());
    }
    [
        path.join("processed").join("data.csv"),
        path.join("data.csv"),
    ]
    .into_iter()
    .find(|p| p.is_file())
    .ok_or_else(|| Error::file(path, "not a RIDI sequence: no processed/data.csv"))
}

/// The sequence folder's name: the folder holding `processed/`.
fn sequence_name(csv: &Path) -> String {
    let dir = csv.parent();
    let seq = match dir {
        Some(d) if d.file_name().is_some_and(|n| n == "processed") => d.parent(),
        other => other,
    };
    seq.and_then(Path::file_name)
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Prompt metadata from a RIDI sequence name `<user>_<mount>[_<variant>]<n>` (e.g.
/// `hang_handheld_speed2`): person = user, placement = the mount word if it is one of
/// [`PLACEMENTS`], in its prompt wording (the variant words and the trial number stay in the
/// sequence name only).
pub fn metadata(sequence: &str) -> Metadata {
    let stem = sequence.trim_end_matches(|c: char| c.is_ascii_digit());
    let mut words = stem.split('_').filter(|w| !w.is_empty());
    let person = words.next().map(str::to_owned);
    let placement = words.next().and_then(|w| {
        PLACEMENTS
            .iter()
            .find(|(word, _)| *word == w)
            .map(|(_, placement)| (*placement).to_owned())
    });
    Metadata {
        dataset: "RIDI".into(),
        sequence: sequence.to_owned(),
        person,
        action: Some("walking".into()),
        device: Some(DEVICE.into()),
        placement,
        environment: None,
        annotation: Some("Tango".into()),
    }
}

/// RIDI's split list `<root>/{train,val,test}_list.txt`; a name `s` is found in
/// `<root>/data_publish_v2/s`, `<root>/datasets/data_publish_v2/s` or `<root>/s`.
pub fn split_list(root: &Path, split: Split) -> Result<SplitList> {
    let file = list_file("RIDI", split, &TRAIN_VAL_TEST_LISTS)?;
    read_list(
        &root.join(file),
        |name| {
            vec![
                root.join("data_publish_v2").join(name),
                root.join("datasets").join("data_publish_v2").join(name),
                root.join(name),
            ]
        },
        |dir| dir.join("processed").join("data.csv").is_file(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metadata_strips_the_trial_digit_and_keeps_the_mount() {
        let m = metadata("hang_handheld_speed12");
        assert_eq!(m.person.as_deref(), Some("hang"));
        assert_eq!(m.placement.as_deref(), Some("handheld"));
        assert_eq!(m.sequence, "hang_handheld_speed12");
        let m = metadata("dan_bag1");
        assert_eq!(
            (m.person.as_deref(), m.placement.as_deref()),
            (Some("dan"), Some("bag"))
        );
        let m = metadata("hao_leg_front2");
        assert_eq!(m.placement.as_deref(), Some("pocket"));
        let m = metadata("huayi_lopata1");
        assert_eq!((m.person.as_deref(), m.placement), (Some("huayi"), None));
    }

    #[test]
    fn sequence_name_is_the_folder_above_processed() {
        assert_eq!(
            sequence_name(Path::new("/r/dan_leg2/processed/data.csv")),
            "dan_leg2"
        );
        assert_eq!(sequence_name(Path::new("/r/dan_leg2/data.csv")), "dan_leg2");
    }
}
