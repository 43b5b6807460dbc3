//! Batches: the windows of the training and validation recordings, their prompts, and seeded
//! batches of them.
//!
//! Everything random about a batch (the epoch's window order, each window's yaw, each window's
//! prompt variant) is a pure function of the run's seed and the step, so that a resumed run draws
//! exactly what the uninterrupted one would have.

use std::sync::Arc;

use burn::prelude::*;
use pdnav_data::prompt::{
    Profile, PromptSampler, PromptTemplate, TrainingPrompts, VariantWeighting,
};
use pdnav_data::windows::{
    SensorAugmentation, Tiling, Window, WindowConfig, WindowSpan, YawAugmentation, CHANNELS,
    TEST_STRIDE,
};
use pdnav_data::Metadata;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};

use crate::config::DataConfig;
use crate::seed::{derive_seed, Stream};
use crate::{Error, Result};
use pdnav_data::sources::SourcedRecording;

/// A batch: `imu` and `target` are `(size, 6, length)` row-major, physical units.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleBatch {
    pub size: usize,
    pub length: usize,
    pub imu: Vec<f32>,
    pub target: Vec<f32>,
    pub prompts: Vec<String>,
}

impl SampleBatch {
    /// The batch as `(size, 6, length)` tensors on `device`.
    pub fn tensors(&self, device: &Device) -> (Tensor<3>, Tensor<3>) {
        let shape = [self.size, CHANNELS, self.length];
        let make = |v: &Vec<f32>| Tensor::<3>::from_data(TensorData::new(v.clone(), shape), device);
        (make(&self.imu), make(&self.target))
    }

    fn from_windows<'a>(
        windows: impl Iterator<Item = (&'a Window, String)>,
    ) -> Result<SampleBatch> {
        let mut batch = SampleBatch {
            size: 0,
            length: 0,
            imu: Vec::new(),
            target: Vec::new(),
            prompts: Vec::new(),
        };
        for (w, prompt) in windows {
            let y = w.y.as_ref().ok_or_else(|| {
                Error::invalid(format!(
                    "recording {} has no ground truth: it cannot be a training or validation sample",
                    w.metadata.sequence
                ))
            })?;
            batch.length = w.length;
            batch.imu.extend_from_slice(&w.x);
            batch.target.extend_from_slice(y);
            batch.prompts.push(prompt);
            batch.size += 1;
        }
        if batch.size == 0 {
            return Err(Error::invalid("a batch needs at least one window"));
        }
        Ok(batch)
    }
}

/// The training windows (stride `[data] stride`) as spans with the margin that random offsets
/// and time stretch draw from, each recording's prompt variants, and the augmentation settings.
#[derive(Debug, Clone)]
pub struct TrainingSet {
    spans: Vec<WindowSpan>,
    /// An epoch's entries: span indices, a span repeated for windows at rest and source weights.
    entries: Vec<usize>,
    /// Per recording (the windows' `sequence` index).
    prompts: Vec<TrainingPrompts>,
    /// Per recording, for the "unknown" average over profiles.
    metadata: Vec<Arc<Metadata>>,
    yaw_augmentation: bool,
    random_offsets: bool,
    time_stretch: f64,
    sensor: SensorAugmentation,
    weighting: VariantWeighting,
}

impl TrainingSet {
    pub fn new(recordings: &[SourcedRecording], data: &DataConfig) -> Result<TrainingSet> {
        let config = WindowConfig {
            length: data.window,
            stride: data.stride,
            tiling: Tiling::Authors,
        };
        let margin = data.span_margin();
        let mut spans = Vec::new();
        let mut entries = Vec::new();
        let mut prompts = Vec::new();
        let mut metadata = Vec::new();
        for (i, r) in recordings.iter().enumerate() {
            if r.recording.ground_truth.is_none() {
                return Err(Error::invalid(format!(
                    "{}: a training recording needs ground truth",
                    r.path.display()
                )));
            }
            let starts: Vec<usize> = config
                .tiles(r.recording.len())
                .map_err(|e| Error::invalid(format!("{}: {e}", r.path.display())))?
                .iter()
                .map(|t| t.start)
                .collect();
            let weight = data.sources.get(r.source).map_or(1, |s| s.weight);
            for span in
                WindowSpan::cut_all(&r.recording, i, &starts, data.window, margin, data.frame)?
            {
                let rest = if span.nominal().is_at_rest() {
                    data.rest_repeat
                } else {
                    1
                };
                entries.extend(std::iter::repeat_n(spans.len(), rest * weight));
                spans.push(span);
            }
            prompts.push(TrainingPrompts::from_metadata(
                &r.recording.metadata,
                data.prompt_template,
            ));
            metadata.push(Arc::new(r.recording.metadata.clone()));
        }
        if entries.is_empty() {
            return Err(Error::invalid(format!(
                "the training split holds no {}-sample window ({} recordings)",
                data.window,
                recordings.len()
            )));
        }
        Ok(TrainingSet {
            spans,
            entries,
            prompts,
            metadata,
            yaw_augmentation: data.yaw_augmentation,
            random_offsets: data.random_offsets,
            time_stretch: data.time_stretch,
            sensor: data.augmentation,
            weighting: data.prompt_weighting,
        })
    }

    /// Windows per epoch (repeats included).
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// An epoch's windows as cut (no offset, stretch or augmentation), repeats included.
    pub fn nominal_windows(&self) -> Vec<Window> {
        self.entries
            .iter()
            .map(|&i| self.spans[i].nominal())
            .collect()
    }

    pub fn metadata(&self) -> impl Iterator<Item = &Metadata> {
        self.metadata.iter().map(|m| m.as_ref())
    }

    /// Batches per epoch (the last one may be smaller).
    pub fn batches_per_epoch(&self, batch: usize) -> usize {
        self.entries.len().div_ceil(batch.max(1))
    }

    /// The batch of optimiser step `step`: epoch `step / batches_per_epoch` visits the windows
    /// in an order drawn from (`seed`, epoch); offsets, stretches, yaw, sensor errors and prompts
    /// are drawn from (`seed`, step).
    pub fn batch(&self, seed: u64, step: usize, batch: usize) -> Result<SampleBatch> {
        let per_epoch = self.batches_per_epoch(batch);
        let (epoch, position) = (step / per_epoch, step % per_epoch);
        let mut order: Vec<usize> = (0..self.entries.len()).collect();
        order.shuffle(&mut StdRng::seed_from_u64(derive_seed(
            seed,
            Stream::WindowOrder,
            epoch as u64,
        )));
        let chosen = &order[position * batch..((position + 1) * batch).min(order.len())];
        let mut yaw = YawAugmentation::new(derive_seed(seed, Stream::Yaw, step as u64));
        let mut sampler = PromptSampler::new(
            self.weighting,
            derive_seed(seed, Stream::Prompt, step as u64),
        );
        let mut excerpt = StdRng::seed_from_u64(derive_seed(seed, Stream::Excerpt, step as u64));
        let sensor_seed = derive_seed(seed, Stream::Sensor, step as u64);
        let augmented: Vec<(Window, String)> = chosen
            .iter()
            .enumerate()
            .map(|(k, &i)| {
                let offset = if self.random_offsets {
                    excerpt.random_range(0.0..=1.0)
                } else {
                    0.0
                };
                let speed = if self.time_stretch > 0.0 {
                    1.0 + excerpt.random_range(-self.time_stretch..=self.time_stretch)
                } else {
                    1.0
                };
                let mut w = self.spans[self.entries[i]].draw(offset, speed);
                if self.yaw_augmentation {
                    yaw.apply(&mut w);
                }
                self.sensor
                    .apply(&mut w, derive_seed(sensor_seed, Stream::Sensor, k as u64));
                let prompt = sampler.draw(&self.prompts[w.sequence]).to_string();
                (w, prompt)
            })
            .collect();
        SampleBatch::from_windows(augmented.iter().map(|(w, p)| (w, p.clone())))
    }
}

/// Validation windows: non-overlapping, at most `[data] max_val_windows` of them evenly spread
/// over the validation recordings, each with its recording's full prompt. No augmentation.
#[derive(Debug, Clone)]
pub struct ValidationSet {
    windows: Vec<Window>,
    prompts: Vec<String>,
}

impl ValidationSet {
    pub fn new(recordings: &[SourcedRecording], data: &DataConfig) -> Result<ValidationSet> {
        let config = WindowConfig {
            length: data.window,
            stride: TEST_STRIDE,
            tiling: Tiling::Authors,
        };
        let mut all = Vec::new();
        for (i, r) in recordings.iter().enumerate() {
            if r.recording.ground_truth.is_none() {
                return Err(Error::invalid(format!(
                    "{}: a validation recording needs ground truth",
                    r.path.display()
                )));
            }
            let mut cut = Window::from_recording(&r.recording, i, &config)?;
            data.frame.apply(&mut cut, &r.recording);
            all.extend(cut);
        }
        let keep = data.max_val_windows.min(all.len());
        let windows: Vec<Window> = (0..keep)
            .map(|k| all[k * all.len() / keep].clone())
            .collect();
        let prompts = windows
            .iter()
            .map(|w| test_prompt(&w.metadata, data.prompt_template))
            .collect();
        Ok(ValidationSet { windows, prompts })
    }

    pub fn len(&self) -> usize {
        self.windows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.windows.is_empty()
    }

    /// The windows in batches of at most `batch`.
    pub fn batches(&self, batch: usize) -> Result<Vec<SampleBatch>> {
        self.windows
            .chunks(batch.max(1))
            .zip(self.prompts.chunks(batch.max(1)))
            .map(|(w, p)| SampleBatch::from_windows(w.iter().zip(p.iter().cloned())))
            .collect()
    }
}

/// The fully specified prompt of a recording, as inference uses it.
pub fn test_prompt(metadata: &Metadata, template: PromptTemplate) -> String {
    Profile::from_metadata(metadata).sentence(template)
}

/// The prompt of an unknown profile (every slot "unknown").
pub fn unknown_prompt(template: PromptTemplate) -> String {
    Profile::unknown().sentence(template)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use pdnav_data::simulator::{simulate_dataset, writer, SimulationConfig};
    use pdnav_data::sources::{SourceConfig, SourceKind};

    /// Half a minute of simulated walking, loaded as a training recording.
    fn simulated(dir: &std::path::Path) -> [SourcedRecording; 1] {
        let sim = SimulationConfig {
            minutes: 0.5,
            sequence_minutes: 0.5,
            ..SimulationConfig::default()
        };
        let report = simulate_dataset(&sim, dir, &mut |_| {}).unwrap();
        let path = writer::sequence_dir(dir, &report.manifest.sequences[0].spec.name);
        let recording = pdnav_data::load(&path, None, &pdnav_data::LoadOptions::default()).unwrap();
        [SourcedRecording {
            source: 0,
            dataset: "Simulated".into(),
            path,
            recording,
        }]
    }

    #[test]
    fn windows_at_rest_are_repeated_rest_repeat_times() {
        let d = tempfile::tempdir().unwrap();
        let mut recordings = simulated(d.path());
        // The first 3 s at rest: at least the 7 windows that start at 0, 33, ..., 198.
        let gt = recordings[0].recording.ground_truth.as_mut().unwrap();
        for v in &mut gt.velocity[..300] {
            *v = Vector3::zeros();
        }
        let mut data =
            DataConfig::with_sources(vec![SourceConfig::new(SourceKind::Simulator, "sim")]);
        let once = TrainingSet::new(&recordings, &data).unwrap();
        let at_rest = once
            .nominal_windows()
            .iter()
            .filter(|w| w.is_at_rest())
            .count();
        assert!(at_rest >= 7, "{at_rest} windows at rest");
        data.rest_repeat = 3;
        let thrice = TrainingSet::new(&recordings, &data).unwrap();
        assert_eq!(thrice.len(), once.len() + 2 * at_rest);
    }

    #[test]
    fn offsets_and_stretch_are_drawn_per_step_and_repeat_on_resume() {
        let d = tempfile::tempdir().unwrap();
        let recordings = simulated(d.path());
        let mut data =
            DataConfig::with_sources(vec![SourceConfig::new(SourceKind::Simulator, "sim")]);
        data.yaw_augmentation = false;
        let plain = TrainingSet::new(&recordings, &data).unwrap();
        data.random_offsets = true;
        data.time_stretch = 0.2;
        let drawn = TrainingSet::new(&recordings, &data).unwrap();
        assert_eq!(drawn.len(), plain.len());
        let a = drawn.batch(7, 3, 8).unwrap();
        assert_eq!(a, drawn.batch(7, 3, 8).unwrap());
        let base = plain.batch(7, 3, 8).unwrap();
        assert_ne!(a.imu, base.imu);
        // The vertical rate and velocity stay within the stretch of the recording's range.
        let peak = |v: &[f32]| v.iter().fold(0.0_f32, |m, x| m.max(x.abs()));
        let n = a.length;
        for k in 0..a.size {
            let window = &a.target[k * 6 * n..(k + 1) * 6 * n];
            assert!(peak(window) <= 1.2 * peak(&base.target) + 0.5);
        }
        assert_ne!(drawn.batch(7, 4, 8).unwrap().imu, a.imu);
    }
}
