//! What the phone-app loaders (Sensor Logger, phyphox) share: an export is a folder or a zip
//! archive of CSV files, one per sensor, each sensor on its own clock; the vectors of the sensors
//! a recording needs are put on one 100 Hz timeline and pdnav's attitude filter gives the `device`
//! orientation (neither app records one pdnav can trust, see the loaders).
//!
//! * [`Export`] lists and reads the files of a folder or zip (entries nested in one top folder, as
//!   some zip tools write them, are read as if at the top; macOS's `__MACOSX/` copies are skipped).
//! * [`Csv`] reads one file: the header names the columns (quoted or not), the separator is the
//!   one the header uses (comma, semicolon or tab), and where it is not a comma a decimal comma is
//!   read as well (phyphox's "Semicolon, decimal comma" export). Data lines must have as many
//!   fields as the header (a short one is a truncated file); an empty field, `""` or `NaN` is a
//!   missing value (the row is dropped and the gap bridged); anything else that is not a finite
//!   number is an error naming file, line and column.
//! * [`Series`] checks one sensor's times (increasing, gaps up to [`MAX_GAP_S`], a rate of at
//!   least [`MIN_RATE_HZ`]); a row repeating its predecessor exactly, time included, is dropped
//!   and reported as `held-samples` (Sensor Logger's documentation says its exports can hold such
//!   duplicates). [`common_grid`] interpolates every series onto an exact grid at its own multiple
//!   of 100 Hz over the span all of them cover and decimates it behind the anti-alias filter, as
//!   ADVIO's separately sampled accelerometer and gyroscope are.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use pdnav_core::signal::{decimate_vec3, resample_linear, uniform_grid};
use zip::ZipArchive;

use super::device_attitude::{filter_attitude, Magnetometer};
use super::options::LoadOptions;
use super::rate::AtRecordingRate;
use super::synced::Stream;
use super::table::{truncation_hint, Table};
use crate::error::InFile;
use crate::recording::{
    Calibration, Metadata, OrientationSource, Provenance, Recording, Repair, RepairKind,
    RECORDING_RATE_HZ,
};
use crate::{Error, Result};

/// Longest gap in a sensor's times bridged by interpolation (s), as for phone logs.
pub const MAX_GAP_S: f64 = 0.2;
/// Slowest sensor rate accepted (Hz). The network sees 100 Hz spectra: a slower sensor is
/// interpolated up and has nothing above its own Nyquist frequency, which below 50 Hz is most of
/// a walk's band (some Android phones give their fused sensors at 65-80 Hz: accepted, and noted).
pub const MIN_RATE_HZ: f64 = 50.0;
/// Shortest span covered by every sensor needed (s): one 100-sample window.
pub const MIN_OVERLAP_S: f64 = 1.0;
/// Plausible mean |specific force| (m/s²): outside it a unit or a sum is wrong.
pub const ACCEL_NORM_RANGE: (f64, f64) = (5.0, 15.0);

/// Bytes read for a file's first line (format detection).
const FIRST_LINE_LIMIT: u64 = 64 * 1024;

/// A folder or a zip archive of exported files.
pub(crate) struct Export {
    /// The folder or zip file given.
    pub path: PathBuf,
    /// The files, relative to the export's top (`/`-separated), sorted.
    pub files: Vec<String>,
    zip: Option<ZipFiles>,
}

struct ZipFiles {
    archive: ZipArchive<File>,
    /// The folder inside the archive that holds the files (`""` or `"NAME/"`).
    prefix: String,
}

impl Export {
    /// The export at `path`: a folder, or a file ending in `.zip`.
    pub fn open(path: &Path) -> Result<Export> {
        if path.is_dir() {
            return Ok(Export {
                path: path.to_path_buf(),
                files: folder_files(path)?,
                zip: None,
            });
        }
        if !is_zip(path) {
            return Err(Error::file(
                path,
                "is neither a folder nor a .zip archive of an app's export",
            ));
        }
        let file = File::open(path).map_err(Error::io(path))?;
        let archive = ZipArchive::new(file).map_err(|e| {
            Error::file(
                path,
                format!("not a readable zip archive ({e}): a truncated or damaged download? export it again"),
            )
        })?;
        let names: Vec<String> = archive
            .file_names()
            .filter_map(|n| n.ok().map(|n| n.into_owned()))
            .filter(|n| !n.ends_with('/') && !n.starts_with("__MACOSX/"))
            .collect();
        let prefix = common_folder(&names);
        let mut files: Vec<String> = names
            .iter()
            .filter_map(|n| n.strip_prefix(prefix.as_str()).map(str::to_owned))
            .collect();
        files.sort();
        Ok(Export {
            path: path.to_path_buf(),
            files,
            zip: Some(ZipFiles { archive, prefix }),
        })
    }

    /// Whether the export holds `name` (relative to its top).
    pub fn contains(&self, name: &str) -> bool {
        self.files.iter().any(|f| f == name)
    }

    /// The CSV files at the export's top.
    pub fn top_csv_files(&self) -> Vec<String> {
        self.files
            .iter()
            .filter(|f| !f.contains('/') && is_csv(Path::new(f)))
            .cloned()
            .collect()
    }

    /// How `name` is named in messages: the folder's or archive's path joined with it.
    pub fn path_of(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// The text of `name`.
    pub fn read(&mut self, name: &str) -> Result<String> {
        let shown = self.path_of(name);
        let bytes = match &mut self.zip {
            None => std::fs::read(&shown).map_err(Error::io(&shown))?,
            Some(zip) => {
                let mut bytes = Vec::new();
                zip.archive
                    .by_name(&format!("{}{name}", zip.prefix))
                    .map_err(|e| zip_error(&shown, e))?
                    .read_to_end(&mut bytes)
                    .map_err(|e| zip_error(&shown, e))?;
                bytes
            }
        };
        String::from_utf8(bytes).map_err(|e| {
            Error::file(
                &shown,
                format!(
                    "is not UTF-8 text (byte {}): not a CSV export",
                    e.utf8_error().valid_up_to()
                ),
            )
        })
    }

    /// The first line of `name` (read no further), for format detection.
    pub fn first_line(&mut self, name: &str) -> Result<String> {
        let shown = self.path_of(name);
        match &mut self.zip {
            None => first_line(&shown),
            Some(zip) => {
                let entry = zip
                    .archive
                    .by_name(&format!("{}{name}", zip.prefix))
                    .map_err(|e| zip_error(&shown, e))?;
                first_line_of(entry, &shown, true)
            }
        }
    }
}

/// Whether `path` names a zip file.
pub(crate) fn is_zip(path: &Path) -> bool {
    path.is_file()
        && path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("zip"))
}

/// Whether `path` names a CSV file.
pub(crate) fn is_csv(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// The files of a folder and of its `meta/` subfolder (phyphox's metadata), relative to it.
fn folder_files(dir: &Path) -> Result<Vec<String>> {
    let mut files = Vec::new();
    for (sub, prefix) in [(dir.to_path_buf(), ""), (dir.join("meta"), "meta/")] {
        if !sub.is_dir() {
            continue;
        }
        for entry in std::fs::read_dir(&sub).map_err(Error::io(&sub))? {
            let entry = entry.map_err(Error::io(&sub))?;
            if entry.path().is_file() {
                if let Some(name) = entry.file_name().to_str() {
                    files.push(format!("{prefix}{name}"));
                }
            }
        }
    }
    files.sort();
    Ok(files)
}

/// The one folder (`"NAME/"`) every entry lies in, or `""` when the files are at the top.
fn common_folder(names: &[String]) -> String {
    let Some(first) = names.first().and_then(|n| n.split_once('/')) else {
        return String::new();
    };
    let prefix = format!("{}/", first.0);
    if names.iter().all(|n| n.starts_with(&prefix)) {
        prefix
    } else {
        String::new()
    }
}

fn zip_error(shown: &Path, e: impl std::fmt::Display) -> Error {
    Error::file(
        shown,
        format!("cannot be read from the zip archive ({e}): a truncated or damaged download? export it again"),
    )
}

/// The first line of the file `path` (read no further; bytes that are not UTF-8 replaced).
pub(crate) fn first_line(path: &Path) -> Result<String> {
    let file = File::open(path).map_err(Error::io(path))?;
    first_line_of(file, path, false)
}

/// The first line `reader` gives: `shown` names it in errors, `in_zip` says whether it is being
/// decompressed.
fn first_line_of(reader: impl Read, shown: &Path, in_zip: bool) -> Result<String> {
    let mut line = Vec::new();
    BufReader::new(reader.take(FIRST_LINE_LIMIT))
        .read_until(b'\n', &mut line)
        .map_err(|e| {
            if in_zip {
                zip_error(shown, e)
            } else {
                Error::io(shown)(e)
            }
        })?;
    Ok(String::from_utf8_lossy(&line).into_owned())
}

/// The fields of one line split at each `separator` outside quotes, trimmed, their surrounding
/// quotes removed (phyphox quotes every text: `"iPhone14,5"` is one field).
pub(crate) fn split_fields(line: &str, separator: char) -> Vec<String> {
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    for c in line.trim_start_matches('\u{feff}').chars() {
        if c == '"' {
            quoted = !quoted;
        }
        if c == separator && !quoted {
            fields.push(unquote(field.trim()));
            field.clear();
        } else {
            field.push(c);
        }
    }
    fields.push(unquote(field.trim()));
    fields
}

/// A field without its surrounding quotes, a doubled quote inside read as one.
fn unquote(field: &str) -> String {
    match field.strip_prefix('"').and_then(|f| f.strip_suffix('"')) {
        Some(inner) => inner.replace("\"\"", "\""),
        None => field.to_owned(),
    }
}

/// The separator a header line uses: the most frequent of comma, semicolon and tab outside
/// quotes (a comma when there is none: a one-column file).
pub(crate) fn separator_of(header: &str) -> char {
    let mut counts = [(',', 0usize), (';', 0), ('\t', 0)];
    let mut quoted = false;
    for c in header.chars() {
        if c == '"' {
            quoted = !quoted;
        } else if !quoted {
            for (s, n) in counts.iter_mut() {
                if c == *s {
                    *n += 1;
                }
            }
        }
    }
    counts
        .iter()
        .copied()
        .max_by_key(|&(s, n)| (n, s == ','))
        .map_or(',', |(s, _)| s)
}

/// The first line's fields of an exported CSV.
pub(crate) fn header_fields(first_line: &str) -> Vec<String> {
    let line = first_line.trim_end_matches(['\r', '\n']);
    split_fields(line, separator_of(line))
}

/// One exported CSV file, its header read.
pub(crate) struct Csv {
    /// The file as named in messages.
    pub path: PathBuf,
    pub separator: char,
    /// Column names in file order, unquoted and trimmed.
    pub names: Vec<String>,
    header_line: usize,
    text: String,
}

impl Csv {
    /// Reads the header of `text` (the file `path`): its first non-blank line.
    pub fn new(path: PathBuf, text: String) -> Result<Csv> {
        let (index, header) = text
            .lines()
            .enumerate()
            .find(|(_, l)| !l.trim().is_empty())
            .ok_or_else(|| Error::file(&path, "empty file: no header line naming the columns"))?;
        let separator = separator_of(header);
        let names = split_fields(header, separator);
        Ok(Csv {
            path,
            separator,
            names,
            header_line: index + 1,
            text,
        })
    }

    /// The index of the column `name` (ASCII case ignored), if any.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n.eq_ignore_ascii_case(name))
    }

    /// The index of `name`, or an error naming the file, its header line and the columns it has.
    pub fn require(&self, name: &str, hint: &str) -> Result<usize> {
        self.index(name).ok_or_else(|| {
            Error::parse(
                &self.path,
                self.header_line,
                format!(
                    "no column {name:?} in the header (columns: {}){hint}",
                    self.names.join(",")
                ),
            )
        })
    }

    /// The data lines: their 1-based numbers and fields (unquoted and trimmed), blank lines
    /// skipped.
    pub fn rows(&self) -> impl Iterator<Item = (usize, Vec<String>)> + '_ {
        self.text
            .lines()
            .enumerate()
            .skip(self.header_line)
            .filter(|(_, line)| !line.trim().is_empty())
            .map(|(index, line)| (index + 1, split_fields(line, self.separator)))
    }

    /// The columns `picked` (in that order) of every data line, as numbers.
    pub fn table(&self, picked: &[usize]) -> Result<Table> {
        let mut table = Table::empty(&self.path, picked.len());
        let columns = self.names.len();
        let decimal_comma = self.separator != ',';
        for (line_no, mut fields) in self.rows() {
            if fields.len() != columns {
                return Err(Error::parse(
                    &self.path,
                    line_no,
                    format!(
                        "expected {columns} {} columns (as many as the header), found {}{}",
                        separator_name(self.separator),
                        fields.len(),
                        truncation_hint(fields.len(), columns)
                    ),
                ));
            }
            if decimal_comma {
                for f in fields.iter_mut() {
                    *f = f.replace(',', ".");
                }
            }
            table.push_row(line_no, picked.iter().map(|&j| fields[j].as_str()), |k| {
                format!("{:?}", self.names[picked[k]])
            })?;
        }
        if table.rows() == 0 {
            return Err(Error::file(&self.path, "no data rows after the header"));
        }
        Ok(table)
    }
}

fn separator_name(separator: char) -> &'static str {
    match separator {
        ';' => "semicolon-separated",
        '\t' => "tab-separated",
        _ => "comma-separated",
    }
}

/// One sensor's vectors on its own clock.
pub(crate) struct Series {
    pub stream: Stream,
    pub values: Vec<Vector3<f64>>,
}

impl Series {
    /// The sensor in `table`: time (s) in column 0, x, y, z in columns 1-3. `slow_hint` says what
    /// to do about a rate below [`MIN_RATE_HZ`]. Repairs are appended to `repairs`.
    pub fn new(table: Table, slow_hint: &str, repairs: &mut Vec<Repair>) -> Result<Series> {
        let series = Series::at_any_rate(table, repairs)?;
        if series.stream.measured_hz < MIN_RATE_HZ {
            return Err(Error::file(
                &series.stream.file,
                format!(
                    "samples at {:.1} Hz; pdnav needs {RECORDING_RATE_HZ} Hz ({MIN_RATE_HZ} at the \
                     least): {slow_hint}",
                    series.stream.measured_hz
                ),
            ));
        }
        Ok(series)
    }

    /// [`Series::new`] without the rate check: a sensor that only steers the attitude filter
    /// (the magnetometer) may be slow.
    pub fn at_any_rate(mut table: Table, repairs: &mut Vec<Repair>) -> Result<Series> {
        let repeated: Vec<bool> = (0..table.rows())
            .map(|i| i > 0 && table.row(i) == table.row(i - 1))
            .collect();
        if let Some(r) = super::repair::record(RepairKind::HeldSamples, &table.path, &repeated) {
            repairs.push(r);
            let keep: Vec<bool> = repeated.iter().map(|r| !r).collect();
            table.retain_rows(&keep);
        }
        let stream = Stream::from_table(&table, &table.column(0), MAX_GAP_S)?;
        let values = stream.kept.iter().map(|&i| table.vec3(i, 1)).collect();
        repairs.extend(stream.repairs.iter().cloned());
        Ok(Series { stream, values })
    }

    /// The series as a magnetometer (µT) for the attitude filter.
    pub fn into_magnetometer(self) -> Magnetometer {
        Magnetometer {
            file: self.stream.file,
            t: self.stream.t,
            field: self.values,
        }
    }

    /// A note when the sensor is slower than the recording rate (accepted, but interpolated up).
    pub fn slow_note(&self) -> Option<String> {
        let hz = self.stream.measured_hz;
        (hz < 0.98 * RECORDING_RATE_HZ).then(|| {
            format!(
                "{} at {hz:.1} Hz, below {RECORDING_RATE_HZ} Hz: interpolated up, so the network \
                 sees nothing above {:.0} Hz from it",
                self.stream.file.display(),
                hz / 2.0
            )
        })
    }

    fn span(&self) -> (f64, f64) {
        (self.stream.t[0], self.stream.t[self.stream.t.len() - 1])
    }
}

/// The 100 Hz times and every series on them, over the span all of them cover (interpolated onto
/// an exact grid at each one's multiple of 100 Hz, then decimated behind the anti-alias filter).
pub(crate) fn common_grid(export: &Path, series: &[&Series]) -> Result<AtRecordingRate> {
    let t0 = series.iter().map(|s| s.span().0).fold(f64::MIN, f64::max);
    let t1 = series.iter().map(|s| s.span().1).fold(f64::MAX, f64::min);
    if t1 - t0 < MIN_OVERLAP_S {
        let spans: Vec<String> = series
            .iter()
            .map(|s| {
                let (a, b) = s.span();
                format!(
                    "{} {a:.3}-{b:.3} s",
                    s.stream
                        .file
                        .file_name()
                        .unwrap_or_default()
                        .to_string_lossy()
                )
            })
            .collect();
        return Err(Error::file(
            export,
            format!(
                "the sensors cover {}: {:.3} s in common, at least {MIN_OVERLAP_S} s needed",
                spans.join(", "),
                (t1 - t0).max(0.0)
            ),
        ));
    }
    let mut out = Vec::with_capacity(series.len());
    for s in series {
        let grid = uniform_grid(t0, t1, s.stream.grid_hz);
        let native = resample_linear(&s.stream.t, &s.values, &grid).in_file(&s.stream.file)?;
        out.push(decimate_vec3(&native, s.stream.factor).in_file(&s.stream.file)?);
    }
    let n = out.iter().map(Vec::len).min().unwrap_or(0);
    for x in out.iter_mut() {
        x.truncate(n);
    }
    let t = (0..n).map(|k| t0 + k as f64 / RECORDING_RATE_HZ).collect();
    Ok((t, out))
}

/// An error unless `options` ask for what an app export has: the `device` orientation only.
pub(crate) fn check_options(path: &Path, options: &LoadOptions, app: &str) -> Result<()> {
    if options.orientation == Some(OrientationSource::GroundTruth) {
        return Err(Error::Unsupported(format!(
            "{}: a {app} export has no ground truth; use the device orientation",
            path.display()
        )));
    }
    Ok(())
}

/// An error naming `file` unless the specific force averages about g in magnitude.
pub(crate) fn check_accel_norm(
    file: &Path,
    specific_force: &[Vector3<f64>],
    hint: &str,
) -> Result<()> {
    let mean =
        specific_force.iter().map(|a| a.norm()).sum::<f64>() / specific_force.len().max(1) as f64;
    let (lo, hi) = ACCEL_NORM_RANGE;
    if !(lo..=hi).contains(&mean) {
        return Err(Error::file(
            file,
            format!(
                "the specific force averages {mean:.3} m/s² in magnitude; expected about 9.81 \
                 (gravity included): {hint}"
            ),
        ));
    }
    Ok(())
}

/// A device-frame IMU on the 100 Hz grid, with where it came from.
pub(crate) struct DeviceImu {
    pub t: Vec<f64>,
    /// Specific force (m/s², Android sign: +g on the up axis at rest).
    pub specific_force: Vec<Vector3<f64>>,
    /// Angular rate (rad/s).
    pub gyro: Vec<Vector3<f64>>,
    /// The files read.
    pub files: Vec<PathBuf>,
    /// The gyroscope's measured rate (Hz).
    pub native_rate_hz: f64,
    pub repairs: Vec<Repair>,
    /// The export's magnetometer, for the attitude filter's heading.
    pub magnetometer: Option<Magnetometer>,
}

impl DeviceImu {
    /// The recording of this IMU turned into the world by pdnav's attitude filter
    /// (gravity-aligned, heading free unless a magnetometer holds it), with `notes` and the
    /// filter's own in its provenance. Errors name `export`.
    pub fn recording(
        self,
        metadata: Metadata,
        export: &Path,
        mut notes: Vec<String>,
    ) -> Result<Recording> {
        let orientation = filter_attitude(
            &self.t,
            &self.specific_force,
            &self.gyro,
            self.magnetometer.as_ref(),
            &mut notes,
        )?;
        Recording::from_device_frame(
            self.t,
            self.specific_force,
            self.gyro,
            orientation,
            OrientationSource::Device,
            None,
            metadata,
            Provenance {
                files: self.files,
                native_rate_hz: self.native_rate_hz,
                calibration: Calibration::from_dataset(),
                repairs: self.repairs,
                notes,
            },
        )
        .in_file(export)
    }
}

/// The stem of the export's folder or file: the recording's sequence name.
pub(crate) fn sequence_name(path: &Path) -> String {
    let name = if path.is_dir() {
        path.file_name()
    } else {
        path.file_stem()
    };
    name.map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separators_and_quotes() {
        assert_eq!(separator_of("time,seconds_elapsed,z,y,x"), ',');
        assert_eq!(separator_of("\"Time (s)\";\"Acceleration x (m/s^2)\""), ';');
        assert_eq!(separator_of("\"Time (s)\"\t\"X (rad/s)\""), '\t');
        assert_eq!(separator_of("\"a;b\",\"c\""), ',');
        assert_eq!(separator_of("\"Time (s)\""), ',');
        assert_eq!(
            header_fields("\u{feff}\"Time (s)\";\"Gyroscope x (rad/s)\"\r\n"),
            ["Time (s)", "Gyroscope x (rad/s)"]
        );
        assert_eq!(
            split_fields("\"deviceModel\",\"iPhone14,5\", \"\" ,\"a \"\"b\"\"\"", ','),
            ["deviceModel", "iPhone14,5", "", "a \"b\""]
        );
    }

    #[test]
    fn nested_zip_folders_are_read_as_the_top() {
        let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        assert_eq!(common_folder(&names(&["rec/A.csv", "rec/B.csv"])), "rec/");
        assert_eq!(common_folder(&names(&["A.csv", "meta/device.csv"])), "");
        assert_eq!(common_folder(&names(&["a/A.csv", "b/B.csv"])), "");
        assert_eq!(common_folder(&[]), "");
    }

    #[test]
    fn decimal_commas_missing_values_and_truncation() {
        let csv = |text: &str| Csv::new(PathBuf::from("x.csv"), text.to_owned()).unwrap();
        let c = csv("\"Time (s)\";\"X (m/s^2)\"\n1,5E-1;2,25E0\n\n2,0E0;NaN\n3,0E0;\"\"\n");
        let t = c.table(&[0, 1]).unwrap();
        assert_eq!(t.row(0), &[0.15, 2.25]);
        assert_eq!(t.lines, vec![2, 4, 5]);
        assert_eq!(t.complete, vec![true, false, false]);
        let e = csv("a,b\n1,2\n3\n").table(&[0, 1]).unwrap_err().to_string();
        assert!(e.starts_with("x.csv:3:") && e.contains("truncated"), "{e}");
        let e = csv("a,b\n1,x\n").table(&[0, 1]).unwrap_err().to_string();
        assert!(e.starts_with("x.csv:2:") && e.contains("\"b\""), "{e}");
        let e = csv("a,b\n").require("c", "").unwrap_err().to_string();
        assert!(
            e.starts_with("x.csv:1:") && e.contains("columns: a,b"),
            "{e}"
        );
        assert!(Csv::new(PathBuf::from("x.csv"), " \n".into()).is_err());
    }
}
