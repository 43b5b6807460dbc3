//! Resuming training from a checkpoint: restored parameter ids reconnect a saved AdamW record
//! to a loaded model, so the next step equals the one the uninterrupted run takes.
//!
//! The temporal convolutions' dropout draws from the device's global RNG, which the test seeds
//! before each step, so no other test may draw from it meanwhile (see the binary's notes).

use burn::optim::{AdamWConfig, GradientsParams};
use burn::prelude::*;
use pdnav_model::pedestrian_diffusion::{
    load_pd, param_ids, restore_param_ids, save_pd, PdConfig, PedestrianDiffusion,
};
use rand::rngs::StdRng;
use rand::SeedableRng;

use crate::own_global_rng;
use crate::pd_support::{max_abs_diff, prompts, windows};

#[test]
fn restored_parameter_ids_let_the_optimiser_resume() {
    let _rng = own_global_rng();
    let device = Device::flex().autodiff();
    let config = PdConfig::tiny().regression();
    let (imu, target) = windows(2, 2, &device);
    let p = prompts(2);
    let step = |model: PedestrianDiffusion, optim: &mut burn::optim::ModuleOptimizer| {
        device.seed(42);
        let loss = model
            .training_loss(
                imu.clone(),
                target.clone(),
                &p,
                &mut StdRng::seed_from_u64(0),
            )
            .unwrap()
            .total;
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        optim.step(1e-3, model, grads)
    };
    let mut optim = AdamWConfig::new().init();
    let model = step(
        PedestrianDiffusion::new(&config, &device).unwrap(),
        &mut optim,
    );
    let ids = param_ids(&model);
    assert!(ids.len() > 100);
    assert!(
        ids.keys().any(|k| k == "unet.conv_in.weight"),
        "{:?}",
        ids.keys().next()
    );

    let dir = tempfile::tempdir().unwrap();
    save_pd(dir.path(), &model, &config).unwrap();
    let (_, loaded) = load_pd(dir.path(), &device).unwrap();
    assert_ne!(param_ids(&loaded), ids, "loading gives fresh ids");
    let restored = restore_param_ids(loaded, &ids).unwrap();
    assert_eq!(param_ids(&restored), ids);

    // The same second step from the original and from the checkpoint + optimiser record.
    let mut resumed = AdamWConfig::new().init().load_record(optim.to_record());
    let continued = step(model, &mut optim);
    let from_checkpoint = step(restored, &mut resumed);
    let (check, _) = windows(1, 3, &Device::flex());
    let a = continued.predict(check.clone(), &p[..1], 1, 0).unwrap();
    let b = from_checkpoint.predict(check, &p[..1], 1, 0).unwrap();
    assert!(max_abs_diff(a, b) < 1e-6);
}
