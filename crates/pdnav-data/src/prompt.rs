//! The text prompt: a sentence naming a recording's profile (person, action, device, mounting,
//! environment, annotation), any of which may be "unknown", for the CLIP text encoder.
//!
//! * The sentence is the paper's template ([`PromptTemplate`]), with `_`, `-` and `/` replaced by
//!   spaces as the authors do before tokenising (RIDI's `handheld_speed1` reads "handheld
//!   speed1").
//! * A metadata attribute that is absent, empty or "unknown" fills its slot with [`UNKNOWN`].
//! * Training draws, for each window, one of the profile's variants: every subset of the known
//!   attributes replaced by "unknown" (2^k sentences for k known attributes), so the network
//!   also learns what partial or no information looks like ([`TrainingPrompts`],
//!   [`PromptSampler`]).
//! * [`all_profiles`] lists the distinct prompts of a training set, for the paper's "unknown"
//!   condition: the average embedding of all profiles.
//!
//! The sentences are built here, in the data crate; the model only encodes strings.

use std::collections::HashSet;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};
use strum::VariantArray;

use crate::{Error, Metadata};

/// The word in a slot whose value is not known.
pub const UNKNOWN: &str = "unknown";
/// Characters the authors replace by spaces before tokenising.
pub const SEPARATORS: [char; 3] = ['_', '-', '/'];
/// The authors' probability of drawing the fully specified training prompt.
pub const AUTHORS_FULL_PROMPT_PROBABILITY: f64 = 0.5;

/// Which sentence the profile is written into.
///
/// The authors' code writes "{person} person" for training and "{person} personnel" for
/// validation and test, so no test prompt is a sentence the network saw in training (docs/MODEL.md,
/// authors' code §7; the paper describes a single template). [`PromptTemplate::Paper`], the default,
/// uses the training sentence everywhere so that test conditioning comes from the distribution
/// the network was trained on; the authors' pair stays available to reproduce their numbers.
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    strum::IntoStaticStr,
    strum::Display,
    strum::EnumString,
    strum::VariantArray,
)]
#[serde(rename_all = "kebab-case")]
#[strum(
    serialize_all = "kebab-case",
    parse_err_ty = Error,
    parse_err_fn = unknown_template
)]
pub enum PromptTemplate {
    /// "This collected by {person} person doing {action} with {device} device mounted on
    /// {mounted} in {environment} environment with {annotation} annotation." for every split.
    #[default]
    Paper,
    /// The authors' training sentence (the same words as `Paper`).
    AuthorsTrain,
    /// The authors' validation/test sentence: "... {person} personnel doing ..." (sic).
    AuthorsTest,
}

impl PromptTemplate {
    /// The command-line / configuration name.
    pub fn name(self) -> &'static str {
        self.into()
    }

    /// The noun after the person slot.
    fn person_noun(self) -> &'static str {
        match self {
            PromptTemplate::Paper | PromptTemplate::AuthorsTrain => "person",
            PromptTemplate::AuthorsTest => "personnel",
        }
    }
}

fn unknown_template(s: &str) -> Error {
    Error::invalid(format!(
        "unknown prompt template {s:?} (expected {})",
        pdnav_core::names::alternatives::<PromptTemplate>()
    ))
}

/// A slot of the sentence. The variants are in the authors' order (their attribute dictionary
/// sorted by key), which fixes the order of [`Profile::training_variants`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, strum::VariantArray)]
#[serde(rename_all = "kebab-case")]
pub enum Attribute {
    Action,
    Annotation,
    Device,
    Environment,
    Mounted,
    Person,
}

/// The attributes a prompt names; a slot holding [`UNKNOWN`] is not known.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Profile {
    pub person: String,
    pub action: String,
    pub device: String,
    /// Where the device is carried (the recording's `placement`).
    pub mounted: String,
    pub environment: String,
    pub annotation: String,
}

impl Profile {
    /// Every slot "unknown" (the authors' test-time condition for an unknown profile).
    pub fn unknown() -> Profile {
        let u = || UNKNOWN.to_string();
        Profile {
            person: u(),
            action: u(),
            device: u(),
            mounted: u(),
            environment: u(),
            annotation: u(),
        }
    }

    /// The profile of a recording: values trimmed; absent, empty or "unknown" (any case)
    /// become [`UNKNOWN`]. The dataset name is not part of the sentence.
    pub fn from_metadata(metadata: &Metadata) -> Profile {
        let slot = |value: &Option<String>| match value.as_deref().map(str::trim) {
            Some(v) if !v.is_empty() && !v.eq_ignore_ascii_case(UNKNOWN) => v.to_string(),
            _ => UNKNOWN.to_string(),
        };
        Profile {
            person: slot(&metadata.person),
            action: slot(&metadata.action),
            device: slot(&metadata.device),
            mounted: slot(&metadata.placement),
            environment: slot(&metadata.environment),
            annotation: slot(&metadata.annotation),
        }
    }

    pub fn get(&self, attribute: Attribute) -> &str {
        match attribute {
            Attribute::Action => &self.action,
            Attribute::Annotation => &self.annotation,
            Attribute::Device => &self.device,
            Attribute::Environment => &self.environment,
            Attribute::Mounted => &self.mounted,
            Attribute::Person => &self.person,
        }
    }

    fn slot_mut(&mut self, attribute: Attribute) -> &mut String {
        match attribute {
            Attribute::Action => &mut self.action,
            Attribute::Annotation => &mut self.annotation,
            Attribute::Device => &mut self.device,
            Attribute::Environment => &mut self.environment,
            Attribute::Mounted => &mut self.mounted,
            Attribute::Person => &mut self.person,
        }
    }

    /// The attributes with a value, in [`Attribute`]'s order.
    pub fn known(&self) -> Vec<Attribute> {
        Attribute::VARIANTS
            .iter()
            .copied()
            .filter(|&a| self.get(a) != UNKNOWN)
            .collect()
    }

    /// This profile with `attributes` replaced by "unknown".
    pub fn with_unknown(&self, attributes: &[Attribute]) -> Profile {
        let mut profile = self.clone();
        for &a in attributes {
            *profile.slot_mut(a) = UNKNOWN.to_string();
        }
        profile
    }

    /// The sentence, cleaned of `_`, `-` and `/` as the authors do before tokenising.
    pub fn sentence(&self, template: PromptTemplate) -> String {
        format!(
            "This collected by {} {} doing {} with {} device mounted on {} in {} environment \
             with {} annotation.",
            self.person,
            template.person_noun(),
            self.action,
            self.device,
            self.mounted,
            self.environment,
            self.annotation
        )
        .replace(SEPARATORS, " ")
    }

    /// Every subset of the known attributes replaced by "unknown": 2^k distinct profiles for k
    /// known attributes. Authors' order: all unknown first, fully known last, the first
    /// attribute of [`Attribute`]'s order varying slowest.
    pub fn training_variants(&self) -> Vec<Profile> {
        let known = self.known();
        (0..1usize << known.len())
            .map(|code| {
                // Bit j (from the most significant) set: known[j] keeps its value.
                let hidden: Vec<Attribute> = known
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| code >> (known.len() - 1 - j) & 1 == 0)
                    .map(|(_, &a)| a)
                    .collect();
                self.with_unknown(&hidden)
            })
            .collect()
    }
}

/// How a training prompt is drawn from a profile's variants.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VariantWeighting {
    /// The authors' draw: the fully specified prompt with probability 1/2, otherwise any of
    /// the 2^k variants uniformly (the full one included).
    ///
    /// The authors' list holds every sentence twice (the dataset attribute is in their product
    /// but not in the sentence) plus the full sentence once more at the end, and draws that
    /// last entry with probability 1/2 and the others uniformly. The duplicates weigh all
    /// sentences alike, so that is exactly this distribution over the distinct sentences:
    /// P(full) = 1/2 + 1/2^(k+1), every other variant 1/2^(k+1).
    #[default]
    Authors,
    /// Every variant with probability 1/2^k.
    Uniform,
}

/// Which prompt settings a run uses at training and at test time.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PromptConfig {
    pub train_template: PromptTemplate,
    pub test_template: PromptTemplate,
    pub weighting: VariantWeighting,
}

impl PromptConfig {
    /// The authors' settings: "person" in training, "personnel" at test, their weighting.
    pub fn authors() -> PromptConfig {
        PromptConfig {
            train_template: PromptTemplate::AuthorsTrain,
            test_template: PromptTemplate::AuthorsTest,
            weighting: VariantWeighting::Authors,
        }
    }
}

/// The distinct training sentences of one profile, in [`Profile::training_variants`] order
/// (the fully specified sentence last). Built once per recording, drawn from per window.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrainingPrompts {
    sentences: Vec<String>,
}

impl TrainingPrompts {
    pub fn new(profile: &Profile, template: PromptTemplate) -> TrainingPrompts {
        TrainingPrompts {
            sentences: profile
                .training_variants()
                .iter()
                .map(|p| p.sentence(template))
                .collect(),
        }
    }

    pub fn from_metadata(metadata: &Metadata, template: PromptTemplate) -> TrainingPrompts {
        TrainingPrompts::new(&Profile::from_metadata(metadata), template)
    }

    pub fn sentences(&self) -> &[String] {
        &self.sentences
    }

    /// The fully specified sentence (the one used at test time for a known profile).
    pub fn full(&self) -> &str {
        self.sentences.last().map_or("", String::as_str)
    }

    /// The probability of each sentence under `weighting` (same order as [`Self::sentences`]).
    pub fn probabilities(&self, weighting: VariantWeighting) -> Vec<f64> {
        let n = self.sentences.len() as f64;
        let mut p = match weighting {
            VariantWeighting::Uniform => vec![1.0 / n; self.sentences.len()],
            VariantWeighting::Authors => {
                vec![(1.0 - AUTHORS_FULL_PROMPT_PROBABILITY) / n; self.sentences.len()]
            }
        };
        if let (VariantWeighting::Authors, Some(last)) = (weighting, p.last_mut()) {
            *last += AUTHORS_FULL_PROMPT_PROBABILITY;
        }
        p
    }
}

/// A seeded drawer of training prompts: the same seed gives the same draws in the same order
/// (for a given version of `rand`'s `StdRng`).
#[derive(Debug)]
pub struct PromptSampler {
    weighting: VariantWeighting,
    rng: StdRng,
}

impl PromptSampler {
    pub fn new(weighting: VariantWeighting, seed: u64) -> PromptSampler {
        PromptSampler {
            weighting,
            rng: StdRng::seed_from_u64(seed),
        }
    }

    /// One sentence of `prompts`, drawn with the sampler's weighting.
    pub fn draw<'a>(&mut self, prompts: &'a TrainingPrompts) -> &'a str {
        let full = self.weighting == VariantWeighting::Authors
            && self.rng.random_bool(AUTHORS_FULL_PROMPT_PROBABILITY);
        if full {
            return prompts.full();
        }
        let index = self.rng.random_range(0..prompts.sentences.len());
        &prompts.sentences[index]
    }
}

/// Which sentences stand for "all profiles" of a training set.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProfileSet {
    /// The profiles as recorded: one sentence per distinct profile (the paper's "average
    /// embedding of all user profiles").
    #[default]
    Recorded,
    /// Every training variant of every profile: all sentences the network was trained on.
    TrainingVariants,
}

/// The distinct prompts of a training set, in order of first appearance (for the "unknown"
/// condition computed as the average embedding of all profiles).
pub fn all_profiles<'a>(
    metadata: impl IntoIterator<Item = &'a Metadata>,
    template: PromptTemplate,
    set: ProfileSet,
) -> Vec<String> {
    let mut seen = HashSet::new();
    let mut sentences = Vec::new();
    for m in metadata {
        let profile = Profile::from_metadata(m);
        let profiles = match set {
            ProfileSet::Recorded => vec![profile],
            ProfileSet::TrainingVariants => profile.training_variants(),
        };
        for p in profiles {
            let sentence = p.sentence(template);
            if seen.insert(sentence.clone()) {
                sentences.push(sentence);
            }
        }
    }
    sentences
}
