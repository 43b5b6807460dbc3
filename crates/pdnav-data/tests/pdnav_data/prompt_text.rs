//! Prompts against hand-written sentences, the 2^k training variants, the authors' weighting
//! (rebuilt here from their duplicated list), seeded sampling and the "all profiles" list.

use std::collections::{HashMap, HashSet};

use pdnav_data::prompt::{
    all_profiles, Attribute, Profile, ProfileSet, PromptConfig, PromptSampler, PromptTemplate,
    TrainingPrompts, VariantWeighting, UNKNOWN,
};
use pdnav_data::Metadata;
use strum::VariantArray;

fn some(s: &str) -> Option<String> {
    Some(s.to_string())
}

/// RoNIN as the authors describe it (datasets-and-oracles §4).
fn ronin() -> Metadata {
    Metadata {
        dataset: "RoNIN".into(),
        sequence: "a000_1".into(),
        person: None,
        action: some("walking"),
        device: some("asus4"),
        placement: some("handheld"),
        environment: None,
        annotation: some("ARCore"),
    }
}

/// A RIDI file name: person "dan", placement with the trial digit.
fn ridi() -> Metadata {
    Metadata {
        dataset: "RIDI".into(),
        sequence: "dan_handheld_speed1".into(),
        person: some("dan"),
        action: some("walking"),
        placement: some("handheld_speed1"),
        annotation: some("tango"),
        ..Metadata::default()
    }
}

#[test]
fn sentences_follow_the_papers_template() {
    let p = Profile::from_metadata(&ronin());
    assert_eq!(
        p.sentence(PromptTemplate::AuthorsTest),
        "This collected by unknown personnel doing walking with asus4 device mounted on handheld \
         in unknown environment with ARCore annotation."
    );
    let train = "This collected by unknown person doing walking with asus4 device mounted on \
                 handheld in unknown environment with ARCore annotation.";
    assert_eq!(p.sentence(PromptTemplate::AuthorsTrain), train);
    assert_eq!(p.sentence(PromptTemplate::Paper), train);
    assert_eq!(PromptTemplate::default(), PromptTemplate::Paper);
    assert_eq!(
        Profile::from_metadata(&ridi()).sentence(PromptTemplate::Paper),
        "This collected by dan person doing walking with unknown device mounted on handheld \
         speed1 in unknown environment with tango annotation."
    );
    assert_eq!(
        Profile::unknown().sentence(PromptTemplate::AuthorsTest),
        "This collected by unknown personnel doing unknown with unknown device mounted on \
         unknown in unknown environment with unknown annotation."
    );
}

#[test]
fn separators_become_spaces_and_blanks_become_unknown() {
    let m = Metadata {
        person: some("  "),
        action: some("Unknown"),
        device: some("nexus-5x/google_pixel"),
        placement: some(""),
        environment: some(" office "),
        annotation: some("unknown"),
        ..Metadata::default()
    };
    let p = Profile::from_metadata(&m);
    assert_eq!(p.known(), [Attribute::Device, Attribute::Environment]);
    assert_eq!(
        p.sentence(PromptTemplate::Paper),
        "This collected by unknown person doing unknown with nexus 5x google pixel device mounted \
         on unknown in office environment with unknown annotation."
    );
}

#[test]
fn variants_are_every_subset_of_known_attributes() {
    let full = Profile::from_metadata(&ridi());
    for k in 0..=Attribute::VARIANTS.len() {
        // Keep the first k attributes of a fully known profile.
        let mut profile = Profile {
            person: "p".into(),
            action: "a".into(),
            device: "d".into(),
            mounted: "m".into(),
            environment: "e".into(),
            annotation: "n".into(),
        };
        profile = profile.with_unknown(&Attribute::VARIANTS[k..]);
        let variants = profile.training_variants();
        assert_eq!(variants.len(), 1 << k, "k = {k}");
        assert_eq!(variants.first(), Some(&Profile::unknown()));
        assert_eq!(variants.last(), Some(&profile));
        let distinct: HashSet<String> = variants
            .iter()
            .map(|v| v.sentence(PromptTemplate::Paper))
            .collect();
        assert_eq!(distinct.len(), 1 << k);
        // Each variant is the profile with some known attributes hidden, and each subset occurs.
        let subsets: HashSet<Vec<Attribute>> = variants
            .iter()
            .map(|v| {
                Attribute::VARIANTS
                    .iter()
                    .copied()
                    .filter(|&a| v.get(a) == UNKNOWN && profile.get(a) != UNKNOWN)
                    .collect()
            })
            .collect();
        assert_eq!(subsets.len(), 1 << k);
        for v in &variants {
            for &a in Attribute::VARIANTS {
                assert!(v.get(a) == UNKNOWN || v.get(a) == profile.get(a));
            }
        }
    }
    // RIDI: person, action, mounted and annotation known.
    assert_eq!(full.known().len(), 4);
    assert_eq!(full.training_variants().len(), 16);
}

#[test]
fn variants_keep_the_authors_order() {
    // Attributes sorted by name, the first varying slowest, "unknown" before the value.
    let p = Profile::unknown();
    let p = Profile {
        action: "walking".into(),
        person: "dan".into(),
        ..p
    };
    let order: Vec<(String, String)> = p
        .training_variants()
        .into_iter()
        .map(|v| (v.action, v.person))
        .collect();
    let pair = |a: &str, b: &str| (a.to_string(), b.to_string());
    assert_eq!(
        order,
        [
            pair(UNKNOWN, UNKNOWN),
            pair(UNKNOWN, "dan"),
            pair("walking", UNKNOWN),
            pair("walking", "dan")
        ]
    );
}

/// The authors' list, rebuilt independently: the product over their 7 attributes sorted by key
/// (the dataset among them but not in the sentence), each known one "unknown" or its value,
/// then the full sentence once more; the last entry is drawn with probability 1/2, the others
/// uniformly. Returns the probability of each distinct sentence.
fn authors_distribution(m: &Metadata) -> HashMap<String, f64> {
    let value = |v: &Option<String>| v.clone().unwrap_or_else(|| UNKNOWN.to_string());
    let attributes = [
        ("action", value(&m.action)),
        ("annotation", value(&m.annotation)),
        ("dataset", m.dataset.clone()),
        ("device", value(&m.device)),
        ("environment", value(&m.environment)),
        ("mounted", value(&m.placement)),
        ("person", value(&m.person)),
    ];
    let mut list: Vec<HashMap<&str, String>> = vec![HashMap::new()];
    for (key, v) in &attributes {
        let options: Vec<String> = if v == UNKNOWN {
            vec![UNKNOWN.to_string()]
        } else {
            vec![UNKNOWN.to_string(), v.clone()]
        };
        list = list
            .into_iter()
            .flat_map(|d| {
                options.iter().map(move |o| {
                    let mut d = d.clone();
                    d.insert(*key, o.clone());
                    d
                })
            })
            .collect();
    }
    list.push(attributes.iter().map(|(k, v)| (*k, v.clone())).collect());
    let sentence = |d: &HashMap<&str, String>| {
        format!(
            "This collected by {} person doing {} with {} device mounted on {} in {} environment with {} annotation.",
            d["person"], d["action"], d["device"], d["mounted"], d["environment"], d["annotation"]
        )
        .replace(['_', '-', '/'], " ")
    };
    let n = list.len();
    let mut p = HashMap::new();
    for (i, d) in list.iter().enumerate() {
        let w = if i == n - 1 {
            0.5
        } else {
            0.5 / (n - 1) as f64
        };
        *p.entry(sentence(d)).or_insert(0.0) += w;
    }
    p
}

#[test]
fn authors_weighting_equals_their_duplicated_list() {
    for m in [ridi(), ronin(), Metadata::default()] {
        let prompts = TrainingPrompts::from_metadata(&m, PromptTemplate::Paper);
        let ours: HashMap<String, f64> = prompts
            .sentences()
            .iter()
            .cloned()
            .zip(prompts.probabilities(VariantWeighting::Authors))
            .collect();
        let theirs = authors_distribution(&m);
        assert_eq!(ours.len(), theirs.len());
        for (s, p) in &theirs {
            assert!((ours[s] - p).abs() < 1e-12, "{s}: {} vs {p}", ours[s]);
        }
    }
    // RIDI (k = 4): the full prompt ≈ 53 %, as docs/MODEL.md, authors' code §7 says.
    let ridi = TrainingPrompts::from_metadata(&ridi(), PromptTemplate::Paper);
    assert!(ridi
        .full()
        .starts_with("This collected by dan person doing walking"));
    let p = ridi.probabilities(VariantWeighting::Authors);
    assert!((p[15] - 0.53125).abs() < 1e-12);
    assert!(p[..15].iter().all(|&q| (q - 1.0 / 32.0).abs() < 1e-12));
    assert!(ridi
        .probabilities(VariantWeighting::Uniform)
        .iter()
        .all(|&q| q == 1.0 / 16.0));
    assert_eq!(ridi.full(), ridi.sentences()[15]);
}

#[test]
fn sampler_draws_with_the_weighting_and_is_seeded() {
    let m = Metadata {
        action: some("walking"),
        device: some("asus4"),
        ..Metadata::default()
    };
    let prompts = TrainingPrompts::from_metadata(&m, PromptTemplate::Paper);
    assert_eq!(prompts.sentences().len(), 4);
    for weighting in [VariantWeighting::Authors, VariantWeighting::Uniform] {
        let mut sampler = PromptSampler::new(weighting, 11);
        let draws = 40_000;
        let mut counts: HashMap<&str, usize> = HashMap::new();
        for _ in 0..draws {
            *counts.entry(sampler.draw(&prompts)).or_insert(0) += 1;
        }
        for (s, p) in prompts
            .sentences()
            .iter()
            .zip(prompts.probabilities(weighting))
        {
            let f = counts.get(s.as_str()).copied().unwrap_or(0) as f64 / draws as f64;
            assert!((f - p).abs() < 0.01, "{weighting:?} {s}: {f} vs {p}");
        }
    }
    let sequence = |seed| {
        let mut s = PromptSampler::new(VariantWeighting::Authors, seed);
        (0..200)
            .map(|_| s.draw(&prompts).to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(sequence(5), sequence(5));
    assert_ne!(sequence(5), sequence(6));
}

#[test]
fn all_profiles_lists_distinct_prompts() {
    let a = Metadata {
        action: some("walking"),
        device: some("asus4"),
        ..Metadata::default()
    };
    let b = Metadata {
        action: some("walking"),
        person: some("dan"),
        ..Metadata::default()
    };
    let set = [a.clone(), b.clone(), a.clone()];
    let recorded = all_profiles(&set, PromptTemplate::Paper, ProfileSet::Recorded);
    assert_eq!(
        recorded,
        [a.clone(), b.clone()].map(|m| Profile::from_metadata(&m).sentence(PromptTemplate::Paper))
    );
    // 4 + 4 variants, sharing the all-unknown and the action-only sentences.
    let variants = all_profiles(&set, PromptTemplate::Paper, ProfileSet::TrainingVariants);
    assert_eq!(variants.len(), 6);
    assert_eq!(variants.iter().collect::<HashSet<_>>().len(), 6);
    assert!(variants.contains(&Profile::unknown().sentence(PromptTemplate::Paper)));
}

#[test]
fn templates_and_configs_have_stable_names() {
    let names: Vec<_> = PromptTemplate::VARIANTS.iter().map(|t| t.name()).collect();
    assert_eq!(names, ["paper", "authors-train", "authors-test"]);
    for &t in PromptTemplate::VARIANTS {
        assert_eq!(t.name().parse::<PromptTemplate>().unwrap(), t);
        assert_eq!(serde_json::to_string(&t).unwrap(), format!("\"{t}\""));
    }
    let err = "personnel"
        .parse::<PromptTemplate>()
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        "unknown prompt template \"personnel\" (expected paper, authors-train or authors-test)"
    );
    let config: PromptConfig = serde_json::from_str(
        r#"{"train_template": "authors-train", "test_template": "authors-test", "weighting": "authors"}"#,
    )
    .unwrap();
    assert_eq!(config, PromptConfig::authors());
    assert_eq!(PromptConfig::default().test_template, PromptTemplate::Paper);
    assert_eq!(
        serde_json::to_string(&VariantWeighting::Uniform).unwrap(),
        "\"uniform\""
    );
}
