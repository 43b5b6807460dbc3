//! Atomic writes: a file or a folder appears complete or not at all, so that a crash, a full disk
//! or Ctrl-C while saving never leaves a truncated file where a complete one was.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// Writes `bytes` to `path` through a temporary file in the same folder, synced and renamed into
/// place (`tempfile`'s persist).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    write_files(&[(path, bytes)])
}

/// Writes several files so that none is renamed into place before all are written: each goes to
/// a temporary file beside its place first.
pub fn write_files(files: &[(&Path, &[u8])]) -> Result<()> {
    let mut staged = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        fs::create_dir_all(dir).map_err(Error::io(dir))?;
        let mut tmp = tempfile::NamedTempFile::new_in(dir).map_err(Error::io(dir))?;
        tmp.write_all(bytes).map_err(Error::io(path))?;
        tmp.as_file().sync_all().map_err(Error::io(path))?;
        staged.push((tmp, *path));
    }
    for (tmp, path) in staged {
        tmp.persist(path).map_err(|e| Error::io(path)(e.error))?;
    }
    Ok(())
}

/// Fills a fresh temporary folder with `fill`, then puts it at `dir`, replacing what was there.
///
/// The old folder is moved aside before the new one takes its place and removed afterwards;
/// [`recover_dir`] restores it if a crash happened between the two renames.
pub fn replace_dir<E: From<Error>>(
    dir: &Path,
    fill: impl FnOnce(&Path) -> std::result::Result<(), E>,
) -> std::result::Result<(), E> {
    let tmp = sibling(dir, "partial");
    let old = sibling(dir, "old");
    if tmp.exists() {
        fs::remove_dir_all(&tmp).map_err(Error::io(&tmp))?;
    }
    fs::create_dir_all(&tmp).map_err(Error::io(&tmp))?;
    if let Err(e) = fill(&tmp) {
        // What a failed fill wrote (a full disk's part of the weights) goes with it.
        let _ = fs::remove_dir_all(&tmp);
        return Err(e);
    }
    recover_dir(dir)?;
    if dir.exists() {
        if old.exists() {
            fs::remove_dir_all(&old).map_err(Error::io(&old))?;
        }
        fs::rename(dir, &old).map_err(Error::io(dir))?;
    }
    fs::rename(&tmp, dir).map_err(Error::io(dir))?;
    if old.exists() {
        fs::remove_dir_all(&old).map_err(Error::io(&old))?;
    }
    Ok(())
}

/// Puts back the previous version of `dir` if a [`replace_dir`] was interrupted after moving it
/// aside; a no-op otherwise.
pub fn recover_dir(dir: &Path) -> Result<()> {
    let old = sibling(dir, "old");
    if !dir.exists() && old.is_dir() {
        fs::rename(&old, dir).map_err(Error::io(dir))?;
    }
    Ok(())
}

/// `path` with `.suffix` appended to its file name.
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".");
    name.push(suffix);
    path.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn write_file_replaces_and_leaves_no_temporary() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.txt");
        write_file(&p, b"1").unwrap();
        write_file(&p, b"22").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"22");
        assert_eq!(fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn write_files_renames_none_when_one_cannot_be_written() {
        let d = tempfile::tempdir().unwrap();
        let good = d.path().join("good.txt");
        // The second file's folder would be inside a plain file: staging it fails, after the
        // first was staged, and the first must not have been put in place.
        let plain = d.path().join("plain");
        fs::write(&plain, b"x").unwrap();
        let e = write_files(&[(&good, b"1"), (&plain.join("b.txt"), b"2")]);
        assert!(e.unwrap_err().to_string().contains("plain"));
        assert!(!good.exists());
        assert_eq!(fs::read_dir(d.path()).unwrap().count(), 1);
    }

    #[test]
    fn replaces_folders_and_recovers_an_interrupted_swap() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("last");
        replace_dir::<Error>(&dir, |t| write_file(&t.join("a"), b"1")).unwrap();
        replace_dir::<Error>(&dir, |t| write_file(&t.join("a"), b"2")).unwrap();
        assert_eq!(fs::read(dir.join("a")).unwrap(), b"2");
        assert!(!d.path().join("last.old").exists() && !d.path().join("last.partial").exists());

        // A failing fill leaves the old folder untouched, and its own part removed.
        let e = replace_dir(&dir, |t| {
            write_file(&t.join("a"), b"3")?;
            Err(Error::invalid("boom"))
        });
        assert!(e.is_err());
        assert_eq!(fs::read(dir.join("a")).unwrap(), b"2");
        assert!(!d.path().join("last.partial").exists());

        // Crash between the renames: only `last.old` is left.
        fs::rename(&dir, d.path().join("last.old")).unwrap();
        recover_dir(&dir).unwrap();
        assert_eq!(fs::read(dir.join("a")).unwrap(), b"2");
    }
}
