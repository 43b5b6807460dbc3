//! Streaming inference (`pdnav track`): a phone log read line by line as it is written, its
//! trajectory given back stretch by stretch as soon as no later sample can change it, and equal
//! to `pdnav infer` on the finished file (with the same batch, seed, steps and prompt) but for
//! the one step that needs the whole recording (below).
//!
//! Each stage is the streaming twin of a batch step, does the same arithmetic in the same order
//! (so the numbers agree bit for bit), and keeps only the samples it still needs:
//!
//! * [`PhoneCsv`]: the phone loader's columns and value rules (`pdnav_data::loaders::phone`).
//! * [`PhoneResampler`]: its 100 Hz series: rows interpolated onto an exact grid at a multiple
//!   of 100 Hz from the first row, decimated behind the zero-phase anti-alias filter, the log's
//!   quaternions slerped at the 100 Hz times. It waits for the next row, and for a log faster
//!   than 100 Hz for the filter's half length (0.2 s).
//! * [`StreamingRest`] and [`StreamingAttitude`]: pdnav's attitude filter
//!   (`pdnav_data::attitude`) with its rest detection, where the log has no quaternions. A
//!   sample's rest flag waits for the detector's centred windows (0.62 s), and, while a rest is
//!   shorter than the shortest one used (1 s), for it to reach that length or end.
//! * [`Tracker`]: the harness's test windows (`windowing`): 100 samples each from the first
//!   sample on, run `batch` windows at a time with the seed `seed + k` of the k-th batch, as
//!   `inference::infer` runs them. The windows do not overlap, so once a batch has run its
//!   samples are final: their stretch is integrated (`integration`) and given back. At the end
//!   the remaining windows and one window aligned to the last sample are the last batch, of
//!   which only the new samples are kept, as in `infer`.
//! * [`PhoneTracker`]: all of them on one log.
//!
//! What differs from `infer` on the finished file:
//!
//! * Without quaternions, the attitude filter's gyro bias starts at 0 (and so does the one that
//!   carries the first half second back for the starting tilt), where the batch filter starts it
//!   at the mean gyro over every rest sample of the whole recording, known only at its end. Both
//!   then learn it at each rest (with a 2 s time constant). A log with quaternions, or one
//!   without a rest, gives the same orientations; in one with rests the heading drifts
//!   differently until the rests have taught the bias (by 8° over 12 s in the test of a
//!   0.023 rad/s bias with a 3 s rest after 2 s).
//! * The rate is measured over the first [`RATE_INTERVALS`] intervals (the loader: over all of
//!   them; the same grid for a steady log), and the two plausibility checks look at the start of
//!   the log: the accelerometer's unit at those rows, the world's gravity (with quaternions) at
//!   the first window.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::{
    integrate_angular_velocity, integrate_velocity, parse_quat, rotate_series,
    AngularVelocityFrame, Integrator, QuatOrder,
};
use pdnav_core::signal::{anti_alias_taps, decimate_vec3, resample_linear, resample_slerp};
use pdnav_core::trajectory::Trajectory;
use pdnav_data::attitude::{AttitudeConfig, AttitudeFilter, ImuSample, RestConfig};
use pdnav_data::loaders::phone::{
    column_set, ACCEL_NORM_RANGE, ACC_COLUMNS, GYRO_COLUMNS, MAG_COLUMNS, MAX_GAP_S, POS_COLUMNS,
    QUAT_COLUMNS, TIME_COLUMNS, WORLD_GRAVITY_TOLERANCE,
};
use pdnav_data::loaders::{parse_field, PLAUSIBLE_RATE_HZ, RATE_TOLERANCE};
use pdnav_data::windows::WINDOW_LENGTH;
use pdnav_data::{
    Calibration, Metadata, OrientationSource, Provenance, Recording, RECORDING_RATE_HZ,
};

use crate::estimator::{Motion, MotionEstimator, PredictRequest};
use crate::{Error, Result};

/// Intervals between the first rows over which the rate is measured (1 s at 100 Hz).
pub const RATE_INTERVALS: usize = 100;
/// The fastest rate accepted (Hz), the loaders': a faster one means times in a smaller unit
/// than the column's name says, and an anti-alias filter as long as the factor is large.
pub const MAX_RATE_HZ: f64 = PLAUSIBLE_RATE_HZ.1;
/// Slack of the loaders' grid count (`pdnav_core::signal::uniform_grid`).
const GRID_SLACK: f64 = 1e-9;

/// A parse error at `line` of `source`.
fn parse_error(source: &Path, line: usize, msg: impl Into<String>) -> Error {
    pdnav_data::Error::parse(source, line, msg).into()
}

fn file_error(source: &Path, msg: impl Into<String>) -> Error {
    pdnav_data::Error::file(source, msg).into()
}

/// A series indexed from the start of the stream of which only the recent part is kept.
#[derive(Debug, Clone)]
struct Tail<T> {
    /// Index of the first value kept.
    offset: usize,
    values: VecDeque<T>,
}

impl<T: Copy> Tail<T> {
    fn new() -> Tail<T> {
        Tail {
            offset: 0,
            values: VecDeque::new(),
        }
    }

    /// One past the index of the last value.
    fn end(&self) -> usize {
        self.offset + self.values.len()
    }

    fn push(&mut self, value: T) {
        self.values.push_back(value);
    }

    fn get(&self, i: usize) -> T {
        self.values[i - self.offset]
    }

    /// Drops the values before index `i`.
    fn forget_before(&mut self, i: usize) {
        let n = i.saturating_sub(self.offset).min(self.values.len());
        self.values.drain(..n);
        self.offset += n;
    }
}

// ---------------------------------------------------------------------------------------------
// The phone log's lines.

/// The phone loader's columns in a log's header, and its rules for the data lines: any column
/// order, ASCII case ignored, other columns ignored; an empty field or `nan` is a missing value
/// (the row is dropped), anything else that is not a finite number an error naming the line and
/// the column. Fields are split at commas (no quoting: a phone log has none).
#[derive(Debug, Clone)]
pub struct PhoneCsv {
    source: PathBuf,
    names: Vec<String>,
    time: usize,
    /// Seconds per unit of the time column.
    time_scale: f64,
    acc: [usize; 3],
    gyro: [usize; 3],
    /// w, x, y, z.
    quat: Option<[usize; 4]>,
    pos: Option<[usize; 3]>,
    /// The header has magnetometer columns and no orientation: `infer` steers its attitude
    /// filter's heading with them, the streaming filter cannot (the field's hard-iron fit
    /// takes the whole log).
    magnetometer_ignored: bool,
}

/// One data line of a phone log.
#[derive(Debug, Clone, PartialEq)]
pub struct PhoneRow {
    pub line: usize,
    /// Time (s).
    pub t: f64,
    /// Every value is present (an incomplete row is dropped, as the loader drops it).
    pub complete: bool,
    /// Specific force (m/s², device frame).
    pub accel: Vector3<f64>,
    /// Body rate (rad/s).
    pub gyro: Vector3<f64>,
    /// Device → world, where the log has quaternions (parsed in complete rows only).
    pub orientation: Option<UnitQuaternion<f64>>,
    /// Ground-truth position (m), where the log has one.
    pub position: Option<Vector3<f64>>,
}

impl PhoneCsv {
    /// The columns named by `header`, line `line` of `source` (which errors name).
    pub fn from_header(source: &Path, line: usize, header: &str) -> Result<PhoneCsv> {
        let names: Vec<String> = header.split(',').map(|n| n.trim().to_string()).collect();
        if names.iter().all(String::is_empty) {
            return Err(parse_error(
                source,
                line,
                "empty header: the first line must name the columns",
            ));
        }
        let index = |name: &str| names.iter().position(|n| n.eq_ignore_ascii_case(name));
        let error = |msg: String| parse_error(source, line, msg);
        let times: Vec<(usize, f64, &str)> = TIME_COLUMNS
            .iter()
            .filter_map(|&(name, scale)| index(name).map(|i| (i, scale, name)))
            .collect();
        let (time, time_scale) = match times.as_slice() {
            [(i, scale, _)] => (*i, *scale),
            [] => {
                let wanted: Vec<&str> = TIME_COLUMNS.iter().map(|(n, _)| *n).collect();
                return Err(error(format!(
                    "no time column: name it with its unit, one of {wanted:?} (columns: {})",
                    names.join(",")
                )));
            }
            many => {
                let found: Vec<&str> = many.iter().map(|(_, _, n)| *n).collect();
                return Err(error(format!(
                    "columns {} mean the same thing; keep one",
                    found.join(", ")
                )));
            }
        };
        let required = |sets: &[[&'static str; 3]]| -> Result<[usize; 3]> {
            column_set(&names, sets).map_err(&error)?.ok_or_else(|| {
                let first: Vec<&str> = sets.iter().map(|s| s[0]).collect();
                error(format!(
                    "no one of the columns {first:?} in the header (columns: {})",
                    names.join(",")
                ))
            })
        };
        let acc = required(&ACC_COLUMNS)?;
        let gyro = required(&GYRO_COLUMNS)?;
        let quat = column_set(&names, &QUAT_COLUMNS).map_err(&error)?;
        let pos = column_set(&names, &POS_COLUMNS).map_err(&error)?;
        let magnetometer_ignored =
            quat.is_none() && column_set(&names, &MAG_COLUMNS).map_err(&error)?.is_some();
        Ok(PhoneCsv {
            source: source.to_path_buf(),
            names,
            time,
            time_scale,
            acc,
            gyro,
            quat,
            pos,
            magnetometer_ignored,
        })
    }

    /// Whether the log carries its own orientation.
    pub fn has_orientation(&self) -> bool {
        self.quat.is_some()
    }

    /// Data line `line`; `None` for a blank line.
    pub fn parse(&self, line: usize, text: &str) -> Result<Option<PhoneRow>> {
        if text.trim().is_empty() {
            return Ok(None);
        }
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != self.names.len() {
            return Err(parse_error(
                &self.source,
                line,
                format!(
                    "expected {} comma-separated columns (as many as the header), found {}{}",
                    self.names.len(),
                    fields.len(),
                    if fields.len() < self.names.len() {
                        " (missing columns, or a truncated file)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        let value = |j: usize| -> Result<f64> {
            parse_field(fields[j]).map_err(|msg| {
                parse_error(
                    &self.source,
                    line,
                    format!("column {:?}: {msg}", self.names[j]),
                )
            })
        };
        let vector = |c: [usize; 3]| -> Result<Vector3<f64>> {
            Ok(Vector3::new(value(c[0])?, value(c[1])?, value(c[2])?))
        };
        let t = value(self.time)? * self.time_scale;
        let accel = vector(self.acc)?;
        let gyro = vector(self.gyro)?;
        let quat = match self.quat {
            Some(q) => Some([value(q[0])?, value(q[1])?, value(q[2])?, value(q[3])?]),
            None => None,
        };
        let position = self.pos.map(vector).transpose()?;
        if !t.is_finite() {
            return Err(parse_error(
                &self.source,
                line,
                "missing or non-finite timestamp",
            ));
        }
        let complete = accel.iter().chain(&gyro).all(|v| v.is_finite())
            && quat.is_none_or(|q| q.iter().all(|v| v.is_finite()))
            && position.is_none_or(|p| p.iter().all(|v| v.is_finite()));
        let orientation = match quat {
            Some(q) if complete => Some(
                parse_quat(q, QuatOrder::Wxyz)
                    .map_err(|e| parse_error(&self.source, line, format!("orientation: {e}")))?,
            ),
            _ => None,
        };
        Ok(Some(PhoneRow {
            line,
            t,
            complete,
            accel,
            gyro,
            orientation,
            position,
        }))
    }
}

// ---------------------------------------------------------------------------------------------
// The 100 Hz series.

/// One 100 Hz sample in the device frame, with the log's orientation where it has one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resampled {
    /// Time (s).
    pub t: f64,
    pub specific_force: Vector3<f64>,
    pub angular_rate: Vector3<f64>,
    pub orientation: Option<UnitQuaternion<f64>>,
}

/// A kept row.
#[derive(Debug, Clone, Copy)]
struct Row {
    t: f64,
    accel: Vector3<f64>,
    gyro: Vector3<f64>,
    orientation: Option<UnitQuaternion<f64>>,
}

/// The exact grid the rows are interpolated onto: from the first row's time, at a multiple of
/// 100 Hz, decimated by `factor` to 100 Hz.
#[derive(Debug, Clone, Copy)]
struct Grid {
    t0: f64,
    hz: f64,
    factor: usize,
}

/// The phone loader's 100 Hz series (`synced` and `rate` in `pdnav_data::loaders`) from rows
/// as they arrive: rows must increase in time with gaps of at most [`MAX_GAP_S`]; the rate is
/// the nearest multiple of 100 Hz to the median of the first [`RATE_INTERVALS`] intervals (the
/// next one above where none is within 2 %).
#[derive(Debug, Clone)]
pub struct PhoneResampler {
    source: PathBuf,
    /// Time and line of the last kept row.
    last: Option<(f64, usize)>,
    /// Kept rows while the rate is measured.
    first_rows: Vec<Row>,
    grid: Option<Grid>,
    measured_hz: f64,
    /// Rows from the one at or before the next grid point on.
    rows: VecDeque<Row>,
    /// The next grid point.
    next: usize,
    /// Grid samples from the first one the anti-alias filter of the next output reaches.
    native: Tail<Resampled>,
    /// The filter's half length (grid samples).
    half_filter: usize,
    /// 100 Hz samples given out.
    out: usize,
    first_position: Option<Vector3<f64>>,
    dropped: usize,
}

impl PhoneResampler {
    pub fn new(source: &Path) -> PhoneResampler {
        PhoneResampler {
            source: source.to_path_buf(),
            last: None,
            first_rows: Vec::new(),
            grid: None,
            measured_hz: f64::NAN,
            rows: VecDeque::new(),
            next: 0,
            native: Tail::new(),
            half_filter: 0,
            out: 0,
            first_position: None,
            dropped: 0,
        }
    }

    /// The position of the first kept row (the ground truth's first, where the log has one).
    pub fn first_position(&self) -> Option<Vector3<f64>> {
        self.first_position
    }

    /// Rows dropped for a missing value.
    pub fn dropped_rows(&self) -> usize {
        self.dropped
    }

    /// The rate measured from the first rows (Hz; NaN before it is known).
    pub fn measured_hz(&self) -> f64 {
        self.measured_hz
    }

    /// The 100 Hz samples that `row` completes.
    pub fn push(&mut self, row: PhoneRow) -> Result<Vec<Resampled>> {
        if !row.complete {
            self.dropped += 1;
            return Ok(Vec::new());
        }
        if let Some((t, line)) = self.last {
            if row.t <= t {
                let kind = if row.t == t { "duplicate" } else { "unsorted" };
                return Err(parse_error(
                    &self.source,
                    row.line,
                    format!(
                        "{kind} timestamp: {} s is not after {t} s on line {line}",
                        row.t
                    ),
                ));
            }
            let gap = row.t - t;
            if gap > MAX_GAP_S {
                return Err(parse_error(
                    &self.source,
                    row.line,
                    format!(
                        "gap of {gap:.3} s after line {line}; at most {MAX_GAP_S} s can be bridged"
                    ),
                ));
            }
        } else {
            self.first_position = row.position;
        }
        self.last = Some((row.t, row.line));
        let kept = Row {
            t: row.t,
            accel: row.accel,
            gyro: row.gyro,
            orientation: row.orientation,
        };
        let mut out = Vec::new();
        if self.grid.is_some() {
            self.rows.push_back(kept);
        } else {
            self.first_rows.push(kept);
            if self.first_rows.len() <= RATE_INTERVALS {
                return Ok(out);
            }
            self.start_grid()?;
        }
        self.grid_points(false, &mut out)?;
        Ok(out)
    }

    /// The remaining samples, the last grid point at the last row (as the loader ends it).
    pub fn finish(&mut self) -> Result<Vec<Resampled>> {
        if self.grid.is_none() {
            if self.first_rows.len() < 2 {
                return Err(file_error(
                    &self.source,
                    format!(
                        "{} complete rows; at least 2 are needed",
                        self.first_rows.len()
                    ),
                ));
            }
            self.start_grid()?;
        }
        let mut out = Vec::new();
        self.grid_points(true, &mut out)?;
        self.decimate(true, &mut out)?;
        Ok(out)
    }

    /// Measures the rate over the first rows, checks the accelerometer's unit on them and
    /// starts the grid at the first.
    fn start_grid(&mut self) -> Result<()> {
        let mut dt: Vec<f64> = self
            .first_rows
            .windows(2)
            .map(|w| w[1].t - w[0].t)
            .collect();
        let mid = dt.len() / 2;
        let (_, median, _) = dt.select_nth_unstable_by(mid, f64::total_cmp);
        let measured = 1.0 / *median;
        if measured > MAX_RATE_HZ {
            return Err(file_error(
                &self.source,
                format!(
                    "the first rows' times imply {measured:.0} Hz, but an IMU samples at most at                      {MAX_RATE_HZ} Hz: does the time column's name give their unit?"
                ),
            ));
        }
        let nearest = (measured / RECORDING_RATE_HZ).round() as usize;
        let nominal = nearest as f64 * RECORDING_RATE_HZ;
        let factor = if nearest == 0 || ((measured - nominal) / measured).abs() > RATE_TOLERANCE {
            (measured / RECORDING_RATE_HZ).ceil().max(1.0) as usize
        } else {
            nearest
        };
        let accel = self.first_rows.iter().map(|r| r.accel.norm()).sum::<f64>()
            / self.first_rows.len() as f64;
        let (lo, hi) = ACCEL_NORM_RANGE;
        if !(lo..=hi).contains(&accel) {
            return Err(file_error(
                &self.source,
                format!(
                    "the accelerometer averages {accel:.3} in magnitude over the first rows; \
                     expected m/s² with gravity included (about 9.81); multiply g units by 9.81"
                ),
            ));
        }
        self.measured_hz = measured;
        self.half_filter = anti_alias_taps(factor)?.len() - 1;
        self.grid = Some(Grid {
            t0: self.first_rows[0].t,
            hz: factor as f64 * RECORDING_RATE_HZ,
            factor,
        });
        self.rows = self.first_rows.drain(..).collect();
        Ok(())
    }

    /// The grid points up to the last row (their values need the rows on both sides); with
    /// `end`, all of them.
    fn grid_points(&mut self, end: bool, out: &mut Vec<Resampled>) -> Result<()> {
        let (Some(grid), Some(latest)) = (self.grid, self.rows.back().map(|r| r.t)) else {
            return Ok(());
        };
        let covered = ((latest - grid.t0) * grid.hz + GRID_SLACK).floor() as usize;
        while self.next <= covered {
            let k = self.next;
            let mut time = grid.t0 + k as f64 / grid.hz;
            if time > latest {
                if !end {
                    break;
                }
                time = latest;
            }
            while self.rows.len() > 1 && self.rows[1].t <= time {
                self.rows.pop_front();
            }
            let pair: Vec<Row> = self.rows.iter().take(2).copied().collect();
            let t: Vec<f64> = pair.iter().map(|r| r.t).collect();
            let at = |x: Vec<Vector3<f64>>| -> Result<Vector3<f64>> {
                Ok(resample_linear(&t, &x, &[time])?[0])
            };
            let quats: Option<Vec<UnitQuaternion<f64>>> =
                pair.iter().map(|r| r.orientation).collect();
            let orientation = match quats {
                // Only the samples that become 100 Hz samples need one.
                Some(q) if k.is_multiple_of(grid.factor) => {
                    Some(resample_slerp(&t, &q, &[time])?[0])
                }
                _ => None,
            };
            self.native.push(Resampled {
                t: time,
                specific_force: at(pair.iter().map(|r| r.accel).collect())?,
                angular_rate: at(pair.iter().map(|r| r.gyro).collect())?,
                orientation,
            });
            self.next += 1;
        }
        self.decimate(false, out)
    }

    /// The 100 Hz samples whose anti-alias filter the grid covers (all of them at the end, the
    /// filter's edge extension then at the last sample as in the loader).
    fn decimate(&mut self, end: bool, out: &mut Vec<Resampled>) -> Result<()> {
        let Some(grid) = self.grid else {
            return Ok(());
        };
        let (f, total) = (grid.factor, self.native.end());
        if f == 1 {
            out.extend(self.native.values.drain(..));
            self.native.offset = total;
            self.out = total;
            return Ok(());
        }
        let ready = if end {
            total.div_ceil(f)
        } else if total > self.half_filter {
            (total - 1 - self.half_filter) / f + 1
        } else {
            0
        };
        if ready <= self.out {
            return Ok(());
        }
        let (force, rate): (Vec<_>, Vec<_>) = self
            .native
            .values
            .iter()
            .map(|s| (s.specific_force, s.angular_rate))
            .unzip();
        let (force, rate) = (decimate_vec3(&force, f)?, decimate_vec3(&rate, f)?);
        let first = self.native.offset / f;
        for j in self.out..ready {
            let s = self.native.get(j * f);
            out.push(Resampled {
                specific_force: force[j - first],
                angular_rate: rate[j - first],
                ..s
            });
        }
        self.out = ready;
        // The filter of the next output reaches back half its length (a multiple of `f`).
        self.native
            .forget_before((self.out * f).saturating_sub(self.half_filter));
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// The attitude filter.

/// Running sums of the smoothed series, the ones the rest tests take means of.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    force: Vector3<f64>,
    force_squared: f64,
    rate_norm: f64,
    rate: Vector3<f64>,
    rate_squared: f64,
}

/// [`RestConfig::mask`] on samples as they arrive: the same centred moving average, detector
/// windows and shortest run, from running sums accumulated in the same order.
#[derive(Debug, Clone)]
pub struct StreamingRest {
    config: Option<RestConfig>,
    smooth: usize,
    window: usize,
    min_run: usize,
    /// Samples received.
    n: usize,
    /// The samples (specific force, angular rate), for a moving average of one sample.
    samples: Tail<(Vector3<f64>, Vector3<f64>)>,
    /// Running sums of the specific force and the angular rate (entry i: of the first i).
    raw: Tail<(Vector3<f64>, Vector3<f64>)>,
    /// Running sums of the smoothed series.
    smoothed: Tail<Sums>,
    /// Samples whose raw flag is known.
    flagged: usize,
    /// Start of the run of raw rest flags not yet as long as the shortest run, if one is open,
    /// and whether the open run is long enough.
    run: Option<(usize, bool)>,
}

impl StreamingRest {
    /// Rest detection of `config` at the recording rate; `None`: no sample is at rest.
    pub fn new(config: Option<RestConfig>) -> StreamingRest {
        let dt = 1.0 / RECORDING_RATE_HZ;
        let (smooth, window, min_run) = config.map_or((1, 1, 0), |c| {
            let scale = 1.0 / (RECORDING_RATE_HZ * dt);
            (
                ((c.smoothing_s / dt).round() as usize).max(1),
                ((c.detector.window as f64 * scale).round() as usize).max(1),
                (c.min_duration_s / dt).round() as usize,
            )
        });
        let mut raw = Tail::new();
        raw.push((Vector3::zeros(), Vector3::zeros()));
        let mut smoothed = Tail::new();
        smoothed.push(Sums::default());
        StreamingRest {
            config,
            smooth,
            window,
            min_run,
            n: 0,
            samples: Tail::new(),
            raw,
            smoothed,
            flagged: 0,
            run: None,
        }
    }

    /// The flags that the sample (specific force, angular rate) makes final, in order.
    pub fn push(&mut self, force: Vector3<f64>, rate: Vector3<f64>) -> Vec<bool> {
        let (f, w) = self.raw.get(self.n);
        self.raw.push((f + force, w + rate));
        self.samples.push((force, rate));
        self.n += 1;
        self.flags(false)
    }

    /// The flags of the remaining samples, the windows cut at the last one.
    pub fn finish(&mut self) -> Vec<bool> {
        self.flags(true)
    }

    fn flags(&mut self, end: bool) -> Vec<bool> {
        let n = self.n;
        let mut out = Vec::new();
        let Some(config) = self.config else {
            out.resize(n - self.flagged, false);
            self.flagged = n;
            return out;
        };
        // The moving average, as `moving_average` in pdnav_data::attitude.
        let half = self.smooth / 2;
        while self.smoothed.end() - 1 < n {
            let j = self.smoothed.end() - 1;
            let b = j + self.smooth - half;
            if b > n && !end {
                break;
            }
            let (a, b) = (j.saturating_sub(half), b.min(n));
            let (f, w) = if self.smooth <= 1 {
                self.samples.get(j)
            } else {
                let ((fb, wb), (fa, wa)) = (self.raw.get(b), self.raw.get(a));
                let count = (b - a) as f64;
                ((fb - fa) / count, (wb - wa) / count)
            };
            let s = self.smoothed.get(j);
            self.smoothed.push(Sums {
                force: s.force + f,
                force_squared: s.force_squared + f.norm_squared(),
                rate_norm: s.rate_norm + w.norm(),
                rate: s.rate + w,
                rate_squared: s.rate_squared + w.norm_squared(),
            });
        }
        // The detector and the gyro's spread over the centred window, as RestConfig::mask.
        let smoothed = self.smoothed.end() - 1;
        let half = self.window / 2;
        while self.flagged < n {
            let i = self.flagged;
            let b = i + self.window - half;
            if b > smoothed && !end {
                break;
            }
            let (a, b) = (i.saturating_sub(half), b.min(n));
            let count = (b - a) as f64;
            let (sb, sa) = (self.smoothed.get(b), self.smoothed.get(a));
            let mean = (sb.force - sa.force) / count;
            let variance = (sb.force_squared - sa.force_squared) / count - mean.norm_squared();
            let rate = (sb.rate_norm - sa.rate_norm) / count;
            let mut rest = variance.max(0.0).sqrt() < config.detector.max_specific_force_std
                && rate < config.detector.max_angular_rate;
            let mean = (sb.rate - sa.rate) / count;
            let variance = (sb.rate_squared - sa.rate_squared) / count - mean.norm_squared();
            rest &= variance.max(0.0).sqrt() < config.max_angular_rate_std;
            self.flagged += 1;
            // Runs shorter than the shortest are dropped.
            match (rest, self.run) {
                (true, None) if self.min_run <= 1 => {
                    self.run = Some((i, true));
                    out.push(true);
                }
                (true, None) => self.run = Some((i, false)),
                (true, Some((_, true))) => out.push(true),
                (true, Some((start, false))) => {
                    if i + 1 - start >= self.min_run {
                        self.run = Some((start, true));
                        out.resize(out.len() + i + 1 - start, true);
                    }
                }
                (false, Some((start, false))) => {
                    self.run = None;
                    out.resize(out.len() + i + 1 - start, false);
                }
                (false, _) => {
                    self.run = None;
                    out.push(false);
                }
            }
        }
        if end {
            if let Some((start, false)) = self.run.take() {
                out.resize(out.len() + n - start, false);
            }
        }
        // What the next smoothed value and the next flag reach back to.
        let next = self.smoothed.end() - 1;
        self.samples.forget_before(next);
        self.raw.forget_before(next.saturating_sub(self.smooth / 2));
        self.smoothed
            .forget_before(self.flagged.saturating_sub(self.window / 2));
        out
    }
}

/// pdnav's attitude filter on samples as they arrive: the batch filter
/// (`pdnav_data::attitude::estimate_attitude`, without a magnetometer) step for step, but with
/// the gyro bias starting at 0 (the batch filter's start, the mean gyro over every rest of the
/// recording, needs the whole recording).
#[derive(Debug, Clone)]
pub struct StreamingAttitude {
    config: AttitudeConfig,
    rest: StreamingRest,
    /// Samples waiting for their rest flag (or for the starting tilt).
    waiting: VecDeque<Resampled>,
    /// Rest flags not yet used.
    flags: VecDeque<bool>,
    /// Samples of the starting tilt, until it is known.
    start: Vec<Resampled>,
    filter: Option<AttitudeFilter>,
    /// The last sample filtered (the filter steps with the mean rate of two).
    previous: Option<Resampled>,
}

impl StreamingAttitude {
    pub fn new(config: AttitudeConfig) -> StreamingAttitude {
        StreamingAttitude {
            config,
            rest: StreamingRest::new(config.rest),
            waiting: VecDeque::new(),
            flags: VecDeque::new(),
            start: Vec::new(),
            filter: None,
            previous: None,
        }
    }

    /// The samples whose orientation is now known, with it.
    pub fn push(&mut self, sample: Resampled) -> Vec<Resampled> {
        let flags = self.rest.push(sample.specific_force, sample.angular_rate);
        self.flags.extend(flags);
        self.waiting.push_back(sample);
        if self.filter.is_none() {
            self.start.push(sample);
        }
        self.filtered(false)
    }

    /// The remaining samples with their orientations.
    pub fn finish(&mut self) -> Vec<Resampled> {
        let flags = self.rest.finish();
        self.flags.extend(flags);
        self.filtered(true)
    }

    fn filtered(&mut self, end: bool) -> Vec<Resampled> {
        let dt = 1.0 / RECORDING_RATE_HZ;
        let mut out = Vec::new();
        if self.filter.is_none() {
            let n = (self.config.initial_tilt_s / dt).round() as usize;
            if self.start.is_empty() || (self.start.len() < n && !end) {
                return out;
            }
            let up = initial_up(&self.start, n, dt);
            let q0 = UnitQuaternion::rotation_between(&up, &Vector3::z()).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
            self.filter = Some(AttitudeFilter::new(self.config, q0));
            self.start = Vec::new();
        }
        let Some(filter) = &mut self.filter else {
            return out;
        };
        // Each flag belongs to a sample received, so a flag always has its sample waiting.
        while !self.waiting.is_empty() && !self.flags.is_empty() {
            let (Some(sample), Some(at_rest)) = (self.waiting.pop_front(), self.flags.pop_front())
            else {
                break;
            };
            if let Some(previous) = self.previous {
                filter.update(
                    &ImuSample {
                        gyro: 0.5 * (previous.angular_rate + sample.angular_rate),
                        specific_force: sample.specific_force,
                        magnetic_field: None,
                        at_rest,
                    },
                    dt,
                );
            }
            self.previous = Some(sample);
            out.push(Resampled {
                orientation: Some(filter.orientation()),
                ..sample
            });
        }
        out
    }
}

/// The up direction in the first sample's frame from the specific force of the first `n`
/// samples (all of `samples` if fewer), each carried back by the gyro: `initial_up` of
/// `pdnav_data::attitude` with a zero bias.
fn initial_up(samples: &[Resampled], n: usize, dt: f64) -> Vector3<f64> {
    let n = n.clamp(1, samples.len());
    let mut first_from_k = UnitQuaternion::identity();
    let mut sum = samples[0].specific_force;
    for k in 1..n {
        let rate = 0.5 * (samples[k - 1].angular_rate + samples[k].angular_rate);
        first_from_k *= UnitQuaternion::from_scaled_axis(rate * dt);
        sum += first_from_k * samples[k].specific_force;
    }
    if sum.norm() > 0.0 {
        sum
    } else {
        Vector3::z()
    }
}

// ---------------------------------------------------------------------------------------------
// The windows, stitching and integration.

/// One 100 Hz sample for the [`Tracker`]: the device-frame IMU and the device → world
/// orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    pub specific_force: Vector3<f64>,
    pub angular_rate: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
}

/// The samples of the windows not run yet (and of the last window, for the end's).
#[derive(Debug, Clone, Default)]
struct Buffer {
    t: Vec<f64>,
    force: Vec<Vector3<f64>>,
    rate: Vec<Vector3<f64>>,
    force_world: Vec<Vector3<f64>>,
    rate_world: Vec<Vector3<f64>>,
    orientation: Vec<UnitQuaternion<f64>>,
}

impl Buffer {
    fn forget(&mut self, n: usize) {
        self.t.drain(..n);
        self.force.drain(..n);
        self.rate.drain(..n);
        self.force_world.drain(..n);
        self.rate_world.drain(..n);
        self.orientation.drain(..n);
    }
}

/// Where the integration stands: the last sample given back.
#[derive(Debug, Clone, Copy)]
struct Last {
    velocity: Vector3<f64>,
    angular_velocity: Option<Vector3<f64>>,
    position: Vector3<f64>,
    orientation: UnitQuaternion<f64>,
}

/// What a [`Tracker`] has run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrackStats {
    /// Samples given back.
    pub samples: usize,
    /// Windows and batches the estimator ran.
    pub windows: usize,
    pub batches: usize,
    /// Time in the estimator, in all and at most for one batch.
    pub compute: Duration,
    pub slowest_batch: Duration,
    /// The sentence the windows were conditioned on, and the sampler steps.
    pub prompt: Option<String>,
    pub steps: Option<usize>,
}

/// The harness's test windows on samples as they arrive (see the module docs), for an
/// estimator that runs on them window by window like [`crate::estimators::PdEstimator`]: its
/// motion at a sample depends only on the window holding it and on the batch's seed, `seed + k`
/// for its k-th batch of `request.batch` windows, and it predicts dense motion.
#[derive(Debug)]
pub struct Tracker<'a> {
    estimator: &'a dyn MotionEstimator,
    request: PredictRequest,
    metadata: Metadata,
    native_rate_hz: f64,
    start: Vector3<f64>,
    buffer: Buffer,
    /// Index of the buffer's first sample.
    first: usize,
    received: usize,
    /// Samples given back (whole batches until the end).
    given: usize,
    last: Option<Last>,
    stats: TrackStats,
}

impl<'a> Tracker<'a> {
    /// A tracker starting at `start` (m) with `metadata` for the prompt; `native_rate_hz` is
    /// the rate of the log (provenance only).
    pub fn new(
        estimator: &'a dyn MotionEstimator,
        request: PredictRequest,
        metadata: Metadata,
        native_rate_hz: f64,
        start: Vector3<f64>,
    ) -> Tracker<'a> {
        Tracker {
            estimator,
            request,
            metadata,
            native_rate_hz,
            start,
            buffer: Buffer::default(),
            first: 0,
            received: 0,
            given: 0,
            last: None,
            stats: TrackStats::default(),
        }
    }

    pub fn stats(&self) -> &TrackStats {
        &self.stats
    }

    /// Samples per batch.
    fn batch_samples(&self) -> usize {
        WINDOW_LENGTH * self.request.batch.max(1)
    }

    /// Adds a sample; the stretch of trajectory it completes, if it completes a batch.
    pub fn push(&mut self, sample: Sample) -> Result<Option<Trajectory>> {
        let q = [sample.orientation];
        let b = &mut self.buffer;
        b.t.push(sample.t);
        b.force.push(sample.specific_force);
        b.rate.push(sample.angular_rate);
        b.force_world
            .extend(rotate_series(&q, &[sample.specific_force])?);
        b.rate_world
            .extend(rotate_series(&q, &[sample.angular_rate])?);
        b.orientation.push(sample.orientation);
        self.received += 1;
        if self.received - self.given < self.batch_samples() {
            return Ok(None);
        }
        self.run(self.given).map(Some)
    }

    /// The rest of the trajectory: the windows not run yet and one aligned to the last sample,
    /// as the last batch (`None` if nothing is left).
    pub fn finish(&mut self) -> Result<Option<Trajectory>> {
        if self.received == self.given {
            return Ok(None);
        }
        let from = if self.received - self.given >= WINDOW_LENGTH {
            self.given
        } else {
            self.received.saturating_sub(WINDOW_LENGTH)
        };
        self.run(from).map(Some)
    }

    /// Runs the windows of samples `from..` as one batch; gives back its new samples.
    fn run(&mut self, from: usize) -> Result<Trajectory> {
        let range = from - self.first..self.received - self.first;
        let b = &self.buffer;
        let recording = Recording {
            t: b.t[range.clone()].to_vec(),
            specific_force_world: b.force_world[range.clone()].to_vec(),
            angular_rate_world: b.rate_world[range.clone()].to_vec(),
            specific_force_device: b.force[range.clone()].to_vec(),
            angular_rate_device: b.rate[range.clone()].to_vec(),
            orientation: b.orientation[range.clone()].to_vec(),
            orientation_source: OrientationSource::Device,
            ground_truth: None,
            metadata: self.metadata.clone(),
            provenance: Provenance {
                files: Vec::new(),
                native_rate_hz: self.native_rate_hz,
                calibration: Calibration::from_dataset(),
                repairs: Vec::new(),
                notes: Vec::new(),
            },
        };
        let request = PredictRequest {
            seed: self.request.seed.wrapping_add(self.stats.batches as u64),
            ..self.request.clone()
        };
        let started = Instant::now();
        let prediction = self.estimator.predict(&recording, &request)?;
        let elapsed = started.elapsed();
        let name = &self.estimator.info().name;
        let Motion::Dense(motion) = prediction.motion else {
            return Err(Error::invalid(format!(
                "{name} predicts window displacements; streaming needs dense motion per window"
            )));
        };
        if motion.velocity.len() != recording.len() {
            return Err(Error::invalid(format!(
                "{name} predicted {} samples for a stretch of {}",
                motion.velocity.len(),
                recording.len()
            )));
        }
        let new = self.given - from;
        let velocity = &motion.velocity[new..];
        let angular_velocity = motion.angular_velocity.as_ref().map(|w| &w[new..]);
        let dt = 1.0 / RECORDING_RATE_HZ;
        // Integration goes on from the last sample given back, as if it were one series.
        let (p, q) = match self.last {
            None => (
                integrate_velocity(velocity, dt, self.start, Integrator::Trapezoid),
                angular_velocity.map(|w| {
                    integrate_angular_velocity(
                        w,
                        dt,
                        recording.orientation[new],
                        AngularVelocityFrame::World,
                    )
                }),
            ),
            Some(last) => {
                let v: Vec<Vector3<f64>> = std::iter::once(last.velocity)
                    .chain(velocity.iter().copied())
                    .collect();
                let mut p = integrate_velocity(&v, dt, last.position, Integrator::Trapezoid);
                p.remove(0);
                let q = match (last.angular_velocity, angular_velocity) {
                    (Some(w0), Some(w)) => {
                        let w: Vec<Vector3<f64>> =
                            std::iter::once(w0).chain(w.iter().copied()).collect();
                        let mut q = integrate_angular_velocity(
                            &w,
                            dt,
                            last.orientation,
                            AngularVelocityFrame::World,
                        );
                        q.remove(0);
                        Some(q)
                    }
                    _ => None,
                };
                (p, q)
            }
        };
        let (Some(&velocity), Some(&position)) = (velocity.last(), p.last()) else {
            return Err(Error::invalid(format!("{name} gave back no samples")));
        };
        self.last = Some(Last {
            velocity,
            angular_velocity: angular_velocity.and_then(|w| w.last().copied()),
            position,
            orientation: q
                .as_ref()
                .and_then(|q| q.last().copied())
                .unwrap_or_else(UnitQuaternion::identity),
        });
        let t = recording.t[new..].to_vec();
        self.given = self.received;
        let s = &mut self.stats;
        s.samples = self.given;
        s.windows += prediction.windows;
        s.batches += 1;
        s.compute += elapsed;
        s.slowest_batch = s.slowest_batch.max(elapsed);
        s.prompt = prediction.prompt;
        s.steps = prediction.steps;
        // The last window is kept for the end's window aligned to the last sample.
        let keep_from = self.given.saturating_sub(WINDOW_LENGTH);
        self.buffer.forget(keep_from - self.first);
        self.first = keep_from;
        Ok(Trajectory::new(t, p, q)?)
    }
}

// ---------------------------------------------------------------------------------------------
// A recording that arrives whole.

/// A recording already loaded (an app export, which the phone writes whole at the end of the
/// walk) through the [`Tracker`], sample by sample: its trajectory given to `emit` stretch by
/// stretch, equal to `infer`'s on the same input with the same batch, seed, steps and prompt
/// (the same loader made the recording; both start at the origin with its first device
/// orientation). A recording with ground truth is refused: `infer` starts it at the ground
/// truth's first pose, and scores it.
pub fn track_recording(
    estimator: &dyn MotionEstimator,
    request: PredictRequest,
    recording: &Recording,
    mut emit: impl FnMut(Trajectory) -> Result<()>,
) -> Result<TrackStats> {
    if recording.ground_truth.is_some() {
        return Err(Error::invalid(format!(
            "{}: a recording with ground truth is for `pdnav infer` (which starts it at the \
             ground truth's first pose and scores it)",
            recording.metadata.sequence
        )));
    }
    let mut tracker = Tracker::new(
        estimator,
        request,
        recording.metadata.clone(),
        recording.provenance.native_rate_hz,
        Vector3::zeros(),
    );
    for k in 0..recording.len() {
        let sample = Sample {
            t: recording.t[k],
            specific_force: recording.specific_force_device[k],
            angular_rate: recording.angular_rate_device[k],
            orientation: recording.orientation[k],
        };
        if let Some(stretch) = tracker.push(sample)? {
            emit(stretch)?;
        }
    }
    if let Some(stretch) = tracker.finish()? {
        emit(stretch)?;
    }
    Ok(tracker.stats().clone())
}

// ---------------------------------------------------------------------------------------------
// All of it on one log.

/// [`PhoneCsv`], [`PhoneResampler`], [`StreamingAttitude`] (where the log has no quaternions)
/// and [`Tracker`] on a phone log's lines as they arrive: the first non-blank line is the
/// header.
#[derive(Debug)]
pub struct PhoneTracker<'a> {
    source: PathBuf,
    estimator: &'a dyn MotionEstimator,
    request: PredictRequest,
    csv: Option<PhoneCsv>,
    resampler: PhoneResampler,
    attitude: Option<StreamingAttitude>,
    /// Sum and count of the world-frame specific force over the first window (with the log's
    /// own quaternions), until checked.
    gravity: Option<(Vector3<f64>, usize)>,
    tracker: Option<Tracker<'a>>,
    latest: Option<f64>,
}

impl<'a> PhoneTracker<'a> {
    /// `source` names the log in errors and gives the recording's name.
    pub fn new(
        estimator: &'a dyn MotionEstimator,
        request: PredictRequest,
        source: &Path,
    ) -> PhoneTracker<'a> {
        PhoneTracker {
            source: source.to_path_buf(),
            estimator,
            request,
            csv: None,
            resampler: PhoneResampler::new(source),
            attitude: None,
            gravity: None,
            tracker: None,
            latest: None,
        }
    }

    /// The time (s) of the latest row read.
    pub fn latest_time(&self) -> Option<f64> {
        self.latest
    }

    /// What the tracker leaves out of the log that `infer` would use, in words.
    pub fn notes(&self) -> Vec<String> {
        match &self.csv {
            Some(csv) if csv.magnetometer_ignored => vec![format!(
                "{}: the magnetometer columns are not used by the streaming attitude filter (its \
                 hard-iron fit takes the whole log), so the heading may drift where `pdnav \
                 infer` holds it",
                self.source.display()
            )],
            _ => Vec::new(),
        }
    }

    pub fn resampler(&self) -> &PhoneResampler {
        &self.resampler
    }

    pub fn stats(&self) -> TrackStats {
        self.tracker
            .as_ref()
            .map(|t| t.stats().clone())
            .unwrap_or_default()
    }

    /// Line `line` of the log; the stretches of trajectory it completes.
    pub fn push_line(&mut self, line: usize, text: &str) -> Result<Vec<Trajectory>> {
        let Some(csv) = &self.csv else {
            if !text.trim().is_empty() {
                let csv = PhoneCsv::from_header(&self.source, line, text)?;
                if csv.has_orientation() {
                    self.gravity = Some((Vector3::zeros(), 0));
                } else {
                    self.attitude = Some(StreamingAttitude::new(AttitudeConfig::default()));
                }
                self.csv = Some(csv);
            }
            return Ok(Vec::new());
        };
        let Some(row) = csv.parse(line, text)? else {
            return Ok(Vec::new());
        };
        self.latest = Some(row.t);
        let samples = self.resampler.push(row)?;
        self.track(samples, false)
    }

    /// The end of the log: the rest of the trajectory.
    pub fn finish(&mut self) -> Result<Vec<Trajectory>> {
        if self.csv.is_none() {
            return Err(file_error(
                &self.source,
                "no header line naming the columns",
            ));
        }
        let samples = self.resampler.finish()?;
        let mut out = self.track(samples, true)?;
        if let Some(tracker) = &mut self.tracker {
            out.extend(tracker.finish()?);
        }
        Ok(out)
    }

    fn track(&mut self, samples: Vec<Resampled>, end: bool) -> Result<Vec<Trajectory>> {
        let mut oriented = Vec::with_capacity(samples.len());
        match &mut self.attitude {
            Some(attitude) => {
                for s in samples {
                    oriented.extend(attitude.push(s));
                }
                if end {
                    oriented.extend(attitude.finish());
                }
            }
            None => oriented = samples,
        }
        let mut out = Vec::new();
        for s in oriented {
            let Some(orientation) = s.orientation else {
                return Err(Error::invalid("a resampled sample has no orientation"));
            };
            let sample = Sample {
                t: s.t,
                specific_force: s.specific_force,
                angular_rate: s.angular_rate,
                orientation,
            };
            self.check_gravity(&sample)?;
            if self.tracker.is_none() {
                self.tracker = Some(Tracker::new(
                    self.estimator,
                    self.request.clone(),
                    self.metadata(),
                    self.resampler.measured_hz(),
                    self.resampler
                        .first_position()
                        .unwrap_or_else(Vector3::zeros),
                ));
            }
            if let Some(tracker) = &mut self.tracker {
                out.extend(tracker.push(sample)?);
            }
        }
        if end {
            self.check_gravity_now()?;
        }
        Ok(out)
    }

    /// The phone loader's recording metadata.
    fn metadata(&self) -> Metadata {
        Metadata {
            dataset: "phone".into(),
            sequence: self
                .source
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            ..Metadata::default()
        }
    }

    /// Adds a sample to the gravity check of a log with quaternions; checks at the first
    /// window's end.
    fn check_gravity(&mut self, sample: &Sample) -> Result<()> {
        if let Some((sum, count)) = &mut self.gravity {
            *sum += sample.orientation * sample.specific_force;
            *count += 1;
            if *count == WINDOW_LENGTH {
                self.check_gravity_now()?;
            }
        }
        Ok(())
    }

    /// The loader's check that the quaternions rotate into a z-up world, over what was seen.
    fn check_gravity_now(&mut self) -> Result<()> {
        let Some((sum, count)) = self.gravity.take() else {
            return Ok(());
        };
        let mean = sum / count.max(1) as f64;
        let up = Vector3::new(0.0, 0.0, pdnav_data::attitude::STANDARD_GRAVITY_M_S2);
        if count > 0 && (mean - up).norm() > WORLD_GRAVITY_TOLERANCE {
            return Err(file_error(
                &self.source,
                format!(
                    "rotated by the orientation columns, the specific force of the first second \
                     averages ({:.2}, {:.2}, {:.2}) m/s², not about (0, 0, 9.81): the quaternion \
                     must rotate device-frame vectors into a z-up world (is it inverted, or the \
                     accelerometer's sign iOS's?)",
                    mean.x, mean.y, mean.z
                ),
            ));
        }
        Ok(())
    }
}
