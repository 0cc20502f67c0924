//! The metrics on hand-computed cases.

use eval::metrics::{bone_length_error, mpjpe_eq37, pa_mpjpe, proportion_error, true_orientation};
use nalgebra::{Point3, Rotation3, Vector3};

fn pose() -> Vec<Point3<f64>> {
    (0..15)
        .map(|i| {
            Point3::new(0.1 * i as f64, (0.37 * i as f64).sin(), 4.0 + 0.05 * (i as f64).cos())
        })
        .collect()
}

#[test]
fn mpjpe_ignores_a_shift_and_applies_the_depth_scale() {
    let truth = pose();
    let shifted: Vec<_> = truth.iter().map(|p| p + Vector3::new(0.3, -0.2, 1.0)).collect();
    assert!(mpjpe_eq37(&shifted, &truth, 5.0, 5.0) < 1e-12);
    // Supposed twice as far as it is, the estimate is twice as large: Eq. 37
    // rescales it by d_gt / d_s.
    let root = truth[0];
    let double: Vec<_> = truth.iter().map(|p| root + (p - root) * 2.0).collect();
    assert!(mpjpe_eq37(&double, &truth, 8.0, 4.0) < 1e-12);
    assert!(mpjpe_eq37(&double, &truth, 4.0, 4.0) > 0.1);
    // A known error: one joint off by 14 cm averages to 1 cm over 14 joints.
    let mut off = truth.clone();
    off[5].x += 0.14;
    assert!((mpjpe_eq37(&off, &truth, 5.0, 5.0) - 0.01).abs() < 1e-12);
}

#[test]
fn procrustes_removes_rotation_translation_and_scale() {
    let truth = pose();
    let r = Rotation3::from_euler_angles(0.3, -0.5, 1.1);
    let moved: Vec<_> = truth
        .iter()
        .map(|p| Point3::from(r * p.coords * 1.7 + Vector3::new(1.0, 2.0, 3.0)))
        .collect();
    assert!(pa_mpjpe(&moved, &truth) < 1e-9);
    // A reflection is not a rotation: it leaves an error.
    let mirrored: Vec<_> = truth.iter().map(|p| Point3::new(-p.x, p.y, p.z)).collect();
    assert!(pa_mpjpe(&mirrored, &truth) > 1e-3);
}

#[test]
fn proportion_and_bone_length_errors() {
    assert!(
        (proportion_error(&[1.0, 0.5, 0.3], &[1.0, 0.4, 0.6]) - (0.1 + 0.3) / 3.0).abs() < 1e-15
    );
    // Lengths recovered at d_s = 5 for a person at d_gt = 4 are 5/4 too long.
    let truth = [400.0, 300.0];
    let at_ds = [500.0, 375.0];
    assert!(bone_length_error(&at_ds, &truth, 5.0, 4.0) < 1e-12);
    assert!((bone_length_error(&[500.0, 400.0], &truth, 5.0, 4.0) - 10.0).abs() < 1e-12);
}

#[test]
fn the_true_orientation_follows_eq_32() {
    // A body facing the camera: left is +x, F = (0,1,0) x (+x) = -z: along Z,
    // not scored.
    let mut j = [Point3::origin(); 15];
    j[3] = Point3::new(0.2, 0.0, 4.0);
    j[6] = Point3::new(-0.2, 0.0, 4.0);
    j[9] = Point3::new(0.1, 0.5, 4.0);
    j[12] = Point3::new(-0.1, 0.5, 4.0);
    let (_, scored) = true_orientation(&j);
    assert!(!scored);
    // Turned so that its left points away from the camera (+z): F = (0,1,0) x z = +x.
    for p in [3, 9] {
        j[p] = Point3::new(0.0, j[p].y, 4.2);
    }
    for p in [6, 12] {
        j[p] = Point3::new(0.0, j[p].y, 3.8);
    }
    let (fx, scored) = true_orientation(&j);
    assert!(scored && fx > 0.0, "{fx}");
}
