//! TUM trajectory files: one pose per line, `t x y z qx qy qz qw` (seconds, metres, quaternion
//! scalar last, body -> world), separated by whitespace; `#` comment lines and blank lines are
//! skipped. This is the format evo and the TUM RGB-D benchmark read.
//!
//! Position-only files with four columns `t x y z` are accepted too (every line must then have
//! four), and position-only trajectories are written that way, so that no orientation is ever
//! invented. Malformed input is an [`Error::Parse`] naming file and line: a value that is not a
//! number (with any invisible character in it shown), a coordinate beyond
//! [`MAX_COORDINATE_M`], a quaternion that is not unit up to rounding. A UTF-8 byte-order mark
//! is dropped; a file that is not UTF-8, or a path that is no regular file, is refused by name.

use std::path::Path;

use nalgebra::Vector3;

use crate::geometry::{quat_components, QuatOrder};
use crate::io::quaternion::unit_quat_from_file;
use crate::io::text::{read_text, strip_bom};
use crate::trajectory::Trajectory;
use crate::{Error, Result};

/// Columns of a full TUM line.
pub const TUM_COLUMNS: usize = 8;
/// Columns of a position-only line.
pub const TUM_POSITION_COLUMNS: usize = 4;

/// Largest |coordinate| (m) of a position read. No trajectory reaches it, and far beyond it (at
/// about 1e154 m) squared distances overflow f64, so that the metrics would come out infinite.
pub const MAX_COORDINATE_M: f64 = 1e12;

const COLUMN_NAMES: [&str; TUM_COLUMNS] = ["t", "x", "y", "z", "qx", "qy", "qz", "qw"];

/// Reads a TUM file.
pub fn read_tum(path: impl AsRef<Path>) -> Result<Trajectory> {
    let path = path.as_ref();
    parse_tum(&read_text(path)?, path)
}

/// Parses TUM text; `path` names the source in errors.
pub fn parse_tum(text: &str, path: &Path) -> Result<Trajectory> {
    let err = |line: usize, msg: String| Error::Parse {
        path: path.to_path_buf(),
        line,
        msg,
    };
    let mut t = Vec::new();
    let mut p = Vec::new();
    let mut q = Vec::new();
    // (columns, line number) of the first pose line.
    let mut layout: Option<(usize, usize)> = None;
    for (idx, raw) in strip_bom(text).lines().enumerate() {
        let line = idx + 1;
        let content = raw.trim();
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = content.split_whitespace().collect();
        let columns = match layout {
            None => {
                if fields.len() != TUM_COLUMNS && fields.len() != TUM_POSITION_COLUMNS {
                    return Err(err(
                        line,
                        format!(
                            "expected {TUM_COLUMNS} columns (t x y z qx qy qz qw) or \
                             {TUM_POSITION_COLUMNS} (t x y z), found {}",
                            fields.len()
                        ),
                    ));
                }
                layout = Some((fields.len(), line));
                fields.len()
            }
            Some((columns, first)) => {
                if fields.len() != columns {
                    return Err(err(
                        line,
                        format!(
                            "expected {columns} columns like line {first}, found {}",
                            fields.len()
                        ),
                    ));
                }
                columns
            }
        };
        let mut v = [0.0; TUM_COLUMNS];
        for (k, field) in fields.iter().enumerate() {
            // Named in errors only: formatting it for every field would cost more than the parse.
            let column = || format!("column {} ({})", k + 1, COLUMN_NAMES[k]);
            let value: f64 = field.parse().map_err(|_| {
                err(
                    line,
                    format!(
                        "{}: '{field}' is not a number{}",
                        column(),
                        invisible(field)
                    ),
                )
            })?;
            if !value.is_finite() {
                return Err(err(line, format!("{}: '{field}' is not finite", column())));
            }
            if (1..4).contains(&k) && value.abs() > MAX_COORDINATE_M {
                return Err(err(
                    line,
                    format!(
                        "{}: {value:e} m is beyond ±{MAX_COORDINATE_M:e} m, which no \
                         trajectory reaches (a unit mistake or a damaged file?); metrics on it \
                         would overflow",
                        column()
                    ),
                ));
            }
            v[k] = value;
        }
        if let Some(&prev) = t.last() {
            if v[0] == prev {
                return Err(err(line, format!("duplicate timestamp {}", fields[0])));
            }
            if v[0] < prev {
                return Err(err(
                    line,
                    format!(
                        "timestamp {} is earlier than the previous one ({prev}); timestamps must \
                         increase",
                        fields[0]
                    ),
                ));
            }
        }
        t.push(v[0]);
        p.push(Vector3::new(v[1], v[2], v[3]));
        if columns == TUM_COLUMNS {
            let quat = unit_quat_from_file([v[4], v[5], v[6], v[7]], QuatOrder::Xyzw)
                .map_err(|e| err(line, format!("orientation (columns 5-8): {e}")))?;
            q.push(quat);
        }
    }
    let Some((columns, _)) = layout else {
        return Err(Error::File {
            path: path.to_path_buf(),
            msg: "no poses (the file is empty or holds only comments and blank lines)".into(),
        });
    };
    Ok(Trajectory {
        t,
        p,
        q: (columns == TUM_COLUMNS).then_some(q),
    })
}

/// Shows the characters of a field that is not a number escaped when some are not plain ASCII
/// (a byte-order mark, a non-breaking space, a control character may not show), or nothing.
fn invisible(field: &str) -> String {
    if field.chars().all(|c| c.is_ascii_graphic()) {
        return String::new();
    }
    format!(" (it holds characters beyond plain ASCII, perhaps invisible: {field:?})")
}

/// Writes a TUM file (with a `#` header line) beside its place and renames it there, so that a
/// crash never leaves a truncated file. Numbers use the shortest representation that reads back
/// to the same f64, so a write/read round trip is exact.
pub fn write_tum(path: impl AsRef<Path>, traj: &Trajectory) -> Result<()> {
    crate::io::atomic::write_file(path.as_ref(), tum_text(traj)?.as_bytes())
}

/// A trajectory as the text of a TUM file (see [`write_tum`]).
pub fn tum_text(traj: &Trajectory) -> Result<String> {
    use std::fmt::Write as _;
    traj.validate()?;
    let mut text = String::from(match traj.q {
        Some(_) => "# t x y z qx qy qz qw\n",
        None => "# t x y z\n",
    });
    for i in 0..traj.len() {
        let p = &traj.p[i];
        let _ = write!(text, "{} {} {} {}", traj.t[i], p.x, p.y, p.z);
        if let Some(q) = &traj.q {
            let [x, y, z, qw] = quat_components(&q[i], QuatOrder::Xyzw);
            let _ = write!(text, " {x} {y} {z} {qw}");
        }
        text.push('\n');
    }
    Ok(text)
}
