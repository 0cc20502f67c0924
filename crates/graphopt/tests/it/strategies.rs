//! Shared proptest strategies.

use graphopt::math::{UnitQuaternion, Vector3, Vector6};
use graphopt::{Se2, Se3};
use proptest::prelude::*;

pub(crate) fn scalar(range: f64) -> impl Strategy<Value = f64> {
    -range..range
}

pub(crate) fn se2() -> impl Strategy<Value = Se2> {
    (scalar(10.0), scalar(10.0), scalar(3.1)).prop_map(|(x, y, t)| Se2::new(x, y, t))
}

pub(crate) fn se3() -> impl Strategy<Value = Se3> {
    (vector3(10.0), vector3(3.0)).prop_map(|(t, r)| {
        // Rotation vectors up to |r| = 3 * sqrt(3) wrap around; keep the angle below pi.
        let r = if r.norm() > 3.0 { r * (3.0 / r.norm()) } else { r };
        Se3::from_parts(UnitQuaternion::from_scaled_axis(r), t)
    })
}

pub(crate) fn vector3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    (scalar(range), scalar(range), scalar(range)).prop_map(|(a, b, c)| Vector3::new(a, b, c))
}

/// A tangent vector of SE(2) with rotation angle below `max_angle`.
pub(crate) fn se2_tangent(max_angle: f64) -> impl Strategy<Value = Vector3<f64>> {
    (scalar(5.0), scalar(5.0), scalar(max_angle)).prop_map(|(a, b, c)| Vector3::new(a, b, c))
}

/// A tangent vector of SE(3) with rotation angle below `max_angle`.
pub(crate) fn se3_tangent(max_angle: f64) -> impl Strategy<Value = Vector6<f64>> {
    (vector3(5.0), vector3(1.0), 0.0..max_angle).prop_map(|(t, r, a)| {
        let r = if r.norm() > 1e-9 { r * (a / r.norm()) } else { r };
        Vector6::new(t.x, t.y, t.z, r.x, r.y, r.z)
    })
}
