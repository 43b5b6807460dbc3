//! Building a configuration's [`Target`] from a batch of windows' dense labels: velocity
//! (B, 3, T) in m/s and, for the rotation target, angular velocity (B, 3, T) in rad/s, both in
//! the frame of the inputs (world for every PD preset), sampled at the input rate.

use burn::prelude::*;
use burn::tensor::TensorData;

use crate::config::{BaselineConfig, TargetKind};
use crate::output::Target;
use crate::{Error, Result};

impl BaselineConfig {
    /// The target of windows whose labels are `velocity` and, for
    /// [`TargetKind::DisplacementRotation`], `angular_velocity`, at `input.rate_hz`.
    pub fn build_target(
        &self,
        velocity: Tensor<3>,
        angular_velocity: Option<Tensor<3>>,
    ) -> Result<Target> {
        self.target
            .build(velocity, angular_velocity, self.input.rate_hz)
    }
}

impl TargetKind {
    /// See [`BaselineConfig::build_target`]; `rate_hz` gives dt = 1/rate.
    pub fn build(
        &self,
        velocity: Tensor<3>,
        angular_velocity: Option<Tensor<3>>,
        rate_hz: f64,
    ) -> Result<Target> {
        check_labels("velocity labels", &velocity)?;
        let dt = 1.0 / rate_hz;
        let [b, _, _] = velocity.dims();
        Ok(match *self {
            TargetKind::MeanHorizontalVelocity => {
                Target::Window(velocity.narrow(1, 0, 2).mean_dim(2).reshape([b, 2]))
            }
            TargetKind::Displacement => Target::Window(displacement(velocity, dt)),
            TargetKind::DenseVelocity { dims } => Target::Dense(velocity.narrow(1, 0, dims)),
            TargetKind::Polar { stride } => {
                Target::Window(polar_chords(velocity, stride, rate_hz)?)
            }
            TargetKind::DisplacementRotation { pd_quat_bug } => {
                let omega = angular_velocity.ok_or_else(|| {
                    Error::InvalidInput(
                        "the displacement-rotation target needs angular-velocity labels".into(),
                    )
                })?;
                if omega.dims() != velocity.dims() {
                    return Err(Error::ShapeMismatch {
                        tensor: "angular-velocity labels".into(),
                        expected: format!("{:?} (the velocity labels')", velocity.dims()),
                        actual: omega.dims().to_vec(),
                    });
                }
                Target::Pose {
                    displacement: displacement(velocity, dt),
                    rotation: integrate_rotation(omega, rate_hz, pd_quat_bug)?,
                }
            }
        })
    }
}

/// Σ v·dt over the window, (B, 3).
fn displacement(velocity: Tensor<3>, dt: f64) -> Tensor<2> {
    let [b, c, _] = velocity.dims();
    (velocity.sum_dim(2) * dt).reshape([b, c])
}

fn check_labels(what: &str, labels: &Tensor<3>) -> Result<()> {
    let [b, c, t] = labels.dims();
    if b == 0 || c != 3 || t == 0 {
        return Err(Error::ShapeMismatch {
            tensor: what.into(),
            expected: "(B ≥ 1, 3, T ≥ 1)".into(),
            actual: labels.dims().to_vec(),
        });
    }
    Ok(())
}

/// IONet's polar target (Δl, Δψ), (B, 2), from velocity (B, 3, T): with c = T/2 and
/// a = c − stride/2, the central chord d = Σ_{a ≤ k < a+stride} v_k·dt and the chord before it
/// d' over [a − stride, a); Δl = |d_xy| and Δψ = heading(d) − heading(d') wrapped to [−π, π).
pub fn polar_chords(velocity: Tensor<3>, stride: usize, rate_hz: f64) -> Result<Tensor<2>> {
    check_labels("velocity labels", &velocity)?;
    let [b, _, t] = velocity.dims();
    let a = (t / 2).saturating_sub(stride / 2);
    if stride == 0 || a < stride || a + stride > t {
        return Err(Error::InvalidInput(format!(
            "polar target: windows of {t} samples cannot hold a central chord of {stride} \
             samples and the one before it"
        )));
    }
    let dt = 1.0 / rate_hz;
    let chord = |from: usize| {
        velocity
            .clone()
            .narrow(1, 0, 2)
            .narrow(2, from, stride)
            .sum_dim(2)
            * dt
    };
    let (d, before) = (chord(a), chord(a - stride));
    let heading = |d: Tensor<3>| d.clone().narrow(1, 1, 1).atan2(d.narrow(1, 0, 1));
    let length = d.clone().powi_scalar(2).sum_dim(1).sqrt();
    let turn = heading(d) - heading(before);
    let tau = std::f64::consts::TAU;
    let turn = turn.clone() - ((turn + std::f64::consts::PI) / tau).floor() * tau;
    Ok(Tensor::cat(vec![length, turn], 1).reshape([b, 2]))
}

/// The rotation over each window (B, 4, w x y z) integrated from world-frame angular velocity
/// (B, 3, T) at `rate_hz`, from the identity: q ← Exp(ω_k·dt) ⊗ q, world increments composing
/// on the left.
///
/// With `pd_quat_bug`, PD's `angular_velocity_to_quaternion` instead (Q-P1): the step
/// [cos(θ/2), ω/θ·sin(θ/2)] with θ = |ω|·dt, whose axis has norm 1/dt, composed on the right
/// and renormalised each step (identity below θ = 1e-8).
pub fn integrate_rotation(
    angular_velocity: Tensor<3>,
    rate_hz: f64,
    pd_quat_bug: bool,
) -> Result<Tensor<2>> {
    check_labels("angular-velocity labels", &angular_velocity)?;
    let [b, _, t] = angular_velocity.dims();
    let device = angular_velocity.device();
    let omega: Vec<f32> = angular_velocity
        .into_data()
        .try_into_vec_as::<f32>()
        .map_err(|e| Error::ReadBack {
            what: "angular-velocity labels".into(),
            cause: format!("{e:?}"),
        })?;
    let dt = 1.0 / rate_hz;
    let mut out = Vec::with_capacity(4 * b);
    for window in omega.chunks_exact(3 * t) {
        let mut q = [1.0, 0.0, 0.0, 0.0];
        for k in 0..t {
            let w = [0, 1, 2].map(|axis| f64::from(window[axis * t + k]));
            let norm = w.iter().map(|v| v * v).sum::<f64>().sqrt();
            q = if pd_quat_bug {
                let theta = norm * dt;
                let step = if theta < 1e-8 {
                    [1.0, 0.0, 0.0, 0.0]
                } else {
                    let s = (theta / 2.0).sin() / theta;
                    [(theta / 2.0).cos(), w[0] * s, w[1] * s, w[2] * s]
                };
                normalised(multiply(q, step))
            } else {
                let angle = norm * dt;
                // sin(θ/2)/|ω| → dt/2 as |ω| → 0.
                let s = if norm > 0.0 {
                    (angle / 2.0).sin() / norm
                } else {
                    dt / 2.0
                };
                normalised(multiply(
                    [(angle / 2.0).cos(), w[0] * s, w[1] * s, w[2] * s],
                    q,
                ))
            };
        }
        out.extend(q.map(|v| v as f32));
    }
    Ok(Tensor::from_data(TensorData::new(out, [b, 4]), &device))
}

/// The Hamilton product a ⊗ b of w, x, y, z quaternions.
fn multiply(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

fn normalised(q: [f64; 4]) -> [f64; 4] {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    q.map(|v| v / n)
}
