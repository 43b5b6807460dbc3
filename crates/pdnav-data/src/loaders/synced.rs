//! A synchronised stream: rows that share one clock and carry IMU and pose columns together
//! (RIDI's `data.csv`, RoNIN's `synced/` + `pose/` groups, TLIO's `imu0_resampled.npy`, a phone
//! log), brought to the recording rate.
//!
//! Rows with a missing or non-finite value are dropped (and reported); the gaps they leave are
//! bridged by the resampling when shorter than the loader's limit. IMU vectors go through
//! [`super::rate::to_recording_rate`] (exact grid at a multiple of 100 Hz, then the anti-alias
//! decimation); positions are interpolated linearly and orientations by slerp at the 100 Hz times.
//! A rate that is not a multiple of 100 Hz (phone logs at 50, 150 or 420 Hz) is first
//! interpolated onto the next multiple above it. [`Stream::recording`] makes the [`Recording`],
//! with the provenance every synchronised loader records.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::signal::{resample_linear, resample_slerp};

use super::rate::{
    check_gaps, check_increasing, implausible_rate, median_interval, nominal_rate, short,
    to_recording_rate, PLAUSIBLE_RATE_HZ,
};
use super::repair::record;
use super::table::Table;
use crate::error::InFile;
use crate::recording::{
    Calibration, GroundTruth, Metadata, OrientationSource, Provenance, Recording, Repair,
    RepairKind, RECORDING_RATE_HZ,
};
use crate::{Error, Result};

/// One vector per sample.
pub(crate) type Series = Vec<Vector3<f64>>;

/// How rows are named in messages: text files have lines, arrays have rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RowNames {
    /// `file:line:` with the 1-based line numbers given.
    Lines,
    /// `file: row i:` with the 0-based row indices given.
    Rows,
}

/// The complete rows of a synchronised file, with their times and rate.
#[derive(Debug, Clone)]
pub(crate) struct Stream {
    pub file: PathBuf,
    /// Times of the kept rows (s), strictly increasing.
    pub t: Vec<f64>,
    /// Indices (into the input rows) of the kept rows.
    pub kept: Vec<usize>,
    /// The rate the rows are brought to before decimation: a multiple of 100 Hz.
    pub grid_hz: f64,
    /// The decimation factor from `grid_hz` to 100 Hz.
    pub factor: usize,
    /// The rate measured from the timestamps (Hz).
    pub measured_hz: f64,
    /// The rows dropped and the gaps bridged.
    pub repairs: Vec<Repair>,
}

/// A stream's IMU at the recording rate, in the device frame.
#[derive(Debug, Clone)]
pub(crate) struct Imu {
    /// The 100 Hz times (s).
    pub t: Vec<f64>,
    pub specific_force: Series,
    pub gyro: Series,
}

impl Stream {
    /// Keeps the `complete` rows of `file`, whose times are `t` (s) and whose names in messages
    /// are `names[i]`; checks that times increase, measures the rate (which must be an IMU's,
    /// [`PLAUSIBLE_RATE_HZ`]), and errors at a gap longer than `max_gap_s`. Dropped rows and
    /// bridged gaps are recorded in [`Stream::repairs`].
    pub fn new(
        file: &Path,
        t: &[f64],
        names: &[usize],
        naming: RowNames,
        complete: &[bool],
        max_gap_s: f64,
    ) -> Result<Stream> {
        let named = |e: Error| rename(e, naming);
        if let Some(i) = t.iter().position(|v| !v.is_finite()) {
            return Err(named(Error::parse(
                file,
                names[i],
                "missing or non-finite timestamp",
            )));
        }
        let missing: Vec<bool> = complete.iter().map(|c| !c).collect();
        let mut repairs: Vec<Repair> = record(RepairKind::MissingValues, file, &missing)
            .into_iter()
            .collect();
        let kept: Vec<usize> = (0..t.len()).filter(|&i| complete[i]).collect();
        if kept.len() < 2 {
            return Err(Error::file(
                file,
                format!("{} complete rows; at least 2 are needed", kept.len()),
            ));
        }
        let tk: Vec<f64> = kept.iter().map(|&i| t[i]).collect();
        let lines: Vec<usize> = kept.iter().map(|&i| names[i]).collect();
        check_increasing(file, &tk, &lines).map_err(named)?;
        if let Some(bad) = implausible_rate(&tk, 1.0) {
            let (lo, hi) = PLAUSIBLE_RATE_HZ;
            return Err(Error::file(
                file,
                format!(
                    "the timestamps imply a native rate of {} Hz, but an IMU samples at \
                     {lo}-{hi} Hz: they are not in the unit this format states (or not times)",
                    short(bad.rate_hz)
                ),
            ));
        }
        let measured_hz = 1.0 / median_interval(&tk).unwrap_or(f64::NAN);
        let (grid_hz, factor) = match nominal_rate(file, &tk) {
            Ok(nominal) => nominal,
            Err(_) => {
                let factor = (measured_hz / RECORDING_RATE_HZ).ceil().max(1.0) as usize;
                (factor as f64 * RECORDING_RATE_HZ, factor)
            }
        };
        repairs.extend(check_gaps(file, &tk, &lines, measured_hz, max_gap_s).map_err(named)?);
        Ok(Stream {
            file: file.to_path_buf(),
            t: tk,
            kept,
            grid_hz,
            factor,
            measured_hz,
            repairs,
        })
    }

    /// The rows of a text table, at times `t` (s, one per row), named by their lines.
    pub fn from_table(table: &Table, t: &[f64], max_gap_s: f64) -> Result<Stream> {
        Stream::new(
            &table.path,
            t,
            &table.lines,
            RowNames::Lines,
            &table.complete,
            max_gap_s,
        )
    }

    /// IMU series (one value per kept row) at 100 Hz, behind the anti-alias filter; returns the
    /// 100 Hz times and the series, in the order given.
    pub fn imu_at_recording_rate<const N: usize>(
        &self,
        series: [&[Vector3<f64>]; N],
    ) -> Result<(Vec<f64>, [Series; N])> {
        let (t, out) = to_recording_rate(&self.file, &self.t, &series, self.grid_hz, self.factor)?;
        let mut out = out.into_iter();
        Ok((t, std::array::from_fn(|_| out.next().unwrap_or_default())))
    }

    /// Device-frame specific force and gyro (one value per kept row) at 100 Hz, behind the
    /// anti-alias filter.
    pub fn device_imu(
        &self,
        specific_force: &[Vector3<f64>],
        gyro: &[Vector3<f64>],
    ) -> Result<Imu> {
        let (t, [specific_force, gyro]) = self.imu_at_recording_rate([specific_force, gyro])?;
        Ok(Imu {
            t,
            specific_force,
            gyro,
        })
    }

    /// Positions (one per kept row) interpolated linearly at times `t`.
    pub fn positions_at(&self, p: &[Vector3<f64>], t: &[f64]) -> Result<Vec<Vector3<f64>>> {
        resample_linear(&self.t, p, t).in_file(&self.file)
    }

    /// Orientations (one per kept row) interpolated by slerp at times `t`.
    pub fn orientations_at(
        &self,
        q: &[UnitQuaternion<f64>],
        t: &[f64],
    ) -> Result<Vec<UnitQuaternion<f64>>> {
        resample_slerp(&self.t, q, t).in_file(&self.file)
    }

    /// The recording of `imu` turned into the world by `orientation` (at the 100 Hz times);
    /// its provenance is `files` (read to make it), the measured rate, the dataset's own
    /// calibration and this stream's repairs. Errors name the stream's file.
    pub fn recording(
        self,
        imu: Imu,
        orientation: Vec<UnitQuaternion<f64>>,
        source: OrientationSource,
        ground_truth: Option<GroundTruth>,
        metadata: Metadata,
        files: Vec<PathBuf>,
    ) -> Result<Recording> {
        Recording::from_device_frame(
            imu.t,
            imu.specific_force,
            imu.gyro,
            orientation,
            source,
            ground_truth,
            metadata,
            Provenance {
                files,
                native_rate_hz: self.measured_hz,
                calibration: Calibration::from_dataset(),
                repairs: self.repairs,
                notes: Vec::new(),
            },
        )
        .in_file(&self.file)
    }
}

/// For array files, says "row i" where the shared helpers say "line i".
fn rename(e: Error, naming: RowNames) -> Error {
    match (naming, e) {
        (RowNames::Rows, Error::Parse { path, line, msg }) => Error::File {
            path,
            msg: format!("row {line}: {}", msg.replace("line", "row")),
        },
        (_, e) => e,
    }
}

/// An error about row `i` of an array file or line `i` of a text file.
pub(crate) fn row_error(file: &Path, naming: RowNames, i: usize, msg: impl Into<String>) -> Error {
    rename(Error::parse(file, i, msg), naming)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn times(n: usize, rate: f64) -> Vec<f64> {
        (0..n).map(|i| 10.0 + i as f64 / rate).collect()
    }

    /// The stream of `file`, bridging gaps up to 0.1 s.
    fn stream(
        file: &str,
        t: &[f64],
        names: &[usize],
        naming: RowNames,
        complete: &[bool],
    ) -> Result<Stream> {
        Stream::new(Path::new(file), t, names, naming, complete, 0.1)
    }

    #[test]
    fn drops_incomplete_rows_and_reports_them() {
        let t = times(400, 200.0);
        let rows: Vec<usize> = (0..400).collect();
        let mut complete = vec![true; 400];
        complete[100] = false;
        complete[101] = false;
        let s = stream("a.npy", &t, &rows, RowNames::Rows, &complete).unwrap();
        assert_eq!((s.grid_hz, s.factor, s.kept.len()), (200.0, 2, 398));
        let kinds: Vec<_> = s.repairs.iter().map(|r| (r.kind, r.samples)).collect();
        assert_eq!(
            kinds,
            vec![
                (RepairKind::MissingValues, 2),
                (RepairKind::TimestampGap, 2)
            ]
        );
    }

    #[test]
    fn odd_rates_go_to_the_next_multiple_of_100_hz() {
        for (rate, grid) in [
            (150.0, 200.0),
            (50.0, 100.0),
            (420.0, 500.0),
            (100.0, 100.0),
        ] {
            let t = times(300, rate);
            let rows: Vec<usize> = (1..=300).collect();
            let s = stream("p.csv", &t, &rows, RowNames::Lines, &[true; 300]).unwrap();
            assert_eq!(s.grid_hz, grid, "{rate}");
            let (t100, x) = s
                .imu_at_recording_rate([&vec![Vector3::new(1.0, 2.0, 3.0); 300]])
                .unwrap();
            assert!((t100[1] - t100[0] - 0.01).abs() < 1e-9);
            assert!((x[0][5] - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-9);
        }
    }

    #[test]
    fn errors_say_row_for_arrays_and_line_for_text() {
        let mut t = times(50, 200.0);
        t.swap(10, 11);
        let rows: Vec<usize> = (0..50).collect();
        let e = stream("a.npy", &t, &rows, RowNames::Rows, &[true; 50])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("a.npy: row 11: unsorted") && !e.contains("line"),
            "{e}"
        );
        let lines: Vec<usize> = (2..52).collect();
        let e = stream("d.csv", &t, &lines, RowNames::Lines, &[true; 50])
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("d.csv:13: unsorted"), "{e}");
        let mut complete = vec![true; 50];
        complete[20..45].fill(false);
        let t = times(50, 200.0);
        let e = stream("a.npy", &t, &rows, RowNames::Rows, &complete)
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 45: gap"), "{e}");
    }
}
