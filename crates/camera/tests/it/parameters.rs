//! Intrinsics, extrinsics and the default camera: validation and conventions.

use camera::{CameraFromWorld, DEFAULT_HORIZONTAL_FOV_DEG, Distortion, Error, Intrinsics};
use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use proptest::prelude::*;

#[test]
fn bad_intrinsics_are_errors() {
    assert!(matches!(Intrinsics::new(0.0, 1.0, 0.0, 0.0, 10, 10), Err(Error::NonPositiveFocal(_))));
    assert!(matches!(
        Intrinsics::new(1.0, -1.0, 0.0, 0.0, 10, 10),
        Err(Error::NonPositiveFocal(_))
    ));
    assert!(matches!(
        Intrinsics::new(f64::NAN, 1.0, 0.0, 0.0, 10, 10),
        Err(Error::NonPositiveFocal(_))
    ));
    assert!(matches!(
        Intrinsics::new(1.0, 1.0, f64::INFINITY, 0.0, 10, 10),
        Err(Error::NonFinite(_))
    ));
    assert!(matches!(Intrinsics::new(1.0, 1.0, 0.0, 0.0, 0, 10), Err(Error::EmptyImage { .. })));
    assert!(matches!(Intrinsics::from_fov(640, 480, 180.0), Err(Error::BadFieldOfView(_))));
    assert!(matches!(Intrinsics::from_fov(640, 0, 60.0), Err(Error::EmptyImage { .. })));
    let nan = Distortion::H36m { radial: [f64::NAN, 0.0, 0.0], tangential: [0.0; 2] };
    let k = Intrinsics::new(1.0, 1.0, 0.0, 0.0, 10, 10).unwrap();
    assert!(matches!(camera::Camera::new(k, nan), Err(Error::NonFinite(_))));
}

#[test]
fn the_default_camera_has_the_stated_field_of_view() {
    let k = Intrinsics::from_fov(1920, 1080, DEFAULT_HORIZONTAL_FOV_DEG).unwrap();
    assert!((k.horizontal_fov_deg() - 60.0).abs() < 1e-12);
    assert_eq!((k.cx(), k.cy()), (960.0, 540.0));
    assert_eq!(k.fx(), k.fy());
    // fx = 960 / tan(30 deg).
    assert!((k.fx() - 960.0 / 30f64.to_radians().tan()).abs() < 1e-9);
}

#[test]
fn not_a_rotation_is_an_error() {
    let scaled = Matrix3::identity() * 2.0;
    assert!(matches!(CameraFromWorld::new(scaled, Point3::origin()), Err(Error::NotARotation(_))));
    let reflection = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
    assert!(matches!(
        CameraFromWorld::new(reflection, Point3::origin()),
        Err(Error::NotARotation(_))
    ));
}

proptest! {
    #[test]
    fn extrinsics_follow_the_h36m_convention(axis in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64), c in (-5.0..5.0f64, -5.0..5.0f64, 0.0..3.0f64), p in (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64)) {
        let r = Rotation3::new(Vector3::new(axis.0, axis.1, axis.2));
        let center = Point3::new(c.0, c.1, c.2);
        let e = CameraFromWorld::new(*r.matrix(), center).unwrap();
        let point = Point3::new(p.0, p.1, p.2);
        let in_camera = e.transform_point(&point);
        // X_cam = R (X_world - C) = R X_world + t.
        prop_assert!((in_camera - Point3::from(r * (point - center))).norm() < 1e-12);
        prop_assert!((in_camera.coords - (r * point.coords + e.translation())).norm() < 1e-12);
        prop_assert!((e.inverse_transform_point(&in_camera) - point).norm() < 1e-12);
        // The camera centre maps to the origin.
        prop_assert!(e.transform_point(&center).coords.norm() < 1e-12);
    }
}
