//! Input files read as text, with the mistakes a user cannot see named plainly: a path that is no
//! regular file (a folder, a named pipe, a device) is refused before it is opened, since reading
//! a FIFO waits for a writer forever; a UTF-8 byte-order mark is dropped, since it is invisible
//! and would glue itself to the first value; bytes that are not UTF-8 are reported with their
//! line instead of a decoder's dump.

use std::path::Path;

use crate::{Error, Result};

/// The UTF-8 byte-order mark some editors and spreadsheet exports put before the text.
pub const BOM: char = '\u{feff}';

/// The text of `path`, without a leading byte-order mark.
pub fn read_text(path: &Path) -> Result<String> {
    text_of(path, read_bytes(path)?)
}

/// The bytes of `path`, which must be a regular file (or a link to one).
pub fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    check_regular_file(path)?;
    std::fs::read(path).map_err(Error::io(path))
}

/// `text` without a leading byte-order mark.
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix(BOM).unwrap_or(text)
}

/// Errors unless `path` is a regular file, saying what it is instead.
pub fn check_regular_file(path: &Path) -> Result<()> {
    let meta = std::fs::metadata(path).map_err(Error::io(path))?;
    if meta.is_file() {
        return Ok(());
    }
    let what = if meta.is_dir() {
        "a folder, not a regular file"
    } else {
        special_file_kind(&meta)
    };
    Err(Error::file(
        path,
        format!("is {what}: give the path of the file itself"),
    ))
}

#[cfg(unix)]
fn special_file_kind(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    let kind = meta.file_type();
    if kind.is_fifo() {
        "a named pipe (FIFO), not a regular file (reading it would wait for a program to write it)"
    } else if kind.is_socket() {
        "a socket, not a regular file"
    } else if kind.is_char_device() || kind.is_block_device() {
        "a device, not a regular file"
    } else {
        "not a regular file"
    }
}

#[cfg(not(unix))]
fn special_file_kind(_: &std::fs::Metadata) -> &'static str {
    "not a regular file"
}

/// `bytes` read from `path` as UTF-8 text without a byte-order mark, or an error naming the line
/// and byte that are not UTF-8.
fn text_of(path: &Path, bytes: Vec<u8>) -> Result<String> {
    if bytes.starts_with(&[0xff, 0xfe]) || bytes.starts_with(&[0xfe, 0xff]) {
        return Err(Error::file(
            path,
            "is UTF-16 text (it starts with a UTF-16 byte-order mark); save it as UTF-8",
        ));
    }
    match String::from_utf8(bytes) {
        Ok(text) => Ok(match text.strip_prefix(BOM) {
            Some(rest) => rest.to_owned(),
            None => text,
        }),
        Err(e) => {
            let bytes = e.as_bytes();
            let at = e.utf8_error().valid_up_to();
            let line = 1 + bytes[..at].iter().filter(|b| **b == b'\n').count();
            let line_start = bytes[..at]
                .iter()
                .rposition(|b| *b == b'\n')
                .map_or(0, |i| i + 1);
            Err(Error::Parse {
                path: path.to_path_buf(),
                line,
                msg: format!(
                    "not UTF-8 text: byte 0x{:02x} at column {} (a file in another encoding, \
                     e.g. Latin-1, or not a text file); save it as UTF-8",
                    bytes[at],
                    at - line_start + 1
                ),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boms_are_dropped_and_bad_bytes_named_by_line() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        std::fs::write(&p, "\u{feff}1 2\n").unwrap();
        assert_eq!(read_text(&p).unwrap(), "1 2\n");
        std::fs::write(&p, b"ok\nt\xe9st\n").unwrap();
        let e = read_text(&p).unwrap_err().to_string();
        assert!(
            e.contains("a.txt:2:") && e.contains("0xe9 at column 2") && e.contains("UTF-8"),
            "{e}"
        );
        std::fs::write(&p, b"\xff\xfe1\x002\x00").unwrap();
        let e = read_text(&p).unwrap_err().to_string();
        assert!(e.contains("UTF-16"), "{e}");
        let e = read_text(d.path()).unwrap_err().to_string();
        assert!(e.contains("is a folder, not a regular file"), "{e}");
        assert_eq!(strip_bom("\u{feff}x"), "x");
    }
}
