//! Geometry on nalgebra: quaternion conventions, rotation of series, angular velocity,
//! integration and trajectory alignment. One concern per file.

pub mod align;
mod angular_velocity;
mod integrate;
mod quaternion;
mod rotate;
#[cfg(test)]
mod test_support;

pub use align::{align_position_yaw, align_trajectory, umeyama, Alignment, Similarity};
pub use angular_velocity::{angular_velocity, AngularVelocityFrame};
pub use integrate::{integrate_angular_velocity, integrate_velocity, Integrator};
pub use quaternion::{make_sign_continuous, parse_quat, quat_components, QuatOrder, MIN_QUAT_NORM};
pub use rotate::{rotate_series, rotate_series_inverse};
