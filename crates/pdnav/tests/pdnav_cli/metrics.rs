//! `pdnav metrics` as a user runs it: the binary on TUM files, checked against evo 1.38.1
//! (fixture in crates/pdnav-core/tests/fixtures/metrics) and on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use pdnav_core::io::shared_data::shared_data_or_skip;
use serde_json::Value;

const REL_TOL: f64 = 1e-6;

fn fixture() -> Value {
    serde_json::from_str(include_str!(
        "../../../pdnav-core/tests/fixtures/metrics/evo_v1_02_medium.json"
    ))
    .unwrap()
}

fn pdnav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .arg("metrics")
        .args(args)
        .output()
        .expect("run pdnav")
}

fn json_of(args: &[&str]) -> Value {
    let out = pdnav(&[args, &["--json"]].concat());
    assert!(
        out.status.success(),
        "pdnav metrics {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn close(name: &str, got: &Value, want: &Value) {
    let (got, want) = (got.as_f64().unwrap(), want.as_f64().unwrap());
    let rel = (got - want).abs() / want.abs();
    assert!(
        rel <= REL_TOL,
        "{name}: pdnav {got} vs evo {want} (relative {rel:e})"
    );
}

/// The fixture's TUM pair written to `dir`, or `None` (with a skip message) without the data.
fn euroc_files(test: &str, dir: &Path) -> Option<(String, String)> {
    let shared = shared_data_or_skip(test)?;
    let csv = crate::euroc_perturbed::ground_truth_csv(&shared);
    if !csv.is_file() {
        eprintln!("SKIPPED {test}: {} not found", csv.display());
        return None;
    }
    let (gt, est) = crate::euroc_perturbed::tum_pair(&csv);
    let (gp, ep) = (dir.join("gt.tum"), dir.join("est.tum"));
    std::fs::write(&gp, gt).unwrap();
    std::fs::write(&ep, est).unwrap();
    Some((gp.display().to_string(), ep.display().to_string()))
}

#[test]
fn json_output_matches_evo() {
    let dir = tempfile::tempdir().unwrap();
    let Some((gt, est)) = euroc_files("json_output_matches_evo", dir.path()) else {
        return;
    };
    let fx = fixture();
    for (key, align) in [
        ("none", "none"),
        ("se3", "se3"),
        ("sim3", "sim3"),
        ("origin", "origin-pose"),
    ] {
        let j = json_of(&[&gt, &est, "--align", align]);
        assert_eq!(j["alignment"], align);
        assert_eq!(j["protocol"], "euclidean");
        assert_eq!(j["matched_poses"], fx["matched_poses"]);
        close(&format!("ate {key}"), &j["ate"], &fx["ape_m"][key]);
        close(
            &format!("ate_rad {key}"),
            &j["ate_rad"],
            &fx["ape_rad"][key],
        );
        for field in ["rte", "tlr", "mcs", "rpe"] {
            assert!(j[field].is_f64(), "{field} missing in {j}");
        }
        if key == "none" {
            close("rpe 1", &j["rpe"], &fx["rpe_m"]["1"]);
            close("rpe_rad 1", &j["rpe_rad"], &fx["rpe_rad"]["1"]);
        }
    }
    let j = json_of(&[&gt, &est, "--rpe-delta-frames", "10"]);
    close("rpe 10", &j["rpe"], &fx["rpe_m"]["10"]);
    close("rpe_rad 10", &j["rpe_rad"], &fx["rpe_rad"]["10"]);
    let j = json_of(&[&gt, &est, "--rpe-delta-frames", "10", "--rpe-all-pairs"]);
    close("rpe 10 all pairs", &j["rpe"], &fx["rpe_m"]["10_all_pairs"]);
    let j = json_of(&[&gt, &est, "--rpe-delta-frames", "10", "--align", "sim3"]);
    close("rpe 10 sim3", &j["rpe"], &fx["rpe_m"]["10_sim3"]);
    close(
        "sim3 scale",
        &j["alignment_transform"]["scale"],
        &fx["sim3_scale"],
    );
    let j = json_of(&[&gt, &est, "--dims", "2", "--align", "se3"]);
    close("ate xy se3", &j["ate"], &fx["ape_m_xy"]["se3"]);
    close("ate_rad xy se3", &j["ate_rad"], &fx["ape_rad_xy"]["se3"]);
    // Other protocols, against the numpy versions of their formulas.
    let np = &fx["numpy_protocols_unaligned"];
    let j = json_of(&[&gt, &est, "--protocol", "pd-code", "--dims", "2"]);
    assert_eq!(j["protocol"], "pd-code");
    close("pd-code 2d ate", &j["ate"], &np["2d"]["pd_code"]["ate"]);
    close("pd-code 2d rte", &j["rte"], &np["2d"]["pd_code"]["rte"]);
    let j = json_of(&[&gt, &est, "--protocol", "ronin", "--dims", "2"]);
    close("ronin 2d ate", &j["ate"], &np["2d"]["ronin"]["ate"]);
    let j = json_of(&[&gt, &est, "--protocol", "paper"]);
    close("paper rte", &j["rte"], &np["3d"]["paper"]["rte"]);
    close("paper tlr", &j["tlr"], &np["3d"]["paper"]["tlr"]);
    close("paper mcs", &j["mcs"], &np["3d"]["paper"]["mcs"]);
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const SMALL_GT: &str = "# t x y z qx qy qz qw\n0.0 0 0 0 0 0 0 1\n0.1 1 0 0 0 0 0 1\n0.2 2 0 0 0 0 0 1\n0.3 3 1 0 0 0 0 1\n";

#[test]
fn table_states_protocol_and_alignment_next_to_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let gt = write(dir.path(), "gt.tum", SMALL_GT);
    let est = write(
        dir.path(),
        "est.tum",
        "0.0 0 0.5 0\n0.1 1 0.5 0\n0.2 2 0.5 0\n0.3 3 1.5 0\n",
    );
    let out = pdnav(&[
        gt.to_str().unwrap(),
        est.to_str().unwrap(),
        "--protocol",
        "ronin",
        "--align",
        "origin",
        "--dims",
        "2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let ate = text
        .lines()
        .find(|l| l.trim_start().starts_with("ATE"))
        .expect("ATE row");
    assert!(ate.contains("[ronin, align origin, 2D]"), "{ate}");
    assert!(
        ate.contains("0.000000 m"),
        "origin alignment removes the constant offset: {ate}"
    );
    assert!(text.contains("positions only"), "{text}");
    assert!(
        text.contains("orientation metrics need orientations"),
        "{text}"
    );
    // Without alignment the 0.5 m offset gives RoNIN's 2D ATE 0.5/√2.
    let j = json_of(&[
        gt.to_str().unwrap(),
        est.to_str().unwrap(),
        "--protocol",
        "ronin",
        "--dims",
        "2",
    ]);
    close("ronin offset", &j["ate"], &Value::from(0.5 / 2f64.sqrt()));
    assert!(j.get("ate_rad").is_none());
}

fn fails_with(args: &[&str], needles: &[&str]) {
    let out = pdnav(args);
    assert!(!out.status.success(), "pdnav metrics {args:?} should fail");
    let err = String::from_utf8_lossy(&out.stderr);
    for n in needles {
        assert!(err.contains(n), "stderr lacks '{n}':\n{err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_input_fails_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let gt = write(dir.path(), "gt.tum", SMALL_GT);
    let g = gt.to_str().unwrap();
    let bad = write(
        dir.path(),
        "bad.tum",
        "0.0 0 0 0 0 0 0 1\n0.1 0 zero 0 0 0 0 1\n",
    );
    fails_with(
        &[g, bad.to_str().unwrap()],
        &["bad.tum:2:", "'zero' is not a number"],
    );
    let late = write(
        dir.path(),
        "late.tum",
        "10.0 0 0 0 0 0 0 1\n10.1 1 0 0 0 0 0 1\n",
    );
    fails_with(
        &[g, late.to_str().unwrap()],
        &["matching the timestamps", "no estimated pose"],
    );
    fails_with(&[g, g, "--align", "umeyama"], &["umeyama", "se3"]);
    fails_with(&[g, g, "--dims", "4"], &["4"]);
    fails_with(&[g, g, "--rpe-delta-frames", "10"], &["no pose pair"]);
    fails_with(
        &[g, dir.path().join("missing.tum").to_str().unwrap()],
        &["missing.tum"],
    );
    let flat = write(
        dir.path(),
        "flat.tum",
        "0.0 0 0 0\n0.1 0 0 0\n0.2 0 0 0\n0.3 0 0 0\n",
    );
    fails_with(
        &[g, flat.to_str().unwrap(), "--align", "origin-pose"],
        &["origin-pose needs orientations"],
    );
}
