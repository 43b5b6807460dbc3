//! Windows of the real OxIOD handheld recordings in ../shared/data/oxiod (skipped where absent):
//! the test tiling covers every sample and stitches back exactly, and the training-set
//! standardisation of the velocity matches what the walking speed predicts.

use std::path::{Path, PathBuf};

use pdnav_core::io::shared_data::shared_data_or_skip;
use pdnav_core::signal::Stft;
use pdnav_data::loaders::oxiod;
use pdnav_data::windows::{
    stitch, Batch, Standardization, Tile, Window, WindowConfig, YawAugmentation, CHANNELS,
    PAPER_STD_SCALING,
};
use pdnav_data::{LoadOptions, Recording};

/// Sum of the paper's periodic Hann window of 30 samples: the DC gain of one STFT frame.
const HANN_SUM: f64 = 15.0;

fn handheld(root: &Path) -> Vec<Recording> {
    let dir = root.join("oxiod/handheld/data1/syn");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.retain(|p| pdnav_data::loaders::detect::oxiod_partner(p).is_some());
    files.sort();
    files
        .iter()
        .map(|f| {
            oxiod::load(f, &LoadOptions::default())
                .unwrap_or_else(|e| panic!("{}: {e}", f.display()))
        })
        .collect()
}

#[test]
fn test_windows_cover_real_recordings_and_stitch_back() {
    let Some(root) = shared_data_or_skip("windows_real::test_windows_cover") else {
        return;
    };
    let recordings = handheld(&root);
    assert!(!recordings.is_empty());
    for (i, rec) in recordings.iter().enumerate() {
        let windows = Window::from_recording(rec, i, &WindowConfig::test()).unwrap();
        let tiles: Vec<Tile> = windows.iter().map(Window::tile).collect();
        let labels = Batch::from_windows(&windows).unwrap().y.unwrap();
        let joined = stitch(&tiles, CHANNELS, 100, &labels).unwrap();
        let gt = rec.ground_truth.as_ref().unwrap();
        assert_eq!(
            joined.len(),
            CHANNELS * rec.len(),
            "{}",
            rec.metadata.sequence
        );
        for k in 0..rec.len() {
            assert_eq!(joined[k], gt.velocity[k].x as f32);
            assert_eq!(joined[5 * rec.len() + k], gt.angular_velocity[k].z as f32);
        }
        // The authors' count would have dropped the tail (and sometimes a whole window).
        let authors = WindowConfig {
            tiling: pdnav_data::windows::Tiling::Authors,
            ..WindowConfig::test()
        };
        let kept = authors.tiles(rec.len()).unwrap().len();
        assert!(kept * 100 < rec.len() && windows.len() > kept);
    }
}

#[test]
fn velocity_divisor_matches_the_walking_speed() {
    let Some(root) = shared_data_or_skip("windows_real::velocity_divisor") else {
        return;
    };
    let mut windows = Vec::new();
    for (i, rec) in handheld(&root).iter().enumerate() {
        windows.extend(Window::from_recording(rec, i, &WindowConfig::train()).unwrap());
    }
    let mut yaw = YawAugmentation::new(1);
    for w in &mut windows {
        yaw.apply(w);
    }
    let s = Standardization::from_windows(&windows, &Stft::paper(), PAPER_STD_SCALING).unwrap();
    println!("OxIOD handheld/data1 ({} windows): {s:?}", windows.len());
    // Under random yaw a DC feature of horizontal velocity is 15 · speed · cos(heading): its
    // standard deviation is 15 · rms(speed) / √2.
    let (mut sum, mut n) = (0.0, 0usize);
    for w in &windows {
        let (vx, vy) = (w.y_channel(0).unwrap(), w.y_channel(1).unwrap());
        for (x, y) in vx.iter().zip(vy) {
            sum += f64::from(x * x + y * y);
            n += 1;
        }
    }
    let predicted = f64::from(PAPER_STD_SCALING) * HANN_SUM * (sum / n as f64 / 2.0).sqrt();
    let ratio = f64::from(s.vel) / predicted;
    println!("velocity divisor / prediction from the speed: {ratio:.4}");
    assert!((0.95..1.1).contains(&ratio), "vel {} vs {predicted}", s.vel);
}
