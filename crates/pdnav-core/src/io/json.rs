//! JSON files: read with errors that name the file, line and column; written pretty and atomically.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::{Error, Result};

/// Reads and parses `path` (a regular UTF-8 file; a byte-order mark is dropped).
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = crate::io::text::read_text(path)?;
    parse_json(path, &text)
}

/// Parses `text` read from `path` (named in the error).
pub fn parse_json<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    serde_json::from_str(text).map_err(|e| Error::Parse {
        path: path.to_path_buf(),
        line: e.line(),
        msg: format!(
            "does not parse as the expected JSON (column {}): {e}",
            e.column()
        ),
    })
}

/// `value` as pretty JSON with a final newline.
pub fn to_json_text<T: Serialize + ?Sized>(value: &T) -> Result<String> {
    serde_json::to_string_pretty(value)
        .map(|mut s| {
            s.push('\n');
            s
        })
        .map_err(|e| Error::invalid(format!("cannot serialise to JSON: {e}")))
}

/// Writes `value` to `path` as pretty JSON, atomically.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    crate::io::atomic::write_file(path, to_json_text(value)?.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    #[test]
    fn round_trip_and_errors_name_file_and_line() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("x.json");
        let mut m = BTreeMap::new();
        m.insert("a".to_string(), 1.5f64);
        write_json(&p, &m).unwrap();
        let back: BTreeMap<String, f64> = read_json(&p).unwrap();
        assert_eq!(back, m);
        std::fs::write(&p, "{\n  \"a\": oops\n}").unwrap();
        let e = read_json::<BTreeMap<String, f64>>(&p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.json:2:"), "{e}");
        let e = read_json::<BTreeMap<String, f64>>(&d.path().join("none.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.json"), "{e}");
    }
}
