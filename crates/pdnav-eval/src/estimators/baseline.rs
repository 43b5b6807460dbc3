//! Any baseline of `pdnav-baselines` (IoNet, RoNIN ResNet/LSTM/TCN, TLIO, LLIO, upstream or PD
//! port) as an estimator: the model folder's network run on the recording at its preset's rate,
//! channel order and frame, its outputs turned into motion as the configuration's
//! [`Trajectory`] says, so that nothing downstream knows which preset ran.
//!
//! Windows are cut from the recording's 100 Hz series, [`InputView::source_window`] samples
//! each, the preset's test stride apart, the last one aligned to the recording's end so that
//! every sample is covered ([`Tiling::Cover`]); [`InputView`] resamples them to the network's
//! rate and channel order. A preset without a test stride (upstream RoNIN LSTM/TCN) runs once
//! over the whole recording instead. Per trajectory:
//!
//! * `Impulse` and `Filter`: one displacement per window (the harness's stitching lays them
//!   out), with the covariance diag(e^{2·max(u, −4)}) where the network predicts a log σ u
//!   (TLIO's measurement noise). Where windows do not overlap (the PD ports) the end-aligned
//!   last one keeps only the samples the others leave, its displacement scaled to them, so that
//!   impulse stitching still applies. `Filter` is the network-only trajectory; the EKF that takes
//!   these displacements as measurements is [`super::EkfEstimator`], for which every network with
//!   a log σ measures filter windows ([`WindowMeasurer`]).
//! * `Velocity` (RoNIN ResNet): each window's mean horizontal velocity, stamped at the window's
//!   centre (or start) and linearly interpolated to every sample.
//! * `Polar` (IONet): the chords (Δl, Δψ) integrated (Eq. 17) from the ground truth's heading
//!   where the recording has ground truth (IONet's initial pose), else from heading 0 (along x);
//!   the half windows at either end, which no chord reaches, hold the nearest chord's velocity.
//! * `Dense`: the per-sample velocities at 100 Hz, the new samples of each window joined (or the
//!   one pass); a horizontal model's z is 0.
//!
//! No angular velocity is predicted except by the 6-DoF IoNet (`ionet-pd`): its window
//! quaternion becomes the window's mean world-frame angular velocity, spread over the samples its
//! displacement stands for (none when the model was trained on PD's buggy quaternions).
//!
//! Velocities and displacements stay in the recording's world frame, the frame the network saw.

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::prelude::*;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use pdnav_baselines::{
    load_baseline, Baseline, BaselineConfig, BaselineOutput, InputFrame, InputView, LossKind,
    Stamp, TargetKind, Trajectory, IMU_CHANNELS,
};
use pdnav_core::signal::resample_linear;
use pdnav_data::windows::{Tiling, WindowConfig, WindowFrame};
use pdnav_data::{Recording, RECORDING_RATE_HZ};
use pdnav_filter::{LocalWindow, Measurement, MeasurementSource};
use pdnav_model::model_folder::{resolve_model_dir, TrainingInfo, CONFIG_FILE};

use crate::estimator::{
    DenseMotion, EstimatorInfo, MeasureRequest, Motion, MotionEstimator, PredictRequest,
    Prediction, WindowDisplacement, WindowMeasurer, WindowSource,
};
use crate::{Error, Result};

/// TLIO's filter floor on the log σ before it becomes a measurement covariance (§6.5 of
/// `baselines.md`; the loss's floor is lower).
pub const FILTER_MIN_LOG_STD: f64 = -4.0;

/// A trained baseline ready to predict.
#[derive(Debug)]
pub struct BaselineEstimator {
    pub dir: PathBuf,
    pub config: BaselineConfig,
    pub model: Baseline,
    pub training: Option<TrainingInfo>,
    view: InputView,
    layout: Layout,
    plan: Plan,
    info: EstimatorInfo,
    flops: f64,
    device: Device,
}

/// Where a preset's windows lie on the recording's 100 Hz clock.
#[derive(Debug, Clone, Copy)]
struct Layout {
    /// Samples cut per window: enough to interpolate its last network sample.
    cut: usize,
    /// Samples a window lasts (its network samples ÷ rate): what its value stands for.
    span: usize,
    /// Samples between window starts; `None`: one pass over the whole recording.
    stride: Option<usize>,
    /// Recording samples per network sample.
    ratio: f64,
}

impl Layout {
    fn new(config: &BaselineConfig, view: &InputView) -> Layout {
        let ratio = RECORDING_RATE_HZ / config.input.rate_hz;
        let samples = |network: usize| ((network as f64 * ratio).round() as usize).max(1);
        Layout {
            cut: view.source_window(),
            span: samples(config.input.window),
            stride: config.input.test_stride.map(samples),
            ratio,
        }
    }
}

/// How the outputs become motion, resolved from the configuration once.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Plan {
    /// One displacement per window (`Impulse`, `Filter`).
    Displacements,
    /// A mean velocity per window, stamped `offset` samples after the window's start.
    Velocity {
        offset: f64,
    },
    /// IONet's chords: the first starts `first` samples into its window, each lasts `chord`
    /// samples (the test stride, so that they follow one another).
    Polar {
        first: usize,
        chord: usize,
    },
    Dense {
        drop_first: bool,
    },
}

/// One window's output, read back: the window value (the pose's displacement, or a dense
/// `dims × T` series, row-major), its log σ, and the pose's quaternion (w, x, y, z).
#[derive(Debug)]
struct Row {
    value: Vec<f64>,
    log_std: Option<Vec<f64>>,
    rotation: Option<Vec<f64>>,
}

impl BaselineEstimator {
    /// Loads a baseline model folder, or the best (else last) checkpoint of a training run
    /// folder, in inference mode on the CPU; its `training.json` is optional.
    pub fn load(path: &Path) -> Result<BaselineEstimator> {
        let dir = resolve_model_dir(path)?;
        let device = Device::flex();
        let (config, model) = load_baseline(&dir, &device)?;
        let training = TrainingInfo::read(&dir)?;
        BaselineEstimator::new(dir, config, model.valid(), training, device)
    }

    /// Wraps a model in memory (`dir` names its folder in errors and settings). Fails, naming
    /// the folder's `config.json`, when the trajectory does not fit the target, stride or frame.
    pub fn new(
        dir: PathBuf,
        config: BaselineConfig,
        model: Baseline,
        training: Option<TrainingInfo>,
        device: Device,
    ) -> Result<BaselineEstimator> {
        let view = InputView::new(&config.input, RECORDING_RATE_HZ)?;
        let layout = Layout::new(&config, &view);
        let plan = plan(&config, &layout).map_err(|problem| {
            pdnav_core::Error::file(
                &dir.join(CONFIG_FILE),
                format!("baseline '{}': {problem}", config.name),
            )
        })?;
        let flops = config.window_flops()? as f64;
        let counts = model.parameter_counts();
        let input = &config.input;
        let test_stride = input.test_stride.map_or_else(
            || "none (one pass over the recording)".to_string(),
            |s| format!("{s} samples"),
        );
        let info = EstimatorInfo {
            name: config.name.clone(),
            reference: false,
            parameters: vec![
                ("network".into(), counts.network as u64),
                ("loss".into(), counts.loss as u64),
            ],
            frame: WindowFrame::World,
            orientation: training.as_ref().and_then(|i| i.orientation),
            default_steps: None,
            conditioned: false,
            trained_on: training
                .as_ref()
                .map(|i| i.datasets.clone())
                .unwrap_or_default(),
            settings: vec![
                ("model folder".into(), dir.display().to_string()),
                ("preset".into(), config.name.clone()),
                ("rate".into(), format!("{} Hz", input.rate_hz)),
                ("window".into(), format!("{} samples", input.window)),
                ("test stride".into(), test_stride),
                ("input frame".into(), frame_name(input.frame).into()),
                ("trajectory".into(), trajectory_name(config.trajectory)),
            ],
        };
        Ok(BaselineEstimator {
            dir,
            config,
            model,
            training,
            view,
            layout,
            plan,
            info,
            flops,
            device,
        })
    }

    /// The specific force and angular rate the network reads. `World` and `LocalGravityAligned`
    /// both read the world frame: TLIO's local frame is the world frame turned by a yaw per
    /// window, and the window-level networks were trained with a random yaw, so the world frame
    /// serves them and gives the network-only trajectory in the recording's frame directly.
    fn series<'a>(&self, r: &'a Recording) -> [&'a [Vector3<f64>]; 2] {
        match self.config.input.frame {
            InputFrame::World | InputFrame::LocalGravityAligned => {
                [&r.specific_force_world, &r.angular_rate_world]
            }
            InputFrame::Body => [&r.specific_force_device, &r.angular_rate_device],
        }
    }

    /// The network on `len` recording samples from each of `starts` (`samples` network samples
    /// each), `batch` windows per pass; every output must be finite.
    fn run(
        &self,
        recording: &Recording,
        starts: &[usize],
        (len, samples): (usize, usize),
        batch: usize,
    ) -> Result<Vec<Row>> {
        let mut rows = Vec::with_capacity(starts.len());
        for chunk in starts.chunks(batch.max(1)) {
            let mut data = Vec::with_capacity(chunk.len() * IMU_CHANNELS * len);
            for &s in chunk {
                for series in self.series(recording) {
                    for axis in 0..3 {
                        data.extend(series[s..s + len].iter().map(|v| v[axis] as f32));
                    }
                }
            }
            let x = self
                .view
                .imu(&data, chunk.len(), len, samples, &self.device)?;
            rows.extend(read(self.model.forward(x)?)?);
        }
        for (row, start) in rows.iter().zip(starts) {
            let mut values = row.value.iter().chain(row.log_std.iter().flatten());
            if !values.all(|v| v.is_finite())
                || !row.rotation.iter().flatten().all(|v| v.is_finite())
            {
                return Err(Error::invalid(format!(
                    "{}: the network's output for the window at sample {start} of {} is not \
                     finite",
                    self.config.name, recording.metadata.sequence
                )));
            }
        }
        Ok(rows)
    }

    /// The window starts (every sample covered), or `None` for the whole-recording pass.
    fn starts(&self, recording: &Recording) -> Result<Option<Vec<usize>>> {
        let Some(stride) = self.layout.stride else {
            return Ok(None);
        };
        let config = WindowConfig {
            length: self.layout.cut,
            stride,
            tiling: Tiling::Cover,
        };
        let tiles = config.tiles(recording.len()).map_err(|e| {
            Error::invalid(format!(
                "{}: recording {}: {e}",
                self.config.name, recording.metadata.sequence
            ))
        })?;
        let mut starts: Vec<usize> = tiles.iter().map(|t| t.start).collect();
        if matches!(self.plan, Plan::Polar { .. }) {
            // IONet's chords follow one another; the end-aligned window's would not.
            starts.retain(|s| s % stride == 0);
        }
        Ok(Some(starts))
    }

    /// One displacement per window, and the pose network's angular velocity.
    fn displacement_motion(&self, recording: &Recording, starts: &[usize], rows: &[Row]) -> Motion {
        let n = recording.len();
        let Layout { span, stride, .. } = self.layout;
        let values: Vec<(Vector3<f64>, Option<Vector3<f64>>)> = rows
            .iter()
            .map(|r| (vector(&r.value), r.log_std.as_deref().map(vector)))
            .collect();
        let windows = displacements(n, starts, span, stride.is_some_and(|s| s < span), &values);
        // PD's buggy quaternion target is no rotation: it gives no angular velocity.
        let physical = matches!(
            self.config.target,
            TargetKind::DisplacementRotation { pd_quat_bug: false }
        );
        let rates: Option<Vec<Vector3<f64>>> = rows
            .iter()
            .map(|r| {
                let q = r.rotation.as_deref().filter(|_| physical)?;
                Some(rotation_rate(q, span as f64 / RECORDING_RATE_HZ))
            })
            .collect();
        Motion::Displacements {
            t: recording.t.clone(),
            angular_velocity: rates.map(|w| spread(n, &windows, &w)),
            windows,
        }
    }

    /// A dense network's `dims × samples` rows as one velocity per recording sample: each
    /// window's output at 100 Hz, of which only the samples no earlier window covered are kept.
    fn dense_velocity(
        &self,
        n: usize,
        starts: &[usize],
        (len, samples): (usize, usize),
        rows: &[Row],
    ) -> Result<Vec<Vector3<f64>>> {
        let mut velocity = vec![Vector3::zeros(); n];
        let mut covered = 0;
        for (&start, row) in starts.iter().zip(rows) {
            let series =
                at_recording_rate(&dense_series(&row.value, samples), len, self.layout.ratio)?;
            let new = covered.max(start);
            velocity[new..start + len].copy_from_slice(&series[new - start..]);
            covered = start + len;
        }
        Ok(velocity)
    }
}

impl MotionEstimator for BaselineEstimator {
    fn info(&self) -> &EstimatorInfo {
        &self.info
    }

    fn predict(&self, recording: &Recording, request: &PredictRequest) -> Result<Prediction> {
        let n = recording.len();
        let (starts, shape, batch) = match self.starts(recording)? {
            Some(starts) => (starts, (self.layout.cut, self.view.window), request.batch),
            None => (vec![0], (n, self.view.samples_in(n)), 1),
        };
        let rows = self.run(recording, &starts, shape, batch)?;
        let dense = |velocity| {
            Motion::Dense(DenseMotion {
                t: recording.t.clone(),
                velocity,
                angular_velocity: None,
            })
        };
        let motion = match self.plan {
            Plan::Displacements => self.displacement_motion(recording, &starts, &rows),
            Plan::Velocity { offset } => {
                let knots: Vec<(f64, Vector3<f64>)> = starts
                    .iter()
                    .zip(&rows)
                    .map(|(&s, r)| (s as f64 + offset, Vector3::new(r.value[0], r.value[1], 0.0)))
                    .collect();
                dense(interpolate(n, &knots)?)
            }
            Plan::Polar { first, chord } => {
                let steps: Vec<[f64; 2]> = rows.iter().map(|r| [r.value[0], r.value[1]]).collect();
                let heading = initial_heading(recording, first, chord);
                dense(polar_velocity(n, first, chord, &steps, heading))
            }
            Plan::Dense { drop_first } => {
                let mut velocity = self.dense_velocity(n, &starts, shape, &rows)?;
                if drop_first && n > 1 {
                    // RoNIN drops the first prediction (the zero state's): the next one is held.
                    velocity[0] = velocity[1];
                }
                dense(velocity)
            }
        };
        Ok(Prediction {
            motion,
            prompt: None,
            steps: None,
            windows: rows.len(),
            diagnostics: Vec::new(),
        })
    }

    fn flops_per_window(&self, _steps: Option<usize>) -> Option<f64> {
        Some(self.flops)
    }

    /// One untimed pass warms caches and allocators; batch 1 is timed over five passes.
    fn milliseconds_per_window(&self, batch: usize, _: &PredictRequest) -> Result<Option<f64>> {
        let batch = batch.max(1);
        let x = Tensor::<3>::random(
            [batch, IMU_CHANNELS, self.view.window],
            burn::tensor::Distribution::Normal(0.0, 1.0),
            &self.device,
        );
        read(self.model.forward(x.clone())?)?;
        let repeats = if batch == 1 { 5 } else { 1 };
        let started = Instant::now();
        for _ in 0..repeats {
            read(self.model.forward(x.clone())?)?;
        }
        Ok(Some(
            started.elapsed().as_secs_f64() * 1e3 / (repeats * batch) as f64,
        ))
    }

    /// The test stride at 100 Hz; for a whole-sequence pass, the span of the window timed.
    fn samples_per_window(&self) -> usize {
        self.layout.stride.unwrap_or(self.layout.span)
    }

    /// Networks trained with TLIO's Gaussian NLL on the window displacement: TLIO, LLIO and
    /// TLIO's PD port.
    fn measurer(&self) -> Option<&dyn WindowMeasurer> {
        let sigma_head = matches!(self.config.loss, LossKind::GaussianNll { .. });
        (sigma_head && self.config.target == TargetKind::Displacement)
            .then_some(self as &dyn WindowMeasurer)
    }
}

impl WindowMeasurer for BaselineEstimator {
    fn measurement(&self, _: &MeasureRequest) -> String {
        "the network's displacement, covariance diag(e^{2·max(u, −4)}) from its log σ u".into()
    }

    fn source<'a>(&'a self, _: &'a Recording, _: &MeasureRequest) -> Result<WindowSource<'a>> {
        Ok(WindowSource {
            source: Box::new(BaselineWindows(self)),
            prompt: None,
            steps: None,
        })
    }
}

/// A σ-head network measuring filter windows: the local window is gravity-aligned with some yaw,
/// TLIO's input frame, and the world frame turned about z for the random-yaw PD port.
struct BaselineWindows<'a>(&'a BaselineEstimator);

impl BaselineWindows<'_> {
    /// The window resampled by [`InputView`]; where the network's window ends after the
    /// filter's last sample (TLIO's 200 samples at 200 Hz end 5 ms after 100 at 100 Hz) that
    /// sample is held.
    fn measure_window(&self, window: &LocalWindow) -> Result<Measurement> {
        let estimator = self.0;
        let (view, n) = (&estimator.view, window.len());
        let cut = view.source_window();
        let mut data = Vec::with_capacity(IMU_CHANNELS * cut);
        for series in [&window.acc, &window.gyro] {
            let held: Vec<&Vector3<f64>> = (0..cut).map(|k| &series[k.min(n - 1)]).collect();
            for axis in 0..3 {
                data.extend(held.iter().map(|v| v[axis] as f32));
            }
        }
        let x = view.imu(&data, 1, cut, view.window, &estimator.device)?;
        let row = read(estimator.model.forward(x)?)?
            .pop()
            .ok_or_else(|| Error::invalid("the network gave no output for a window"))?;
        let u = row.log_std.as_deref().map(vector).ok_or_else(|| {
            Error::invalid(format!(
                "{}: the network gave no log σ",
                estimator.config.name
            ))
        })?;
        let d = vector(&row.value);
        if !d.iter().chain(u.iter()).all(|v| v.is_finite()) {
            return Err(Error::invalid(format!(
                "{}: the network's output for the window at {} s is not finite",
                estimator.config.name, window.t_i
            )));
        }
        Ok(Measurement {
            displacement: d,
            covariance: log_std_covariance(&u),
        })
    }
}

impl MeasurementSource for BaselineWindows<'_> {
    /// The window the network was trained on.
    fn window_seconds(&self) -> f64 {
        let input = &self.0.config.input;
        input.window as f64 / input.rate_hz
    }

    fn sample_rate_hz(&self) -> f64 {
        self.0.view.source_rate_hz
    }

    fn measure(&mut self, window: &LocalWindow) -> pdnav_filter::Result<Option<Measurement>> {
        self.measure_window(window)
            .map(Some)
            .map_err(pdnav_filter::Error::measurement_source)
    }
}

/// How `config`'s outputs become motion, or why its trajectory does not fit the rest.
fn plan(config: &BaselineConfig, layout: &Layout) -> std::result::Result<Plan, String> {
    let input = &config.input;
    if input.frame == InputFrame::Body && config.trajectory != Trajectory::Polar {
        return Err(
            "a body-frame network's displacements and velocities are in no fixed frame: only \
             IONet's polar chords (which need no frame) can be evaluated from body-frame input"
                .into(),
        );
    }
    let windowed = |plan: Plan| match layout.stride {
        Some(_) => Ok(plan),
        None => Err(format!(
            "the {} trajectory is one value per window and needs input.test_stride",
            trajectory_name(config.trajectory)
        )),
    };
    match (config.trajectory, config.target) {
        (
            Trajectory::Impulse | Trajectory::Filter,
            TargetKind::Displacement | TargetKind::DisplacementRotation { .. },
        ) => windowed(Plan::Displacements),
        (Trajectory::Velocity { stamp }, TargetKind::MeanHorizontalVelocity) => {
            windowed(Plan::Velocity {
                offset: match stamp {
                    Stamp::Centre => input.window as f64 * layout.ratio / 2.0,
                    Stamp::Start => 0.0,
                },
            })
        }
        (Trajectory::Polar, TargetKind::Polar { stride }) => match layout.stride {
            Some(chord) if input.test_stride == Some(stride) => Ok(Plan::Polar {
                first: (((input.window / 2).saturating_sub(stride / 2)) as f64 * layout.ratio)
                    .round() as usize,
                chord,
            }),
            _ => Err(format!(
                "IONet's chords must follow one another: input.test_stride must be the polar \
                 stride {stride}, got {}",
                input.test_stride.map_or("none".into(), |s| s.to_string())
            )),
        },
        (Trajectory::Dense { drop_first }, TargetKind::DenseVelocity { .. }) => {
            Ok(Plan::Dense { drop_first })
        }
        (trajectory, target) => Err(format!(
            "the {} trajectory does not apply to the target {target:?}",
            trajectory_name(trajectory)
        )),
    }
}

fn frame_name(frame: InputFrame) -> &'static str {
    match frame {
        InputFrame::Body => "body (device)",
        InputFrame::World => "world",
        InputFrame::LocalGravityAligned => {
            "local gravity-aligned (world frame, random-yaw trained)"
        }
    }
}

fn trajectory_name(trajectory: Trajectory) -> String {
    match trajectory {
        Trajectory::Impulse => "window displacements".into(),
        Trajectory::Filter => "window displacements with covariance (network only, no EKF)".into(),
        Trajectory::Velocity { stamp } => format!(
            "mean velocity stamped at the window {}",
            match stamp {
                Stamp::Centre => "centre",
                Stamp::Start => "start",
            }
        ),
        Trajectory::Polar => "polar chords (IONet)".into(),
        Trajectory::Dense { drop_first: false } => "dense velocity".into(),
        Trajectory::Dense { drop_first: true } => "dense velocity, first sample dropped".into(),
    }
}

/// The rows of a network output (one per window).
fn read(output: BaselineOutput) -> Result<Vec<Row>> {
    let row = |value, log_std, rotation| Row {
        value,
        log_std,
        rotation,
    };
    Ok(match output {
        BaselineOutput::Window { value, log_std } => {
            let mut log_std = log_std.map(rows).transpose()?.map(Vec::into_iter);
            rows(value)?
                .into_iter()
                .map(|v| row(v, log_std.as_mut().and_then(Iterator::next), None))
                .collect()
        }
        BaselineOutput::Pose {
            displacement,
            rotation,
        } => rows(displacement)?
            .into_iter()
            .zip(rows(rotation)?)
            .map(|(d, q)| row(d, None, Some(q)))
            .collect(),
        BaselineOutput::Dense(series) => rows(series)?
            .into_iter()
            .map(|v| row(v, None, None))
            .collect(),
    })
}

/// A batch-first tensor as one row of values per batch element.
fn rows<const D: usize>(t: Tensor<D>) -> Result<Vec<Vec<f64>>> {
    let batch = t.dims()[0].max(1);
    let values: Vec<f32> = t
        .into_data()
        .try_to_vec::<f32>()
        .map_err(|e| Error::invalid(format!("reading a baseline's output: {e:?}")))?;
    Ok(values
        .chunks_exact((values.len() / batch).max(1))
        .map(|r| r.iter().map(|&v| f64::from(v)).collect())
        .collect())
}

/// A 3-D window value (its configuration validated it as one) as a vector.
fn vector(v: &[f64]) -> Vector3<f64> {
    Vector3::from_column_slice(&v[..3])
}

/// A `dims × samples` row-major series as one vector per sample (z = 0 for a horizontal one).
fn dense_series(values: &[f64], samples: usize) -> Vec<Vector3<f64>> {
    let dims = values.len() / samples;
    (0..samples)
        .map(|k| {
            Vector3::from_fn(|c, _| {
                if c < dims {
                    values[c * samples + k]
                } else {
                    0.0
                }
            })
        })
        .collect()
}

/// A network-rate series (`ratio` recording samples per network sample) at `len` recording
/// samples from its first: linear interpolation, the last network sample held past its end.
fn at_recording_rate(series: &[Vector3<f64>], len: usize, ratio: f64) -> Result<Vec<Vector3<f64>>> {
    let t: Vec<f64> = (0..series.len()).map(|k| k as f64).collect();
    let last = (series.len() - 1) as f64;
    let at: Vec<f64> = (0..len).map(|j| (j as f64 / ratio).min(last)).collect();
    Ok(resample_linear(&t, series, &at)?)
}

/// Values stamped at increasing (fractional) sample positions, linearly interpolated to the
/// `n` samples and held before the first stamp and after the last.
fn interpolate(n: usize, knots: &[(f64, Vector3<f64>)]) -> Result<Vec<Vector3<f64>>> {
    let (t, values): (Vec<f64>, Vec<Vector3<f64>>) = knots.iter().copied().unzip();
    let (first, last) = (t[0], t[t.len() - 1]);
    let at: Vec<f64> = (0..n).map(|i| (i as f64).clamp(first, last)).collect();
    Ok(resample_linear(&t, &values, &at)?)
}

/// One displacement per window from its network value `d` (m over `span` samples) and log σ.
/// Each window stands for `span` samples from its start (the last one for the rest of the
/// recording) at its mean velocity d / span. Windows that do not `overlap` keep only the
/// samples no earlier window stands for, so the end-aligned last one adds just the tail (its
/// displacement scaled to it) and impulse stitching still applies. The covariance is
/// diag(e^{2·max(u, −4)}), scaled by the square of the displacement's scale.
fn displacements(
    n: usize,
    starts: &[usize],
    span: usize,
    overlap: bool,
    values: &[(Vector3<f64>, Option<Vector3<f64>>)],
) -> Vec<WindowDisplacement> {
    let mut covered = 0;
    let mut windows = Vec::with_capacity(starts.len());
    for (k, (&start, (d, log_std))) in starts.iter().zip(values).enumerate() {
        let end = if k + 1 == starts.len() {
            n
        } else {
            (start + span).min(n)
        };
        let begin = if overlap { start } else { start.max(covered) };
        covered = end;
        if begin >= end {
            continue;
        }
        let scale = (end - begin) as f64 / span as f64;
        windows.push(WindowDisplacement {
            start: begin,
            end,
            displacement: d * scale,
            covariance: log_std.map(|u| log_std_covariance(&u) * scale.powi(2)),
        });
    }
    windows
}

/// TLIO's measurement covariance diag(e^{2·max(u, −4)}) of a log σ `u`.
fn log_std_covariance(u: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_diagonal(&u.map(|u| (2.0 * u.max(FILTER_MIN_LOG_STD)).exp()))
}

/// The constant world-frame angular velocity that turns by the (unnormalised) quaternion
/// w, x, y, z in `seconds`: its rotation vector ÷ time (none for a zero quaternion).
fn rotation_rate(q: &[f64], seconds: f64) -> Vector3<f64> {
    let q = Quaternion::new(q[0], q[1], q[2], q[3]);
    if q.norm() == 0.0 {
        return Vector3::zeros();
    }
    UnitQuaternion::from_quaternion(q).scaled_axis() / seconds
}

/// Per-window rates spread over their windows' samples, overlaps averaged (zero where none).
fn spread(n: usize, windows: &[WindowDisplacement], rates: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut sum = vec![Vector3::zeros(); n];
    let mut count = vec![0usize; n];
    for (w, rate) in windows.iter().zip(rates) {
        for i in w.start..w.end {
            sum[i] += rate;
            count[i] += 1;
        }
    }
    sum.into_iter()
        .zip(count)
        .map(|(s, c)| s / c.max(1) as f64)
        .collect()
}

/// ψ₋₁, the heading IONet's first chord turns from: that of the ground truth's displacement
/// over the chord before it (samples `first − chord .. first`) in the recording's world frame,
/// so that a perfect network retraces the ground truth; 0 (along x) without ground truth.
fn initial_heading(recording: &Recording, first: usize, chord: usize) -> f64 {
    let Some(labels) = recording.labels_in_input_frame() else {
        return 0.0;
    };
    let before: Vector3<f64> = labels.velocity[first.saturating_sub(chord)..first]
        .iter()
        .sum();
    before.y.atan2(before.x)
}

/// IONet's trajectory (Eq. 17) as velocities: ψ_k = ψ_{k−1} + Δψ_k from ψ₋₁ = `heading`, and
/// chord k, samples `first + k·chord` on, moves Δl_k along ψ_k in its `chord` samples. The
/// samples before the first chord and after the last (half a window each, which no chord
/// reaches) hold the nearest chord's velocity.
fn polar_velocity(
    n: usize,
    first: usize,
    chord: usize,
    steps: &[[f64; 2]],
    heading: f64,
) -> Vec<Vector3<f64>> {
    let mut psi = heading;
    let chords: Vec<Vector3<f64>> = steps
        .iter()
        .map(|&[length, turn]| {
            psi += turn;
            Vector3::new(psi.cos(), psi.sin(), 0.0) * length * RECORDING_RATE_HZ / chord as f64
        })
        .collect();
    (0..n)
        .map(|i| {
            let k = (i.saturating_sub(first) / chord).min(chords.len().saturating_sub(1));
            chords.get(k).copied().unwrap_or_default()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use pdnav_baselines::BaselinePreset;

    use super::*;
    use crate::integration::integrate_from;

    fn plan_of(config: &BaselineConfig) -> std::result::Result<Plan, String> {
        let view = InputView::new(&config.input, RECORDING_RATE_HZ).unwrap();
        plan(config, &Layout::new(config, &view))
    }

    #[test]
    fn a_constant_mean_velocity_walks_a_straight_line_at_that_speed() {
        let v = Vector3::new(1.2, -0.5, 0.0);
        // RoNIN's windows, every 5 samples and stamped at their centres.
        let knots: Vec<(f64, Vector3<f64>)> = (0..50).map(|k| (5.0 * k as f64 + 50.0, v)).collect();
        let n = 300;
        let motion = DenseMotion {
            t: (0..n).map(|i| i as f64 / RECORDING_RATE_HZ).collect(),
            velocity: interpolate(n, &knots).unwrap(),
            angular_velocity: None,
        };
        let p = integrate_from(&motion, Vector3::zeros(), UnitQuaternion::identity())
            .unwrap()
            .p;
        // 299 steps of 10 ms.
        assert!((p[n - 1] - v * 2.99).norm() < 1e-9, "{}", p[n - 1]);
        assert!((p[150] - v * 1.5).norm() < 1e-9);
    }

    #[test]
    fn the_centre_stamp_lags_the_start_stamp_by_half_a_window() {
        let mut config = BaselinePreset::RoninResnet.config();
        let offset = |config: &BaselineConfig| match plan_of(config).unwrap() {
            Plan::Velocity { offset } => offset,
            other => panic!("{other:?}"),
        };
        // 200 samples at 200 Hz: half a second, 50 recording samples.
        assert_eq!(offset(&config), 50.0);
        config.trajectory = Trajectory::Velocity {
            stamp: Stamp::Start,
        };
        assert_eq!(offset(&config), 0.0);
        // A step from standing to 1 m/s along x at the 11th window (stride 5 samples).
        let knots = |offset: f64| -> Vec<(f64, Vector3<f64>)> {
            (0..30)
                .map(|k| (5.0 * k as f64 + offset, Vector3::x() * f64::from(k >= 10)))
                .collect()
        };
        let (start, centre) = (
            interpolate(300, &knots(0.0)).unwrap(),
            interpolate(300, &knots(50.0)).unwrap(),
        );
        assert_eq!(start[47].x, 0.4);
        assert_eq!(start[50].x, 1.0);
        for i in 0..250 {
            assert!((centre[i + 50] - start[i]).norm() < 1e-12, "sample {i}");
        }
        // Held before the first stamp.
        assert_eq!(centre[10], Vector3::zeros());
    }

    #[test]
    fn polar_chords_of_a_metre_and_a_quarter_turn_walk_a_square() {
        // IONet's windows of 200 samples: the first chord of 10 starts at sample 95.
        let config = BaselinePreset::Ionet.config();
        assert_eq!(
            plan_of(&config).unwrap(),
            Plan::Polar {
                first: 95,
                chord: 10
            }
        );
        let n = 95 + 40 + 95;
        let v = polar_velocity(n, 95, 10, &[[1.0, FRAC_PI_2]; 4], 0.0);
        // Positions as the sum of per-sample steps v / 100 from the first chord's start.
        let corner = |to: usize| -> Vector3<f64> { v[95..to].iter().sum::<Vector3<f64>>() / 100.0 };
        for (to, expected) in [
            (105, [0.0, 1.0]),
            (115, [-1.0, 1.0]),
            (125, [-1.0, 0.0]),
            (135, [0.0, 0.0]),
        ] {
            let c = corner(to);
            assert!(
                (c - Vector3::new(expected[0], expected[1], 0.0)).norm() < 1e-12,
                "{to}: {c}"
            );
        }
        // 1 m per 0.1 s; the half windows no chord reaches hold the nearest chord's velocity.
        assert!((v[0] - Vector3::new(0.0, 10.0, 0.0)).norm() < 1e-12);
        assert!((v[n - 1] - Vector3::new(10.0, 0.0, 0.0)).norm() < 1e-12);
        assert!(v.iter().all(|v| v.z == 0.0));
    }

    #[test]
    fn displacements_cover_every_sample_and_the_tail_keeps_its_new_samples() {
        let values = [
            (
                Vector3::new(1.0, 0.0, 0.0),
                Some(Vector3::new(-5.0, 0.0, 0.5)),
            ),
            (Vector3::new(0.0, 2.0, 0.0), Some(Vector3::zeros())),
            (
                Vector3::new(0.0, 0.0, 4.0),
                Some(Vector3::new(-5.0, 0.0, 0.5)),
            ),
        ];
        // 250 samples: two windows of 100 and the end-aligned one from 150, half of it new.
        let w = displacements(250, &[0, 100, 150], 100, false, &values);
        let spans: Vec<(usize, usize)> = w.iter().map(|w| (w.start, w.end)).collect();
        assert_eq!(spans, [(0, 100), (100, 200), (200, 250)]);
        assert_eq!(w[1].displacement, Vector3::new(0.0, 2.0, 0.0));
        assert_eq!(w[2].displacement, Vector3::new(0.0, 0.0, 2.0));
        // diag(e^{2·max(u, −4)}): the −5 floored at −4, then a quarter for half the samples.
        let c = w[2].covariance.unwrap();
        let expected = Vector3::new((-8.0f64).exp(), 1.0, 1.0f64.exp()) * 0.25;
        assert!((c.diagonal() - expected).norm() < 1e-15 && c[(0, 1)] == 0.0);
        assert_eq!(w[0].covariance.unwrap().diagonal()[0], (-8.0f64).exp());
        // Overlapping windows (TLIO's stride) keep their spans; the last runs to the end.
        let w = displacements(30, &[0, 5, 10], 20, true, &values);
        let spans: Vec<(usize, usize)> = w.iter().map(|w| (w.start, w.end)).collect();
        assert_eq!(spans, [(0, 20), (5, 25), (10, 30)]);
        assert_eq!(w[2].displacement, values[2].0);
    }

    #[test]
    fn a_window_quaternion_is_its_mean_angular_velocity_spread_over_the_window() {
        // 0.3 rad about z in 1 s, unnormalised and with either sign.
        let (c, s) = (0.15f64.cos(), 0.15f64.sin());
        for q in [[2.0 * c, 0.0, 0.0, 2.0 * s], [-c, 0.0, 0.0, -s]] {
            let w = rotation_rate(&q, 1.0);
            assert!(
                (w - Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-12,
                "{q:?}: {w}"
            );
        }
        assert_eq!(rotation_rate(&[0.0; 4], 1.0), Vector3::zeros());
        let windows = displacements(
            150,
            &[0, 50],
            100,
            false,
            &[(Vector3::zeros(), None), (Vector3::zeros(), None)],
        );
        let rates = spread(150, &windows, &[Vector3::z(), Vector3::x()]);
        assert_eq!(rates[99], Vector3::z());
        assert_eq!(rates[100], Vector3::x());
    }

    #[test]
    fn network_rate_series_are_resampled_to_the_recording_rate() {
        // 200 Hz samples k hold k: the 100 Hz sample j is network sample 2j, the last held.
        let series: Vec<Vector3<f64>> = (0..200).map(|k| Vector3::repeat(k as f64)).collect();
        let at = at_recording_rate(&series, 101, 0.5).unwrap();
        assert_eq!(at[7], Vector3::repeat(14.0));
        assert_eq!(at[100], Vector3::repeat(199.0));
        // A horizontal (2 × T) series gets z = 0.
        let v = dense_series(&[1.0, 2.0, 3.0, 4.0], 2);
        assert_eq!(
            v,
            [Vector3::new(1.0, 3.0, 0.0), Vector3::new(2.0, 4.0, 0.0)]
        );
    }

    #[test]
    fn trajectories_that_do_not_fit_their_configuration_are_refused() {
        let mut body = BaselinePreset::RoninResnetPd.config();
        body.input.frame = InputFrame::Body;
        assert!(plan_of(&body).unwrap_err().contains("body-frame"));
        let mut ionet = BaselinePreset::Ionet.config();
        ionet.input.test_stride = Some(20);
        assert!(plan_of(&ionet).unwrap_err().contains("polar stride 10"));
        let mut no_stride = BaselinePreset::TlioPd.config();
        no_stride.input.test_stride = None;
        assert!(plan_of(&no_stride).unwrap_err().contains("test_stride"));
        let mut mismatch = BaselinePreset::RoninLstmPd.config();
        mismatch.trajectory = Trajectory::Impulse;
        assert!(plan_of(&mismatch).unwrap_err().contains("does not apply"));
        for preset in <BaselinePreset as strum::VariantArray>::VARIANTS {
            assert!(plan_of(&preset.config()).is_ok(), "{preset}");
        }
    }
}
