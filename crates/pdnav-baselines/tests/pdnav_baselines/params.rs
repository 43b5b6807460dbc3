//! Parameter counts against the PyTorch values of baselines.md (§0.1, §10): trainable tensors
//! only, two LSTM bias vectors per gate.

use pdnav_baselines::{BaselinePreset, ParameterCounts};
use strum::VariantArray;

use crate::support::seeded;

/// PyTorch's `sum(p.numel())` for each preset's network (the loss's separately).
fn expected(preset: BaselinePreset) -> ParameterCounts {
    use BaselinePreset::*;
    let network = match preset {
        RoninResnet => 4_634_882,
        RoninResnetPd => 15_566_339,
        RoninLstm => 216_620,
        RoninLstmPd => 217_301,
        RoninTcn => 540_488,
        RoninTcnPd => 138_517,
        Tlio => 5_424_646,
        TlioPd => 5_031_430,
        Llio => 7_191_654,
        Ionet => ionet_pytorch_count(6, 96, 2, 2),
        IonetPd => 1_161_735,
    };
    let loss = if preset == IonetPd { 2 } else { 0 };
    ParameterCounts::new(network, loss)
}

/// The original IONet by PyTorch's convention: per layer and direction, 4h·(in + h) weights
/// plus 8h biases (b_ih and b_hh), the second layer taking both directions (2h); then the
/// linear readout 2h → outputs with bias.
fn ionet_pytorch_count(input: usize, h: usize, layers: usize, outputs: usize) -> usize {
    let lstm: usize = (0..layers)
        .map(|l| {
            let d_in = if l == 0 { input } else { 2 * h };
            2 * (4 * h * (d_in + h) + 8 * h)
        })
        .sum();
    lstm + 2 * h * outputs + outputs
}

#[test]
fn ionet_counts_302_978_by_pytorch_and_301_442_by_keras() {
    // 2 · (4·96·102 + 768) + 2 · (4·96·288 + 768) + 192·2 + 2.
    assert_eq!(ionet_pytorch_count(6, 96, 2, 2), 302_978);
    // Keras has one bias per gate: 4h fewer per direction and layer (§2.1).
    assert_eq!(ionet_pytorch_count(6, 96, 2, 2) - 2 * 2 * 4 * 96, 301_442);
}

#[test]
fn every_preset_has_the_pytorch_parameter_count() {
    let _rng = seeded(0);
    for &preset in BaselinePreset::VARIANTS {
        let counts = preset.config().parameter_counts().unwrap();
        assert_eq!(counts, expected(preset), "{preset}");
    }
}
