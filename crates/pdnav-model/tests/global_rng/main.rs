//! The tests that own burn's process-global RNG: they seed it (`Device::seed`) and rely on the
//! draws that follow, which the temporal convolutions' dropout and fresh weights take from it.
//! Any other test drawing from it meanwhile would change their results, so they have a binary of
//! their own, away from the `pdnav_model` tests, and each holds [`own_global_rng`] while it runs,
//! since the test harness runs the tests of one binary on parallel threads.

use std::sync::{Mutex, MutexGuard, PoisonError};

mod pd_overfit;
mod pd_resume;
#[path = "../pdnav_model/pd_support/mod.rs"]
mod pd_support;

static GLOBAL_RNG: Mutex<()> = Mutex::new(());

/// Excludes the other tests of this binary until the guard is dropped (a test that failed while
/// holding it does not block the rest).
pub fn own_global_rng() -> MutexGuard<'static, ()> {
    GLOBAL_RNG.lock().unwrap_or_else(PoisonError::into_inner)
}
