//! The authors' prompt: a sentence naming the recording's profile (person, action, device, mounting,
//! environment, annotation), where any attribute may be "unknown".

use serde::{Deserialize, Serialize};

/// The word the authors put in a slot whose value is not known.
pub const UNKNOWN: &str = "unknown";

/// The two sentences of the authors' code, which differ in one word.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PromptTemplate {
    /// "This collected by {person} person doing ..." (training).
    Train,
    /// "This collected by {person} personnel doing ..." (validation and test; sic).
    Test,
}

/// The attributes of a recording that the prompt names.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Profile {
    pub person: String,
    pub action: String,
    pub device: String,
    pub mounted: String,
    pub environment: String,
    pub annotation: String,
}

impl Profile {
    /// Every slot "unknown".
    pub fn unknown() -> Self {
        let u = || UNKNOWN.to_string();
        Self {
            person: u(),
            action: u(),
            device: u(),
            mounted: u(),
            environment: u(),
            annotation: u(),
        }
    }

    /// The sentence, before the tokenizer's cleaning of `_`, `-` and `/`.
    pub fn sentence(&self, template: PromptTemplate) -> String {
        let person = match template {
            PromptTemplate::Train => "person",
            PromptTemplate::Test => "personnel",
        };
        format!(
            "This collected by {} {person} doing {} with {} device mounted on {} in {} environment with {} annotation.",
            self.person, self.action, self.device, self.mounted, self.environment, self.annotation
        )
    }

    /// The training set of profiles: each known attribute either keeps its value or becomes
    /// "unknown" (2^k profiles for k known attributes), in the authors' order (attributes sorted by
    /// name, the first varying slowest; the fully known profile is last). The authors' list also
    /// repeats entries (the dataset attribute is in the product but not the sentence, and the full
    /// profile is appended again); those repeats only change sampling weights and are left out.
    pub fn training_variants(&self) -> Vec<Profile> {
        // Sorted by name, as the authors' dictionary of attributes.
        type Slot = fn(&mut Profile) -> &mut String;
        let slots: [Slot; 6] = [
            |p| &mut p.action,
            |p| &mut p.annotation,
            |p| &mut p.device,
            |p| &mut p.environment,
            |p| &mut p.mounted,
            |p| &mut p.person,
        ];
        let mut variants = vec![Profile::unknown()];
        for slot in slots {
            let value = slot(&mut self.clone()).clone();
            if value == UNKNOWN {
                continue;
            }
            variants = variants
                .into_iter()
                .flat_map(|v| {
                    let mut known = v.clone();
                    *slot(&mut known) = value.clone();
                    [v, known]
                })
                .collect();
        }
        variants
    }
}
