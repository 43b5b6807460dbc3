//! `pdnav eval --ekf` and `pdnav infer --ekf` as a user runs them, on the synthetic OxIOD
//! recording with narrow baselines of random weights: a network with a σ head gets a second
//! entry under TLIO's EKF (whose orientation is scored), one without gets none, and a lone model
//! without a covariance is refused with the reason.

use std::path::Path;
use std::process::{Command, Output};

use burn::prelude::*;
use pdnav_baselines::{save_baseline, Architecture, Baseline, BaselinePreset};
use serde_json::Value;

fn pdnav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(args)
        .output()
        .expect("run pdnav")
}

/// `preset` with a narrow ResNet (its windows, frame and heads kept), random weights, in `dir`.
fn narrow(dir: &Path, preset: BaselinePreset) -> String {
    let mut cfg = preset.config();
    let (Architecture::Tlio(c) | Architecture::RoninResnet(c)) = &mut cfg.network else {
        panic!("{preset} is no ResNet");
    };
    c.backbone.blocks = vec![1, 1];
    c.backbone.base_planes = 8;
    c.head.trans_planes = 8;
    c.head.fc_dim = 16;
    let model = Baseline::new(&cfg, &Device::flex()).unwrap();
    save_baseline(dir, &model, &cfg).unwrap();
    dir.to_str().unwrap().to_string()
}

#[test]
fn ekf_adds_a_filtered_entry_for_models_with_a_covariance_and_refuses_the_others() {
    let d = tempfile::tempdir().unwrap();
    let tlio = narrow(&d.path().join("tlio"), BaselinePreset::TlioPd);
    let ronin = narrow(&d.path().join("ronin"), BaselinePreset::RoninResnetPd);
    let imu = crate::fixture_layout::oxiod_imu();
    let imu = imu.to_str().unwrap();
    let out = d.path().join("report");
    let run = pdnav(&[
        "eval",
        "--model",
        &tlio,
        "--model",
        &ronin,
        "--data",
        imu,
        "--ekf",
        "--samples",
        "2",
        "--no-sweep",
        "--no-ablation",
        "--no-computation",
        "--no-labels-reference",
        "--no-standing-still",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr),
    );
    assert!(run.status.success(), "{stdout}{stderr}");
    assert!(stdout.contains("tlio-pd + EKF: position ATE"), "{stdout}");
    assert!(
        stderr.contains("'ronin-resnet-pd' gives no window displacement with a covariance"),
        "{stderr}"
    );
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let runs = report["runs"].as_array().unwrap();
    let labels: Vec<&str> = runs.iter().map(|r| r["label"].as_str().unwrap()).collect();
    assert_eq!(labels, ["tlio-pd", "tlio-pd + EKF", "ronin-resnet-pd"]);
    // The network alone predicts no rotation; the filter's orientation is scored.
    let orientation = |run: &Value| run["sequences"][0]["metrics_3d"]["orientation"].clone();
    assert!(orientation(&runs[0]).is_null());
    assert!(
        orientation(&runs[1])["ate"].as_f64().unwrap().is_finite(),
        "{}",
        runs[1]
    );

    // `infer --ekf`: the filter's track, with its update counts.
    let tum = d.path().join("imu1.tum");
    let infer = |model: &str, extra: &[&str]| {
        let mut args = vec![
            "infer",
            "--model",
            model,
            "--input",
            imu,
            "--out",
            tum.to_str().unwrap(),
        ];
        args.extend(extra);
        pdnav(&args)
    };
    let run = infer(&tlio, &["--ekf"]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{stdout}");
    assert!(
        stdout.contains("tlio-pd + EKF") && stdout.contains("EKF updates: "),
        "{stdout}"
    );
    let run = infer(&ronin, &["--ekf"]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(
        stderr.contains("no window displacement with a covariance") && stderr.contains("tlio"),
        "{stderr}"
    );
    // --samples needs --ekf and at least 2.
    for extra in [&["--samples", "4"][..], &["--ekf", "--samples", "1"]] {
        let run = infer(&tlio, extra);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(
            !run.status.success() && stderr.contains("--samples"),
            "{stderr}"
        );
    }
}
