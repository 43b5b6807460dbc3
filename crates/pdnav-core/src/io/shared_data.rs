//! Where the real recordings live. They are never copied into the project: tests and the demo read
//! them from `$PDNAV_SHARED_DATA`, or from a `shared/data` folder beside (or above) the checkout.

use std::path::{Path, PathBuf};

/// Environment variable that overrides the search for the shared data folder.
pub const SHARED_DATA_ENV: &str = "PDNAV_SHARED_DATA";

/// The shared data folder (holding `oxiod/` and `euroc/`), if there is one.
///
/// Searched in order: `$PDNAV_SHARED_DATA`; then `shared/data` in every ancestor of `start`
/// (the current directory for the CLI, `CARGO_MANIFEST_DIR` for tests).
pub fn shared_data_dir_from(start: &Path) -> Option<PathBuf> {
    if let Some(p) = std::env::var_os(SHARED_DATA_ENV) {
        let p = PathBuf::from(p);
        return p.is_dir().then_some(p);
    }
    start
        .ancestors()
        .map(|a| a.join("shared").join("data"))
        .find(|p| p.is_dir())
}

/// [`shared_data_dir_from`] starting at the current directory.
pub fn shared_data_dir() -> Option<PathBuf> {
    std::env::current_dir()
        .ok()
        .and_then(|d| shared_data_dir_from(&d))
}

/// For tests: the shared data folder, or `None` after printing a visible skip message.
pub fn shared_data_or_skip(test: &str) -> Option<PathBuf> {
    let found =
        shared_data_dir_from(Path::new(env!("CARGO_MANIFEST_DIR"))).or_else(shared_data_dir);
    if found.is_none() {
        eprintln!(
            "SKIPPED {test}: real data not found (set {SHARED_DATA_ENV} or place shared/data beside the checkout)"
        );
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_shared_data_in_an_ancestor() {
        let dir = tempfile::tempdir().unwrap();
        let data = dir.path().join("shared").join("data");
        std::fs::create_dir_all(&data).unwrap();
        let deep = dir.path().join("a").join("b");
        std::fs::create_dir_all(&deep).unwrap();
        if std::env::var_os(SHARED_DATA_ENV).is_none() {
            assert_eq!(shared_data_dir_from(&deep), Some(data));
        }
    }
}
