//! Atomic writes: a file or a folder appears complete or not at all, so that a crash or Ctrl-C
//! while saving never leaves a half-written checkpoint where a resume would read it.

use std::fs;
use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir).map_err(Error::io(dir))?;
    }
    let tmp = sibling(path, "partial");
    fs::write(&tmp, bytes).map_err(Error::io(&tmp))?;
    fs::rename(&tmp, path).map_err(Error::io(path))
}

/// Fills a fresh temporary folder with `fill`, then puts it at `dir`, replacing what was there.
///
/// The old folder is moved aside before the new one takes its place and removed afterwards;
/// [`recover_dir`] restores it if a crash happened between the two renames.
pub fn replace_dir(dir: &Path, fill: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let tmp = sibling(dir, "partial");
    let old = sibling(dir, "old");
    if tmp.exists() {
        fs::remove_dir_all(&tmp).map_err(Error::io(&tmp))?;
    }
    fs::create_dir_all(&tmp).map_err(Error::io(&tmp))?;
    fill(&tmp)?;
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
    fn replaces_folders_and_recovers_an_interrupted_swap() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path().join("last");
        replace_dir(&dir, |t| write_file(&t.join("a"), b"1")).unwrap();
        replace_dir(&dir, |t| write_file(&t.join("a"), b"2")).unwrap();
        assert_eq!(fs::read(dir.join("a")).unwrap(), b"2");
        assert!(!d.path().join("last.old").exists() && !d.path().join("last.partial").exists());

        // A failing fill leaves the old folder untouched.
        let e = replace_dir(&dir, |_| Err(Error::invalid("boom")));
        assert!(e.is_err());
        assert_eq!(fs::read(dir.join("a")).unwrap(), b"2");

        // Crash between the renames: only `last.old` is left.
        fs::rename(&dir, d.path().join("last.old")).unwrap();
        recover_dir(&dir).unwrap();
        assert_eq!(fs::read(dir.join("a")).unwrap(), b"2");
    }
}
