//! Cutting recordings into the paper's network samples and preparing them for the model.
//!
//! * [`WindowConfig`]: 100-sample windows, stride 33 for training (the authors' count) and 100 at
//!   test time, where the tail is covered by a final end-aligned window and [`stitch`] joins
//!   the per-window outputs back into one series;
//! * [`Window`]: world-frame specific force and angular rate (`x`, 6 × 100 f32) and, with
//!   ground truth, velocity and angular-velocity labels (`y`, 6 × 100 f32);
//! * [`WindowFrame`]: the world frame (the paper's) or the device's heading frame;
//! * [`YawAugmentation`]: the random rotation about world z applied to inputs and labels alike;
//! * [`SensorAugmentation`]: a real phone's errors (attitude tilt, bias, scale, noise) on inputs;
//! * [`WindowSpan`]: a training window with a margin, for random start offsets and gait-speed
//!   time stretch drawn at batch time;
//! * [`Standardization`]: the global divisors of the STFT (the paper's, or computed from a
//!   training set);
//! * [`Batch`]: windows stacked into flat `(B, 6, 100)` arrays.

mod batch;
mod frame;
mod rotation;
mod sensor_augmentation;
mod span;
mod standardization;
mod tiling;
mod window;
mod yaw_augmentation;

pub use batch::Batch;
pub use frame::{device_heading, WindowFrame};
pub use rotation::{rotate_triplets, rotate_yaw};
pub use sensor_augmentation::SensorAugmentation;
pub use span::{WindowSpan, MAX_TIME_STRETCH};
pub use standardization::{
    Standardization, PAPER_ACC_STD, PAPER_ANG_VEL_STD, PAPER_GYRO_STD, PAPER_STD_SCALING,
    PAPER_VEL_STD,
};
pub use tiling::{stitch, Tile, Tiling, WindowConfig, TEST_STRIDE, TRAIN_STRIDE, WINDOW_LENGTH};
pub use window::{Window, AXES, CHANNELS, REST_SPEED_M_S};
pub use yaw_augmentation::YawAugmentation;
