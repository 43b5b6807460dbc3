//! The signal module against independent oracles: torch.stft/istft and numpy (STFT), numpy.interp
//! (resampling) and scipy firwin/filtfilt (decimation), plus closed forms and error cases.
//! Fixtures and how they were made: tests/fixtures/signal/README.md.

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::signal::{
    anti_alias_taps, decimate, decimate_vec3, resample_linear, resample_slerp, uniform_grid,
    Complex, Spectrum, Stft, HOP_LENGTH, N_BINS, N_FFT, N_FRAMES, STFT_PAD, WINDOW_SAMPLES,
    WIN_LENGTH,
};
use serde::Deserialize;

fn fixture<T: for<'de> Deserialize<'de>>(name: &str) -> T {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/signal")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn max_abs_diff(a: &[f32], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "length mismatch");
    a.iter()
        .zip(b)
        .map(|(x, y)| (f64::from(*x) - y).abs())
        .fold(0.0, f64::max)
}

fn err_text<T: std::fmt::Debug>(r: pdnav_core::Result<T>) -> String {
    r.expect_err("expected an error").to_string()
}

// ------------------------------------------------------------------------------------------------
// STFT

#[derive(Deserialize)]
struct StftCase {
    name: String,
    x: Vec<f64>,
    bins: usize,
    frames: usize,
    real_imag: Vec<f64>,
}

#[derive(Deserialize)]
struct StftBatch {
    channels: usize,
    samples: usize,
    x: Vec<f64>,
    spectra: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct IstftCase {
    name: String,
    bins: usize,
    frames: usize,
    real_imag: Vec<f64>,
    length: usize,
    y: Vec<f64>,
}

#[derive(Deserialize)]
struct StftGolden {
    stft: Vec<StftCase>,
    batch: StftBatch,
    istft: Vec<IstftCase>,
}

const STFT_TOL: f64 = 1e-5;

fn to_f32(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

#[test]
fn paper_constants_give_16_bins_by_8_frames() {
    assert_eq!((N_FFT, WIN_LENGTH, HOP_LENGTH, STFT_PAD), (30, 30, 14, 15));
    assert_eq!((WINDOW_SAMPLES, N_BINS, N_FRAMES), (100, 16, 8));
    let stft = Stft::paper();
    assert_eq!(stft.bins(), N_BINS);
    assert_eq!(stft.frames_for(WINDOW_SAMPLES), N_FRAMES);
    assert_eq!(stft.max_length(N_FRAMES), 113);
}

#[test]
fn stft_matches_torch_and_round_trips() {
    let golden: StftGolden = fixture("stft_golden.json");
    let stft = Stft::paper();
    for case in &golden.stft {
        let x = to_f32(&case.x);
        let s = stft.forward(&x).unwrap();
        assert_eq!(
            (s.bins(), s.frames()),
            (case.bins, case.frames),
            "{}",
            case.name
        );
        let err = max_abs_diff(&s.to_real_imag(), &case.real_imag);
        assert!(err <= STFT_TOL, "{}: STFT max abs error {err:e}", case.name);
        let back = stft.inverse(&s, x.len()).unwrap();
        let rt = max_abs_diff(&back, &case.x);
        assert!(
            rt <= STFT_TOL,
            "{}: round-trip max abs error {rt:e}",
            case.name
        );
    }
}

#[test]
fn stft_batch_matches_torch_and_round_trips() {
    let golden: StftGolden = fixture("stft_golden.json");
    let b = &golden.batch;
    let stft = Stft::paper();
    let x = to_f32(&b.x);
    let spectra = stft.forward_batch(&x, b.channels, b.samples).unwrap();
    assert_eq!(spectra.len(), 6);
    for (c, (s, want)) in spectra.iter().zip(&b.spectra).enumerate() {
        let err = max_abs_diff(&s.to_real_imag(), want);
        assert!(err <= STFT_TOL, "channel {c}: STFT max abs error {err:e}");
    }
    let back = stft.inverse_batch(&spectra, b.samples).unwrap();
    let rt = max_abs_diff(&back, &b.x);
    assert!(rt <= STFT_TOL, "batch round-trip max abs error {rt:e}");
}

#[test]
fn istft_of_arbitrary_spectra_matches_torch() {
    // Random spectra (as a network outputs them), including imaginary DC/Nyquist parts that
    // torch's irfft ignores, and lengths 90 and 113 besides 100.
    let golden: StftGolden = fixture("stft_golden.json");
    let stft = Stft::paper();
    for case in &golden.istft {
        let s = Spectrum::from_real_imag(case.bins, case.frames, &to_f32(&case.real_imag)).unwrap();
        let y = stft.inverse(&s, case.length).unwrap();
        let err = max_abs_diff(&y, &case.y);
        assert!(
            err <= STFT_TOL,
            "{}: iSTFT max abs error {err:e}",
            case.name
        );
    }
}

#[test]
fn stft_of_constant_has_closed_form_interior_frames() {
    // Frames 2..=6 lie wholly inside the signal; the periodic Hann of 30 has DFT 15 at bin 0,
    // -7.5 at bin 1 and 0 elsewhere.
    let c = 2.5f32;
    let s = Stft::paper().forward(&[c; 100]).unwrap();
    for frame in 2..=6 {
        for bin in 0..N_BINS {
            let want = match bin {
                0 => 15.0 * c,
                1 => -7.5 * c,
                _ => 0.0,
            };
            let got = s.get(bin, frame);
            assert!(
                (got.re - want).abs() < 1e-5 && got.im.abs() < 1e-5,
                "bin {bin} frame {frame}: {got}"
            );
        }
    }
}

#[test]
fn real_imag_layout_is_bins_frames_pairs() {
    let values: Vec<f32> = (0..N_BINS * N_FRAMES * 2).map(|v| v as f32).collect();
    let s = Spectrum::from_real_imag(N_BINS, N_FRAMES, &values).unwrap();
    // (bin 3, frame 5) sits at ((3 * 8) + 5) * 2.
    assert_eq!(s.get(3, 5), Complex::new(58.0, 59.0));
    assert_eq!(s.to_real_imag(), values);
}

#[test]
fn istft_ignores_imaginary_dc_and_nyquist() {
    let stft = Stft::paper();
    let x: Vec<f32> = (0..100).map(|i| (i as f32 * 0.37).sin()).collect();
    let mut values = stft.forward(&x).unwrap().to_real_imag();
    for frame in 0..N_FRAMES {
        values[frame * 2 + 1] = 5.0; // imag of bin 0
        values[((N_BINS - 1) * N_FRAMES + frame) * 2 + 1] = -3.0; // imag of bin 15
    }
    let s = Spectrum::from_real_imag(N_BINS, N_FRAMES, &values).unwrap();
    let back = stft.inverse(&s, 100).unwrap();
    let x64: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
    assert!(max_abs_diff(&back, &x64) <= STFT_TOL);
}

#[test]
fn stft_rejects_bad_input() {
    let stft = Stft::paper();
    assert!(err_text(stft.forward(&[])).contains("empty"));
    let mut x = vec![0.0f32; 100];
    x[7] = f32::NAN;
    assert!(err_text(stft.forward(&x)).contains("sample 7 is not finite"));
    x[7] = f32::INFINITY;
    assert!(stft.forward(&x).is_err());
    let msg = err_text(stft.forward_batch(&[0.0; 599], 6, 100));
    assert!(msg.contains("600") && msg.contains("599"), "{msg}");
    assert!(stft.forward_batch(&[], 0, 100).is_err());
    let mut batch = vec![0.0f32; 200];
    batch[150] = f32::NAN;
    assert!(err_text(stft.forward_batch(&batch, 2, 100)).contains("channel 1"));
}

#[test]
fn istft_rejects_bad_spectra_and_lengths() {
    let stft = Stft::paper();
    let s = stft.forward(&[1.0; 100]).unwrap();
    assert!(err_text(stft.inverse(&s, 0)).contains("length"));
    assert!(err_text(stft.inverse(&s, 114)).contains("1..=113"));
    let narrow = Spectrum::from_real_imag(10, 8, &[0.0; 160]).unwrap();
    assert!(err_text(stft.inverse(&narrow, 100)).contains("16 bins"));
    assert!(stft.inverse_batch(&[], 100).is_err());
    let msg = err_text(Spectrum::from_real_imag(16, 8, &[0.0; 255]));
    assert!(msg.contains("256") && msg.contains("255"), "{msg}");
    let mut values = vec![0.0f32; 256];
    values[2 * 8 * 2 + 1] = f32::NAN; // imag of (bin 2, frame 0)
    assert!(err_text(Spectrum::from_real_imag(16, 8, &values)).contains("bin 2, frame 0"));
    assert!(Spectrum::from_complex(0, 8, vec![]).is_err());
}

#[test]
fn stft_settings_are_checked_and_nola_failure_is_an_error() {
    assert!(Stft::new(1, 1).is_err());
    assert!(Stft::new(30, 0).is_err());
    assert!(Stft::new(30, 31).is_err());
    // Hann of 4 with hop 4: the window is 0 at every frame start, so the envelope vanishes there.
    let stft = Stft::new(4, 4).unwrap();
    let s = stft.forward(&[1.0; 12]).unwrap();
    assert!(err_text(stft.inverse(&s, 12)).contains("NOLA"));
    // A general configuration still round-trips.
    let stft = Stft::new(16, 4).unwrap();
    let x: Vec<f32> = (0..50).map(|i| ((i * i) % 7) as f32 - 3.0).collect();
    let back = stft.inverse(&stft.forward(&x).unwrap(), 50).unwrap();
    let x64: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
    assert!(max_abs_diff(&back, &x64) <= STFT_TOL);
}

// ------------------------------------------------------------------------------------------------
// Resampling

#[derive(Deserialize)]
struct ResampleGolden {
    t: Vec<f64>,
    x: Vec<[f64; 3]>,
    t_out: Vec<f64>,
    y: Vec<[f64; 3]>,
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

#[test]
fn resample_linear_matches_numpy_interp_on_irregular_grid() {
    let g: ResampleGolden = fixture("resample_golden.json");
    let x: Vec<_> = g.x.iter().map(v3).collect();
    let y = resample_linear(&g.t, &x, &g.t_out).unwrap();
    assert_eq!(y.len(), g.y.len());
    for (i, (got, want)) in y.iter().zip(&g.y).enumerate() {
        // Times near 1000 s: one ulp (1.1e-13 s, e.g. from JSON parsing) times slopes of
        // ~200 per second allows ~2e-11.
        assert!(
            (got - v3(want)).amax() < 1e-10,
            "sample {i}: {got:?} vs {want:?}"
        );
    }
}

#[test]
fn resample_linear_is_exact_for_linear_functions() {
    let t: Vec<f64> = (0..60)
        .map(|i| 3.0 + 0.02 * i as f64 + 0.004 * ((i * 7) % 5) as f64)
        .collect();
    let f = |s: f64| Vector3::new(2.0 * s - 1.0, -0.5 * s, 7.0 + 1e-3 * s);
    let x: Vec<_> = t.iter().map(|&s| f(s)).collect();
    let grid = uniform_grid(t[0], t[t.len() - 1], 100.0);
    let y = resample_linear(&t, &x, &grid).unwrap();
    for (s, v) in grid.iter().zip(&y) {
        assert!((v - f(*s)).amax() < 1e-12);
    }
}

#[test]
fn uniform_grid_spans_the_range_without_overshoot() {
    let g = uniform_grid(0.0, 1.0, 100.0);
    assert_eq!(g.len(), 101);
    assert_eq!(g[100], 1.0);
    assert!((g[37] - 0.37).abs() < 1e-15);
    assert_eq!(uniform_grid(0.0, 0.995, 100.0).len(), 100);
    // (0.3 - 0.1) * 10 rounds to 1.9999999999999998: the end point must still be there.
    let g = uniform_grid(0.1, 0.3, 10.0);
    assert_eq!(g.len(), 3);
    assert!(g[2] <= 0.3 && (g[2] - 0.3).abs() < 1e-15);
    assert_eq!(uniform_grid(5.0, 5.0, 100.0), vec![5.0]);
    assert!(uniform_grid(1.0, 0.0, 100.0).is_empty());
    assert!(uniform_grid(0.0, 1.0, 0.0).is_empty());
    assert!(uniform_grid(f64::NAN, 1.0, 100.0).is_empty());
}

#[test]
fn resample_slerp_is_exact_for_constant_rate_rotation() {
    // q(t) = Exp(w t) q0 (world-frame constant rate): slerp between samples gives q(t) exactly.
    let w = Vector3::new(0.3, -1.1, 2.0);
    let q0 = UnitQuaternion::from_euler_angles(0.4, -0.2, 1.3);
    let truth = |s: f64| UnitQuaternion::from_scaled_axis(w * s) * q0;
    let t: Vec<f64> = (0..40)
        .map(|i| 0.13 * i as f64 + 0.05 * ((i * 3) % 4) as f64)
        .collect();
    // Alternate signs: q and -q are the same rotation and must not send slerp the long way round.
    let q: Vec<_> = t
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            let r = truth(s);
            if i % 2 == 1 {
                UnitQuaternion::new_unchecked(-r.into_inner())
            } else {
                r
            }
        })
        .collect();
    let grid = uniform_grid(t[0], t[t.len() - 1], 100.0);
    let out = resample_slerp(&t, &q, &grid).unwrap();
    for (s, r) in grid.iter().zip(&out) {
        assert!(
            r.angle_to(&truth(*s)) < 1e-12,
            "t = {s}: off by {}",
            r.angle_to(&truth(*s))
        );
    }
}

#[test]
fn resample_slerp_takes_the_shortest_arc() {
    let a = UnitQuaternion::identity();
    // 270 deg about z is -90 deg the short way: halfway is -45 deg.
    let b = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.5 * PI);
    let mid = resample_slerp(&[0.0, 1.0], &[a, b], &[0.5]).unwrap()[0];
    let want = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -0.25 * PI);
    assert!(mid.angle_to(&want) < 1e-12);
    let same = resample_slerp(&[0.0, 1.0], &[a, a], &[0.25]).unwrap()[0];
    assert!(same.angle_to(&a) < 1e-15);
}

#[test]
fn resampling_rejects_bad_timestamps_and_ranges() {
    let x = vec![Vector3::zeros(); 3];
    let q = vec![UnitQuaternion::identity(); 3];
    let unsorted = err_text(resample_linear(&[0.0, 2.0, 1.0], &x, &[0.5]));
    assert!(
        unsorted.contains("unsorted") && unsorted.contains("t[2]"),
        "{unsorted}"
    );
    let dup = err_text(resample_slerp(&[0.0, 1.0, 1.0], &q, &[0.5]));
    assert!(dup.contains("duplicate"), "{dup}");
    assert!(
        err_text(resample_linear(&[0.0, f64::NAN, 2.0], &x, &[0.5])).contains("t[1] is not finite")
    );
    let mismatch = err_text(resample_linear(&[0.0, 1.0], &x, &[0.5]));
    assert!(
        mismatch.contains("2 timestamps but 3 samples"),
        "{mismatch}"
    );
    assert!(resample_slerp(&[0.0, 1.0], &q, &[0.5]).is_err());
    let after = err_text(resample_linear(&[0.0, 1.0, 2.0], &x, &[0.5, 2.01]));
    assert!(
        after.contains("t_out[1] = 2.01 is outside the input range [0, 2]"),
        "{after}"
    );
    let before = err_text(resample_slerp(&[0.0, 1.0, 2.0], &q, &[-0.1]));
    assert!(before.contains("outside the input range"), "{before}");
    assert!(err_text(resample_linear(&[0.0, 1.0, 2.0], &x, &[f64::NAN])).contains("t_out[0]"));
    assert!(resample_linear(&[], &[], &[]).is_err());
    let mut bad = x.clone();
    bad[1].y = f64::INFINITY;
    assert!(err_text(resample_linear(&[0.0, 1.0, 2.0], &bad, &[0.5])).contains("x[1]"));
    // A single sample can be "resampled" at its own time.
    assert_eq!(
        resample_linear(&[4.0], &x[..1], &[4.0]).unwrap(),
        vec![Vector3::zeros()]
    );
}

// ------------------------------------------------------------------------------------------------
// Decimation

#[derive(Deserialize)]
struct DecimateCase {
    factor: usize,
    taps: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
}

#[derive(Deserialize)]
struct DecimateGolden {
    cases: Vec<DecimateCase>,
}

fn sine(freq_hz: f64, rate_hz: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| (2.0 * PI * freq_hz * i as f64 / rate_hz + 0.7).sin())
        .collect()
}

#[test]
fn anti_alias_taps_match_scipy_firwin() {
    let g: DecimateGolden = fixture("decimate_golden.json");
    for case in &g.cases {
        let taps = anti_alias_taps(case.factor).unwrap();
        assert_eq!(taps.len(), case.taps.len());
        let err = taps
            .iter()
            .zip(&case.taps)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            err < 1e-15,
            "factor {}: taps differ by {err:e}",
            case.factor
        );
    }
}

#[test]
fn decimate_matches_scipy_filtfilt() {
    let g: DecimateGolden = fixture("decimate_golden.json");
    for case in &g.cases {
        let y = decimate(&case.x, case.factor).unwrap();
        assert_eq!(y.len(), case.y.len(), "factor {}", case.factor);
        let err = y
            .iter()
            .zip(&case.y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            err < 1e-12,
            "factor {} n {}: max abs error {err:e}",
            case.factor,
            case.x.len()
        );
    }
}

/// Output samples this far from either end are free of edge effects (one filter length).
const EDGE: usize = 21;

#[test]
fn decimate_keeps_5hz_and_removes_70hz_at_200_to_100hz() {
    let n = 800;
    let y = decimate(&sine(5.0, 200.0, n), 2).unwrap();
    assert_eq!(y.len(), 400);
    let want = sine(5.0, 100.0, 400);
    let interior = EDGE..400 - EDGE;
    // Least-squares amplitude of the output against the ideal 100 Hz sine.
    let gain: f64 = interior.clone().map(|i| y[i] * want[i]).sum::<f64>()
        / interior.clone().map(|i| want[i] * want[i]).sum::<f64>();
    assert!((gain - 1.0).abs() < 0.01, "5 Hz gain {gain}");
    let worst = interior
        .clone()
        .map(|i| (y[i] - want[i]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.01, "5 Hz max deviation {worst}");

    // 70 Hz would fold to 30 Hz at 100 Hz: it must be at least 40 dB down.
    let y = decimate(&sine(70.0, 200.0, n), 2).unwrap();
    let peak = interior.map(|i| y[i].abs()).fold(0.0, f64::max);
    assert!(20.0 * peak.log10() < -40.0, "70 Hz residual {peak:e}");
}

#[test]
fn decimate_keeps_constants_and_lines_exactly_to_the_edges() {
    let y = decimate(&[3.25; 101], 2).unwrap();
    assert_eq!(y.len(), 51);
    assert!(y.iter().all(|v| (v - 3.25).abs() < 1e-12), "{y:?}");
    let ramp: Vec<f64> = (0..90).map(|i| 0.5 - 0.02 * i as f64).collect();
    let y = decimate(&ramp, 3).unwrap();
    assert_eq!(y.len(), 30);
    for (k, v) in y.iter().enumerate() {
        assert!(
            (v - ramp[3 * k]).abs() < 1e-12,
            "sample {k}: {v} vs {}",
            ramp[3 * k]
        );
    }
}

#[test]
fn decimate_vec3_is_per_component() {
    let n = 120;
    let (a, b, c) = (sine(5.0, 200.0, n), sine(33.0, 200.0, n), vec![-1.0; n]);
    let x: Vec<_> = (0..n).map(|i| Vector3::new(a[i], b[i], c[i])).collect();
    let y = decimate_vec3(&x, 2).unwrap();
    let (da, db, dc) = (
        decimate(&a, 2).unwrap(),
        decimate(&b, 2).unwrap(),
        decimate(&c, 2).unwrap(),
    );
    for (k, v) in y.iter().enumerate() {
        assert_eq!(*v, Vector3::new(da[k], db[k], dc[k]));
    }
}

#[test]
fn decimate_rejects_bad_input() {
    assert!(err_text(decimate(&[0.0; 100], 0)).contains("at least 1"));
    assert!(anti_alias_taps(0).is_err());
    let short = err_text(decimate(&[0.0; 40], 2));
    assert!(
        short.contains("at least 41") && short.contains("got 40"),
        "{short}"
    );
    let mut x = vec![0.0; 100];
    x[9] = f64::NAN;
    assert!(err_text(decimate(&x, 2)).contains("sample 9"));
    let mut v = vec![Vector3::zeros(); 100];
    v[3].z = f64::NAN;
    assert!(err_text(decimate_vec3(&v, 2)).contains("component 2"));
    assert_eq!(decimate(&[1.0, 2.0, 3.0], 1).unwrap(), vec![1.0, 2.0, 3.0]);
}
