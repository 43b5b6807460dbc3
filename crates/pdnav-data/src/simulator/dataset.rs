//! The simulated data set: planning its sequences from a seed, writing them in RIDI's layout with
//! the split lists and `simulation.json`, and resuming an interrupted run.
//!
//! The plan is a pure function of [`SimulationConfig`]: `minutes` of data cut into sequences of at
//! most `sequence_minutes`, walked by `people` simulated people, who take turns with the seven
//! placements; each sequence gets a phone unit of one of [`DEVICE_MODELS`], a random scenario
//! and its own seed. About 70 / 15 / 15 % of the sequences go to train / val / test (at least one
//! each from three sequences on; fewer sequences all train).
//!
//! Resuming: `simulation.json` is written before the first sequence and again after each one,
//! recording the finished sequences with the size of their `data.csv` (written under a temporary
//! name and renamed when complete). A later run with the same configuration into the same folder
//! skips every sequence whose entry is finished and whose file has that size; a folder holding a
//! different configuration is refused rather than mixed.

use std::fs;
use std::path::{Path, PathBuf};

use pdnav_core::io::{read_json, write_json};
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};
use strum::VariantArray;

use super::path::Scenario;
use super::people::{simulated_people, Person};
use super::placement::Placement;
use super::sensor::DEVICE_MODELS;
use super::sequence::{simulate_sequence, SequenceSpec, GRAVITY_M_S2, SIMULATION_RATE_HZ};
use super::writer::{sequence_csv, split_list_path, write_ridi_csv, write_split_list};
use crate::loaders::lists::Split;
use crate::{Error, Result};

/// The manifest's file name in the data set root.
pub const MANIFEST_FILE: &str = "simulation.json";
/// Version of the simulation's output: runs of another version are not resumed.
pub const FORMAT_VERSION: u32 = 1;
/// Shares of the sequences held out for validation and for testing.
const VAL_SHARE: f64 = 0.15;
const TEST_SHARE: f64 = 0.15;
/// Magnetic field: horizontal and downward strength ranges (µT), mid-latitude Earth field.
const FIELD_HORIZONTAL_UT: (f64, f64) = (18.0, 30.0);
const FIELD_DOWN_UT: (f64, f64) = (30.0, 50.0);
/// Range of the first timestamp (ns): a phone's time since boot.
const START_TIME_NS: (i64, i64) = (100_000_000_000, 10_000_000_000_000);

/// What to simulate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimulationConfig {
    /// Total duration of all sequences (minutes).
    pub minutes: f64,
    pub seed: u64,
    /// Number of simulated people.
    pub people: usize,
    /// Longest sequence (minutes).
    pub sequence_minutes: f64,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        SimulationConfig {
            minutes: 60.0,
            seed: 0,
            people: 8,
            sequence_minutes: 4.0,
        }
    }
}

impl std::fmt::Display for SimulationConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} minutes, seed {}, {} people, sequences of at most {} minutes",
            self.minutes, self.seed, self.people, self.sequence_minutes
        )
    }
}

impl SimulationConfig {
    pub fn validate(&self) -> Result<()> {
        let shortest = super::path::MIN_SCENARIO_S / 60.0;
        if !(self.minutes.is_finite() && self.minutes * 60.0 >= super::path::MIN_SCENARIO_S) {
            return Err(Error::invalid(format!(
                "simulation: --minutes must be at least {shortest:.3} (got {})",
                self.minutes
            )));
        }
        if !(self.sequence_minutes.is_finite() && self.sequence_minutes >= shortest) {
            return Err(Error::invalid(format!(
                "simulation: the sequence length must be at least {shortest:.3} minutes (got {})",
                self.sequence_minutes
            )));
        }
        if self.people == 0 {
            return Err(Error::invalid("simulation: at least one person is needed"));
        }
        Ok(())
    }
}

/// One sequence of the data set, as `simulation.json` records it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceEntry {
    pub split: Split,
    #[serde(flatten)]
    pub spec: SequenceSpec,
    /// Size of the finished `data.csv` (bytes); `None` until it is written.
    pub data_csv_bytes: Option<u64>,
}

/// `simulation.json`: the configuration, the people and every sequence's full parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format_version: u32,
    /// The layout written (`RIDI`).
    pub layout: String,
    pub config: SimulationConfig,
    pub rate_hz: f64,
    pub gravity_m_s2: f64,
    pub people: Vec<Person>,
    pub sequences: Vec<SequenceEntry>,
}

impl Manifest {
    pub fn read(path: &Path) -> Result<Manifest> {
        Ok(read_json(path)?)
    }

    /// Writes atomically, so that neither a crash nor a second process preparing the same data
    /// set leaves half a manifest.
    pub fn write(&self, path: &Path) -> Result<()> {
        Ok(write_json(path, self)?)
    }

    /// The names of the sequences in `split`, in plan order.
    pub fn split_names(&self, split: Split) -> Vec<&str> {
        self.sequences
            .iter()
            .filter(|s| s.split == split)
            .map(|s| s.spec.name.as_str())
            .collect()
    }
}

/// The data set `config` describes (nothing is simulated yet).
pub fn plan(config: &SimulationConfig) -> Result<Manifest> {
    config.validate()?;
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(config.seed);
    let people = simulated_people(config.people, &mut rng);
    let total_samples = (config.minutes * 60.0 * SIMULATION_RATE_HZ).round() as usize;
    let min_samples = (super::path::MIN_SCENARIO_S * SIMULATION_RATE_HZ) as usize;
    let longest = (config.sequence_minutes * 60.0 * SIMULATION_RATE_HZ).round() as usize;
    let count = total_samples
        .div_ceil(longest)
        .min(total_samples / min_samples)
        .max(1);

    let mut placements = Placement::VARIANTS.to_vec();
    placements.shuffle(&mut rng);
    let mut trials = std::collections::HashMap::new();
    let mut sequences = Vec::with_capacity(count);
    for i in 0..count {
        let samples = total_samples / count + usize::from(i < total_samples % count);
        let person = &people[i % people.len()];
        // Turn the placements one further each time every person has had a sequence.
        let placement = placements[(i + i / people.len()) % placements.len()];
        let trial = trials.entry((person.name.clone(), placement)).or_insert(0);
        *trial += 1;
        let model = &DEVICE_MODELS[(i % people.len()) % DEVICE_MODELS.len()];
        let duration_s = samples as f64 / SIMULATION_RATE_HZ;
        let scenario = Scenario::random(person, placement.scenario_style(), duration_s, &mut rng)?;
        let azimuth = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let horizontal = rng.random_range(FIELD_HORIZONTAL_UT.0..FIELD_HORIZONTAL_UT.1);
        let spec = SequenceSpec {
            name: format!("{}_{}{}", person.name, placement.ridi_name(), trial),
            seed: rng.random(),
            samples,
            person: person.clone(),
            placement,
            imu: model.draw(&mut rng),
            scenario,
            magnetic_field_ut: [
                horizontal * azimuth.cos(),
                horizontal * azimuth.sin(),
                -rng.random_range(FIELD_DOWN_UT.0..FIELD_DOWN_UT.1),
            ],
            rv_heading_offset_rad: rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            start_time_ns: rng.random_range(START_TIME_NS.0..START_TIME_NS.1),
        };
        sequences.push(SequenceEntry {
            split: Split::Train,
            spec,
            data_csv_bytes: None,
        });
    }
    assign_splits(&mut sequences, &mut rng);
    Ok(Manifest {
        format_version: FORMAT_VERSION,
        layout: "RIDI".into(),
        config: *config,
        rate_hz: SIMULATION_RATE_HZ,
        gravity_m_s2: GRAVITY_M_S2,
        people,
        sequences,
    })
}

fn assign_splits<R: rand::Rng>(sequences: &mut [SequenceEntry], rng: &mut R) {
    let n = sequences.len();
    if n < 3 {
        return;
    }
    let held_out = |share: f64| ((n as f64 * share).round() as usize).max(1);
    let (test, val) = (held_out(TEST_SHARE), held_out(VAL_SHARE));
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(rng);
    for (rank, &i) in order.iter().enumerate() {
        sequences[i].split = if rank < test {
            Split::Test
        } else if rank < test + val {
            Split::Val
        } else {
            Split::Train
        };
    }
}

/// Progress of [`simulate_dataset`], reported after each sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceProgress {
    /// 0-based position in the plan.
    pub index: usize,
    pub total: usize,
    pub name: String,
    pub samples: usize,
    /// Already finished by an earlier run.
    pub skipped: bool,
}

/// What [`simulate_dataset`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetReport {
    pub root: PathBuf,
    pub manifest: Manifest,
    pub simulated: usize,
    pub skipped: usize,
}

/// Simulates the data set of `config` into `root` (RIDI layout), resuming an earlier run there.
pub fn simulate_dataset(
    config: &SimulationConfig,
    root: &Path,
    progress: &mut dyn FnMut(&SequenceProgress),
) -> Result<DatasetReport> {
    let mut manifest = plan(config)?;
    let manifest_path = root.join(MANIFEST_FILE);
    if manifest_path.is_file() {
        let earlier = Manifest::read(&manifest_path)?;
        if earlier.format_version != manifest.format_version || earlier.config != manifest.config {
            return Err(Error::file(
                &manifest_path,
                format!(
                    "holds another simulation ({}, format {}); not mixing it with {} (format {}): \
                     choose another output folder or delete this one",
                    earlier.config,
                    earlier.format_version,
                    manifest.config,
                    manifest.format_version
                ),
            ));
        }
        for (entry, old) in manifest.sequences.iter_mut().zip(&earlier.sequences) {
            let on_disk = fs::metadata(sequence_csv(root, &entry.spec.name))
                .map(|m| m.len())
                .ok();
            if old.spec.name == entry.spec.name
                && old.data_csv_bytes.is_some()
                && old.data_csv_bytes == on_disk
            {
                entry.data_csv_bytes = on_disk;
            }
        }
    }
    fs::create_dir_all(root).map_err(Error::io(root))?;
    for split in [Split::Train, Split::Val, Split::Test] {
        write_split_list(&split_list_path(root, split)?, &manifest.split_names(split))?;
    }
    manifest.write(&manifest_path)?;

    let total = manifest.sequences.len();
    let (mut simulated, mut skipped) = (0, 0);
    for index in 0..total {
        let entry = &manifest.sequences[index];
        let done = entry.data_csv_bytes.is_some();
        if !done {
            let seq = simulate_sequence(&entry.spec)?;
            let bytes = write_ridi_csv(&sequence_csv(root, &entry.spec.name), &seq)?;
            manifest.sequences[index].data_csv_bytes = Some(bytes);
            manifest.write(&manifest_path)?;
            simulated += 1;
        } else {
            skipped += 1;
        }
        let entry = &manifest.sequences[index];
        progress(&SequenceProgress {
            index,
            total,
            name: entry.spec.name.clone(),
            samples: entry.spec.samples,
            skipped: done,
        });
    }
    Ok(DatasetReport {
        root: root.to_path_buf(),
        manifest,
        simulated,
        skipped,
    })
}
