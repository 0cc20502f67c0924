//! Projection, back-projection, distortion and the dual point obey their laws.

use camera::{Camera, Distortion, Intersections, Intrinsics, Ray, dual_point};
use nalgebra::{Point2, Point3};
use proptest::prelude::*;

/// The first Human3.6M camera (../shared/data/h36m/cameras.json, 54138969).
fn h36m_camera() -> Camera {
    let intrinsics = Intrinsics::new(1145.0494, 1143.7811, 512.5415, 515.4515, 1000, 1002).unwrap();
    let distortion = Distortion::H36m {
        radial: [-0.207098910824901, 0.247775183068982, -0.00307515035078854],
        tangential: [-0.000975698859470499, -0.00142447157470321],
    };
    Camera::new(intrinsics, distortion).unwrap()
}

/// A wide-angle OpenCV camera with strong barrel distortion.
fn opencv_camera() -> Camera {
    let intrinsics = Intrinsics::new(600.0, 610.0, 640.0, 360.0, 1280, 720).unwrap();
    let distortion =
        Distortion::BrownConrady { radial: [-0.28, 0.09, -0.01], tangential: [0.001, -0.0005] };
    Camera::new(intrinsics, distortion).unwrap()
}

fn cameras() -> [Camera; 3] {
    [h36m_camera(), opencv_camera(), Camera::pinhole(Intrinsics::from_fov(640, 480, 60.0).unwrap())]
}

fn pixel_in(camera: &Camera) -> impl Strategy<Value = Point2<f64>> {
    let (w, h) = (f64::from(camera.intrinsics().width()), f64::from(camera.intrinsics().height()));
    (0.0..w, 0.0..h).prop_map(|(u, v)| Point2::new(u, v))
}

proptest! {
    /// A point `d` off the ray, square to it, is `d` from it, wherever along
    /// the ray it lies; a sphere of that radius around it just touches the ray.
    #[test]
    fn a_point_square_off_the_ray_is_its_offset_away(pixel in pixel_in(&h36m_camera()), t in 0.5..10.0f64, d in 0.0..2.0f64, angle in 0.0..std::f64::consts::TAU) {
        let ray = h36m_camera().back_project(&pixel).unwrap();
        let u = ray.direction.into_inner();
        let a = u.cross(&nalgebra::Vector3::x()).normalize();
        let b = u.cross(&a);
        let point = ray.at(t) + (a * angle.cos() + b * angle.sin()) * d;
        prop_assert!((ray.distance_to(&point) - d).abs() < 1e-9);
        if d > 1e-6 && d < t {
            prop_assert!(matches!(ray.sphere_intersections(&point, 0.999 * d), Intersections::None));
            prop_assert!(matches!(ray.sphere_intersections(&point, 1.001 * d), Intersections::Two(..)));
        }
    }

    #[test]
    fn projecting_a_back_projected_pixel_gives_the_pixel(k in 0usize..3, u in 0.0..1.0f64, v in 0.0..1.0f64, depth in 0.5..10.0f64) {
        let camera = cameras()[k];
        let pixel = Point2::new(u * f64::from(camera.intrinsics().width()), v * f64::from(camera.intrinsics().height()));
        let point = camera.point_at_depth(&pixel, depth).unwrap();
        prop_assert!((point.z - depth).abs() < 1e-12);
        let back = camera.project(&point).unwrap();
        prop_assert!((back - pixel).norm() < 1e-6, "{pixel} -> {point} -> {back}");
        // The ray through the pixel contains the point.
        let ray = camera.back_project(&pixel).unwrap();
        prop_assert!((ray.at(point.coords.norm()) - point).norm() < 1e-9);
    }

    #[test]
    fn undistortion_inverts_distortion_inside_the_valid_radius(k in 0usize..2, x in -1.0..1.0f64, y in -1.0..1.0f64) {
        let camera = cameras()[k];
        let d = camera.distortion();
        let p = Point2::new(x, y);
        prop_assume!(p.coords.norm() < 0.9 * d.monotonic_radius().min(1.0));
        let back = d.undistort(&d.distort(&p)).unwrap();
        prop_assert!((back - p).norm() < 1e-10, "{p} -> {back}");
    }

    /// The pixel alone is the pixel of the projection with its Jacobian, to
    /// the bit, for every lens model (the optimizer evaluates trial steps
    /// with the one and linearizes with the other).
    #[test]
    fn the_pixel_alone_is_the_pixel_with_its_jacobian(k in 0usize..3, x in -1.5..1.5f64, y in -1.5..1.5f64, z in -1.0..8.0f64) {
        let camera = cameras()[k];
        let p = Point3::new(x, y, z);
        let alone = camera.project(&p);
        let with = camera.project_with_jacobian(&p).map(|(px, _)| px);
        prop_assert_eq!(alone.map(|q| [q.x.to_bits(), q.y.to_bits()]), with.map(|q| [q.x.to_bits(), q.y.to_bits()]));
        let n = Point2::new(x / 2.0, y / 2.0);
        let d = *camera.distortion();
        let (a, (b, _)) = (d.distort(&n), d.distort_with_jacobian(&n));
        prop_assert_eq!([a.x.to_bits(), a.y.to_bits()], [b.x.to_bits(), b.y.to_bits()]);
    }

    #[test]
    fn projection_jacobian_matches_central_differences(k in 0usize..3, x in -1.5..1.5f64, y in -1.5..1.5f64, z in 1.0..8.0f64) {
        let camera = cameras()[k];
        let p = Point3::new(x, y, z);
        let (_, j) = camera.project_with_jacobian(&p).unwrap();
        let h = 1e-6;
        for c in 0..3 {
            let (mut a, mut b) = (p, p);
            a[c] += h;
            b[c] -= h;
            let numeric = (camera.project(&a).unwrap() - camera.project(&b).unwrap()) / (2.0 * h);
            for r in 0..2 {
                prop_assert!((j[(r, c)] - numeric[r]).abs() < 1e-4 * (1.0 + numeric[r].abs()),
                    "d pixel[{r}] / d p[{c}]: {} vs {}", j[(r, c)], numeric[r]);
            }
        }
    }

    #[test]
    fn the_dual_point_projects_to_the_same_pixel_and_keeps_the_bone(k in 0usize..3, pixel in pixel_in(&h36m_camera()), depth in 2.0..8.0f64, bone in (-0.4..0.4f64, -0.4..0.4f64, -0.4..0.4f64)) {
        let camera = cameras()[k];
        let a = camera.without_distortion().point_at_depth(&pixel, depth).unwrap();
        let c = a + nalgebra::Vector3::new(bone.0, bone.1, bone.2);
        let Some(dual) = dual_point(&a, &c) else {
            // No second solution in front of the camera: only possible when the
            // parent is far behind the joint along the ray.
            prop_assert!(Ray::through(&a).unwrap().direction.dot(&c.coords) * 2.0 <= a.coords.norm());
            return Ok(());
        };
        prop_assert!(((dual - c).norm() - (a - c).norm()).abs() < 1e-9);
        let (pa, pd) = (camera.project(&a).unwrap(), camera.project(&dual).unwrap());
        prop_assert!((pa - pd).norm() < 1e-6, "{pa} vs {pd}");
        // The dual of the dual is the joint again.
        let back = dual_point(&dual, &c).unwrap();
        prop_assert!((back - a).norm() < 1e-9);
    }

    #[test]
    fn sphere_intersections_lie_on_the_ray_and_the_sphere(dir in (-0.5..0.5f64, -0.5..0.5f64), center in (-1.0..1.0f64, -1.0..1.0f64, 2.0..6.0f64), radius in 0.1..1.0f64) {
        let ray = Ray::through(&Point3::new(dir.0, dir.1, 1.0)).unwrap();
        let c = Point3::new(center.0, center.1, center.2);
        let ts: Vec<f64> = match ray.sphere_intersections(&c, radius) {
            Intersections::None => vec![],
            Intersections::One(t) => vec![t],
            Intersections::Two(a, b) => { prop_assert!(a < b); vec![a, b] }
        };
        for t in &ts {
            prop_assert!(*t > 0.0);
            prop_assert!(((ray.at(*t) - c).norm() - radius).abs() < 1e-9);
        }
        // A miss means the ray's closest approach to the centre is beyond the radius.
        if ts.is_empty() {
            let closest = ray.at(ray.direction.dot(&c.coords));
            prop_assert!((closest - c).norm() >= radius - 1e-12);
        }
    }
}

#[test]
fn the_distortion_formulas_match_hand_computed_values() {
    let p = Point2::new(0.1, 0.2);
    // r2 = 0.05.
    let radial_only = Distortion::H36m { radial: [0.1, 0.0, 0.0], tangential: [0.0, 0.0] };
    let d = radial_only.distort(&p);
    assert!((d.x - 0.1005).abs() < 1e-15 && (d.y - 0.201).abs() < 1e-15, "{d}");
    // H36M tangential: tan = p1 x = 0.001; xd = x (1 + tan) + p1 r2, yd = y (1 + tan).
    let h36m = Distortion::H36m { radial: [0.0; 3], tangential: [0.01, 0.0] };
    let d = h36m.distort(&p);
    assert!((d.x - 0.1006).abs() < 1e-15 && (d.y - 0.2002).abs() < 1e-15, "{d}");
    // OpenCV tangential: xd = x + 2 p1 x y, yd = y + p1 (r2 + 2 y^2).
    let opencv = Distortion::BrownConrady { radial: [0.0; 3], tangential: [0.01, 0.0] };
    let d = opencv.distort(&p);
    assert!((d.x - 0.1004).abs() < 1e-15 && (d.y - 0.2013).abs() < 1e-15, "{d}");
    let opencv = Distortion::BrownConrady { radial: [0.0; 3], tangential: [0.0, 0.01] };
    let d = opencv.distort(&p);
    // xd = x + p2 (r2 + 2 x^2) = 0.1 + 0.01 * 0.07, yd = y + 2 p2 x y = 0.2 + 0.0004.
    assert!((d.x - 0.1007).abs() < 1e-15 && (d.y - 0.2004).abs() < 1e-15, "{d}");
}

#[test]
fn distortion_jacobians_match_central_differences() {
    for d in [*h36m_camera().distortion(), *opencv_camera().distortion()] {
        for p in [Point2::new(0.1, 0.2), Point2::new(-0.4, 0.3), Point2::new(0.0, -0.5)] {
            let (_, j) = d.distort_with_jacobian(&p);
            let h = 1e-7;
            for c in 0..2 {
                let (mut a, mut b) = (p, p);
                a[c] += h;
                b[c] -= h;
                let n = (d.distort(&a) - d.distort(&b)) / (2.0 * h);
                for r in 0..2 {
                    assert!(
                        (j[(r, c)] - n[r]).abs() < 1e-7,
                        "{d:?} at {p}: {} vs {}",
                        j[(r, c)],
                        n[r]
                    );
                }
            }
        }
    }
}

#[test]
fn points_behind_the_camera_do_not_project() {
    let camera = h36m_camera();
    assert_eq!(camera.project(&Point3::new(0.0, 0.0, -1.0)), None);
    assert_eq!(camera.project(&Point3::new(0.0, 0.0, 0.0)), None);
    assert_eq!(camera.project(&Point3::new(0.0, 0.0, f64::NAN)), None);
}

#[test]
fn no_dual_point_behind_the_camera() {
    // The parent sits on the ray far in front of the joint... mirrored through
    // the camera: the second solution has t < 0.
    let a = Point3::new(0.0, 0.0, 3.0);
    let c = Point3::new(0.0, 0.1, 1.0);
    // 2 (u.c) - |a| = 2 - 3 < 0.
    assert_eq!(dual_point(&a, &c), None);
    // Tangent case: c perpendicular to the ray at a gives the point itself.
    let c = Point3::new(0.3, 0.0, 3.0);
    let d = dual_point(&a, &c).unwrap();
    assert!((d - a).norm() < 1e-12);
}

#[test]
fn undistortion_far_outside_the_lens_model_is_an_error() {
    // Barrel distortion folds back beyond its monotonic radius: a distorted point
    // beyond the fold has no preimage.
    let d = Distortion::BrownConrady { radial: [-0.5, 0.0, 0.0], tangential: [0.0, 0.0] };
    let r = d.monotonic_radius();
    // r (1 - 0.5 r^2) has its maximum at r = sqrt(2/3).
    assert!((r - (2.0f64 / 3.0).sqrt()).abs() < 1e-9, "{r}");
    let peak = r * (1.0 - 0.5 * r * r);
    assert!(d.undistort(&Point2::new(peak * 1.2, 0.0)).is_err());
    assert!(d.undistort(&Point2::new(peak * 0.8, 0.0)).is_ok());
}
