//! Split names, and reading one split-list file: one sequence name a line, each resolved to its
//! sequence folder on disk. Each dataset's loader knows where its list files are and where its
//! sequences live; [`super::split`] picks the loader for a format.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// A split of a dataset.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::Display,
    strum::EnumString,
    strum::VariantArray,
)]
#[serde(rename_all = "kebab-case")]
#[strum(
    serialize_all = "kebab-case",
    parse_err_ty = Error,
    parse_err_fn = unknown_split
)]
pub enum Split {
    Train,
    Val,
    /// The test split of RIDI and TLIO.
    Test,
    /// RoNIN's test sequences of subjects seen in training.
    // Also read with an underscore, as RoNIN's list files are named.
    #[strum(to_string = "test-seen", serialize = "test_seen")]
    TestSeen,
    /// RoNIN's test sequences of subjects never seen in training.
    #[strum(to_string = "test-unseen", serialize = "test_unseen")]
    TestUnseen,
}

impl Split {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        self.into()
    }
}

fn unknown_split(s: &str) -> Error {
    Error::invalid(format!(
        "unknown split {s:?} (expected {})",
        pdnav_core::names::alternatives::<Split>()
    ))
}

/// A list entry whose sequence folder is not on disk.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissingSequence {
    /// 1-based line in the list file.
    pub line: usize,
    pub name: String,
    /// Where the sequence was looked for (the dataset's usual place first).
    pub looked_in: Vec<PathBuf>,
}

/// The sequences a split list names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitList {
    pub list_file: PathBuf,
    /// Folders of the listed sequences found on disk, in list order (each loadable by
    /// [`super::load`]).
    pub sequences: Vec<PathBuf>,
    pub missing: Vec<MissingSequence>,
}

impl SplitList {
    /// The sequence folders, or an error naming the list file, the line of the first missing
    /// entry and how many are missing.
    pub fn require_all(self) -> Result<Vec<PathBuf>> {
        match self.missing.first() {
            None => Ok(self.sequences),
            Some(m) => Err(Error::parse(
                &self.list_file,
                m.line,
                format!(
                    "sequence {:?} is not on disk (looked in {}); {} of {} listed sequences are \
                     missing",
                    m.name,
                    m.looked_in
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    self.missing.len(),
                    self.missing.len() + self.sequences.len()
                ),
            )),
        }
    }
}

/// The list files of RIDI and TLIO, in the dataset root.
pub(crate) const TRAIN_VAL_TEST_LISTS: [(Split, &str); 3] = [
    (Split::Train, "train_list.txt"),
    (Split::Val, "val_list.txt"),
    (Split::Test, "test_list.txt"),
];

/// The file of `split` among a dataset's `lists` (each split with its list file), or an error
/// naming the splits the dataset has.
pub(crate) fn list_file(
    dataset: &str,
    split: Split,
    lists: &[(Split, &'static str)],
) -> Result<&'static str> {
    match lists.iter().find(|(s, _)| *s == split) {
        Some((_, file)) => Ok(file),
        None => {
            let has: Vec<Split> = lists.iter().map(|(s, _)| *s).collect();
            Err(no_such_split(dataset, split, &has))
        }
    }
}

/// The error for a split a dataset does not have.
fn no_such_split(dataset: &str, split: Split, has: &[Split]) -> Error {
    let names: Vec<_> = has.iter().map(|s| s.name()).collect();
    Error::Unsupported(format!(
        "{dataset} has no {split} split (it has {})",
        names.join(", ")
    ))
}

/// Reads `list_file` (one name a line; blank lines and `#` comments skipped) and resolves each
/// name with `candidates` (the folders it may be in, usual place first) and `is_sequence`.
pub(crate) fn read_list(
    list_file: &Path,
    candidates: impl Fn(&str) -> Vec<PathBuf>,
    is_sequence: impl Fn(&Path) -> bool,
) -> Result<SplitList> {
    let text = std::fs::read_to_string(list_file).map_err(Error::io(list_file))?;
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut list = SplitList {
        list_file: list_file.to_path_buf(),
        sequences: Vec::new(),
        missing: Vec::new(),
    };
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let name = raw.trim();
        if name.is_empty() || name.starts_with('#') {
            continue;
        }
        let relative = Path::new(name);
        if !relative
            .components()
            .all(|c| matches!(c, Component::Normal(_)))
        {
            return Err(Error::parse(
                list_file,
                line,
                format!("{name:?} is not a sequence name inside the dataset root"),
            ));
        }
        if let Some(first) = seen.insert(name.to_owned(), line) {
            return Err(Error::parse(
                list_file,
                line,
                format!("sequence {name:?} is listed twice (first on line {first})"),
            ));
        }
        let looked_in = candidates(name);
        match looked_in.iter().find(|p| is_sequence(p)) {
            Some(dir) => list.sequences.push(dir.clone()),
            None => list.missing.push(MissingSequence {
                line,
                name: name.to_owned(),
                looked_in,
            }),
        }
    }
    if seen.is_empty() {
        return Err(Error::file(list_file, "the split list names no sequence"));
    }
    Ok(list)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;
    use strum::VariantArray;

    #[test]
    fn resolves_names_reports_missing_and_rejects_bad_lists() {
        let d = tempfile::tempdir().unwrap();
        let root = d.path();
        fs::create_dir_all(root.join("a")).unwrap();
        fs::create_dir_all(root.join("alt/b")).unwrap();
        let list = root.join("l.txt");
        fs::write(&list, "a\n\n# comment\n b \nc\n").unwrap();
        let candidates = |n: &str| vec![root.join(n), root.join("alt").join(n)];
        let is_seq = |p: &Path| p.is_dir();
        let l = read_list(&list, candidates, is_seq).unwrap();
        assert_eq!(l.sequences, vec![root.join("a"), root.join("alt/b")]);
        assert_eq!(l.missing.len(), 1);
        assert_eq!((l.missing[0].line, l.missing[0].name.as_str()), (5, "c"));
        let e = l.require_all().unwrap_err().to_string();
        assert!(
            e.contains("l.txt:5:") && e.contains("\"c\"") && e.contains("1 of 3"),
            "{e}"
        );

        fs::write(&list, "a\nb\na\n").unwrap();
        let e = read_list(&list, candidates, is_seq)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("l.txt:3:") && e.contains("first on line 1"),
            "{e}"
        );
        fs::write(&list, "../x\n").unwrap();
        let e = read_list(&list, candidates, is_seq)
            .unwrap_err()
            .to_string();
        assert!(e.contains("l.txt:1:"), "{e}");
        fs::write(&list, "\n# none\n").unwrap();
        assert!(read_list(&list, candidates, is_seq).is_err());
        let e = read_list(&root.join("none.txt"), candidates, is_seq)
            .unwrap_err()
            .to_string();
        assert!(e.contains("none.txt"), "{e}");
    }

    #[test]
    fn split_names_round_trip() {
        let names: Vec<_> = Split::VARIANTS.iter().map(|s| s.name()).collect();
        assert_eq!(names, ["train", "val", "test", "test-seen", "test-unseen"]);
        for &s in Split::VARIANTS {
            assert_eq!(s.name().parse::<Split>().unwrap(), s);
            assert_eq!(s.to_string(), s.name());
            assert_eq!(serde_json::to_string(&s).unwrap(), format!("\"{s}\""));
        }
        assert_eq!("test_seen".parse::<Split>().unwrap(), Split::TestSeen);
        assert_eq!("test_unseen".parse::<Split>().unwrap(), Split::TestUnseen);
        assert!("val_".parse::<Split>().is_err());
        assert_eq!(
            "dev".parse::<Split>().unwrap_err().to_string(),
            "unknown split \"dev\" (expected train, val, test, test-seen or test-unseen)"
        );
    }
}
