//! FLOPs per window (2·MAC at batch 1) against the values measured for PD's configurations
//! (baselines.md §0.4; the paper's FLOPs column is 4× these, 16× for the TCN).

use pdnav_baselines::BaselinePreset;

/// The measured GFLOPs per window, within 3 % (the LSTM's and IoNet's were counted by hand,
/// and given to two digits).
#[test]
fn pd_presets_match_the_measured_flops() {
    for (preset, measured) in [
        (BaselinePreset::TlioPd, 0.044),
        (BaselinePreset::RoninResnetPd, 0.179),
        (BaselinePreset::Llio, 0.053),
        (BaselinePreset::RoninLstmPd, 0.042),
        (BaselinePreset::RoninTcnPd, 0.034),
        (BaselinePreset::IonetPd, 0.10),
    ] {
        let g = preset.config().window_flops().unwrap() as f64 / 1e9;
        assert!(
            (g / measured - 1.0).abs() < 0.03,
            "{preset}: {g:.4} GFLOPs, measured {measured}"
        );
    }
}

#[test]
fn ionet_flops_are_its_lstm_gate_products() {
    // Per step: layer 1, 2 directions × 4·96·(6 + 96); layer 2, 2 × 4·96·(192 + 96); 200 steps;
    // plus the readout 192·2.
    let macs = 200 * (2 * 4 * 96 * 102 + 2 * 4 * 96 * 288) + 192 * 2;
    assert_eq!(
        BaselinePreset::Ionet.config().window_flops().unwrap(),
        2 * macs as u64
    );
}
