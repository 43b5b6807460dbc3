//! Numeric comma-separated tables whose first line names the columns (RIDI's pandas export with
//! its unnamed index column, phone logs), read by name so that column order does not matter.
//!
//! Same value rules as the headerless [`super::table`]: an empty field or `nan` (any case) is a
//! missing value, kept as NaN with its row flagged; anything else that is not a finite number is
//! an error naming file, line and column. Every data line must have as many fields as the header
//! (a short line is reported as a truncated file). Only the selected columns are parsed, so text
//! columns elsewhere in the file do no harm. The file is read as text by
//! [`pdnav_core::io::text`]: a byte-order mark before the header is dropped, and a path that is no
//! regular file or text that is not UTF-8 is refused by name.

use std::path::{Path, PathBuf};

use pdnav_core::io::text::read_text;

use super::table::{truncation_hint, Table};
use crate::{Error, Result};

/// The header line of a named table.
#[derive(Debug, Clone)]
pub(crate) struct Header {
    pub path: PathBuf,
    /// Column names, trimmed, in file order.
    pub names: Vec<String>,
}

impl Header {
    /// The index of the column called `name` (after trimming, ignoring ASCII case), if any.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n.eq_ignore_ascii_case(name))
    }

    /// The index of `name`, or an error naming the file and listing the columns it has.
    pub fn require(&self, name: &str) -> Result<usize> {
        self.index(name).ok_or_else(|| self.missing(&[name]))
    }

    /// The index of whichever of `aliases` the header has: `None` if it has none of them, an error
    /// if it has more than one (the file would be ambiguous).
    pub fn find_one(&self, aliases: &[&str]) -> Result<Option<usize>> {
        let found: Vec<&str> = aliases
            .iter()
            .copied()
            .filter(|a| self.index(a).is_some())
            .collect();
        match found.as_slice() {
            [] => Ok(None),
            [one] => Ok(self.index(one)),
            many => Err(Error::parse(
                &self.path,
                1,
                format!("columns {} mean the same thing; keep one", many.join(", ")),
            )),
        }
    }

    /// An error saying that none of `aliases` is a column.
    pub fn missing(&self, aliases: &[&str]) -> Error {
        let wanted = if aliases.len() == 1 {
            format!("column {:?}", aliases[0])
        } else {
            format!("one of the columns {aliases:?}")
        };
        Error::parse(
            &self.path,
            1,
            format!(
                "no {wanted} in the header (columns: {})",
                self.names.join(",")
            ),
        )
    }
}

/// Reads `path`: `select` maps the header to the indices of the columns wanted (in the order the
/// caller will address them); only those are parsed, into a [`Table`] of the selected columns.
pub(crate) fn read_named_table(
    path: &Path,
    select: impl FnOnce(&Header) -> Result<Vec<usize>>,
) -> Result<Table> {
    let text = read_text(path)?;
    let bytes = text.as_bytes();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let names: Vec<String> = reader
        .headers()
        .map_err(|e| csv_error(path, e, Some(1)))?
        .iter()
        .map(str::to_owned)
        .collect();
    if names.iter().all(String::is_empty) {
        return Err(Error::file(
            path,
            "empty file: no header line naming the columns",
        ));
    }
    let header = Header {
        path: path.to_path_buf(),
        names,
    };
    let picked = select(&header)?;
    let mut table = Table::empty(path, picked.len());
    // Line numbers from byte offsets: the csv reader's own line count skips blank lines.
    let mut lines = LineCounter::default();
    let mut record = csv::StringRecord::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                let line = e
                    .position()
                    .map(|p| lines.line_at(bytes, p.byte() as usize));
                return Err(csv_error(path, e, line));
            }
        }
        let line = record
            .position()
            .map_or(0, |p| lines.line_at(bytes, p.byte() as usize));
        table.push_row(
            line,
            picked.iter().map(|&j| record.get(j).unwrap_or("")),
            |k| format!("{:?}", header.names[picked[k]]),
        )?;
    }
    if table.rows() == 0 {
        return Err(Error::file(path, "no data rows after the header"));
    }
    Ok(table)
}

/// 1-based line numbers of byte offsets met in increasing order.
#[derive(Default)]
struct LineCounter {
    byte: usize,
    line: usize,
}

impl LineCounter {
    /// The line of the first non-blank byte at or after `byte` (the reader's record positions
    /// include the blank lines skipped before the record).
    fn line_at(&mut self, bytes: &[u8], byte: usize) -> usize {
        let skip = bytes.get(byte..).map_or(0, |rest| {
            rest.iter()
                .take_while(|b| matches!(b, b'\n' | b'\r'))
                .count()
        });
        let end = (byte + skip).min(bytes.len());
        if end > self.byte {
            self.line += bytes[self.byte..end]
                .iter()
                .filter(|b| **b == b'\n')
                .count();
            self.byte = end;
        }
        self.line + 1
    }
}

/// A csv error as one naming the file and (where known) the line, in words.
fn csv_error(path: &Path, e: csv::Error, line: Option<usize>) -> Error {
    let msg = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!(
            "expected {expected_len} comma-separated columns (as many as the header), found \
             {len}{}",
            truncation_hint(*len as usize, *expected_len as usize)
        ),
        _ => format!("not a readable CSV table: {e}"),
    };
    match line {
        Some(line) => Error::parse(path, line, msg),
        None => Error::file(path, msg),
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

    fn pick(names: &'static [&'static str]) -> impl FnOnce(&Header) -> Result<Vec<usize>> {
        move |h: &Header| names.iter().map(|n| h.require(n)).collect()
    }

    #[test]
    fn reads_selected_columns_by_name_with_lines() {
        // A pandas-style unnamed index column, a text column, a missing value and a blank line.
        let f = write(",b,note,a\n0,2.5,x,1\n\n1, nan ,y,3\n2,4,z,\n");
        let t = read_named_table(f.path(), pick(&["a", "b"])).unwrap();
        assert_eq!((t.rows(), t.columns), (3, 2));
        assert_eq!(t.lines, vec![2, 4, 5]);
        assert_eq!((t.get(0, 0), t.get(0, 1)), (1.0, 2.5));
        assert_eq!(t.complete, vec![true, false, false]);
        assert_eq!(t.column(0)[1], 3.0);
    }

    #[test]
    fn errors_name_file_line_and_column() {
        let f = write("a,b\n1,2\n3\n");
        let e = read_named_table(f.path(), pick(&["a", "b"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains(":3:") && e.contains("truncated"), "{e}");
        let f = write("a,b\n1,2\n3,oops\n");
        let e = read_named_table(f.path(), pick(&["a", "b"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains(":3:") && e.contains("\"b\""), "{e}");
        let f = write("a,b\n1,2\n");
        let e = read_named_table(f.path(), pick(&["a", "c"]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(":1:") && e.contains("\"c\"") && e.contains("columns: a,b"),
            "{e}"
        );
        let f = write("a,b\n");
        let e = read_named_table(f.path(), pick(&["a"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no data rows"), "{e}");
        let f = write("");
        assert!(read_named_table(f.path(), pick(&["a"])).is_err());
    }

    #[test]
    fn aliases_must_not_clash() {
        let h = Header {
            path: "x.csv".into(),
            names: vec!["t".into(), "acc_x".into(), "accel_x".into()],
        };
        assert_eq!(h.find_one(&["gyro_x"]).unwrap(), None);
        assert_eq!(h.find_one(&["t", "time"]).unwrap(), Some(0));
        let e = h.find_one(&["acc_x", "accel_x"]).unwrap_err().to_string();
        assert!(
            e.contains("x.csv:1:") && e.contains("acc_x, accel_x"),
            "{e}"
        );
    }
}
