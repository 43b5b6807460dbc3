//! Numeric comma-separated tables with line numbers kept, so that every complaint about a value
//! can name its file and line.
//!
//! Lines starting with `#` are comments (EuRoC's header); blank lines are skipped. Each data line
//! must have exactly the expected number of fields (a short last line is reported as a truncated
//! file). An empty field or `nan` (any case) is a *missing* value: it is kept as NaN and the row is
//! flagged, for the loader to repair or reject. Anything else that is not a finite number is an
//! error. A quaternion must be unit up to rounding ([`pdnav_core::io::quaternion`]). The file is
//! read as text by [`pdnav_core::io::text`]: a byte-order mark is dropped, and a path that is no
//! regular file or text that is not UTF-8 is refused by name.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::QuatOrder;
use pdnav_core::io::quaternion::unit_quat_from_file;
use pdnav_core::io::text::read_text;

use crate::{Error, Result};

/// A table of `columns` numbers per row, row-major: a headerless file's fields, or the selected
/// columns of a named table ([`super::named_table`]) in selection order.
#[derive(Debug, Clone)]
pub(crate) struct Table {
    pub path: PathBuf,
    pub columns: usize,
    values: Vec<f64>,
    /// 1-based line number of each row in the file.
    pub lines: Vec<usize>,
    /// Whether each row has all its values (no empty field or NaN).
    pub complete: Vec<bool>,
}

impl Table {
    /// A table of `columns` values per row from `path`, with no rows yet.
    pub(super) fn empty(path: &Path, columns: usize) -> Table {
        Table {
            path: path.to_path_buf(),
            columns,
            values: Vec::new(),
            lines: Vec::new(),
            complete: Vec::new(),
        }
    }

    /// Parses `fields` as the row read from `line`; `column(k)` names field `k` in errors.
    pub(super) fn push_row<'a>(
        &mut self,
        line: usize,
        fields: impl IntoIterator<Item = &'a str>,
        column: impl Fn(usize) -> String,
    ) -> Result<()> {
        let mut complete = true;
        for (k, field) in fields.into_iter().enumerate() {
            let value = parse_field(field).map_err(|msg| {
                Error::parse(&self.path, line, format!("column {}: {msg}", column(k)))
            })?;
            complete &= !value.is_nan();
            self.values.push(value);
        }
        self.lines.push(line);
        self.complete.push(complete);
        Ok(())
    }

    pub fn rows(&self) -> usize {
        self.lines.len()
    }

    pub fn row(&self, i: usize) -> &[f64] {
        &self.values[i * self.columns..(i + 1) * self.columns]
    }

    /// Value `j` of row `i`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.values[i * self.columns + j]
    }

    /// Column `j` as a vector over the rows.
    pub fn column(&self, j: usize) -> Vec<f64> {
        (0..self.rows()).map(|i| self.get(i, j)).collect()
    }

    /// Values `at..at + 3` of row `i` as a vector.
    pub fn vec3(&self, i: usize, at: usize) -> Vector3<f64> {
        Vector3::new(self.get(i, at), self.get(i, at + 1), self.get(i, at + 2))
    }

    /// Values `at..at + 4` of row `i` as a unit quaternion stored in `order`, or an error naming
    /// the file, the row's line and `what` (the columns): a norm farther from 1 than rounding
    /// explains is refused, not normalised.
    pub fn quat(
        &self,
        i: usize,
        at: usize,
        order: QuatOrder,
        what: &str,
    ) -> Result<UnitQuaternion<f64>> {
        let raw = [0, 1, 2, 3].map(|k| self.get(i, at + k));
        unit_quat_from_file(raw, order)
            .map_err(|e| Error::parse(&self.path, self.lines[i], format!("{what}: {e}")))
    }

    /// Keeps the first `n` rows.
    pub fn truncate(&mut self, n: usize) {
        self.values.truncate(n * self.columns);
        self.lines.truncate(n);
        self.complete.truncate(n);
    }

    /// Keeps only the rows for which `keep` is true.
    pub fn retain_rows(&mut self, keep: &[bool]) {
        let mut values = Vec::with_capacity(self.values.len());
        for (i, _) in keep.iter().enumerate().filter(|(_, k)| **k) {
            values.extend_from_slice(self.row(i));
        }
        self.values = values;
        let mut k = keep.iter();
        self.lines.retain(|_| *k.next().unwrap_or(&false));
        let mut k = keep.iter();
        self.complete.retain(|_| *k.next().unwrap_or(&false));
    }
}

/// Reads `path`, expecting `columns` fields on every data line.
pub(crate) fn read_table(path: &Path, columns: usize) -> Result<Table> {
    let text = read_text(path)?;
    let mut table = Table::empty(path, columns);
    let mut total_lines = 0;
    for (index, line) in text.lines().enumerate() {
        let line_no = index + 1;
        total_lines = line_no;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        // The fields present are parsed first, so a bad value is reported before a bad count.
        table.push_row(line_no, line.split(',').take(columns).map(str::trim), |k| {
            (k + 1).to_string()
        })?;
        let found = line.split(',').count();
        if found != columns {
            return Err(Error::parse(
                path,
                line_no,
                format!(
                    "expected {columns} comma-separated columns, found {found}{}",
                    truncation_hint(found, columns)
                ),
            ));
        }
    }
    if table.rows() == 0 {
        return Err(Error::file(
            path,
            format!("no data rows (read {total_lines} lines)"),
        ));
    }
    Ok(table)
}

/// What a line with `found` of `columns` fields suggests: a short one, a truncated file.
pub(super) fn truncation_hint(found: usize, columns: usize) -> &'static str {
    if found < columns {
        " (missing columns, or a truncated file)"
    } else {
        ""
    }
}

/// Largest magnitude of a value read from a recording's table. No sensor, clock (nanoseconds
/// since 1970 are about 1.7e18) or position comes near it, while far beyond it squares and
/// products overflow f64 (from about 1e154): such a value would surface later as an infinite
/// derived series (a world-frame force, a velocity) instead of at its line and column.
pub const MAX_ABS_VALUE: f64 = 1e20;

/// A finite number of magnitude at most [`MAX_ABS_VALUE`], or NaN for a missing value (empty
/// field or `nan`); the message of anything else points out characters beyond plain ASCII.
pub fn parse_field(field: &str) -> std::result::Result<f64, String> {
    if field.is_empty() || field.eq_ignore_ascii_case("nan") {
        return Ok(f64::NAN);
    }
    match field.parse::<f64>() {
        Ok(v) if v.abs() > MAX_ABS_VALUE && v.is_finite() => Err(format!(
            "value {v:e} is beyond ±{MAX_ABS_VALUE:e}, which no sensor, clock or position \
             reaches (a damaged line, or a column in another unit?); fix or remove the line"
        )),
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("value {v} is not finite")),
        Err(_) => Err(format!("{field:?} is not a number{}", hidden(field))),
    }
}

/// A hint for a field that is not a number and holds characters beyond plain ASCII, which a
/// reader easily misses (a non-breaking space or a stray byte-order mark, escaped in the
/// message), or nothing.
fn hidden(field: &str) -> &'static str {
    if field.is_ascii() {
        ""
    } else {
        " (it holds characters beyond plain ASCII; save the file as plain text)"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn write(content: &str) -> tempfile::NamedTempFile {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(content.as_bytes()).unwrap();
        f
    }

    #[test]
    fn reads_values_comments_and_missing_fields() {
        let f = write("#a,b,c\n1,2,3\n\n4, nan ,6\r\n7,,9\n");
        let t = read_table(f.path(), 3).unwrap();
        assert_eq!(t.rows(), 3);
        assert_eq!(t.lines, vec![2, 4, 5]);
        assert_eq!(t.row(0), &[1.0, 2.0, 3.0]);
        assert_eq!(t.complete, vec![true, false, false]);
        assert!(t.row(2)[1].is_nan());
    }

    #[test]
    fn errors_name_the_line() {
        let f = write("1,2,3\n4,5\n");
        let e = read_table(f.path(), 3).unwrap_err().to_string();
        assert!(
            e.contains(":2:") && e.contains("found 2") && e.contains("truncated"),
            "{e}"
        );
        let f = write("1,2,3\n4,x,6\n");
        let e = read_table(f.path(), 3).unwrap_err().to_string();
        assert!(e.contains(":2:") && e.contains("column 2"), "{e}");
        let f = write("1,2,3,4\n");
        let e = read_table(f.path(), 3).unwrap_err().to_string();
        assert!(e.contains(":1:") && e.contains("found 4"), "{e}");
        let f = write("1,inf,3\n");
        assert!(read_table(f.path(), 3).is_err());
        let f = write("# only a header\n");
        let e = read_table(f.path(), 3).unwrap_err().to_string();
        assert!(e.contains("no data rows"), "{e}");
    }

    #[test]
    fn retain_and_truncate_keep_lines_in_step() {
        let f = write("1\n2\n3\n4\n");
        let mut t = read_table(f.path(), 1).unwrap();
        t.retain_rows(&[true, false, true, true]);
        assert_eq!(t.lines, vec![1, 3, 4]);
        assert_eq!(t.row(1), &[3.0]);
        t.truncate(2);
        assert_eq!((t.rows(), t.lines[1]), (2, 3));
    }
}
