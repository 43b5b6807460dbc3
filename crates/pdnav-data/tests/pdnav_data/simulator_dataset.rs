//! The simulated data set on disk: RIDI layout and names, `simulation.json`, determinism for a
//! seed (identical bytes), different seeds differing, resuming an interrupted run, bad settings.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

use pdnav_data::loaders::ridi;
use pdnav_data::loaders::split::Split;
use pdnav_data::simulator::writer::RIDI_HEADER;
use pdnav_data::simulator::{
    plan, sequence_csv, simulate_dataset, Manifest, Placement, SimulationConfig, MANIFEST_FILE,
    SIMULATION_RATE_HZ,
};
use strum::VariantArray;

/// Four 30 s sequences by three people.
fn config(seed: u64) -> SimulationConfig {
    SimulationConfig {
        minutes: 2.0,
        seed,
        people: 3,
        sequence_minutes: 0.5,
    }
}

/// Every file under `root`, by relative path, with its bytes.
fn files(root: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_string_lossy().into_owned();
                out.insert(rel, fs::read(&p).unwrap());
            }
        }
    }
    out
}

#[test]
fn layout_names_and_manifest_are_ridi_like_and_complete() {
    let dir = tempfile::tempdir().unwrap();
    let report = simulate_dataset(&config(1), dir.path(), &mut |_| {}).unwrap();
    let path = dir.path().join(MANIFEST_FILE);
    // The file is the report's manifest (compared as text: serde_json reads floats back only to
    // within an ulp).
    let text = fs::read_to_string(&path).unwrap();
    assert_eq!(
        text,
        serde_json::to_string_pretty(&report.manifest).unwrap() + "\n"
    );
    let m = Manifest::read(&path).unwrap();
    assert_eq!(
        (&m.config, m.sequences.len()),
        (&report.manifest.config, report.manifest.sequences.len())
    );
    assert_eq!(
        (m.layout.as_str(), m.rate_hz, m.people.len()),
        ("RIDI", 200.0, 3)
    );
    assert_eq!(m.sequences.len(), 4);
    let samples: usize = m.sequences.iter().map(|s| s.spec.samples).sum();
    assert_eq!(samples, (2.0 * 60.0 * SIMULATION_RATE_HZ) as usize);
    let mut listed = Vec::new();
    for (split, file) in [
        (Split::Train, "train_list.txt"),
        (Split::Val, "val_list.txt"),
        (Split::Test, "test_list.txt"),
    ] {
        let text = fs::read_to_string(dir.path().join(file)).unwrap();
        let names: Vec<&str> = text.lines().collect();
        assert_eq!(names, m.split_names(split), "{file}");
        assert!(!names.is_empty(), "{file} is empty");
        listed.extend(names.iter().map(|s| s.to_string()));
    }
    assert_eq!(listed.len(), m.sequences.len());
    for entry in &m.sequences {
        let spec = &entry.spec;
        // `<person>_<placement><trial>`, read back by the RIDI loader's name rules.
        assert!(spec.name.starts_with(&format!(
            "{}_{}",
            spec.person.name,
            spec.placement.ridi_name()
        )));
        let meta = ridi::metadata(&spec.name);
        assert_eq!(meta.person.as_deref(), Some(spec.person.name.as_str()));
        let csv = sequence_csv(dir.path(), &spec.name);
        let text = fs::read_to_string(&csv).unwrap();
        assert_eq!(entry.data_csv_bytes, Some(text.len() as u64));
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(RIDI_HEADER));
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), spec.samples);
        // The pandas index column, then the time in ns at exactly 200 Hz.
        let first: Vec<&str> = rows[0].split(',').collect();
        let second: Vec<&str> = rows[1].split(',').collect();
        assert_eq!(first.len(), 28);
        assert_eq!((first[0], second[0]), ("0", "1"));
        assert_eq!(first[1].parse::<i64>().unwrap(), spec.start_time_ns);
        assert_eq!(
            second[1].parse::<i64>().unwrap() - spec.start_time_ns,
            5_000_000
        );
        entry.spec.imu.validate().unwrap();
        entry.spec.scenario.validate().unwrap();
    }
    // The plan alone is the manifest without the file sizes.
    let planned = plan(&config(1)).unwrap();
    assert_eq!(planned.sequences.len(), m.sequences.len());
    assert!(planned.sequences.iter().all(|s| s.data_csv_bytes.is_none()));
    assert_eq!(planned.sequences[0].spec, report.manifest.sequences[0].spec);
}

#[test]
fn same_seed_gives_identical_bytes_and_another_seed_differs() {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    simulate_dataset(&config(5), a.path(), &mut |_| {}).unwrap();
    simulate_dataset(&config(5), b.path(), &mut |_| {}).unwrap();
    simulate_dataset(&config(6), c.path(), &mut |_| {}).unwrap();
    let (fa, fb, fc) = (files(a.path()), files(b.path()), files(c.path()));
    assert!(fa.len() >= 8, "{:?}", fa.keys());
    assert!(fa == fb, "same seed, different files");
    assert_ne!(fa.get(MANIFEST_FILE), fc.get(MANIFEST_FILE));
    // Different seed: different data, whatever the names.
    let data = |f: &BTreeMap<String, Vec<u8>>| -> Vec<Vec<u8>> {
        f.iter()
            .filter(|(k, _)| k.ends_with("data.csv"))
            .map(|(_, v)| v.clone())
            .collect()
    };
    for (x, y) in data(&fa).iter().zip(data(&fc).iter()) {
        assert_ne!(x, y);
    }
}

#[test]
fn an_interrupted_run_is_resumed_and_finished_sequences_are_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let first = simulate_dataset(&config(2), dir.path(), &mut |_| {}).unwrap();
    assert_eq!((first.simulated, first.skipped), (4, 0));
    let before = files(dir.path());

    // Nothing to do the second time.
    let mut skipped = Vec::new();
    let again = simulate_dataset(&config(2), dir.path(), &mut |p| skipped.push(p.skipped)).unwrap();
    assert_eq!((again.simulated, again.skipped), (0, 4));
    assert_eq!(skipped, vec![true; 4]);
    assert!(files(dir.path()) == before);

    // One file gone, one cut short (a crash while copying): both are redone, identically.
    let names: Vec<String> = first
        .manifest
        .sequences
        .iter()
        .map(|s| s.spec.name.clone())
        .collect();
    fs::remove_file(sequence_csv(dir.path(), &names[0])).unwrap();
    let cut = sequence_csv(dir.path(), &names[2]);
    let text = fs::read(&cut).unwrap();
    fs::write(&cut, &text[..text.len() / 2]).unwrap();
    let resumed = simulate_dataset(&config(2), dir.path(), &mut |_| {}).unwrap();
    assert_eq!((resumed.simulated, resumed.skipped), (2, 2));
    assert!(files(dir.path()) == before);
}

#[test]
fn another_configuration_in_the_same_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    simulate_dataset(&config(3), dir.path(), &mut |_| {}).unwrap();
    let err = simulate_dataset(&config(4), dir.path(), &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(
        err.contains(MANIFEST_FILE) && err.contains("another simulation"),
        "{err}"
    );
    // A damaged manifest is an error naming it, not a panic.
    fs::write(dir.path().join(MANIFEST_FILE), "{ not json").unwrap();
    let err = simulate_dataset(&config(3), dir.path(), &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains(MANIFEST_FILE), "{err}");
}

#[test]
fn bad_settings_are_errors() {
    for bad in [
        SimulationConfig {
            minutes: 0.0,
            ..config(0)
        },
        SimulationConfig {
            minutes: f64::NAN,
            ..config(0)
        },
        SimulationConfig {
            people: 0,
            ..config(0)
        },
        SimulationConfig {
            sequence_minutes: 0.1,
            ..config(0)
        },
    ] {
        assert!(plan(&bad).is_err(), "{bad:?}");
    }
}

#[test]
fn every_placement_appears_in_a_long_plan_with_balanced_people() {
    let m = plan(&SimulationConfig {
        minutes: 60.0,
        ..SimulationConfig::default()
    })
    .unwrap();
    assert_eq!(m.sequences.len(), 15);
    for &p in Placement::VARIANTS {
        assert!(
            m.sequences.iter().any(|s| s.spec.placement == p),
            "{p} missing"
        );
    }
    let count = |split| m.sequences.iter().filter(|s| s.split == split).count();
    assert_eq!(
        (count(Split::Train), count(Split::Val), count(Split::Test)),
        (11, 2, 2)
    );
    let names: std::collections::HashSet<_> = m.sequences.iter().map(|s| &s.spec.name).collect();
    assert_eq!(names.len(), m.sequences.len(), "sequence names repeat");
}
