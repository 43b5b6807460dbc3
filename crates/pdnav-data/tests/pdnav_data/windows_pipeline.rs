//! Windows of a recording: tiling counts and coverage, stitching, the channel layout, batching,
//! and the yaw augmentation checked against physics on a closed-form walk.

use std::f64::consts::{PI, TAU};
use std::path::PathBuf;

use nalgebra::{UnitQuaternion, Vector3};
use pdnav_data::windows::{
    rotate_yaw, stitch, Batch, Tile, Tiling, Window, WindowConfig, YawAugmentation, CHANNELS,
};
use pdnav_data::{
    Calibration, GroundTruth, Metadata, OrientationSource, Provenance, Recording, RECORDING_RATE_HZ,
};

const GRAVITY: f64 = 9.81;
/// Walk around a circle of radius R at angular rate Ω, bouncing vertically.
const RADIUS_M: f64 = 5.0;
const TURN_RATE: f64 = 0.3;
const BOUNCE_M: f64 = 0.03;
const BOUNCE_HZ: f64 = 2.0;

/// Position, velocity and acceleration of the closed-form walk at time t.
fn walk(t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (s, c) = (TURN_RATE * t).sin_cos();
    let wb = TAU * BOUNCE_HZ;
    let p = Vector3::new(RADIUS_M * c, RADIUS_M * s, BOUNCE_M * (wb * t).sin());
    let v = Vector3::new(
        -RADIUS_M * TURN_RATE * s,
        RADIUS_M * TURN_RATE * c,
        BOUNCE_M * wb * (wb * t).cos(),
    );
    let a = Vector3::new(
        -RADIUS_M * TURN_RATE.powi(2) * c,
        -RADIUS_M * TURN_RATE.powi(2) * s,
        -BOUNCE_M * wb * wb * (wb * t).sin(),
    );
    (p, v, a)
}

/// A `samples`-long recording of the walk, the device facing along the path (yaw Ωt + π/2,
/// a little pitch), with ground truth when `with_truth`.
fn recording(samples: usize, with_truth: bool) -> Recording {
    let t: Vec<f64> = (0..samples).map(|i| i as f64 / RECORDING_RATE_HZ).collect();
    let q: Vec<UnitQuaternion<f64>> = t
        .iter()
        .map(|&s| UnitQuaternion::from_euler_angles(0.0, 0.1, TURN_RATE * s + PI / 2.0))
        .collect();
    let g = Vector3::new(0.0, 0.0, GRAVITY);
    let f_device: Vec<Vector3<f64>> = t
        .iter()
        .zip(&q)
        .map(|(&s, q)| q.inverse_transform_vector(&(walk(s).2 + g)))
        .collect();
    let w_device: Vec<Vector3<f64>> = q
        .iter()
        .map(|q| q.inverse_transform_vector(&Vector3::new(0.0, 0.0, TURN_RATE)))
        .collect();
    let truth = with_truth.then(|| {
        let p = t.iter().map(|&s| walk(s).0).collect();
        GroundTruth::from_poses(&t, p, q.clone()).unwrap()
    });
    Recording::from_device_frame(
        t,
        f_device,
        w_device,
        q,
        OrientationSource::GroundTruth,
        truth,
        Metadata {
            dataset: "Synthetic".into(),
            sequence: "circle".into(),
            action: Some("walking".into()),
            ..Metadata::default()
        },
        Provenance {
            files: vec![PathBuf::from("synthetic")],
            native_rate_hz: RECORDING_RATE_HZ,
            calibration: Calibration::from_dataset(),
            repairs: vec![],
            notes: Vec::new(),
        },
    )
    .unwrap()
}

fn config(stride: usize, tiling: Tiling) -> WindowConfig {
    WindowConfig {
        length: 100,
        stride,
        tiling,
    }
}

fn starts(config: WindowConfig, samples: usize) -> Vec<usize> {
    config
        .tiles(samples)
        .unwrap()
        .iter()
        .map(|t| t.start)
        .collect()
}

#[test]
fn authors_tiling_uses_their_count() {
    // (N − 100 + 1) // stride windows at k·stride.
    assert_eq!(WindowConfig::train(), config(33, Tiling::Authors));
    assert_eq!(starts(WindowConfig::train(), 200), [0, 33, 66]); // 101 // 33 = 3; 99 would fit
    assert_eq!(starts(WindowConfig::train(), 232), [0, 33, 66, 99]); // 133 // 33 = 4
    assert_eq!(starts(config(100, Tiling::Authors), 300), [0, 100]); // 201 // 100: 200 dropped
    assert_eq!(starts(config(100, Tiling::Authors), 399), [0, 100, 200]); // 300 // 100
    assert_eq!(starts(config(100, Tiling::Authors), 400), [0, 100, 200]); // 300 would fit
    assert!(starts(WindowConfig::train(), 99).is_empty());
    let tiles = WindowConfig::train().tiles(200).unwrap();
    assert_eq!(
        tiles.iter().map(|t| t.overlap).collect::<Vec<_>>(),
        [0, 67, 67]
    );
}

#[test]
fn test_tiling_covers_the_tail_with_an_end_aligned_window() {
    assert_eq!(WindowConfig::test(), config(100, Tiling::Cover));
    let tiles = |n| WindowConfig::test().tiles(n).unwrap();
    assert_eq!(
        tiles(100),
        [Tile {
            start: 0,
            overlap: 0
        }]
    );
    assert_eq!(
        tiles(300),
        [0, 100, 200].map(|start| Tile { start, overlap: 0 })
    );
    assert_eq!(
        tiles(350),
        [
            Tile {
                start: 0,
                overlap: 0
            },
            Tile {
                start: 100,
                overlap: 0
            },
            Tile {
                start: 200,
                overlap: 0
            },
            Tile {
                start: 250,
                overlap: 50
            },
        ]
    );
    let overlapping = config(33, Tiling::Cover).tiles(200).unwrap();
    assert_eq!(
        overlapping,
        [(0, 0), (33, 67), (66, 67), (99, 67), (100, 99)]
            .map(|(start, overlap)| Tile { start, overlap })
    );
}

#[test]
fn tiling_rejects_what_it_cannot_cover() {
    let err = WindowConfig::test().tiles(99).unwrap_err().to_string();
    assert!(err.contains("99 samples"), "{err}");
    let err = config(101, Tiling::Cover)
        .tiles(500)
        .unwrap_err()
        .to_string();
    assert!(err.contains("stride 101"), "{err}");
    assert!(config(0, Tiling::Authors).tiles(500).is_err());
    let no_length = WindowConfig {
        length: 0,
        ..WindowConfig::test()
    };
    assert!(no_length.tiles(500).is_err());
    // A short recording names itself.
    let err = Window::from_recording(&recording(80, true), 0, &WindowConfig::test())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("circle") && err.contains("80 samples"),
        "{err}"
    );
}

#[test]
fn stitching_a_covering_tiling_gives_the_series_back() {
    let channels = 2;
    for stride in [1, 33, 50, 99, 100] {
        for samples in [100, 101, 199, 250, 333, 401] {
            let cfg = config(stride, Tiling::Cover);
            let tiles = cfg.tiles(samples).unwrap();
            let series = |c: usize, i: usize| (c * 10_000 + i) as f32;
            let values: Vec<f32> = tiles
                .iter()
                .flat_map(|t| {
                    (0..channels)
                        .flat_map(move |c| (t.start..t.start + 100).map(move |i| series(c, i)))
                })
                .collect();
            let joined = stitch(&tiles, channels, 100, &values).unwrap();
            let expected: Vec<f32> = (0..channels)
                .flat_map(|c| (0..samples).map(move |i| series(c, i)))
                .collect();
            assert_eq!(joined, expected, "stride {stride}, {samples} samples");
        }
    }
}

#[test]
fn stitching_rejects_gaps_and_wrong_sizes() {
    let gap = config(150, Tiling::Authors).tiles(400).unwrap();
    assert!(stitch(&gap, 1, 100, &vec![0.0; 200]).is_err());
    let tiles = WindowConfig::test().tiles(300).unwrap();
    let err = stitch(&tiles, 6, 100, &[0.0; 10]).unwrap_err().to_string();
    assert!(err.contains("1800"), "{err}");
}

#[test]
fn windows_hold_world_frame_inputs_and_labels_in_channel_order() {
    let rec = recording(350, true);
    let windows = Window::from_recording(&rec, 7, &WindowConfig::test()).unwrap();
    assert_eq!(windows.len(), 4);
    let gt = rec.ground_truth.as_ref().unwrap();
    for w in &windows {
        assert_eq!((w.sequence, w.length), (7, 100));
        assert_eq!(w.x.len(), CHANNELS * 100);
        assert_eq!(w.metadata.sequence, "circle");
        for i in 0..100 {
            let k = w.start + i;
            for a in 0..3 {
                assert_eq!(w.x_channel(a)[i], rec.specific_force_world[k][a] as f32);
                assert_eq!(w.x_channel(3 + a)[i], rec.angular_rate_world[k][a] as f32);
                assert_eq!(w.y_channel(a).unwrap()[i], gt.velocity[k][a] as f32);
                assert_eq!(
                    w.y_channel(3 + a).unwrap()[i],
                    gt.angular_velocity[k][a] as f32
                );
            }
        }
    }
    assert_eq!(
        windows[3].tile(),
        Tile {
            start: 250,
            overlap: 50
        }
    );
    // World frame: gravity on z, the turn rate on the gyro's z channel.
    assert!((windows[0].x_channel(2)[50] - (GRAVITY + walk(0.5).2.z) as f32).abs() < 1e-3);
    assert!((windows[0].x_channel(5)[50] - TURN_RATE as f32).abs() < 1e-5);

    let unlabelled =
        Window::from_recording(&recording(350, false), 0, &WindowConfig::test()).unwrap();
    assert!(unlabelled
        .iter()
        .all(|w| w.y.is_none() && w.y_channel(0).is_none()));
}

#[test]
fn batches_stack_windows_in_order() {
    let windows = Window::from_recording(&recording(400, true), 0, &WindowConfig::train()).unwrap();
    let picked = [&windows[2], &windows[0]];
    let batch = Batch::from_windows(picked).unwrap();
    assert_eq!(batch.shape(), [2, 6, 100]);
    assert_eq!(batch.x[..600], windows[2].x[..]);
    assert_eq!(batch.x[600..], windows[0].x[..]);
    let y = batch.y.unwrap();
    assert_eq!(y[600..], windows[0].y.as_ref().unwrap()[..]);
    assert_eq!(Batch::from_windows(&windows).unwrap().size, windows.len());
}

#[test]
fn batches_reject_mixed_windows() {
    let labelled = Window::from_recording(&recording(300, true), 0, &WindowConfig::test()).unwrap();
    let unlabelled =
        Window::from_recording(&recording(300, false), 1, &WindowConfig::test()).unwrap();
    let err = Batch::from_windows([&labelled[0], &unlabelled[0]])
        .unwrap_err()
        .to_string();
    assert!(err.contains("window 1") && err.contains("labels"), "{err}");
    assert!(Batch::from_windows(&unlabelled).unwrap().y.is_none());
    assert!(Batch::from_windows(std::iter::empty()).is_err());
    let mut short = labelled[1].clone();
    short.length = 50;
    assert!(Batch::from_windows([&labelled[0], &short]).is_err());
    let mut broken = labelled[1].clone();
    broken.x.pop();
    let err = Batch::from_windows([&broken]).unwrap_err().to_string();
    assert!(err.contains("599"), "{err}");
}

/// Horizontal rotation by ψ of world-frame vectors, as nalgebra does it.
fn yawed(v: &[Vector3<f64>], yaw: f64) -> Vec<Vector3<f64>> {
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    v.iter().map(|v| r * v).collect()
}

fn vec_at(data: &[f32], length: usize, first: usize, i: usize) -> Vector3<f64> {
    Vector3::from_fn(|a, _| f64::from(data[(first + a) * length + i]))
}

#[test]
fn yaw_rotation_commutes_with_windowing() {
    // Rotating the recording's world series and then windowing equals windowing then rotating.
    let yaw = 2.2;
    let rec = recording(300, true);
    let mut turned = rec.clone();
    turned.specific_force_world = yawed(&rec.specific_force_world, yaw);
    turned.angular_rate_world = yawed(&rec.angular_rate_world, yaw);
    let gt = turned.ground_truth.as_mut().unwrap();
    gt.velocity = yawed(&gt.velocity, yaw);
    gt.angular_velocity = yawed(&gt.angular_velocity, yaw);
    let expected = Window::from_recording(&turned, 0, &WindowConfig::test()).unwrap();
    let mut windows = Window::from_recording(&rec, 0, &WindowConfig::test()).unwrap();
    for (w, e) in windows.iter_mut().zip(&expected) {
        rotate_yaw(w, yaw);
        for (got, want) in
            w.x.iter()
                .chain(w.y.as_ref().unwrap())
                .zip(e.x.iter().chain(e.y.as_ref().unwrap()))
        {
            assert!((got - want).abs() < 1e-5, "{got} vs {want}");
        }
    }
}

#[test]
fn yaw_augmentation_keeps_the_physics_between_inputs_and_labels() {
    let original = Window::from_recording(&recording(300, true), 0, &WindowConfig::test()).unwrap();
    let mut augmentation = YawAugmentation::new(42);
    for before in &original {
        let mut after = before.clone();
        let yaw = augmentation.apply(&mut after);
        let (x0, y0) = (&before.x, before.y.as_ref().unwrap());
        let (x1, y1) = (&after.x, after.y.as_ref().unwrap());
        let n = before.length;
        for i in 0..n {
            for (d0, d1, first) in [(x0, x1, 0), (x0, x1, 3), (y0, y1, 0), (y0, y1, 3)] {
                let (u, v) = (vec_at(d0, n, first, i), vec_at(d1, n, first, i));
                assert!((u.norm() - v.norm()).abs() < 1e-4, "norm changed");
                assert!((u.z - v.z).abs() < 1e-6, "vertical changed");
                if u.xy().norm() > 0.1 {
                    let turned = (v.y.atan2(v.x) - u.y.atan2(u.x) - yaw).rem_euclid(TAU);
                    assert!(turned.min(TAU - turned) < 1e-4, "turned by another angle");
                }
            }
            // Relations between input and label triplets survive: specific force · velocity.
            let dot = |x: &[f32], y: &[f32]| vec_at(x, n, 0, i).dot(&vec_at(y, n, 0, i));
            assert!((dot(x0, y0) - dot(x1, y1)).abs() < 1e-3);
        }
        // a = dv/dt + g: the labels' central-difference derivative matches the rotated specific
        // force as well as it matched the original (the residual only turns).
        let residual = |x: &[f32], y: &[f32], i: usize| {
            let dv = (vec_at(y, n, 0, i + 1) - vec_at(y, n, 0, i - 1)) * (RECORDING_RATE_HZ / 2.0);
            vec_at(x, n, 0, i) - Vector3::new(0.0, 0.0, GRAVITY) - dv
        };
        for i in 2..n - 2 {
            let (r0, r1) = (residual(x0, y0, i), residual(x1, y1, i));
            assert!(r0.norm() < 0.05 && r1.norm() < 0.05, "{r0} {r1}");
            assert!((r0.norm() - r1.norm()).abs() < 2e-3);
        }
    }
}

#[test]
fn yaw_augmentation_is_seeded_and_uniform() {
    let window =
        &Window::from_recording(&recording(100, true), 0, &WindowConfig::test()).unwrap()[0];
    let draws = |seed| {
        let mut aug = YawAugmentation::new(seed);
        (0..4000)
            .map(|_| aug.apply(&mut window.clone()))
            .collect::<Vec<f64>>()
    };
    let (a, b, c) = (draws(3), draws(3), draws(4));
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert!(a.iter().all(|&y| (0.0..TAU).contains(&y)));
    // Four equal bins of [0, 2π): about 1000 each (binomial sd ≈ 27).
    for q in 0..4 {
        let count = a
            .iter()
            .filter(|&&y| (y / (TAU / 4.0)) as usize == q)
            .count();
        assert!((count as i64 - 1000).abs() < 150, "bin {q}: {count}");
    }
    // The same seed turns a window the same way.
    let (mut w1, mut w2) = (window.clone(), window.clone());
    YawAugmentation::new(9).apply(&mut w1);
    YawAugmentation::new(9).apply(&mut w2);
    assert_eq!(w1, w2);
}
