//! pdnav-train's integration tests (the pipeline test, which owns burn's global RNG, is its own
//! binary: tests/train_pipeline).

mod checkpoint_digest;
mod errors;
