//! Rotations about world z of a window's xyz triplets: what the yaw augmentation and the heading
//! frame both apply.

use super::window::{Window, AXES};

/// Rotates every xyz triplet of `window` (inputs and labels) by `yaw` radians about world z:
/// `(x, y, z) -> (x cos ψ − y sin ψ, x sin ψ + y cos ψ, z)`.
pub fn rotate_yaw(window: &mut Window, yaw: f64) {
    let length = window.length;
    for data in std::iter::once(&mut window.x).chain(window.y.as_mut()) {
        rotate_triplets(data, length, yaw);
    }
}

/// Rotates every xyz triplet of `(3k, length)` row-major channels by `yaw` about z:
/// `(x, y, z) -> (x cos ψ − y sin ψ, x sin ψ + y cos ψ, z)`.
pub fn rotate_triplets(data: &mut [f32], length: usize, yaw: f64) {
    let (sin, cos) = yaw.sin_cos();
    for triplet in data.chunks_exact_mut(AXES * length) {
        let (xs, rest) = triplet.split_at_mut(length);
        for (x, y) in xs.iter_mut().zip(&mut rest[..length]) {
            let (x0, y0) = (f64::from(*x), f64::from(*y));
            *x = (x0 * cos - y0 * sin) as f32;
            *y = (x0 * sin + y0 * cos) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triplets_turn_by_the_rotation_matrix() {
        // Two triplets of length 2: (1, 0, 5) and (0, 2, -1) at both samples.
        let mut data = vec![1.0, 1.0, 0.0, 0.0, 5.0, 5.0, 0.0, 0.0, 2.0, 2.0, -1.0, -1.0];
        rotate_triplets(&mut data, 2, std::f64::consts::FRAC_PI_2);
        let expected = [
            0.0, 0.0, 1.0, 1.0, 5.0, 5.0, -2.0, -2.0, 0.0, 0.0, -1.0, -1.0,
        ];
        for (a, b) in data.iter().zip(expected) {
            assert!((a - b).abs() < 1e-6, "{data:?}");
        }
    }
}
