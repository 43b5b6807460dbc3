//! The diffusion schedule (squared cosine, zero terminal SNR), forward noising and the DPM-Solver++ sampler.

pub mod dpm_solver;
pub mod forward;
pub mod schedule;

pub use dpm_solver::{
    DpmSolverConfig, DpmSolverPlusPlus, DpmSolverRun, InferenceSchedule, SolverOrder,
    MAX_INFERENCE_STEPS,
};
pub use forward::{add_noise, TimestepDraw, TrainingTimesteps};
pub use schedule::{
    NoiseSchedule, COSINE_OFFSET, MAX_BETA, NUM_TRAIN_TIMESTEPS, TERMINAL_ALPHA_CUMPROD,
};
