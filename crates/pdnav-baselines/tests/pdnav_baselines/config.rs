//! Configurations: every preset round-trips through JSON and validates; typos and settings
//! that do not fit together are refused, naming the field.

use pdnav_baselines::{
    Architecture, BaselineConfig, BaselinePreset, LossKind, Stamp, TargetKind, Trajectory,
};
use strum::VariantArray;

use crate::support::error;

#[test]
fn presets_round_trip_through_json_under_their_names() {
    assert_eq!(BaselinePreset::VARIANTS.len(), 11);
    for &preset in BaselinePreset::VARIANTS {
        let cfg = preset.config();
        cfg.validate().unwrap();
        assert_eq!(cfg.name, preset.name());
        assert_eq!(BaselinePreset::by_name(preset.name()).unwrap(), preset);
        let json = serde_json::to_string_pretty(&cfg).unwrap();
        let back: BaselineConfig = serde_json::from_str(&json).unwrap();
        assert_eq!(back, cfg, "{preset}");
    }
    let e = error(BaselinePreset::by_name("ronin-resnet-18"));
    assert!(
        e.contains("ronin-resnet-18") && e.contains("ionet-pd"),
        "{e}"
    );
}

#[test]
fn the_documented_quirk_flags_default_to_the_corrected_behaviour() {
    let mut json = serde_json::to_value(BaselinePreset::IonetPd.config()).unwrap();
    json["target"]["displacement_rotation"]
        .as_object_mut()
        .unwrap()
        .remove("pd_quat_bug");
    let cfg: BaselineConfig = serde_json::from_value(json).unwrap();
    assert_eq!(
        cfg.target,
        TargetKind::DisplacementRotation { pd_quat_bug: false }
    );
    let mut json = serde_json::to_value(BaselinePreset::RoninResnet.config()).unwrap();
    json["trajectory"]["velocity"]
        .as_object_mut()
        .unwrap()
        .remove("stamp");
    let cfg: BaselineConfig = serde_json::from_value(json).unwrap();
    assert_eq!(
        cfg.trajectory,
        Trajectory::Velocity {
            stamp: Stamp::Centre
        }
    );
}

#[test]
fn unknown_fields_are_refused_by_name() {
    let mut json = serde_json::to_value(BaselinePreset::TlioPd.config()).unwrap();
    json["network"]["tlio"]["head"]["fc_dims"] = 512.into();
    let e = serde_json::from_value::<BaselineConfig>(json)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown field `fc_dims`"), "{e}");
}

#[test]
fn settings_that_do_not_fit_are_named() {
    let invalid = |edit: &dyn Fn(&mut BaselineConfig)| {
        let mut cfg = BaselinePreset::IonetPd.config();
        edit(&mut cfg);
        error(cfg.validate())
    };
    let e = invalid(&|c| c.input.window = 20);
    assert!(
        e.contains("'ionet-pd'") && e.contains("window 20 is too short"),
        "{e}"
    );
    let e = invalid(&|c| c.target = TargetKind::Displacement);
    assert!(e.contains("needs") && e.contains("ionet6_dof"), "{e}");
    let e = invalid(&|c| c.loss = LossKind::Mse);
    assert!(e.contains("loss Mse does not apply to ionet6_dof"), "{e}");
    let e = invalid(&|c| c.recipe.stages.clear());
    assert!(e.contains("recipe.stages"), "{e}");
    let e = invalid(&|c| {
        if let Architecture::Ionet6Dof(n) = &mut c.network {
            n.dropout = 1.0;
        }
    });
    assert!(
        e.contains("network.ionet6_dof.dropout must be in [0, 1)"),
        "{e}"
    );

    let mut llio = BaselinePreset::Llio.config();
    llio.input.window = 110;
    let e = error(llio.validate());
    assert!(
        e.contains("not a whole number of network.llio.patch_len 25"),
        "{e}"
    );
    let mut resnet = BaselinePreset::RoninResnet.config();
    resnet.loss = LossKind::GaussianNll {
        detached_epochs: 10,
    };
    assert!(error(resnet.validate()).contains("does not apply to ronin_resnet"));
    let mut tcn = BaselinePreset::RoninTcn.config();
    tcn.input.window = 200;
    let e = error(tcn.validate());
    assert!(
        e.contains("history must be 1 to window − 2 = 198, got 253"),
        "{e}"
    );
}
