//! Standardisation divisors: the paper's preset, the training-set statistic against torch.stft
//! (tests/fixtures/windows/standardization.json, see the README there), and saving beside a
//! checkpoint.

use std::path::Path;
use std::sync::Arc;

use pdnav_core::signal::Stft;
use pdnav_data::windows::{Standardization, Window, PAPER_STD_SCALING};
use pdnav_data::Metadata;
use serde_json::Value;

fn fixture() -> Value {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/windows/standardization.json");
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `(windows, 6, 100)` nested JSON to row-major f32 per window.
fn rows(v: &Value) -> Vec<Vec<f32>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|w| {
            w.as_array()
                .unwrap()
                .iter()
                .flat_map(|c| {
                    c.as_array()
                        .unwrap()
                        .iter()
                        .map(|s| s.as_f64().unwrap() as f32)
                })
                .collect()
        })
        .collect()
}

fn fixture_windows() -> Vec<Window> {
    let f = fixture();
    let metadata = Arc::new(Metadata::default());
    rows(&f["x"])
        .into_iter()
        .zip(rows(&f["y"]))
        .enumerate()
        .map(|(i, (x, y))| Window {
            sequence: i,
            start: 0,
            overlap: 0,
            length: 100,
            x,
            y: Some(y),
            metadata: Arc::clone(&metadata),
        })
        .collect()
}

#[test]
fn paper_preset_is_the_authors_constants_times_five() {
    let p = Standardization::paper();
    for (got, want) in [
        (p.acc, 28.911),
        (p.gyro, 11.917),
        (p.vel, 65.762),
        (p.ang_vel, 14.014),
    ] {
        assert!((got - want).abs() < 5e-4, "{got} vs {want}");
    }
    assert_eq!(p.acc, (5.782_184_123_992_92f64 * 5.0) as f32);
    assert_eq!(
        p.input_divisors(),
        [p.acc, p.acc, p.acc, p.gyro, p.gyro, p.gyro]
    );
    assert_eq!(
        p.label_divisors(),
        [p.vel, p.vel, p.vel, p.ang_vel, p.ang_vel, p.ang_vel]
    );
}

#[test]
fn training_statistic_matches_torch_stft() {
    let f = fixture();
    let windows = fixture_windows();
    let s = Standardization::from_windows(&windows, &Stft::paper(), PAPER_STD_SCALING).unwrap();
    let expected = &f["expected"];
    for (name, got) in [
        ("acc", s.acc),
        ("gyro", s.gyro),
        ("vel", s.vel),
        ("ang_vel", s.ang_vel),
    ] {
        let want = expected[name].as_f64().unwrap();
        assert!(
            ((f64::from(got) - want) / want).abs() < 2e-6,
            "{name}: {got} vs {want}"
        );
    }
    // The statistic is linear in the data and in the scaling.
    let doubled: Vec<Window> = windows
        .iter()
        .map(|w| {
            let mut w = w.clone();
            w.x.iter_mut()
                .chain(w.y.as_mut().unwrap())
                .for_each(|v| *v *= 2.0);
            w
        })
        .collect();
    let d = Standardization::from_windows(&doubled, &Stft::paper(), 2.5).unwrap();
    for (a, b) in [
        (s.acc, d.acc),
        (s.gyro, d.gyro),
        (s.vel, d.vel),
        (s.ang_vel, d.ang_vel),
    ] {
        assert!((a - b).abs() < 1e-5 * a, "{a} vs {b}");
    }
}

#[test]
fn training_statistic_rejects_unusable_sets() {
    let stft = Stft::paper();
    let none: [&Window; 0] = [];
    assert!(Standardization::from_windows(none, &stft, 5.0).is_err());
    let mut windows = fixture_windows();
    assert!(Standardization::from_windows(&windows, &stft, 0.0).is_err());
    assert!(Standardization::from_windows(&windows, &stft, f32::NAN).is_err());
    let mut short = windows[1].clone();
    short.length = 50;
    short.x.truncate(300);
    short.y.as_mut().unwrap().truncate(300);
    let mixed = [&windows[0], &short];
    let err = Standardization::from_windows(mixed, &stft, 5.0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("one length"), "{err}");
    windows[3].y = None;
    let err = Standardization::from_windows(&windows, &stft, 5.0)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("sequence 3") && err.contains("no labels"),
        "{err}"
    );
    let mut still = fixture_windows();
    for w in &mut still {
        w.y.as_mut().unwrap()[..300].fill(0.0);
    }
    let err = Standardization::from_windows(&still, &stft, 5.0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("vel"), "{err}");
}

#[test]
fn divisors_are_saved_and_loaded_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("standardization.json");
    let s = Standardization::from_windows(&fixture_windows(), &Stft::paper(), 5.0).unwrap();
    s.save(&path).unwrap();
    assert_eq!(Standardization::load(&path).unwrap(), s);
    let text = std::fs::read_to_string(&path).unwrap();
    let json: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["ang_vel"].as_f64().unwrap() as f32, s.ang_vel);

    std::fs::write(
        &path,
        "{\n  \"acc\": 1.0,\n  \"gyro\": 2.0,\n  \"vel\": -3.0,\n  \"ang_vel\": 4.0\n}",
    )
    .unwrap();
    let err = Standardization::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("standardization.json") && err.contains("vel"),
        "{err}"
    );
    std::fs::write(&path, "{\n  \"acc\": 1.0,\n  \"gyro\": oops\n}").unwrap();
    let err = Standardization::load(&path).unwrap_err().to_string();
    assert!(err.contains("standardization.json:3"), "{err}");
    let err = Standardization::load(&dir.path().join("missing.json"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.json"), "{err}");
}
