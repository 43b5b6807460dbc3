//! Data sources: the `[[data.sources]]` part of a run configuration (which sequences of which
//! data sets make up each split), and loading them.
//!
//! A run may mix any number of sources (the paper's "hybrid" setting); each has its loader, its
//! orientation source and either its dataset's split lists or explicit paths. The simulator is a
//! source like the others: its data set is written into `root` (RIDI layout with split lists)
//! when it is not there yet, and read back by the RIDI loader.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::loaders::detect::{oxiod_pairs, oxiod_partner};
use crate::loaders::split::{split_list, Split};
use crate::simulator::{simulate_dataset, SimulationConfig};
use crate::{Error, Format, LoadOptions, OrientationSource, Recording, Result};

/// The kind of a data source: a dataset loader, or the built-in simulator.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::EnumString,
)]
#[serde(rename_all = "kebab-case")]
#[strum(serialize_all = "kebab-case")]
pub enum SourceKind {
    /// Simulated recordings, written into `root` (RIDI layout) when not there yet.
    Simulator,
    Oxiod,
    Ridi,
    Ronin,
    Tlio,
    Euroc,
    Advio,
    Tumvi,
    Phone,
}

impl SourceKind {
    pub fn name(self) -> &'static str {
        self.into()
    }

    /// Whether the dataset ships split lists that `pdnav_data` reads.
    pub fn has_split_lists(self) -> bool {
        matches!(
            self,
            SourceKind::Simulator | SourceKind::Ridi | SourceKind::Ronin | SourceKind::Tlio
        )
    }
}

/// One `[[data.sources]]` entry.
///
/// Each split is either the dataset's own split list (the default where it has one) or explicit
/// `train` / `val` / `test` paths relative to `root` (files or sequence folders; an OxIOD folder
/// stands for every `imuN.csv` + `viN.csv` pair in it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceConfig {
    pub kind: SourceKind,
    pub root: PathBuf,
    /// Orientation that rotates the IMU into the world frame; the dataset's default if absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orientation: Option<OrientationSource>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub train: Option<Vec<PathBuf>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub val: Option<Vec<PathBuf>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test: Option<Vec<PathBuf>>,
    /// Simulator only: minutes of data to simulate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub minutes: Option<f64>,
    /// Simulator only: the simulation's seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// How many times each training window of this source enters an epoch: its weight in a mix
    /// of data sets of different sizes.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub weight: usize,
}

fn one() -> usize {
    1
}

fn is_one(n: &usize) -> bool {
    *n == 1
}

impl SourceConfig {
    /// A source with its dataset's split lists and default orientation.
    pub fn new(kind: SourceKind, root: impl Into<PathBuf>) -> SourceConfig {
        SourceConfig {
            kind,
            root: root.into(),
            orientation: None,
            train: None,
            val: None,
            test: None,
            minutes: None,
            seed: None,
            weight: 1,
        }
    }

    pub fn validate(&self) -> Result<()> {
        if self.kind != SourceKind::Simulator && (self.minutes.is_some() || self.seed.is_some()) {
            return Err(Error::invalid(format!(
                "`minutes` and `seed` are simulator settings, not {} ones",
                self.kind.name()
            )));
        }
        if !self.kind.has_split_lists() && self.train.is_none() {
            return Err(Error::invalid(format!(
                "{} has no split lists: give `train = [...]` (and `val`, `test`) paths relative to root",
                self.kind.name()
            )));
        }
        if self.weight == 0 {
            return Err(Error::invalid(
                "`weight` must be at least 1 (leave a source out instead)",
            ));
        }
        if let Some(m) = self.minutes {
            if !(m.is_finite() && m > 0.0) {
                return Err(Error::invalid(format!(
                    "simulator minutes must be positive, got {m}"
                )));
            }
        }
        Ok(())
    }
}

/// Minutes simulated when a simulator source does not say.
pub const DEFAULT_SIMULATED_MINUTES: f64 = 10.0;

/// The three splits a run uses.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    strum::IntoStaticStr,
    strum::EnumString,
    strum::VariantArray,
)]
#[strum(serialize_all = "kebab-case")]
pub enum RunSplit {
    Train,
    Val,
    Test,
}

impl RunSplit {
    pub fn name(self) -> &'static str {
        self.into()
    }
}

/// A loaded sequence and where it came from.
#[derive(Debug, Clone)]
pub struct SourcedRecording {
    /// Index of its source in `[data] sources`.
    pub source: usize,
    /// The data set's name as the paper writes it (OxIOD, RIDI, ...; "Simulated" for the
    /// simulator).
    pub dataset: String,
    pub path: PathBuf,
    pub recording: Recording,
}

impl SourceKind {
    /// The loader that reads this kind.
    pub fn format(self) -> Format {
        match self {
            SourceKind::Simulator | SourceKind::Ridi => Format::Ridi,
            SourceKind::Oxiod => Format::Oxiod,
            SourceKind::Ronin => Format::Ronin,
            SourceKind::Tlio => Format::Tlio,
            SourceKind::Euroc => Format::Euroc,
            SourceKind::Advio => Format::Advio,
            SourceKind::Tumvi => Format::Tumvi,
            SourceKind::Phone => Format::Phone,
        }
    }

    /// The name reports group results under.
    pub fn dataset_name(self) -> &'static str {
        match self {
            SourceKind::Simulator => "Simulated",
            other => other.format().dataset_name(),
        }
    }
}

/// Simulates the data set of a simulator source into its root (resuming an interrupted
/// simulation; a no-op when it is complete). Other sources are left alone.
pub fn prepare(source: &SourceConfig, progress: &mut dyn FnMut(usize, usize)) -> Result<()> {
    if source.kind != SourceKind::Simulator {
        return Ok(());
    }
    let config = simulation_config(source);
    simulate_dataset(&config, &source.root, &mut |p| {
        progress(p.index + 1, p.total)
    })?;
    Ok(())
}

/// Sequences a small simulation is cut into at least, so that validation and test get some.
pub const MIN_SIMULATED_SEQUENCES: f64 = 8.0;

/// The simulation a simulator source asks for: sequences of at most the simulator's default
/// length, shorter for a small data set so that every split gets sequences.
pub fn simulation_config(source: &SourceConfig) -> SimulationConfig {
    let minutes = source.minutes.unwrap_or(DEFAULT_SIMULATED_MINUTES);
    let default = SimulationConfig::default();
    let shortest = crate::simulator::path::MIN_SCENARIO_S / 60.0;
    SimulationConfig {
        minutes,
        seed: source.seed.unwrap_or(0),
        sequence_minutes: (minutes / MIN_SIMULATED_SEQUENCES)
            .clamp(shortest, default.sequence_minutes),
        ..default
    }
}

/// The sequence paths of `split` in `source`, in a fixed order.
pub fn sequence_paths(source: &SourceConfig, split: RunSplit) -> Result<Vec<PathBuf>> {
    let explicit = match split {
        RunSplit::Train => &source.train,
        RunSplit::Val => &source.val,
        RunSplit::Test => &source.test,
    };
    if let Some(paths) = explicit {
        let mut out = Vec::new();
        for p in paths {
            out.extend(expand(source.kind, &source.root.join(p))?);
        }
        return Ok(out);
    }
    if !source.kind.has_split_lists() {
        // Only train is required for datasets without lists; a missing val/test is empty.
        return Ok(Vec::new());
    }
    let list_split = match (source.kind, split) {
        (_, RunSplit::Train) => Split::Train,
        (_, RunSplit::Val) => Split::Val,
        (SourceKind::Ronin, RunSplit::Test) => Split::TestSeen,
        (_, RunSplit::Test) => Split::Test,
    };
    split_list(source.kind.format(), &source.root, list_split)?.require_all()
}

/// An explicit path: itself, or for OxIOD a folder standing for every pair below it.
fn expand(kind: SourceKind, path: &Path) -> Result<Vec<PathBuf>> {
    if !path.exists() {
        return Err(Error::file(path, "no such file or folder"));
    }
    if kind != SourceKind::Oxiod || !path.is_dir() || oxiod_partner(path).is_some() {
        return Ok(vec![path.to_path_buf()]);
    }
    let found = oxiod_pairs_below(path)?;
    if found.is_empty() {
        return Err(Error::file(
            path,
            "no OxIOD imuN.csv with its viN.csv in this folder or below it",
        ));
    }
    Ok(found)
}

/// Every OxIOD `imuN.csv` with its `viN.csv` in `dir` or below it, in sorted path order.
pub fn oxiod_pairs_below(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    collect_oxiod_pairs(dir, &mut found)?;
    Ok(found)
}

fn collect_oxiod_pairs(dir: &Path, found: &mut Vec<PathBuf>) -> Result<()> {
    found.extend(oxiod_pairs(dir)?);
    let mut subdirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::file(dir, format!("cannot list the folder: {e}")))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    subdirs.sort();
    for sub in subdirs {
        collect_oxiod_pairs(&sub, found)?;
    }
    Ok(())
}

/// Loads every sequence of `split` from all sources, in source then list order. `progress`
/// gets (done, total, path) after each one.
pub fn load_split(
    sources: &[SourceConfig],
    split: RunSplit,
    progress: &mut dyn FnMut(usize, usize, &Path),
) -> Result<Vec<SourcedRecording>> {
    let mut planned = Vec::new();
    for (i, source) in sources.iter().enumerate() {
        for path in sequence_paths(source, split)? {
            planned.push((i, path));
        }
    }
    let total = planned.len();
    let mut out = Vec::with_capacity(total);
    for (done, (i, path)) in planned.into_iter().enumerate() {
        let source = &sources[i];
        let options = LoadOptions {
            orientation: source.orientation,
        };
        let recording = crate::load(&path, Some(source.kind.format()), &options)?;
        progress(done + 1, total, &path);
        out.push(SourcedRecording {
            source: i,
            dataset: source.kind.dataset_name().to_string(),
            path,
            recording,
        });
    }
    Ok(out)
}

/// The `[data]` table's sources of a run configuration file (the rest of the file is the
/// trainer's), with relative roots taken relative to the file's folder.
pub fn run_config_sources(path: &Path) -> Result<Vec<SourceConfig>> {
    #[derive(Deserialize)]
    struct File {
        data: Data,
    }
    #[derive(Deserialize)]
    struct Data {
        sources: Vec<SourceConfig>,
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::file(path, format!("cannot read the run configuration: {e}")))?;
    let file: File = toml::from_str(&text).map_err(|e| Error::file(path, e.to_string()))?;
    let folder = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let base = std::path::absolute(folder)
        .map_err(|e| Error::file(folder, format!("cannot resolve the folder: {e}")))?;
    let mut sources = file.data.sources;
    for s in &mut sources {
        s.validate().map_err(|e| Error::file(path, e.to_string()))?;
        if s.root.is_relative() {
            s.root = base.join(&s.root);
        }
    }
    Ok(sources)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_config_sources_reads_only_the_sources_and_resolves_roots() {
        let d = tempfile::tempdir().unwrap();
        let path = d.path().join("run.toml");
        std::fs::write(
            &path,
            "[data]\nwindow = 100\n[[data.sources]]\nkind = \"oxiod\"\nroot = \"ox\"\n\
             train = [\"a\"]\n[train]\nsteps = 3\n",
        )
        .unwrap();
        let sources = run_config_sources(&path).unwrap();
        assert_eq!(sources.len(), 1);
        assert_eq!(sources[0].kind, SourceKind::Oxiod);
        assert!(sources[0].root.is_absolute() && sources[0].root.ends_with("ox"));
        assert_eq!(sources[0].kind.name(), "oxiod");
        assert_eq!(
            "simulator".parse::<SourceKind>().unwrap(),
            SourceKind::Simulator
        );

        std::fs::write(&path, "[[data.sources]]\nkind = \"oxiod\"\nrot = \"x\"\n").unwrap();
        let e = run_config_sources(&path).unwrap_err().to_string();
        assert!(e.contains("run.toml") && e.contains("rot"), "{e}");
    }

    #[test]
    fn explicit_paths_must_exist_and_lists_are_required_without_split_files() {
        let d = tempfile::tempdir().unwrap();
        let mut s = SourceConfig::new(SourceKind::Oxiod, d.path());
        s.train = Some(vec![PathBuf::from("nope/imu1.csv")]);
        let e = sequence_paths(&s, RunSplit::Train).unwrap_err().to_string();
        assert!(e.contains("nope/imu1.csv"), "{e}");
        assert!(sequence_paths(&s, RunSplit::Val).unwrap().is_empty());

        // A folder expands to the pairs below it, sorted.
        let leaf = d.path().join("handheld/data1/syn");
        std::fs::create_dir_all(&leaf).unwrap();
        for n in [2, 1] {
            std::fs::write(leaf.join(format!("imu{n}.csv")), "").unwrap();
            std::fs::write(leaf.join(format!("vi{n}.csv")), "").unwrap();
        }
        s.train = Some(vec![PathBuf::from("handheld")]);
        let p = sequence_paths(&s, RunSplit::Train).unwrap();
        assert_eq!(p, vec![leaf.join("imu1.csv"), leaf.join("imu2.csv")]);
        s.train = Some(vec![PathBuf::from(".")]);
        std::fs::create_dir_all(d.path().join("empty")).unwrap();
        s.train = Some(vec![PathBuf::from("empty")]);
        let e = sequence_paths(&s, RunSplit::Train).unwrap_err().to_string();
        assert!(e.contains("no OxIOD"), "{e}");
    }
}
