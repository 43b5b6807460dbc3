//! Shared fixtures: the RNG lock, and a small fixed set of windows from pdnav's simulator.

use std::sync::{Mutex, MutexGuard, OnceLock, PoisonError};

use burn::prelude::*;
use burn::tensor::TensorData;
use pdnav_baselines::ChannelOrder;
use pdnav_data::simulator::{simulate_dataset, writer, SimulationConfig};
use pdnav_data::windows::{Batch, Window, WindowConfig};

static GLOBAL_RNG: Mutex<()> = Mutex::new(());

/// Holds burn's global RNG, seeded with `seed`, until the guard drops (a test that failed
/// while holding it does not block the others).
pub fn seeded(seed: u64) -> MutexGuard<'static, ()> {
    let guard = GLOBAL_RNG.lock().unwrap_or_else(PoisonError::into_inner);
    Device::flex().seed(seed);
    guard
}

/// Windows of 100 samples at 100 Hz cut from 30 s of simulated walking (world frame,
/// gravity kept): `x` [acc, gyro] and `y` [velocity, angular velocity], each (size, 6, 100).
pub struct Windows {
    pub size: usize,
    pub length: usize,
    x: Vec<f32>,
    y: Vec<f32>,
}

/// Windows in the fixture.
pub const WINDOWS: usize = 16;

/// The fixture, simulated once per test binary.
pub fn simulated() -> &'static Windows {
    static WINDOWS_ONCE: OnceLock<Windows> = OnceLock::new();
    WINDOWS_ONCE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let sim = SimulationConfig {
            minutes: 0.5,
            sequence_minutes: 0.5,
            seed: 11,
            ..SimulationConfig::default()
        };
        let report = simulate_dataset(&sim, dir.path(), &mut |_| {}).unwrap();
        let path = writer::sequence_dir(dir.path(), &report.manifest.sequences[0].spec.name);
        let recording = pdnav_data::load(&path, None, &pdnav_data::LoadOptions::default()).unwrap();
        let windows = Window::from_recording(&recording, 0, &WindowConfig::train()).unwrap();
        let moving: Vec<&Window> = windows.iter().filter(|w| !w.is_at_rest()).collect();
        assert!(moving.len() >= WINDOWS, "{} moving windows", moving.len());
        let step = moving.len() / WINDOWS;
        let batch = Batch::from_windows(moving.into_iter().step_by(step).take(WINDOWS)).unwrap();
        Windows {
            size: batch.size,
            length: batch.length,
            x: batch.x,
            y: batch.y.unwrap(),
        }
    })
}

impl Windows {
    /// Channels `first..first + 3` of every window of `values`, as (size, 3, length).
    fn triplet(&self, values: &[f32], first: usize, device: &Device) -> Tensor<3> {
        let n = self.length;
        let data: Vec<f32> = values
            .chunks_exact(6 * n)
            .flat_map(|w| w[first * n..(first + 3) * n].iter().copied())
            .collect();
        Tensor::from_data(TensorData::new(data, [self.size, 3, n]), device)
    }

    /// The inputs in `order`.
    pub fn inputs(&self, order: ChannelOrder, device: &Device) -> Tensor<3> {
        let (acc, gyro) = (
            self.triplet(&self.x, 0, device),
            self.triplet(&self.x, 3, device),
        );
        match order {
            ChannelOrder::AccGyro => Tensor::cat(vec![acc, gyro], 1),
            ChannelOrder::GyroAcc => Tensor::cat(vec![gyro, acc], 1),
        }
    }

    pub fn velocity(&self, device: &Device) -> Tensor<3> {
        self.triplet(&self.y, 0, device)
    }

    pub fn angular_velocity(&self, device: &Device) -> Tensor<3> {
        self.triplet(&self.y, 3, device)
    }
}

/// A scalar tensor's value.
pub fn scalar(t: Tensor<1>) -> f64 {
    f64::from(t.into_scalar::<f32>())
}

/// A tensor's values.
pub fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().unwrap()
}

/// `Err` text of a result.
pub fn error<T>(r: pdnav_baselines::Result<T>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

/// A preset shrunk to test size along the same code path: a few channels and blocks, 1-s
/// windows at 100 Hz, dropout off (so the training loss is a function of the weights alone).
pub fn shrunk(preset: pdnav_baselines::BaselinePreset) -> pdnav_baselines::BaselineConfig {
    use pdnav_baselines::{Architecture, GlobalPositionMode, LossKind};
    let mut cfg = preset.config();
    cfg.name = format!("{}-test", cfg.name);
    cfg.input.rate_hz = 100.0;
    cfg.input.window = 100;
    match &mut cfg.network {
        Architecture::RoninResnet(c) | Architecture::Tlio(c) => {
            c.backbone.blocks = vec![1, 1];
            c.backbone.base_planes = 8;
            c.head.trans_planes = 8;
            c.head.fc_dim = 32;
            c.head.dropout = 0.0;
        }
        Architecture::RoninLstm(c) => {
            c.bilinear_features = 8;
            c.hidden = 16;
            c.layers = 2;
            c.dropout = 0.0;
        }
        Architecture::RoninTcn(c) => {
            c.channels = vec![8, 8, 8];
            c.dropout = 0.0;
        }
        Architecture::Ionet(c) => {
            c.hidden = 16;
            c.dropout = 0.0;
        }
        Architecture::Ionet6Dof(c) => {
            c.conv_channels = 8;
            c.hidden = 16;
            c.dropout = 0.0;
        }
        Architecture::Llio(c) => {
            c.features = 16;
            c.layers = 2;
            c.dropout = 0.0;
            c.regression_layers = 2;
            c.regression_dropout = 0.0;
        }
    }
    if let LossKind::GlobalPosition {
        mode: GlobalPositionMode::Part { history },
    } = &mut cfg.loss
    {
        *history = 20;
    }
    cfg.validate().unwrap();
    cfg
}
