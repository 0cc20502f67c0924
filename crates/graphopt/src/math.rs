//! Scalar and linear-algebra aliases used throughout the crate.
//!
//! The scalar is fixed at `f64`: the crate is not generic over the float type.

pub use nalgebra::{
    Matrix2, Matrix3, Matrix6, Quaternion, SMatrix, SVector, UnitComplex, UnitQuaternion, Vector1,
    Vector2, Vector3, Vector6,
};

/// The 3x3 skew-symmetric matrix `[v]x`, with `[v]x w = v x w`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Wraps an angle to `(-pi, pi]`.
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::PI;
    let mut a = angle % (2.0 * PI);
    if a <= -PI {
        a += 2.0 * PI;
    } else if a > PI {
        a -= 2.0 * PI;
    }
    a
}
