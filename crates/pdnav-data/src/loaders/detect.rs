//! Which dataset format a path holds, from its layout (and, for phone apps' exports, the first
//! line of their CSVs: both apps can write an `Accelerometer.csv`).
//!
//! Rules (the layouts of docs/DATA.md):
//! * OxIOD: a file `imuN.csv` with `viN.csv` beside it, or a `syn/` folder holding exactly one
//!   such pair.
//! * EuRoC: a sequence folder holding `mav0/imu0/data.csv` and
//!   `mav0/state_groundtruth_estimate0/data.csv` (or the `mav0` folder itself).
//! * TUM-VI: the same with `mav0/mocap0/data.csv` instead of the ground-truth estimate (a folder
//!   holding both is EuRoC).
//! * RoNIN: a sequence folder holding `data.hdf5` and `info.json`.
//! * RIDI: a sequence folder holding `processed/data.csv` (or that `processed` folder).
//! * TLIO: a sequence folder holding `imu0_resampled.npy`.
//! * ADVIO: a sequence folder holding `ground-truth/pose.csv`, `iphone/accelerometer.csv` and
//!   `iphone/gyro.csv` (or that `iphone` folder).
//! * Sensor Logger: a folder or `.zip` holding one of its sensor files (`Gyroscope.csv`,
//!   `TotalAcceleration.csv`, `Accelerometer.csv`, ...) whose header starts
//!   `time,seconds_elapsed`.
//! * phyphox: a folder or `.zip` holding a CSV whose first column is `"Time (s)"`, or such a CSV.
//! * Phone: never guessed from the layout; name it with `--format phone`.

use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// A recording format pdnav knows about.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    serde::Serialize,
    serde::Deserialize,
    strum::IntoStaticStr,
    strum::Display,
    strum::EnumString,
    strum::VariantArray,
)]
#[serde(rename_all = "lowercase")]
#[strum(
    serialize_all = "lowercase",
    ascii_case_insensitive,
    parse_err_ty = Error,
    parse_err_fn = unknown_format
)]
pub enum Format {
    Oxiod,
    Euroc,
    Ridi,
    Ronin,
    Tlio,
    /// TUM-VI: also parsed from its dataset name, "TUM-VI".
    #[strum(to_string = "tumvi", serialize = "tum-vi")]
    Tumvi,
    Advio,
    Phone,
    /// Sensor Logger's export: also parsed from its dataset name, "Sensor Logger".
    #[strum(to_string = "sensor-logger", serialize = "sensor logger")]
    #[serde(rename = "sensor-logger")]
    SensorLogger,
    Phyphox,
}

impl Format {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        self.into()
    }

    /// The dataset's name as the paper writes it.
    pub fn dataset_name(self) -> &'static str {
        match self {
            Format::Oxiod => "OxIOD",
            Format::Euroc => "EuRoC",
            Format::Ridi => "RIDI",
            Format::Ronin => "RoNIN",
            Format::Tlio => "TLIO",
            Format::Tumvi => "TUM-VI",
            Format::Advio => "ADVIO",
            Format::Phone => "phone",
            Format::SensorLogger => "Sensor Logger",
            Format::Phyphox => "phyphox",
        }
    }
}

fn unknown_format(s: &str) -> Error {
    Error::invalid(format!(
        "unknown format {s:?} (expected one of {})",
        pdnav_core::names::comma_separated::<Format>()
    ))
}

/// The format of the recording at `path`.
pub fn detect(path: &Path) -> Result<Format> {
    if !path.exists() {
        return Err(Error::file(path, "no such file or folder"));
    }
    if !path.is_dir() {
        // A FIFO or a device is named as such instead of failing the folder probes.
        pdnav_core::io::text::check_regular_file(path)?;
    }
    if path.is_file() {
        if oxiod_partner(path).is_some() {
            return Ok(Format::Oxiod);
        }
        if let Some(format) = phone_app_export(path)? {
            return Ok(format);
        }
        return Err(Error::file(
            path,
            "not a recognised recording file (an OxIOD imuN.csv needs its viN.csv beside it, a \
             phyphox CSV starts with \"Time (s)\", a zip must be a Sensor Logger or phyphox \
             export); give a sequence folder or --format",
        ));
    }
    if euroc_root(path).is_some() {
        return Ok(Format::Euroc);
    }
    if tumvi_root(path).is_some() {
        return Ok(Format::Tumvi);
    }
    if path.join("data.hdf5").is_file() && path.join("info.json").is_file() {
        return Ok(Format::Ronin);
    }
    if path.join("processed").join("data.csv").is_file()
        || (path.file_name().is_some_and(|n| n == "processed") && path.join("data.csv").is_file())
    {
        return Ok(Format::Ridi);
    }
    if path.join("imu0_resampled.npy").is_file() {
        return Ok(Format::Tlio);
    }
    if advio_root(path).is_some() {
        return Ok(Format::Advio);
    }
    match oxiod_pairs(path)?.len() {
        0 => {}
        1 => return Ok(Format::Oxiod),
        n => {
            return Err(Error::file(
                path,
                format!("holds {n} OxIOD imuN.csv/viN.csv pairs; give one imuN.csv"),
            ))
        }
    }
    if let Some(format) = phone_app_export(path)? {
        return Ok(format);
    }
    Err(Error::file(
        path,
        "no known recording layout found (OxIOD, EuRoC, TUM-VI, RoNIN, RIDI, TLIO, ADVIO, a \
         Sensor Logger or phyphox export); see docs/DATA.md, or give --format",
    ))
}

/// The phone app whose export `path` is (a folder, a `.zip`, or a phyphox CSV), if any.
fn phone_app_export(path: &Path) -> Result<Option<Format>> {
    use super::app_export::{first_line, is_csv, is_zip, Export};
    if path.is_file() && is_csv(path) {
        let line = first_line(path)?;
        return Ok(super::phyphox::is_header(&line).then_some(Format::Phyphox));
    }
    if !(path.is_dir() || is_zip(path)) {
        return Ok(None);
    }
    let mut export = Export::open(path)?;
    let found = (
        super::sensor_logger::is_export(&mut export)?,
        super::phyphox::is_export(&mut export)?,
    );
    match found {
        (true, true) => Err(Error::file(
            path,
            "holds both Sensor Logger and phyphox files; give one export per folder",
        )),
        (true, false) => Ok(Some(Format::SensorLogger)),
        (false, true) => Ok(Some(Format::Phyphox)),
        (false, false) => Ok(None),
    }
}

/// For an OxIOD `imuN.csv`, the `viN.csv` beside it (if both exist).
pub fn oxiod_partner(imu: &Path) -> Option<PathBuf> {
    let name = imu.file_name()?.to_str()?;
    let n = name.strip_prefix("imu")?.strip_suffix(".csv")?;
    if n.is_empty() || !n.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let vi = imu.with_file_name(format!("vi{n}.csv"));
    (imu.is_file() && vi.is_file()).then_some(vi)
}

/// The `imuN.csv` files of a folder that have their `viN.csv` partner, sorted.
pub fn oxiod_pairs(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(Error::io(dir))?;
    let mut imus: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| oxiod_partner(p).is_some())
        .collect();
    imus.sort();
    Ok(imus)
}

/// The `mav0` folder of a EuRoC sequence given as the sequence folder or as `mav0` itself.
pub fn euroc_root(path: &Path) -> Option<PathBuf> {
    super::asl::mav0_root(path, "state_groundtruth_estimate0")
}

/// The `mav0` folder of a TUM-VI sequence (`mav0/imu0/data.csv` and `mav0/mocap0/data.csv`)
/// given as the sequence folder or as `mav0` itself.
pub fn tumvi_root(path: &Path) -> Option<PathBuf> {
    super::asl::mav0_root(path, "mocap0")
}

/// The folder of an ADVIO sequence (holding `ground-truth/pose.csv`, `iphone/accelerometer.csv`
/// and `iphone/gyro.csv`) given as that folder or as its `iphone` folder.
pub fn advio_root(path: &Path) -> Option<PathBuf> {
    let parent = path
        .file_name()
        .is_some_and(|n| n == "iphone")
        .then(|| path.parent().map(Path::to_path_buf))
        .flatten();
    [Some(path.to_path_buf()), parent]
        .into_iter()
        .flatten()
        .find(|root| {
            let iphone = root.join("iphone");
            root.join("ground-truth").join("pose.csv").is_file()
                && iphone.join("accelerometer.csv").is_file()
                && iphone.join("gyro.csv").is_file()
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;
    use strum::VariantArray;

    fn touch(p: &Path) {
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(p, "").unwrap();
    }

    #[test]
    fn detects_every_layout() {
        let d = tempfile::tempdir().unwrap();
        let r = d.path();
        touch(&r.join("ox/syn/imu3.csv"));
        touch(&r.join("ox/syn/vi3.csv"));
        touch(&r.join("eu/SEQ/mav0/imu0/data.csv"));
        touch(&r.join("eu/SEQ/mav0/state_groundtruth_estimate0/data.csv"));
        touch(&r.join("ronin/a000_1/data.hdf5"));
        touch(&r.join("ronin/a000_1/info.json"));
        touch(&r.join("ridi/dan_bag1/processed/data.csv"));
        touch(&r.join("tlio/123/imu0_resampled.npy"));
        assert_eq!(detect(&r.join("ox/syn/imu3.csv")).unwrap(), Format::Oxiod);
        assert_eq!(detect(&r.join("ox/syn")).unwrap(), Format::Oxiod);
        assert_eq!(detect(&r.join("eu/SEQ")).unwrap(), Format::Euroc);
        assert_eq!(detect(&r.join("eu/SEQ/mav0")).unwrap(), Format::Euroc);
        assert_eq!(detect(&r.join("ronin/a000_1")).unwrap(), Format::Ronin);
        assert_eq!(detect(&r.join("ridi/dan_bag1")).unwrap(), Format::Ridi);
        assert_eq!(
            detect(&r.join("ridi/dan_bag1/processed")).unwrap(),
            Format::Ridi
        );
        assert_eq!(detect(&r.join("tlio/123")).unwrap(), Format::Tlio);
        touch(&r.join("tum/dataset-room1_512/mav0/imu0/data.csv"));
        touch(&r.join("tum/dataset-room1_512/mav0/mocap0/data.csv"));
        let tum = r.join("tum/dataset-room1_512");
        assert_eq!(detect(&tum).unwrap(), Format::Tumvi);
        assert_eq!(detect(&tum.join("mav0")).unwrap(), Format::Tumvi);
        // The motion capture alone, without the IMU, is no recording.
        touch(&r.join("tum/no_imu/mav0/mocap0/data.csv"));
        assert!(detect(&r.join("tum/no_imu")).is_err());
        for f in [
            "ground-truth/pose.csv",
            "iphone/accelerometer.csv",
            "iphone/gyro.csv",
        ] {
            touch(&r.join("advio/advio-02").join(f));
        }
        let advio = r.join("advio/advio-02");
        assert_eq!(detect(&advio).unwrap(), Format::Advio);
        assert_eq!(detect(&advio.join("iphone")).unwrap(), Format::Advio);
        // Without the gyro it is no ADVIO sequence.
        touch(&r.join("advio/advio-03/ground-truth/pose.csv"));
        touch(&r.join("advio/advio-03/iphone/accelerometer.csv"));
        assert!(detect(&r.join("advio/advio-03")).is_err());
    }

    #[test]
    fn ambiguous_or_unknown_paths_are_errors() {
        let d = tempfile::tempdir().unwrap();
        let r = d.path();
        for n in [1, 2] {
            touch(&r.join(format!("syn/imu{n}.csv")));
            touch(&r.join(format!("syn/vi{n}.csv")));
        }
        touch(&r.join("syn/imu9.csv"));
        let e = detect(&r.join("syn")).unwrap_err().to_string();
        assert!(e.contains("2 OxIOD"), "{e}");
        assert!(detect(&r.join("syn/imu9.csv")).is_err());
        assert!(detect(&r.join("missing")).is_err());
        assert!(detect(r).is_err());
    }

    #[test]
    fn names_round_trip() {
        let names: Vec<_> = Format::VARIANTS.iter().map(|f| f.name()).collect();
        assert_eq!(
            names,
            [
                "oxiod",
                "euroc",
                "ridi",
                "ronin",
                "tlio",
                "tumvi",
                "advio",
                "phone",
                "sensor-logger",
                "phyphox"
            ]
        );
        for &f in Format::VARIANTS {
            assert_eq!(f.name().parse::<Format>().unwrap(), f);
            assert_eq!(f.dataset_name().parse::<Format>().unwrap(), f);
            assert_eq!(f.to_string(), f.name());
            assert_eq!(serde_json::to_string(&f).unwrap(), format!("\"{f}\""));
        }
        assert_eq!("OxIOD".parse::<Format>().unwrap(), Format::Oxiod);
        assert_eq!(
            "kitti".parse::<Format>().unwrap_err().to_string(),
            "unknown format \"kitti\" (expected one of oxiod, euroc, ridi, ronin, tlio, tumvi, \
             advio, phone, sensor-logger, phyphox)"
        );
        assert_eq!("tum-vi".parse::<Format>().unwrap(), Format::Tumvi);
    }
}
