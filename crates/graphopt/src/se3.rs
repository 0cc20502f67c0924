//! The rigid motions of space, SE(3), stored as a unit quaternion and a translation.

use crate::math::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6, skew};
use crate::vertex::Vertex;

/// A rigid motion of space: `p -> rotation * p + translation`.
///
/// Tangent vectors are ordered `[rho (3), phi (3)]` (translation first, as g2o).
/// As a [`Vertex`], `oplus` is the right perturbation `X <- X * exp(delta)` with the
/// proper SE(3) exponential.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    /// The rotation part.
    pub rotation: UnitQuaternion<f64>,
    /// The translation part.
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    /// The identity motion.
    pub fn identity() -> Self {
        Self { rotation: UnitQuaternion::identity(), translation: Vector3::zeros() }
    }

    /// The motion from a rotation and a translation.
    pub fn from_parts(rotation: UnitQuaternion<f64>, translation: Vector3<f64>) -> Self {
        Self { rotation, translation }
    }

    /// The inverse motion.
    pub fn inverse(&self) -> Self {
        let rotation = self.rotation.inverse();
        Self { rotation, translation: -(rotation * self.translation) }
    }

    /// Composition `self * other` (apply `other` first).
    pub fn compose(&self, other: &Se3) -> Self {
        Self {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    /// Applies the motion to a point.
    pub fn transform_point(&self, point: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * point + self.translation
    }

    /// The exponential map of `xi = [rho, phi]`: `R = Exp(phi)`, `t = V(phi) rho`.
    pub fn exp(xi: &Vector6<f64>) -> Self {
        let rho = Vector3::new(xi[0], xi[1], xi[2]);
        let phi = Vector3::new(xi[3], xi[4], xi[5]);
        let rotation = UnitQuaternion::from_scaled_axis(phi);
        let (b, c) = v_coefficients(phi.norm_squared());
        let w = skew(&phi);
        let v = Matrix3::identity() + w * b + w * w * c;
        Self { rotation, translation: v * rho }
    }

    /// The logarithm map, the inverse of [`Se3::exp`] for rotation angles below pi.
    pub fn log(&self) -> Vector6<f64> {
        let phi = self.rotation.scaled_axis();
        let theta2 = phi.norm_squared();
        let w = skew(&phi);
        // V^-1 = I - w/2 + d w^2, d = (1 - theta sin(theta) / (2 (1 - cos(theta)))) / theta^2.
        // theta sin(theta) / (2 (1 - cos theta)) = (theta / 2) cot(theta / 2); below
        // theta = 1e-2 the difference from 1 cancels, so use the series there.
        let d = if theta2 < 1e-4 {
            1.0 / 12.0 + theta2 / 720.0 + theta2 * theta2 / 30240.0
        } else {
            let half = 0.5 * theta2.sqrt();
            (1.0 - half / half.tan()) / theta2
        };
        let v_inv = Matrix3::identity() - w * 0.5 + w * w * d;
        let rho = v_inv * self.translation;
        Vector6::new(rho.x, rho.y, rho.z, phi.x, phi.y, phi.z)
    }

    /// The adjoint matrix: `self * exp(xi) * self^-1 = exp(adjoint * xi)`.
    ///
    /// With `[rho, phi]` ordering it is `[[R, [t]x R], [0, R]]`.
    pub fn adjoint(&self) -> Matrix6<f64> {
        let r = *self.rotation.to_rotation_matrix().matrix();
        let tr = skew(&self.translation) * r;
        let mut ad = Matrix6::zeros();
        ad.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
        ad.fixed_view_mut::<3, 3>(0, 3).copy_from(&tr);
        ad.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
        ad
    }

    /// `log(other^-1 * self)`: the tangent vector taking `other` to `self`.
    pub fn ominus(&self, other: &Se3) -> Vector6<f64> {
        other.inverse().compose(self).log()
    }

    /// g2o's SE3:QUAT error vector of this motion: `[t, q.xyz]` with `q.w >= 0`.
    pub fn to_g2o_error(&self) -> Vector6<f64> {
        let q = self.rotation.quaternion();
        let s = if q.w < 0.0 { -1.0 } else { 1.0 };
        let t = self.translation;
        Vector6::new(t.x, t.y, t.z, s * q.i, s * q.j, s * q.k)
    }

    /// The Jacobian of [`Se3::to_g2o_error`] of `self * exp(xi)` at `xi = 0`.
    pub(crate) fn g2o_error_right_jacobian(&self) -> Matrix6<f64> {
        let q = self.rotation.quaternion();
        let s = if q.w < 0.0 { -1.0 } else { 1.0 };
        let v = Vector3::new(q.i, q.j, q.k);
        let r = *self.rotation.to_rotation_matrix().matrix();
        let dq = (Matrix3::identity() * q.w + skew(&v)) * (0.5 * s);
        let mut j = Matrix6::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
        j.fixed_view_mut::<3, 3>(3, 3).copy_from(&dq);
        j
    }
}

/// `b = (1 - cos t) / t^2`, `c = (t - sin t) / t^3`, from `t^2`.
///
/// `1 - cos t` is computed as `2 sin^2(t / 2)`, which does not cancel; `t - sin t`
/// does cancel for small `t`, so below `t = 1e-2` both use their series (the
/// first omitted term is below `1e-20`).
fn v_coefficients(theta2: f64) -> (f64, f64) {
    if theta2 < 1e-4 {
        let t4 = theta2 * theta2;
        (
            0.5 - theta2 / 24.0 + t4 / 720.0 - t4 * theta2 / 40320.0,
            1.0 / 6.0 - theta2 / 120.0 + t4 / 5040.0 - t4 * theta2 / 362880.0,
        )
    } else {
        let theta = theta2.sqrt();
        let s = (0.5 * theta).sin();
        (2.0 * s * s / theta2, (theta - theta.sin()) / (theta2 * theta))
    }
}

impl std::ops::Mul for Se3 {
    type Output = Se3;
    fn mul(self, rhs: Se3) -> Se3 {
        self.compose(&rhs)
    }
}

impl Vertex for Se3 {
    const DIM: usize = 6;
    fn oplus(&mut self, delta: &[f64]) {
        let xi = Vector6::from_column_slice(&delta[..6]);
        *self = self.compose(&Se3::exp(&xi));
        // Repeated products let |q| drift from 1 by rounding; keep it a unit quaternion.
        self.rotation.renormalize_fast();
    }
}
