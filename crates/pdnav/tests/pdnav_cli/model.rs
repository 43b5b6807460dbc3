//! `pdnav model summary` and `pdnav bench` as a user runs them: the binary's JSON against the
//! parameter counts verified on the authors' model (docs/MODEL.md, authors' code §8) and the CLIP
//! ViT-B/32 text tower's count.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn pdnav(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pdnav"))
        .args(args)
        .output()
        .expect("run pdnav")
}

fn json_of(args: &[&str]) -> Value {
    let out = pdnav(args);
    assert!(
        out.status.success(),
        "pdnav {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

fn count(v: &Value, key: &str) -> u64 {
    v[key].as_u64().unwrap_or_else(|| panic!("{key} in {v}"))
}

#[test]
fn paper_summary_has_the_papers_parameter_counts() {
    let v = json_of(&["model", "summary", "--config", "paper", "--json"]);
    assert_eq!(count(&v, "unet_params"), 34_634_252);
    assert_eq!(count(&v, "vae_encoder_params"), 2_625_536);
    assert_eq!(count(&v, "text_encoder_params"), 3_300_416);
    assert_eq!(count(&v, "loss_params"), 10);
    assert_eq!(
        count(&v, "total_params"),
        34_634_252 + 2_625_536 + 3_300_416 + 10
    );
    assert_eq!(v["text"], "embedded");
    // torch FlopCounter on the authors' UNet + their VAE encoder: 5.83 GFLOPs per window.
    assert_eq!(count(&v, "unet_flops"), 5_827_592_192);
    let total = count(&v, "total_flops") as f64 / 1e9;
    assert!((total - 5.83).abs() < 0.005, "{total}");
}

#[test]
fn clip_text_is_counted_without_its_weights() {
    let v = json_of(&["model", "summary", "--text", "clip", "--json"]);
    assert_eq!(count(&v, "text_encoder_params"), 63_165_952);
    assert_eq!(count(&v, "unet_params"), 34_634_252);
    assert_eq!(v["text"], "clip");
    let none = json_of(&[
        "model", "summary", "--config", "small", "--text", "none", "--json",
    ]);
    assert_eq!(count(&none, "text_encoder_params"), 0);
}

#[test]
fn small_fits_in_twenty_megabytes() {
    let v = json_of(&["model", "summary", "--config", "small", "--json"]);
    assert_eq!(count(&v, "unet_params"), 3_275_660);
    assert!(count(&v, "f32_bytes") <= 20_000_000);
    let table = pdnav(&["model", "summary", "--config", "small"]);
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(
        text.contains("3,275,660") && text.contains("MB of f32"),
        "{text}"
    );
}

#[test]
fn unknown_configs_and_conflicting_flags_are_errors() {
    let out = pdnav(&["model", "summary", "--config", "huge"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown model configuration 'huge'"));
    let out = pdnav(&[
        "model",
        "summary",
        "--text",
        "none",
        "--clip-weights",
        "x.safetensors",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--clip-weights"));
}

#[test]
fn bench_reports_milliseconds_per_window_per_case() {
    let v = json_of(&[
        "bench", "--config", "tiny", "--batch", "1,2", "--warmup", "1", "--iters", "2", "--json",
    ]);
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for (case, batch) in cases.iter().zip([1, 2]) {
        assert_eq!(case["config"], "tiny");
        assert_eq!(count(case, "batch"), batch);
        assert_eq!(case["ms_per_window"].as_array().unwrap().len(), 2);
        let (min, median, max) = (
            case["min_ms_per_window"].as_f64().unwrap(),
            case["median_ms_per_window"].as_f64().unwrap(),
            case["max_ms_per_window"].as_f64().unwrap(),
        );
        assert!(0.0 < min && min <= median && median <= max, "{case}");
    }
}

/// The repository's trained model loads with this code and runs on an OxIOD recording out of
/// the box (the synthetic fixture laid out as OxIOD): a TUM file with one pose per sample, the
/// dense CSV beside it, and the score against the recording's ground truth; an output that would
/// replace the input is refused.
#[test]
fn repository_model_infers_an_oxiod_recording() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/oxiod-small");
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("imu1.tum");
    let imu = crate::fixture_layout::oxiod_imu();
    let run = pdnav(&[
        "infer",
        "--model",
        model.to_str().unwrap(),
        "--input",
        imu.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(stdout.contains("position ATE"), "{stdout}");
    let poses = std::fs::read_to_string(&out).unwrap();
    // 2000 IMU rows minus the 3-sample Vicon lag the loader removes.
    assert_eq!(poses.lines().filter(|l| !l.starts_with('#')).count(), 1997);
    let dense = d.path().join("imu1.dense.csv");
    assert_eq!(
        std::fs::read_to_string(&dense).unwrap().lines().count(),
        1998,
        "one row per sample and the header"
    );
    assert!(stdout.contains(dense.to_str().unwrap()), "{stdout}");

    // An output that would overwrite the input recording is refused, and the input is kept.
    let before = std::fs::read(&imu).unwrap();
    let run = pdnav(&[
        "infer",
        "--model",
        model.to_str().unwrap(),
        "--input",
        imu.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--dense-out",
        imu.to_str().unwrap(),
    ]);
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("is the input recording"), "{stderr}");
    assert_eq!(std::fs::read(&imu).unwrap(), before);
}

#[test]
fn every_baseline_preset_has_its_reference_parameter_count() {
    // ../shared/reference/baselines.md: PyTorch counts of the upstream modules and of the PD
    // authors' ports (instantiated); ionet from the IONet paper's 2 × BiLSTM(96) + Linear(192, 2).
    let reference = [
        ("ronin-resnet", 4_634_882),
        ("ronin-lstm", 216_620),
        ("ronin-tcn", 540_488),
        ("tlio", 5_424_646),
        ("llio", 7_191_654),
        ("ionet-pd", 1_161_735),
        ("ronin-resnet-pd", 15_566_339),
        ("ronin-lstm-pd", 217_301),
        ("ronin-tcn-pd", 138_517),
        ("tlio-pd", 5_031_430),
        ("ionet", 302_978),
    ];
    for (name, total) in reference {
        let v = json_of(&["model", "summary", "--config", name, "--json"]);
        assert_eq!(v["kind"], "baseline", "{name}");
        assert_eq!(count(&v, "total_params"), total, "{name}");
        assert!(count(&v, "total_flops") > 0, "{name}");
    }
    // The PD authors' FLOPs column over 4 (baselines.md §0.4): TLIO at 100 Hz, 0.044 G.
    let v = json_of(&["model", "summary", "--config", "tlio-pd", "--json"]);
    let g = count(&v, "total_flops") as f64 / 1e9;
    assert!((g - 0.044).abs() < 0.002, "{g}");
    assert_eq!(count(&v, "network_params"), 5_031_430);
    // ionet-pd's Kendall loss has two learnable log-variances, counted apart from the network.
    let v = json_of(&["model", "summary", "--config", "ionet-pd", "--json"]);
    assert_eq!(count(&v, "loss_params"), 2);
}

/// The model the README names runs on a phone log with nothing but time, accelerometer and
/// gyroscope (pdnav's attitude filter gives the orientation): 20 s of a phone lying still give a
/// trajectory with one pose per sample that stays near its start (walking would cover ~25 m).
#[test]
fn the_model_to_use_runs_on_a_bare_phone_log() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/pedestrian-small");
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("phone.csv");
    let mut text = String::from("time_s,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z\n");
    for k in 0..2000 {
        let t = k as f64 / 100.0;
        // A little sensor noise, deterministic.
        let n = |f: f64| 0.01 * (f * t).sin();
        text.push_str(&format!(
            "{t:.2},{},{},{},{},{},{}\n",
            0.2 + n(7.0),
            0.1 + n(11.0),
            9.80 + n(13.0),
            0.1 * n(3.0),
            0.1 * n(5.0),
            0.1 * n(2.0)
        ));
    }
    std::fs::write(&csv, text).unwrap();
    let out = d.path().join("phone.tum");
    let run = pdnav(&[
        "infer",
        "--model",
        model.to_str().unwrap(),
        "--input",
        csv.to_str().unwrap(),
        "--format",
        "phone",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let poses: Vec<Vec<f64>> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(poses.len(), 2000);
    let (first, last) = (&poses[0], &poses[1999]);
    let moved = ((last[1] - first[1]).powi(2) + (last[2] - first[2]).powi(2)).sqrt();
    assert!(moved < 5.0, "a phone at rest moved {moved} m");
}

/// A baseline preset is benched like a PD configuration, with the process's peak memory and,
/// with `--train`, its training throughput.
#[test]
fn bench_times_a_baseline_preset() {
    let v = json_of(&[
        "bench",
        "--config",
        "ronin-tcn-pd",
        "--batch",
        "1,4",
        "--warmup",
        "1",
        "--iters",
        "2",
        "--train",
        "--json",
    ]);
    let cases = v["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    for (case, batch) in cases.iter().zip([1, 4]) {
        assert_eq!(case["config"], "ronin-tcn-pd");
        assert_eq!(count(case, "batch"), batch);
        assert!(
            case["median_ms_per_window"].as_f64().unwrap() > 0.0,
            "{case}"
        );
        assert!(
            case["process_peak_memory_mb"].as_f64().unwrap() > 1.0,
            "{case}"
        );
        assert!(
            case["train_windows_per_second"].as_f64().unwrap() > 0.0,
            "{case}"
        );
        assert_eq!(case["train_seconds_per_step"].as_array().unwrap().len(), 2);
    }
    let bad = pdnav(&["bench", "--config", "resnet-9000"]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("ronin-tcn-pd"));
}

/// The model to use was trained on both orientation sources: without `--orientation` it runs
/// on the phone's own attitude (`device`), as a deployed phone would, and on the ground truth's
/// only when asked.
#[test]
fn the_model_to_use_defaults_to_the_device_orientation() {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/pedestrian-small");
    let imu = crate::fixture_layout::oxiod_imu();
    let d = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        let out = d.path().join("imu1.tum");
        let mut args = vec![
            "infer",
            "--model",
            model.to_str().unwrap(),
            "--input",
            imu.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let run = pdnav(&args);
        let stdout = String::from_utf8_lossy(&run.stdout).to_string();
        assert!(
            run.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&run.stderr)
        );
        stdout
    };
    let default = run(&[]);
    assert!(default.contains("device orientation"), "{default}");
    let asked = run(&["--orientation", "ground-truth"]);
    assert!(asked.contains("ground-truth orientation"), "{asked}");
}
