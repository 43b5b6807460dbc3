//! pdnav metrics against evo 1.38.1 on the real EuRoC V1_02_medium ground truth and a
//! deterministically perturbed estimate (see tests/fixtures/metrics/README.md).

use crate::metrics_support::euroc_perturbed;
use pdnav_core::geometry::align::Alignment;
use pdnav_core::io::shared_data::shared_data_or_skip;
use pdnav_core::io::tum::read_tum;
use pdnav_core::metrics::{
    aggregate, associate, evaluate, Dims, MetricsConfig, Protocol, ProtocolName, RpeDelta,
    SequenceMetrics, DEFAULT_MAX_DT,
};
use pdnav_core::trajectory::Trajectory;
use serde_json::Value;

const REL_TOL: f64 = 1e-6;

fn fixture() -> Value {
    serde_json::from_str(include_str!(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/metrics/evo_v1_02_medium.json"
    )))
    .unwrap()
}

fn close(name: &str, got: f64, want: &Value) {
    let want = want
        .as_f64()
        .unwrap_or_else(|| panic!("{name}: fixture value missing"));
    let rel = (got - want).abs() / want.abs();
    assert!(
        rel <= REL_TOL,
        "{name}: pdnav {got} vs reference {want} (relative {rel:e})"
    );
}

/// The matched pair, read back from TUM files written to a temporary folder.
fn matched_pair(test: &str) -> Option<(Trajectory, Trajectory)> {
    let shared = shared_data_or_skip(test)?;
    let csv = euroc_perturbed::ground_truth_csv(&shared);
    if !csv.is_file() {
        eprintln!("SKIPPED {test}: {} not found", csv.display());
        return None;
    }
    let (gt_text, est_text) = euroc_perturbed::tum_pair(&csv);
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("gt.tum"), gt_text).unwrap();
    std::fs::write(dir.path().join("est.tum"), est_text).unwrap();
    let gt = read_tum(dir.path().join("gt.tum")).unwrap();
    let est = read_tum(dir.path().join("est.tum")).unwrap();
    let m = associate(&gt, &est, DEFAULT_MAX_DT).unwrap();
    assert!(
        m.max_abs_dt > 2.9e-4 && m.max_abs_dt < 3.1e-4,
        "{}",
        m.max_abs_dt
    );
    Some((m.gt, m.est))
}

fn run(
    gt: &Trajectory,
    est: &Trajectory,
    alignment: Alignment,
    dims: Dims,
    all_pairs: bool,
) -> SequenceMetrics {
    let config = MetricsConfig {
        alignment,
        dims,
        rpe_deltas: vec![RpeDelta::Frames(1), RpeDelta::Frames(10)],
        rpe_all_pairs: all_pairs,
        ..MetricsConfig::default()
    };
    evaluate(gt, est, &config).unwrap()
}

#[test]
fn ape_and_rpe_match_evo() {
    let Some((gt, est)) = matched_pair("ape_and_rpe_match_evo") else {
        return;
    };
    let fx = fixture();
    assert_eq!(gt.len() as u64, fx["matched_poses"].as_u64().unwrap());
    for (key, alignment) in [
        ("none", Alignment::None),
        ("se3", Alignment::Se3),
        ("sim3", Alignment::Sim3),
        ("origin", Alignment::OriginPose),
    ] {
        let m = run(&gt, &est, alignment, Dims::Xyz, false);
        close(&format!("APE m {key}"), m.position.ate, &fx["ape_m"][key]);
        close(
            &format!("APE rad {key}"),
            m.orientation.as_ref().unwrap().ate,
            &fx["ape_rad"][key],
        );
        if alignment == Alignment::Sim3 {
            close("Sim(3) scale", m.alignment.scale, &fx["sim3_scale"]);
            close(
                "RPE m 10 sim3",
                m.position.rpe[1].value,
                &fx["rpe_m"]["10_sim3"],
            );
        }
        if alignment == Alignment::None {
            let o = m.orientation.as_ref().unwrap();
            close("RPE m 1", m.position.rpe[0].value, &fx["rpe_m"]["1"]);
            close("RPE m 10", m.position.rpe[1].value, &fx["rpe_m"]["10"]);
            close("RPE rad 1", o.rpe[0].value, &fx["rpe_rad"]["1"]);
            close("RPE rad 10", o.rpe[1].value, &fx["rpe_rad"]["10"]);
        }
    }
    let all = run(&gt, &est, Alignment::None, Dims::Xyz, true);
    close(
        "RPE m 10 all pairs",
        all.position.rpe[1].value,
        &fx["rpe_m"]["10_all_pairs"],
    );
    close(
        "RPE rad 10 all pairs",
        all.orientation.unwrap().rpe[1].value,
        &fx["rpe_rad"]["10_all_pairs"],
    );

    let xy_none = run(&gt, &est, Alignment::None, Dims::Xy, false);
    close(
        "APE m xy none",
        xy_none.position.ate,
        &fx["ape_m_xy"]["none"],
    );
    close(
        "RPE m 10 xy",
        xy_none.position.rpe[1].value,
        &fx["rpe_m"]["10_xy"],
    );
    let xy_se3 = run(&gt, &est, Alignment::Se3, Dims::Xy, false);
    close("APE m xy se3", xy_se3.position.ate, &fx["ape_m_xy"]["se3"]);
    close(
        "APE rad xy se3",
        xy_se3.orientation.unwrap().ate,
        &fx["ape_rad_xy"]["se3"],
    );
}

#[test]
fn protocols_match_numpy_formulas() {
    let Some((gt, est)) = matched_pair("protocols_match_numpy_formulas") else {
        return;
    };
    let fx = &fixture()["numpy_protocols_unaligned"];
    for (dims, key) in [(Dims::Xy, "2d"), (Dims::Xyz, "3d")] {
        for (name, fkey) in [
            (ProtocolName::Euclidean, "euclidean"),
            (ProtocolName::Ronin, "ronin"),
            (ProtocolName::PdCode, "pd_code"),
            (ProtocolName::Paper, "paper"),
        ] {
            let protocol = Protocol::by_name(name);
            let config = MetricsConfig {
                protocol,
                dims,
                ..MetricsConfig::default()
            };
            let m = evaluate(&gt, &est, &config).unwrap();
            let want = &fx[key][fkey];
            close(&format!("{key} {name} ATE"), m.position.ate, &want["ate"]);
            close(&format!("{key} {name} RTE"), m.position.rte, &want["rte"]);
            if name == ProtocolName::Paper {
                close(
                    &format!("{key} paper TLR"),
                    m.position.tlr.unwrap(),
                    &want["tlr"],
                );
                close(&format!("{key} paper MCS"), m.position.mcs, &want["mcs"]);
            }
            if name == ProtocolName::PdCode {
                let agg = aggregate(&protocol, std::slice::from_ref(&m)).unwrap();
                close(
                    &format!("{key} pd-code pooled MCS"),
                    agg.position.mcs.mean,
                    &want["mcs"],
                );
                close(
                    &format!("{key} pd-code pooled MCS std"),
                    agg.position.mcs.std,
                    &want["mcs_pooled_std"],
                );
            }
        }
    }
}
