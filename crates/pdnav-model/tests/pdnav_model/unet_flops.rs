//! Analytic FLOPs against torch's FlopCounterMode on diffusers' UNet3DConditionModel
//! (tests/fixtures/unet/reference_counts.json; FLOPs = 2·MAC, batch 1).

use pdnav_model::unet::{unet_flops, SampleGeometry, Unet3dConfig, UnetFlops};

use crate::unet_support::{config_from_reference, reference};

/// The fixture's geometries: (frames, height, width, context tokens).
fn geometry(name: &str) -> SampleGeometry {
    match name {
        "paper" => SampleGeometry::PAPER,
        "odd" => SampleGeometry {
            frames: 3,
            height: 5,
            width: 3,
            context_tokens: 7,
        },
        other => panic!("unknown geometry {other}"),
    }
}

#[test]
fn flops_equal_torch_flop_counter_for_every_config_and_geometry() {
    let reference = reference();
    for (name, entry) in reference["configs"].as_object().expect("configs") {
        let config = config_from_reference(entry);
        for (g, counts) in entry["flops"].as_object().expect("flops") {
            let n = |k: &str| counts[k].as_u64().unwrap();
            let expected = UnetFlops {
                convolution: n("convolution"),
                linear: n("linear"),
                attention: n("attention"),
            };
            let got = unet_flops(&config, geometry(g));
            assert_eq!(got, expected, "{name} {g}");
            assert_eq!(got.total(), n("total"), "{name} {g}");
        }
    }
}

#[test]
fn paper_window_lands_on_the_authors_measurement() {
    let unet = unet_flops(&Unet3dConfig::paper(), SampleGeometry::PAPER).total();
    assert_eq!(unet, 5_827_592_192);
    // VAE encoder: Conv3d(6 → 1024, kernel 16×8×2) at one position, then fc_mu and fc_logvar.
    let vae = 2 * 6 * 16 * 8 * 2 * 1024 + 2 * 2 * 1024 * 512;
    let gflops = (unet + vae) as f64 / 1e9;
    assert!((gflops - 5.83).abs() < 0.005, "{gflops}");
}
