//! Exact time derivatives of analytic motion, so that the simulated accelerometer and gyroscope
//! are the true second derivative of the position and the true rate of the orientation (no
//! finite differences, no anti-alias filtering needed).
//!
//! A [`Jet`] is a scalar function of time at one instant with its first two derivatives; jet
//! arithmetic applies the product and chain rules. [`Kinematics`] is a moving frame (position,
//! orientation and their rates, all in the parent frame) and [`Kinematics::then`] chains frames:
//! path → body → limb → device.

use std::ops::{Add, Mul, Neg, Sub};

use nalgebra::{Unit, UnitQuaternion, Vector3};

/// A scalar function of time at one instant: value, first and second time derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jet {
    pub value: f64,
    pub rate: f64,
    pub accel: f64,
}

impl Jet {
    pub const ZERO: Jet = Jet::constant(0.0);

    pub const fn new(value: f64, rate: f64, accel: f64) -> Jet {
        Jet { value, rate, accel }
    }

    pub const fn constant(value: f64) -> Jet {
        Jet::new(value, 0.0, 0.0)
    }

    /// The jet of `t` itself at time `t`.
    pub const fn time(t: f64) -> Jet {
        Jet::new(t, 1.0, 0.0)
    }

    pub fn sin(self) -> Jet {
        let (s, c) = self.value.sin_cos();
        Jet::new(s, c * self.rate, c * self.accel - s * self.rate * self.rate)
    }

    pub fn cos(self) -> Jet {
        let (s, c) = self.value.sin_cos();
        Jet::new(
            c,
            -s * self.rate,
            -s * self.accel - c * self.rate * self.rate,
        )
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, o: Jet) -> Jet {
        Jet::new(
            self.value + o.value,
            self.rate + o.rate,
            self.accel + o.accel,
        )
    }
}

impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        Jet::new(
            self.value - o.value,
            self.rate - o.rate,
            self.accel - o.accel,
        )
    }
}

impl Neg for Jet {
    type Output = Jet;
    fn neg(self) -> Jet {
        Jet::new(-self.value, -self.rate, -self.accel)
    }
}

impl Mul for Jet {
    type Output = Jet;
    fn mul(self, o: Jet) -> Jet {
        Jet::new(
            self.value * o.value,
            self.rate * o.value + self.value * o.rate,
            self.accel * o.value + 2.0 * self.rate * o.rate + self.value * o.accel,
        )
    }
}

impl Mul<f64> for Jet {
    type Output = Jet;
    fn mul(self, k: f64) -> Jet {
        Jet::new(self.value * k, self.rate * k, self.accel * k)
    }
}

/// A vector function of time at one instant: value, first and second time derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vector3Jet {
    pub value: Vector3<f64>,
    pub rate: Vector3<f64>,
    pub accel: Vector3<f64>,
}

impl Vector3Jet {
    pub fn new(x: Jet, y: Jet, z: Jet) -> Vector3Jet {
        Vector3Jet {
            value: Vector3::new(x.value, y.value, z.value),
            rate: Vector3::new(x.rate, y.rate, z.rate),
            accel: Vector3::new(x.accel, y.accel, z.accel),
        }
    }

    pub fn constant(value: Vector3<f64>) -> Vector3Jet {
        Vector3Jet {
            value,
            rate: Vector3::zeros(),
            accel: Vector3::zeros(),
        }
    }
}

/// A moving frame relative to its parent: position, velocity and acceleration of its origin,
/// orientation (child → parent) and its angular velocity and acceleration, all expressed in the
/// parent frame and differentiated in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    pub position: Vector3<f64>,
    pub velocity: Vector3<f64>,
    pub acceleration: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    pub angular_velocity: Vector3<f64>,
    pub angular_acceleration: Vector3<f64>,
}

impl Kinematics {
    pub fn identity() -> Kinematics {
        Kinematics {
            position: Vector3::zeros(),
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }

    /// A frame displaced by `offset` (no rotation).
    pub fn translation(offset: Vector3Jet) -> Kinematics {
        Kinematics {
            position: offset.value,
            velocity: offset.rate,
            acceleration: offset.accel,
            ..Kinematics::identity()
        }
    }

    /// A frame turned by `angle` about the fixed `axis`.
    pub fn rotation(axis: &Unit<Vector3<f64>>, angle: Jet) -> Kinematics {
        Kinematics {
            orientation: UnitQuaternion::from_axis_angle(axis, angle.value),
            angular_velocity: axis.into_inner() * angle.rate,
            angular_acceleration: axis.into_inner() * angle.accel,
            ..Kinematics::identity()
        }
    }

    /// A frame turned by a constant rotation.
    pub fn fixed(orientation: UnitQuaternion<f64>) -> Kinematics {
        Kinematics {
            orientation,
            ..Kinematics::identity()
        }
    }

    /// The frame `child` (given relative to `self`) relative to `self`'s parent:
    /// `ω = ω₁ + R₁ω₂`, `α = α₁ + R₁α₂ + ω₁ × R₁ω₂`, `p = p₁ + R₁p₂`,
    /// `v = v₁ + ω₁ × r + R₁v₂`, `a = a₁ + α₁ × r + ω₁ × (ω₁ × r) + 2ω₁ × R₁v₂ + R₁a₂` with `r = R₁p₂`.
    pub fn then(&self, child: &Kinematics) -> Kinematics {
        let r1 = self.orientation;
        let w1 = self.angular_velocity;
        let w2 = r1 * child.angular_velocity;
        let r = r1 * child.position;
        let v2 = r1 * child.velocity;
        Kinematics {
            position: self.position + r,
            velocity: self.velocity + w1.cross(&r) + v2,
            acceleration: self.acceleration
                + self.angular_acceleration.cross(&r)
                + w1.cross(&w1.cross(&r))
                + 2.0 * w1.cross(&v2)
                + r1 * child.acceleration,
            orientation: r1 * child.orientation,
            angular_velocity: w1 + w2,
            angular_acceleration: self.angular_acceleration
                + r1 * child.angular_acceleration
                + w1.cross(&w2),
        }
    }

    /// What an ideal accelerometer fixed to this frame measures, in this frame:
    /// `Rᵀ (a + g ẑ)` (the parent must be the gravity-aligned world, z up).
    pub fn specific_force(&self, gravity_m_s2: f64) -> Vector3<f64> {
        self.orientation
            .inverse_transform_vector(&(self.acceleration + Vector3::new(0.0, 0.0, gravity_m_s2)))
    }

    /// What an ideal gyroscope fixed to this frame measures, in this frame: `Rᵀ ω`.
    pub fn body_angular_velocity(&self) -> Vector3<f64> {
        self.orientation
            .inverse_transform_vector(&self.angular_velocity)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain with every term of the composition formula active, evaluated at time `t`.
    fn chain(t: f64) -> Kinematics {
        let tj = Jet::time(t);
        let path = Kinematics::translation(Vector3Jet::new(
            tj * 1.3,
            (tj * 0.7).sin() * 2.0,
            tj * tj * 0.1,
        ))
        .then(&Kinematics::rotation(
            &Vector3::z_axis(),
            tj * tj * 0.3 + tj,
        ));
        let limb = Kinematics::rotation(
            &Unit::new_normalize(Vector3::new(0.2, 1.0, -0.3)),
            (tj * 5.0).sin() * 0.6,
        )
        .then(&Kinematics::translation(Vector3Jet::new(
            (tj * 3.0).cos() * 0.1,
            Jet::constant(-0.2),
            Jet::constant(-0.5),
        )))
        .then(&Kinematics::rotation(&Vector3::x_axis(), (tj * 2.0).cos()));
        path.then(&limb)
    }

    #[test]
    fn jet_rules_match_finite_differences() {
        let f = |t: f64| ((Jet::time(t) * 2.0).sin() * Jet::time(t) + Jet::time(t).cos()) * 3.0;
        let (t, h) = (0.7, 1e-4);
        let j = f(t);
        let d = (f(t + h).value - f(t - h).value) / (2.0 * h);
        let dd = (f(t + h).value - 2.0 * j.value + f(t - h).value) / (h * h);
        assert!((j.rate - d).abs() < 1e-7, "{} {d}", j.rate);
        assert!((j.accel - dd).abs() < 1e-5, "{} {dd}", j.accel);
    }

    #[test]
    fn composition_matches_finite_differences_of_the_pose() {
        let (t, h) = (0.9, 1e-4);
        let (a, k, b) = (chain(t - h), chain(t), chain(t + h));
        let v = (b.position - a.position) / (2.0 * h);
        let acc = (b.position - 2.0 * k.position + a.position) / (h * h);
        assert!((k.velocity - v).norm() < 1e-6, "{} {v}", k.velocity);
        assert!(
            (k.acceleration - acc).norm() < 1e-4,
            "{} {acc}",
            k.acceleration
        );
        // World angular velocity: (q(t+h) q(t-h)^-1) = Exp(2h ω).
        let w = (b.orientation * a.orientation.inverse()).scaled_axis() / (2.0 * h);
        assert!(
            (k.angular_velocity - w).norm() < 1e-6,
            "{} {w}",
            k.angular_velocity
        );
        let wa = chain(t - h).angular_velocity;
        let wb = chain(t + h).angular_velocity;
        let alpha = (wb - wa) / (2.0 * h);
        assert!((k.angular_acceleration - alpha).norm() < 1e-5);
    }

    #[test]
    fn ideal_sensors_at_rest_and_in_rotation() {
        let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
        let k = Kinematics::fixed(q);
        let f = k.specific_force(9.81);
        assert!((q * f - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-12);
        let spin = Kinematics::rotation(&Vector3::z_axis(), Jet::new(0.0, 2.0, 0.0));
        assert!((spin.body_angular_velocity() - Vector3::new(0.0, 0.0, 2.0)).norm() < 1e-12);
    }
}
