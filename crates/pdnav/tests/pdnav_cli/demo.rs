//! `pdnav demo --quick` as a user runs it: simulation, VAE, PD and its regression ablation
//! (side by side in child processes on two or more cores), evaluation and the report; a second
//! run into the same folder keeps the finished stages.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn demo(out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(["demo", "--quick", "--quiet", "--out"])
        .arg(out)
        .output()
        .expect("run pdnav demo")
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn quick_demo_trains_both_models_and_writes_the_report() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo");
    let first = demo(&out);
    let stdout = String::from_utf8_lossy(&first.stdout);
    assert!(
        first.status.success(),
        "demo failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let report_line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("report: "))
        .unwrap_or_else(|| panic!("no report line in:\n{stdout}"));
    assert!(Path::new(report_line).is_file(), "{report_line}");

    let plan = read_json(&out.join("demo.json"));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert_eq!(plan["side_by_side"], Value::Bool(cores >= 2), "{plan}");
    let steps = plan["model_steps"].as_u64().unwrap();
    for run in ["pd", "regression"] {
        let state = read_json(&out.join(run).join("checkpoints/last/state.json"));
        assert_eq!(state["finished"], Value::Bool(true), "{run}: {state}");
        assert_eq!(state["step"].as_u64(), Some(steps), "{run}: {state}");
        if cores >= 2 {
            assert!(out.join(run).join("train.log").is_file(), "{run}");
        }
    }
    let report = read_json(&out.join("report/report.json"));
    let labels: Vec<&str> = report["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["label"].as_str().unwrap())
        .collect();
    assert_eq!(
        labels,
        [
            "PD (tiny)",
            "PD regression ablation (tiny)",
            "Ground-truth velocity through the orientation source",
            "Standing still"
        ]
    );

    // Run again: every stage is found finished and only the evaluation is repeated.
    let second = demo(&out);
    assert!(
        second.status.success(),
        "{}",
        String::from_utf8_lossy(&second.stderr)
    );
    let again = read_json(&out.join("pd/checkpoints/last/state.json"));
    assert_eq!(again["step"].as_u64(), Some(steps));
}
