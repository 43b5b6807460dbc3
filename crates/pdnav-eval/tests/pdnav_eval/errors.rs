//! Bad inputs to inference give clear errors naming the file, and never replace a file.

use pdnav_eval::estimators::load;
use pdnav_eval::inference::{infer_file, InferOptions, InferPaths};

#[test]
fn inputs_without_the_needed_columns_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("phone.csv");
    let mut text = String::from("time_s,acc_x,acc_y,acc_z\n");
    for i in 0..300 {
        text.push_str(&format!("{},0,0,9.81\n", i as f64 * 0.01));
    }
    std::fs::write(&csv, text).unwrap();
    // A real (untrained) model, so that the input is what fails.
    let model_dir = d.path().join("model");
    let cfg = pdnav_model::pedestrian_diffusion::PdConfig::tiny();
    let model = pdnav_model::pedestrian_diffusion::PedestrianDiffusion::new(
        &cfg,
        &burn::prelude::Device::flex(),
    )
    .unwrap();
    pdnav_model::pedestrian_diffusion::save_pd(&model_dir, &model, &cfg).unwrap();
    let paths = InferPaths {
        input: csv.clone(),
        tum: d.path().join("out.tum"),
        dense: d.path().join("out.csv"),
    };
    let estimator = load(&model_dir).unwrap();
    let e = infer_file(
        estimator.as_ref(),
        &paths,
        None,
        None,
        &InferOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("phone.csv") && e.contains("gyro"), "{e}");
    assert!(!paths.tum.exists() && !paths.dense.exists());

    // Outputs that would replace the input, or each other, are refused before anything runs.
    let before = std::fs::read(&csv).unwrap();
    let same = d.path().join("same.tum");
    for (tum, dense, expected) in [
        (
            csv.clone(),
            d.path().join("x.csv"),
            "is the input recording",
        ),
        (
            d.path().join("x.tum"),
            csv.clone(),
            "is the input recording",
        ),
        (same.clone(), same, "name them apart"),
    ] {
        let paths = InferPaths {
            input: csv.clone(),
            tum,
            dense,
        };
        let options = InferOptions::default();
        let e = infer_file(estimator.as_ref(), &paths, None, None, &options)
            .unwrap_err()
            .to_string();
        assert!(e.contains(expected), "{e}");
    }
    assert_eq!(std::fs::read(&csv).unwrap(), before);
}
