//! The rigid motions of the plane, SE(2), with exp/log and the adjoint.

use crate::math::{Matrix3, UnitComplex, Vector2, Vector3, wrap_angle};
use crate::vertex::Vertex;

/// A rigid motion of the plane: `p -> rotation * p + translation`.
///
/// Tangent vectors are ordered `[rho_x, rho_y, phi]` (translation first, as g2o).
/// As a [`Vertex`], `oplus` is the right perturbation `X <- X * exp(delta)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se2 {
    /// The rotation part.
    pub rotation: UnitComplex<f64>,
    /// The translation part.
    pub translation: Vector2<f64>,
}

impl Default for Se2 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se2 {
    /// The identity motion.
    pub fn identity() -> Self {
        Self { rotation: UnitComplex::identity(), translation: Vector2::zeros() }
    }

    /// The motion with translation `(x, y)` and rotation angle `theta` (radians).
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { rotation: UnitComplex::new(theta), translation: Vector2::new(x, y) }
    }

    /// The rotation angle in `(-pi, pi]`.
    pub fn angle(&self) -> f64 {
        self.rotation.angle()
    }

    /// g2o's `toVector`: `[x, y, theta]` with theta in `(-pi, pi]`.
    pub fn to_vector(&self) -> Vector3<f64> {
        Vector3::new(self.translation.x, self.translation.y, self.angle())
    }

    /// The inverse motion.
    pub fn inverse(&self) -> Self {
        let rotation = self.rotation.inverse();
        Self { rotation, translation: -(rotation * self.translation) }
    }

    /// Composition `self * other` (apply `other` first).
    pub fn compose(&self, other: &Se2) -> Self {
        Self {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    /// Applies the motion to a point.
    pub fn transform_point(&self, point: &Vector2<f64>) -> Vector2<f64> {
        self.rotation * point + self.translation
    }

    /// The exponential map of `xi = [rho_x, rho_y, phi]`.
    pub fn exp(xi: &Vector3<f64>) -> Self {
        let phi = xi.z;
        let (a, b) = v_coefficients(phi);
        let rho = Vector2::new(xi.x, xi.y);
        // V = [[a, -b], [b, a]].
        let translation = Vector2::new(a * rho.x - b * rho.y, b * rho.x + a * rho.y);
        Self { rotation: UnitComplex::new(phi), translation }
    }

    /// The logarithm map, the inverse of [`Se2::exp`] for `phi` in `(-pi, pi]`.
    pub fn log(&self) -> Vector3<f64> {
        let phi = self.angle();
        let (a, b) = v_coefficients(phi);
        let det = a * a + b * b;
        let t = self.translation;
        // V^-1 = [[a, b], [-b, a]] / (a^2 + b^2).
        Vector3::new((a * t.x + b * t.y) / det, (-b * t.x + a * t.y) / det, phi)
    }

    /// The adjoint matrix: `self * exp(xi) * self^-1 = exp(adjoint * xi)`.
    pub fn adjoint(&self) -> Matrix3<f64> {
        let r = self.rotation.to_rotation_matrix();
        let r = r.matrix();
        let t = self.translation;
        Matrix3::new(r[(0, 0)], r[(0, 1)], t.y, r[(1, 0)], r[(1, 1)], -t.x, 0.0, 0.0, 1.0)
    }

    /// `log(other^-1 * self)`: the tangent vector taking `other` to `self`.
    pub fn ominus(&self, other: &Se2) -> Vector3<f64> {
        other.inverse().compose(self).log()
    }

    /// The Jacobian of [`Se2::to_vector`] of `self * exp(xi)` at `xi = 0`:
    /// `[[R, 0], [0, 1]]`.
    pub(crate) fn error_right_jacobian(&self) -> Matrix3<f64> {
        let r = self.rotation.to_rotation_matrix();
        let r = r.matrix();
        Matrix3::new(r[(0, 0)], r[(0, 1)], 0.0, r[(1, 0)], r[(1, 1)], 0.0, 0.0, 0.0, 1.0)
    }
}

/// `a = sin(phi) / phi`, `b = (1 - cos(phi)) / phi = 2 sin^2(phi / 2) / phi`
/// (no cancellation), with series below `|phi| = 1e-4`.
fn v_coefficients(phi: f64) -> (f64, f64) {
    if phi.abs() < 1e-4 {
        let p2 = phi * phi;
        (1.0 - p2 / 6.0 + p2 * p2 / 120.0, phi / 2.0 - phi * p2 / 24.0)
    } else {
        let s = (0.5 * phi).sin();
        (phi.sin() / phi, 2.0 * s * s / phi)
    }
}

impl std::ops::Mul for Se2 {
    type Output = Se2;
    fn mul(self, rhs: Se2) -> Se2 {
        self.compose(&rhs)
    }
}

impl Vertex for Se2 {
    const DIM: usize = 3;
    fn oplus(&mut self, delta: &[f64]) {
        let xi = Vector3::new(delta[0], delta[1], delta[2]);
        *self = self.compose(&Se2::exp(&xi));
    }
}

/// Wraps the angle of a g2o-style `[x, y, theta]` error vector.
pub(crate) fn wrap_error(mut e: Vector3<f64>) -> Vector3<f64> {
    e.z = wrap_angle(e.z);
    e
}
