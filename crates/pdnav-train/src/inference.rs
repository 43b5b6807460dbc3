//! Inference (`pdnav infer`): a recording's windows through the model, the dense velocity and
//! angular velocity stitched back in order, and the trajectory they integrate to.
//!
//! * Windows: non-overlapping 100-sample test windows covering the whole recording; the tail is
//!   covered by one window aligned to the end, of which only the new samples are kept
//!   (`pdnav_data::windows::stitch`).
//! * Prompt: the recording's profile sentence by default, a given sentence, or the "unknown"
//!   condition (the model's, e.g. the average over the training profiles).
//! * Integration: positions by the trapezoid rule from the first ground-truth position (the
//!   origin without ground truth); orientations by integrating the world-frame angular velocity
//!   (`q ← Exp(ω dt) ⊗ q`) from the first ground-truth orientation (else the device orientation
//!   at sample 0).

use std::io::Write;
use std::path::{Path, PathBuf};

use burn::prelude::*;
use nalgebra::{UnitQuaternion, Vector3};
use pdnav_core::geometry::{
    integrate_angular_velocity, integrate_velocity, AngularVelocityFrame, Integrator,
};
use pdnav_core::trajectory::Trajectory;
use pdnav_data::prompt::PromptTemplate;
use pdnav_data::rest::RestDetector;
use pdnav_data::windows::{
    rotate_triplets, stitch, Tile, Window, WindowConfig, WindowFrame, CHANNELS,
};
use pdnav_data::{Format, LoadOptions, OrientationSource, Recording, RECORDING_RATE_HZ};
use pdnav_model::pedestrian_diffusion::{load_pd, PdConfig, PedestrianDiffusion};

use crate::checkpoint::resolve_model_dir;
use crate::pd_task::TrainingInfo;
use crate::samples::{test_prompt, unknown_prompt};
use crate::{Error, Result};

/// Windows per forward pass.
pub const DEFAULT_BATCH: usize = 32;
/// The sampling noise seed when the caller gives none.
pub const DEFAULT_SEED: u64 = 42;

/// Which text condition inference uses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PromptChoice {
    /// The recording's own profile sentence.
    Recording,
    /// A sentence given by the user.
    Text(String),
    /// The model's "unknown" condition.
    Unknown,
}

impl PromptChoice {
    /// `--prompt` as typed: `unknown` is the unknown condition, anything else a sentence.
    pub fn from_arg(arg: Option<&str>) -> PromptChoice {
        match arg {
            None => PromptChoice::Recording,
            Some(s) if s.trim().eq_ignore_ascii_case("unknown") => PromptChoice::Unknown,
            Some(s) => PromptChoice::Text(s.to_string()),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct InferOptions {
    /// DPM-Solver++ steps; the model's default (1) when `None`.
    pub steps: Option<usize>,
    pub prompt: PromptChoice,
    pub seed: u64,
    pub batch: usize,
    /// Zero velocity and angular velocity where this detector finds the phone at rest (a
    /// zero-velocity update before integration); `None`: the network's output as it is.
    pub zero_velocity: Option<RestDetector>,
}

impl Default for InferOptions {
    fn default() -> Self {
        InferOptions {
            steps: None,
            prompt: PromptChoice::Recording,
            seed: DEFAULT_SEED,
            batch: DEFAULT_BATCH,
            zero_velocity: None,
        }
    }
}

/// The network's dense output over a whole recording.
#[derive(Debug, Clone, PartialEq)]
pub struct DensePrediction {
    pub t: Vec<f64>,
    /// World-frame velocity (m/s), one per sample.
    pub velocity: Vec<Vector3<f64>>,
    /// World-frame angular velocity (rad/s), one per sample.
    pub angular_velocity: Vec<Vector3<f64>>,
    /// The prompt the windows were conditioned on.
    pub prompt: String,
    pub steps: usize,
    pub windows: usize,
}

impl DensePrediction {
    /// Sets velocity and angular velocity to zero at the samples flagged in `rest`.
    pub fn zero_at_rest(&mut self, rest: &[bool]) {
        let samples = self
            .velocity
            .iter_mut()
            .zip(self.angular_velocity.iter_mut());
        for ((v, w), &at_rest) in samples.zip(rest) {
            if at_rest {
                *v = Vector3::zeros();
                *w = Vector3::zeros();
            }
        }
    }

    /// The standing-still reference: zero velocity and angular velocity at every sample, so the
    /// trajectory stays at the first pose. Any useful model must beat its ATE.
    pub fn standing_still(recording: &Recording) -> DensePrediction {
        let n = recording.len();
        DensePrediction {
            t: recording.t.clone(),
            velocity: vec![Vector3::zeros(); n],
            angular_velocity: vec![Vector3::zeros(); n],
            prompt: String::new(),
            steps: 0,
            windows: 0,
        }
    }

    /// The ground truth's own velocity and angular velocity in the input frame, the targets a
    /// perfect network would output; `None` without ground truth. Its score is the share of any
    /// model's error that comes from the orientation source (e.g. a phone's heading drift), not
    /// from the network.
    pub fn ground_truth_labels(recording: &Recording) -> Option<DensePrediction> {
        let labels = recording.labels_in_input_frame()?;
        Some(DensePrediction {
            t: recording.t.clone(),
            velocity: labels.velocity,
            angular_velocity: labels.angular_velocity,
            prompt: String::new(),
            steps: 0,
            windows: 0,
        })
    }
}

/// A trained model ready to predict.
#[derive(Debug)]
pub struct Predictor {
    pub dir: PathBuf,
    pub config: PdConfig,
    pub model: PedestrianDiffusion,
    pub info: Option<TrainingInfo>,
    device: Device,
}

impl Predictor {
    /// Loads a model folder, or the best (else last) checkpoint of a training run folder.
    pub fn load(path: &Path) -> Result<Predictor> {
        let dir = resolve_model_dir(path)?;
        let device = Device::flex();
        let (config, model) = load_pd(&dir, &device)?;
        let info = TrainingInfo::read(&dir)?;
        Ok(Predictor {
            dir,
            config,
            model,
            info,
            device,
        })
    }

    /// The orientation source the model's training data used (if recorded).
    pub fn training_orientation(&self) -> Option<OrientationSource> {
        self.info.as_ref().and_then(|i| i.orientation)
    }

    fn template(&self) -> PromptTemplate {
        self.info
            .as_ref()
            .map_or(PromptTemplate::default(), |i| i.prompt_template)
    }

    /// The frame the model's windows are in (the world frame when not recorded).
    pub fn frame(&self) -> WindowFrame {
        self.info.as_ref().map_or(WindowFrame::World, |i| i.frame)
    }

    /// The sentence of `choice` for `recording` (the unknown condition is named, not encoded).
    pub fn prompt_text(&self, recording: &Recording, choice: &PromptChoice) -> String {
        match choice {
            PromptChoice::Recording => test_prompt(&recording.metadata, self.template()),
            PromptChoice::Text(s) => s.clone(),
            PromptChoice::Unknown => unknown_prompt(self.template()),
        }
    }

    /// Dense velocity and angular velocity for every sample of `recording`.
    pub fn predict(
        &self,
        recording: &Recording,
        options: &InferOptions,
    ) -> Result<DensePrediction> {
        let steps = options.steps.unwrap_or(self.config.default_steps);
        let config = WindowConfig::test();
        let mut windows = Window::from_recording(recording, 0, &config)?;
        let frame = self.frame();
        frame.apply(&mut windows, recording);
        let tiles: Vec<Tile> = windows.iter().map(Window::tile).collect();
        let prompt = self.prompt_text(recording, &options.prompt);
        let context = match &options.prompt {
            PromptChoice::Unknown => {
                let prompts = self
                    .info
                    .as_ref()
                    .map(|i| i.training_prompts.clone())
                    .unwrap_or_default();
                if prompts.is_empty() {
                    // Without the training prompts, the literal "unknown" sentence stands in.
                    self.model
                        .text_context(std::slice::from_ref(&prompt), &self.device)?
                } else {
                    self.model.unknown_context(&prompts, &self.device)?
                }
            }
            _ => self
                .model
                .text_context(std::slice::from_ref(&prompt), &self.device)?,
        };
        let length = config.length;
        let mut values = Vec::with_capacity(windows.len() * CHANNELS * length);
        for (k, chunk) in windows.chunks(options.batch.max(1)).enumerate() {
            let mut imu = Vec::with_capacity(chunk.len() * CHANNELS * length);
            for w in chunk {
                imu.extend_from_slice(&w.x);
            }
            let imu = Tensor::<3>::from_data(
                TensorData::new(imu, [chunk.len(), CHANNELS, length]),
                &self.device,
            );
            let text = context.clone();
            let seed = options.seed.wrapping_add(k as u64);
            let out = self.model.predict_with_context(imu, text, steps, seed)?;
            let mut out: Vec<f32> = out
                .into_data()
                .try_to_vec::<f32>()
                .map_err(|e| Error::invalid(format!("reading a prediction: {e:?}")))?;
            // Back from the window's frame to the world frame.
            for (w, o) in chunk.iter().zip(out.chunks_exact_mut(CHANNELS * length)) {
                rotate_triplets(o, length, -frame.yaw(recording, w.start, length));
            }
            values.extend(out);
        }
        let dense = stitch(&tiles, CHANNELS, length, &values)?;
        let n = recording.len();
        let covered = dense.len() / CHANNELS;
        if covered != n {
            return Err(Error::invalid(format!(
                "stitched {covered} samples for a recording of {n}"
            )));
        }
        let vector = |first: usize, i: usize| {
            Vector3::new(
                f64::from(dense[first * n + i]),
                f64::from(dense[(first + 1) * n + i]),
                f64::from(dense[(first + 2) * n + i]),
            )
        };
        let mut prediction = DensePrediction {
            t: recording.t.clone(),
            velocity: (0..n).map(|i| vector(0, i)).collect(),
            angular_velocity: (0..n).map(|i| vector(3, i)).collect(),
            prompt,
            steps,
            windows: windows.len(),
        };
        if let Some(detector) = &options.zero_velocity {
            prediction.zero_at_rest(&detector.mask(recording));
        }
        Ok(prediction)
    }
}

/// The trajectory of a prediction, started from the recording's first ground-truth pose (or
/// the origin and the device orientation at sample 0).
pub fn integrate(prediction: &DensePrediction, recording: &Recording) -> Result<Trajectory> {
    let (p0, q0) = match &recording.ground_truth {
        Some(gt) => (gt.position[0], gt.orientation[0]),
        None => (
            Vector3::zeros(),
            recording
                .orientation
                .first()
                .copied()
                .unwrap_or_else(UnitQuaternion::identity),
        ),
    };
    integrate_from(prediction, p0, q0)
}

/// Positions by the trapezoid rule from `p0`, orientations by the world-frame rule from `q0`.
pub fn integrate_from(
    prediction: &DensePrediction,
    p0: Vector3<f64>,
    q0: UnitQuaternion<f64>,
) -> Result<Trajectory> {
    let dt = 1.0 / RECORDING_RATE_HZ;
    let p = integrate_velocity(&prediction.velocity, dt, p0, Integrator::Trapezoid);
    let q = integrate_angular_velocity(
        &prediction.angular_velocity,
        dt,
        q0,
        AngularVelocityFrame::World,
    );
    Ok(Trajectory::new(prediction.t.clone(), p, Some(q))?)
}

/// Writes the dense prediction as CSV: `t,vx,vy,vz,wx,wy,wz`.
pub fn write_dense_csv(path: &Path, prediction: &DensePrediction) -> Result<()> {
    let mut text = String::from("t,vx,vy,vz,wx,wy,wz\n");
    for ((t, v), w) in prediction
        .t
        .iter()
        .zip(&prediction.velocity)
        .zip(&prediction.angular_velocity)
    {
        text.push_str(&format!(
            "{t},{},{},{},{},{},{}\n",
            v.x, v.y, v.z, w.x, w.y, w.z
        ));
    }
    let mut file = std::fs::File::create(path).map_err(Error::io(path))?;
    file.write_all(text.as_bytes()).map_err(Error::io(path))
}

/// Loads a recording for inference: the detected format, a plain CSV as a phone log, and the
/// orientation source `orientation` (or `fallback`, the model's training source, or the
/// dataset's default).
pub fn load_recording(
    path: &Path,
    format: Option<Format>,
    orientation: Option<OrientationSource>,
) -> Result<Recording> {
    let format = match format {
        Some(f) => Some(f),
        None => match pdnav_data::detect(path) {
            Ok(f) => Some(f),
            Err(_) if path.is_file() && path.extension().is_some_and(|e| e == "csv") => {
                Some(Format::Phone)
            }
            Err(e) => return Err(e.into()),
        },
    };
    let options = LoadOptions { orientation };
    Ok(pdnav_data::load(path, format, &options)?)
}

/// How an inferred trajectory compares with the recording's ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruthScore {
    pub position_ate_m: f64,
    pub position_tlr: Option<f64>,
    /// Position ATE of staying at the first ground-truth pose.
    pub standing_still_ate_m: f64,
}

impl GroundTruthScore {
    /// `None` without ground truth.
    pub fn of(prediction: &DensePrediction, recording: &Recording) -> Result<Option<Self>> {
        let Some(gt) = recording.ground_truth_trajectory() else {
            return Ok(None);
        };
        let config = pdnav_core::metrics::MetricsConfig::default();
        let est = pdnav_core::metrics::evaluate(&gt, &integrate(prediction, recording)?, &config)?;
        let still = integrate(&DensePrediction::standing_still(recording), recording)?;
        let still = pdnav_core::metrics::evaluate(&gt, &still, &config)?;
        Ok(Some(GroundTruthScore {
            position_ate_m: est.position.ate,
            position_tlr: est.position.tlr,
            standing_still_ate_m: still.position.ate,
        }))
    }
}

/// What [`infer_file`] wrote.
#[derive(Debug, Clone)]
pub struct InferReport {
    pub model_dir: PathBuf,
    pub tum: PathBuf,
    pub csv: PathBuf,
    pub samples: usize,
    pub windows: usize,
    pub steps: usize,
    pub prompt: String,
    pub started_from_ground_truth: bool,
    /// Against the recording's ground truth, where it has one (evo's defaults: euclidean, no
    /// alignment, 3D), with the standing-still reference beside it.
    pub score: Option<GroundTruthScore>,
    pub seconds: f64,
}

/// `pdnav infer`: predicts `input` with the model at `model`, writes the trajectory to `out`
/// (TUM) and the dense prediction beside it (`.csv`).
pub fn infer_file(
    model: &Path,
    input: &Path,
    format: Option<Format>,
    orientation: Option<OrientationSource>,
    options: &InferOptions,
    out: &Path,
) -> Result<InferReport> {
    let started = std::time::Instant::now();
    let predictor = Predictor::load(model)?;
    let orientation = orientation.or(predictor.training_orientation());
    let recording = load_recording(input, format, orientation)?;
    let prediction = predictor.predict(&recording, options)?;
    let trajectory = integrate(&prediction, &recording)?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    }
    pdnav_core::io::write_tum(out, &trajectory)?;
    let csv = out.with_extension("csv");
    write_dense_csv(&csv, &prediction)?;
    let score = GroundTruthScore::of(&prediction, &recording)?;
    Ok(InferReport {
        model_dir: predictor.dir.clone(),
        tum: out.to_path_buf(),
        csv,
        samples: recording.len(),
        windows: prediction.windows,
        steps: prediction.steps,
        prompt: prediction.prompt,
        started_from_ground_truth: recording.ground_truth.is_some(),
        score,
        seconds: started.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integration_starts_at_the_given_pose_and_follows_closed_forms() {
        let n = 201;
        let pred = DensePrediction {
            t: (0..n).map(|i| i as f64 * 0.01).collect(),
            velocity: vec![Vector3::new(1.0, -2.0, 0.5); n],
            angular_velocity: vec![Vector3::new(0.0, 0.0, 0.5); n],
            prompt: String::new(),
            steps: 1,
            windows: 3,
        };
        let p0 = Vector3::new(3.0, 4.0, 5.0);
        let q0 = UnitQuaternion::from_euler_angles(0.1, 0.0, 0.0);
        let traj = integrate_from(&pred, p0, q0).unwrap();
        // 2 s at constant velocity, then a yaw of 0.5 rad/s · 2 s = 1 rad applied in the world.
        let end = p0 + Vector3::new(2.0, -4.0, 1.0);
        assert!((traj.p[n - 1] - end).norm() < 1e-12);
        let q_end = UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0) * q0;
        assert!(traj.q.as_ref().unwrap()[n - 1].angle_to(&q_end) < 1e-9);
        assert_eq!(traj.p[0], p0);
    }

    #[test]
    fn prompt_argument_unknown_is_the_unknown_condition() {
        assert_eq!(PromptChoice::from_arg(None), PromptChoice::Recording);
        assert_eq!(
            PromptChoice::from_arg(Some(" Unknown ")),
            PromptChoice::Unknown
        );
        assert_eq!(
            PromptChoice::from_arg(Some("a walk")),
            PromptChoice::Text("a walk".into())
        );
    }
}
