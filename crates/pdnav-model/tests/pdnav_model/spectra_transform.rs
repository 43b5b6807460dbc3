//! STFT/iSTFT in the graph against torch/numpy goldens, the standardisation constants, and the UNet
//! layout on a hand-worked index example.

use burn::prelude::*;
use pdnav_model::spectra::{
    fold_spectrum, from_unet_output, split_unet_input, to_unet_input, to_unet_output,
    unfold_spectrum, SpectralCodec, Standardization, Stft, StftConfig,
};

use crate::golden_support::{floats, golden, tensor, values};

/// The torch/numpy STFT goldens (tests/fixtures/spectra).
const GOLDEN: &str = "spectra/stft_golden.json";

fn max_abs_diff(a: &[f32], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(&x, &y)| (x as f64 - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn paper_config_gives_16_bins_by_8_frames() {
    let c = StftConfig::paper();
    assert_eq!((c.n_fft, c.hop, c.samples, c.pad()), (30, 14, 100, 15));
    assert_eq!((c.bins(), c.frames()), (16, 8));
}

#[test]
fn stft_matches_torch_golden() {
    let device = Device::flex();
    let g = golden(GOLDEN);
    let stft = Stft::paper(&device).unwrap();
    let x = tensor(&floats(&g, "signal"), [2, 6, 100], &device);
    let spec = stft.forward(x).unwrap();
    assert_eq!(spec.dims(), [2, 6, 16, 8, 2]);
    let err = max_abs_diff(&values(spec), &floats(&g, "spectrum"));
    assert!(err < 1e-5, "STFT max |diff| {err}");
}

#[test]
fn istft_matches_torch_golden_for_an_arbitrary_spectrum() {
    let device = Device::flex();
    let g = golden(GOLDEN);
    let stft = Stft::paper(&device).unwrap();
    let s = tensor(&floats(&g, "any_spectrum"), [2, 6, 16, 8, 2], &device);
    let x = stft.inverse(s).unwrap();
    assert_eq!(x.dims(), [2, 6, 100]);
    let err = max_abs_diff(&values(x), &floats(&g, "istft_of_any_spectrum"));
    assert!(err < 1e-5, "iSTFT max |diff| {err}");
}

#[test]
fn agrees_with_the_core_signal_module() {
    // pdnav_core::signal::Stft is the project's f64-accumulating CPU reference.
    let device = Device::flex();
    let g = golden(GOLDEN);
    let core = pdnav_core::signal::Stft::paper();
    let stft = Stft::paper(&device).unwrap();

    let signal = floats(&g, "signal");
    let want: Vec<f64> = signal
        .chunks(100)
        .flat_map(|row| {
            let row: Vec<f32> = row.iter().map(|&v| v as f32).collect();
            core.forward(&row).unwrap().to_real_imag()
        })
        .map(f64::from)
        .collect();
    let got = values(stft.forward(tensor(&signal, [2, 6, 100], &device)).unwrap());
    let err = max_abs_diff(&got, &want);
    assert!(err < 1e-5, "STFT vs core max |diff| {err}");

    let any = floats(&g, "any_spectrum");
    let want: Vec<f64> = any
        .chunks(16 * 8 * 2)
        .flat_map(|block| {
            let block: Vec<f32> = block.iter().map(|&v| v as f32).collect();
            let s = pdnav_core::signal::Spectrum::from_real_imag(16, 8, &block).unwrap();
            core.inverse(&s, 100).unwrap()
        })
        .map(f64::from)
        .collect();
    let got = values(
        stft.inverse(tensor(&any, [2, 6, 16, 8, 2], &device))
            .unwrap(),
    );
    let err = max_abs_diff(&got, &want);
    assert!(err < 1e-5, "iSTFT vs core max |diff| {err}");
}

#[test]
fn round_trip_recovers_the_signal() {
    let device = Device::flex();
    let g = golden(GOLDEN);
    let stft = Stft::paper(&device).unwrap();
    let signal = floats(&g, "signal");
    let x = tensor(&signal, [2, 6, 100], &device);
    let back = stft.inverse(stft.forward(x).unwrap()).unwrap();
    let err = max_abs_diff(&values(back), &signal);
    assert!(err < 1e-5, "round trip max |diff| {err}");
}

#[test]
fn stft_of_a_constant_has_the_window_sum_in_the_dc_bin() {
    // Frames 1..=6 lie fully inside the signal: DC = Σ w = n_fft / 2 = 15 for a unit constant, and the
    // other bins vanish (the periodic Hann window's DFT is nonzero only at bins 0 and ±1).
    let device = Device::flex();
    let stft = Stft::paper(&device).unwrap();
    let spec = values(
        stft.forward(Tensor::<3>::ones([1, 1, 100], &device))
            .unwrap(),
    );
    let at = |bin: usize, frame: usize, part: usize| spec[(bin * 8 + frame) * 2 + part] as f64;
    for frame in 1..7 {
        assert!((at(0, frame, 0) - 15.0).abs() < 1e-5);
        assert!((at(1, frame, 0) + 7.5).abs() < 1e-5, "bin 1 of Hann = -N/4");
        for bin in 2..16 {
            assert!(at(bin, frame, 0).abs() < 1e-5 && at(bin, frame, 1).abs() < 1e-5);
        }
    }
}

#[test]
fn gradients_flow_through_istft() {
    // d<istft(S), c>/dS from torch autograd.
    let device = Device::flex().autodiff();
    let g = golden(GOLDEN);
    let stft = Stft::paper(&device).unwrap();
    let s = tensor(&floats(&g, "any_spectrum"), [2, 6, 16, 8, 2], &device).require_grad();
    let c = tensor(&floats(&g, "weights"), [2, 6, 100], &device);
    let loss = stft.inverse(s.clone()).unwrap().mul(c).sum();
    let grads = loss.backward();
    let grad = s.grad(&grads).expect("gradient reaches the spectrum");
    let err = max_abs_diff(&values(grad), &floats(&g, "grad_of_weighted_istft"));
    assert!(err < 1e-5, "gradient max |diff| {err}");
}

#[test]
fn gradients_flow_through_the_round_trip_to_the_signal() {
    // istft(stft(x)) = x, so d<istft(stft(x)), c>/dx = c.
    let device = Device::flex().autodiff();
    let g = golden(GOLDEN);
    let stft = Stft::paper(&device).unwrap();
    let x = tensor(&floats(&g, "signal"), [2, 6, 100], &device).require_grad();
    let weights = floats(&g, "weights");
    let c = tensor(&weights, [2, 6, 100], &device);
    let y = stft.inverse(stft.forward(x.clone()).unwrap()).unwrap();
    let grads = y.mul(c).sum().backward();
    let grad = values(x.grad(&grads).expect("gradient reaches the signal"));
    assert!(max_abs_diff(&grad, &weights) < 1e-5);
}

#[test]
fn wrong_shapes_are_errors_not_panics() {
    let device = Device::flex();
    let stft = Stft::paper(&device).unwrap();
    let err = stft
        .forward(Tensor::<3>::zeros([1, 6, 99], &device))
        .unwrap_err();
    assert!(err.to_string().contains("99"), "{err}");
    assert!(stft
        .inverse(Tensor::<5>::zeros([1, 6, 15, 8, 2], &device))
        .is_err());
    let bad = StftConfig {
        n_fft: 30,
        hop: 31,
        samples: 100,
    };
    assert!(Stft::new(bad, &device).is_err());
}

#[test]
fn standardization_from_the_data_side_keeps_its_divisors() {
    let data = pdnav_data::windows::Standardization {
        acc: 10.25,
        gyro: 3.5,
        vel: 8.0,
        ang_vel: 1.75,
    };
    let s = Standardization::from(data);
    assert_eq!([s.acc, s.gyro, s.vel, s.ang_vel], [10.25, 3.5, 8.0, 1.75]);
    // Both sides' paper divisors are the same numbers (the data side stores f32).
    let paper = Standardization::from(pdnav_data::windows::Standardization::paper());
    let model = Standardization::paper();
    for (d, m) in [
        (paper.acc, model.acc),
        (paper.gyro, model.gyro),
        (paper.vel, model.vel),
        (paper.ang_vel, model.ang_vel),
    ] {
        assert!((d - m).abs() < 1e-6 * m, "{d} vs {m}");
    }
}

#[test]
fn standardization_uses_the_authors_constants_on_re_and_im() {
    let s = Standardization::paper();
    assert!((s.acc - 28.911).abs() < 1e-3);
    assert!((s.gyro - 11.917).abs() < 1e-3);
    assert!((s.vel - 65.762).abs() < 1e-3);
    assert!((s.ang_vel - 14.014).abs() < 1e-3);

    let device = Device::flex();
    let x = Tensor::<5>::ones([1, 6, 16, 8, 2], &device);
    let n = values(s.normalize_imu(x.clone()).unwrap());
    let per_channel = 16 * 8 * 2;
    for c in 0..6 {
        let want = if c < 3 { 1.0 / s.acc } else { 1.0 / s.gyro };
        let block = &n[c * per_channel..(c + 1) * per_channel];
        assert!(
            block.iter().all(|&v| (v as f64 - want).abs() < 1e-7),
            "channel {c}"
        );
    }
    let t = values(s.normalize_target(x.clone()).unwrap());
    assert!((t[0] as f64 - 1.0 / s.vel).abs() < 1e-7);
    assert!((t[5 * per_channel + 1] as f64 - 1.0 / s.ang_vel).abs() < 1e-7);
    let back = values(
        s.denormalize_target(s.normalize_target(x).unwrap())
            .unwrap(),
    );
    assert!(back.iter().all(|&v| (v - 1.0).abs() < 1e-6));
    assert!(s
        .normalize_imu(Tensor::<3>::zeros([1, 5, 100], &device))
        .is_err());
}

#[test]
fn codec_denormalises_before_the_istft() {
    let device = Device::flex();
    let g = golden(GOLDEN);
    let codec = SpectralCodec::paper(&device).unwrap();
    // The bases are graph constants, not trainable parameters.
    assert_eq!(burn::module::Module::num_params(&codec), 0);
    let s = Standardization::paper();
    let signal = floats(&g, "signal");
    let x = tensor(&signal, [2, 6, 100], &device);
    // Normalised target spectrum = golden spectrum / (vel | ang_vel) per channel.
    let spec = values(codec.target_spectrum(x.clone()).unwrap());
    let golden_spec = floats(&g, "spectrum");
    let per_channel = 16 * 8 * 2;
    for (i, (&got, &want)) in spec.iter().zip(&golden_spec).enumerate() {
        let c = (i / per_channel) % 6;
        let k = if c < 3 { s.vel } else { s.ang_vel };
        assert!((got as f64 - want / k).abs() < 1e-6, "index {i}");
    }
    let back = codec
        .target_time(codec.target_spectrum(x.clone()).unwrap())
        .unwrap();
    assert!(max_abs_diff(&values(back), &signal) < 1e-5);
    let imu_back = codec.imu_time(codec.imu_spectrum(x).unwrap()).unwrap();
    assert!(max_abs_diff(&values(imu_back), &signal) < 1e-5);
}

/// Value encoding the index of a `(B, 6, 16, 8, 2)` element: `1000·c + 10·f + t + 0.5·I`, plus
/// `10000·tensor` to tell the noisy target (0) from the IMU spectrum (1).
fn encoded(which: usize, c: usize, f: usize, t: usize, i: usize) -> f32 {
    (10000 * which + 1000 * c + 10 * f + t) as f32 + 0.5 * i as f32
}

fn index_tensor(which: usize, device: &Device) -> Tensor<5> {
    let mut v = Vec::with_capacity(6 * 16 * 8 * 2);
    for c in 0..6 {
        for f in 0..16 {
            for t in 0..8 {
                for i in 0..2 {
                    v.push(encoded(which, c, f, t, i));
                }
            }
        }
    }
    Tensor::from_data(TensorData::new(v, [1, 6, 16, 8, 2]), device)
}

#[test]
fn unet_input_layout_hand_worked_example() {
    let device = Device::flex();
    let target = index_tensor(0, &device);
    let imu = index_tensor(1, &device);
    let x = to_unet_input(target.clone(), imu.clone()).unwrap();
    assert_eq!(x.dims(), [1, 24, 8, 4, 4]);
    let v = values(x.clone());
    let at = |ch: usize, t: usize, f1: usize, f2: usize| v[((ch * 8 + t) * 4 + f1) * 4 + f2];
    // Worked by hand from "b c (f1 f2) t I -> b (c I) t f1 f2":
    // target c=0, f=0, t=0, re -> channel 0, frame 0, pixel (0, 0).
    assert_eq!(at(0, 0, 0, 0), encoded(0, 0, 0, 0, 0));
    // target c=0, f=0, t=0, im -> channel 1.
    assert_eq!(at(1, 0, 0, 0), encoded(0, 0, 0, 0, 1));
    // target c=2, f=7 (= 4·1 + 3), t=5, im -> channel 2·2+1 = 5, frame 5, pixel (1, 3).
    assert_eq!(at(5, 5, 1, 3), encoded(0, 2, 7, 5, 1));
    // target c=5, f=15, t=7, re -> channel 10, frame 7, pixel (3, 3).
    assert_eq!(at(10, 7, 3, 3), encoded(0, 5, 15, 7, 0));
    // IMU c=0, f=4, t=2, re -> channel 12 (IMU comes after the 6·2 target channels), pixel (1, 0).
    assert_eq!(at(12, 2, 1, 0), encoded(1, 0, 4, 2, 0));
    // IMU c=4, f=9 (= 4·2 + 1), t=3, im -> channel 12 + 9 = 21, pixel (2, 1).
    assert_eq!(at(21, 3, 2, 1), encoded(1, 4, 9, 3, 1));
    // Every element, by the formula.
    for which in 0..2 {
        for c in 0..6 {
            for f in 0..16 {
                for t in 0..8 {
                    for i in 0..2 {
                        let ch = 12 * which + 2 * c + i;
                        assert_eq!(at(ch, t, f / 4, f % 4), encoded(which, c, f, t, i));
                    }
                }
            }
        }
    }
    // And back.
    let (t_back, imu_back) = split_unet_input(x).unwrap();
    assert_eq!(values(t_back), values(target));
    assert_eq!(values(imu_back), values(imu));
}

#[test]
fn unet_output_layout_round_trips() {
    let device = Device::flex();
    let target = index_tensor(0, &device);
    let y = to_unet_output(target.clone()).unwrap();
    assert_eq!(y.dims(), [1, 12, 8, 4, 4]);
    let v = values(y.clone());
    // c=3, f=14 (= 4·3 + 2), t=6, im -> channel 7, frame 6, pixel (3, 2).
    assert_eq!(v[((7 * 8 + 6) * 4 + 3) * 4 + 2], encoded(0, 3, 14, 6, 1));
    assert_eq!(values(from_unet_output(y).unwrap()), values(target.clone()));
    assert_eq!(
        values(unfold_spectrum(fold_spectrum(target.clone()).unwrap()).unwrap()),
        values(target)
    );
}

#[test]
fn layout_rejects_wrong_shapes() {
    let device = Device::flex();
    let ok = Tensor::<5>::zeros([2, 6, 16, 8, 2], &device);
    let short = Tensor::<5>::zeros([1, 6, 16, 8, 2], &device);
    assert!(to_unet_input(ok.clone(), short).is_err());
    assert!(from_unet_output(Tensor::<5>::zeros([2, 24, 8, 4, 4], &device)).is_err());
    assert!(split_unet_input(Tensor::<5>::zeros([2, 12, 8, 4, 4], &device)).is_err());
    assert!(fold_spectrum(Tensor::<5>::zeros([2, 6, 15, 8, 2], &device)).is_err());
}
