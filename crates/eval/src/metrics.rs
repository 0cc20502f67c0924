//! Pose error metrics.

use nalgebra::{Matrix3, Point3, Vector3};

/// MPJPE of the paper's Eq. 37: the estimate is aligned at the root (joint 0),
/// scaled by `d_gt / d_s` (true over supposed root depth), and the Euclidean
/// errors of the other joints are averaged:
/// `e = (1/(n-1)) sum_{i>0} |(d_gt/d_s)(P_i - P_0) - (P^gt_i - P^gt_0)|`.
///
/// The result is in the unit of `truth`.
///
/// # Panics
///
/// If the slices differ in length or have fewer than two joints.
pub fn mpjpe_eq37(estimate: &[Point3<f64>], truth: &[Point3<f64>], d_s: f64, d_gt: f64) -> f64 {
    assert!(
        estimate.len() == truth.len() && truth.len() > 1,
        "poses must match and have two joints or more"
    );
    let scale = d_gt / d_s;
    let (e0, t0) = (estimate[0], truth[0]);
    let sum: f64 =
        estimate.iter().zip(truth).skip(1).map(|(e, t)| ((e - e0) * scale - (t - t0)).norm()).sum();
    sum / (truth.len() - 1) as f64
}

/// Mean per-joint error after the similarity transform (rotation, translation,
/// uniform scale) that best aligns the estimate to the truth (Procrustes, the
/// standard "PA-MPJPE", protocol 2). Averaged over all joints, in the unit of
/// `truth`.
///
/// # Panics
///
/// If the slices differ in length or are empty.
pub fn pa_mpjpe(estimate: &[Point3<f64>], truth: &[Point3<f64>]) -> f64 {
    assert!(estimate.len() == truth.len() && !truth.is_empty(), "poses must match");
    let n = truth.len() as f64;
    let mean = |p: &[Point3<f64>]| p.iter().fold(Vector3::zeros(), |a, x| a + x.coords) / n;
    let (me, mt) = (mean(estimate), mean(truth));
    let mut cov = Matrix3::zeros();
    let mut var_e = 0.0;
    for (e, t) in estimate.iter().zip(truth) {
        let (a, b) = (e.coords - me, t.coords - mt);
        cov += b * a.transpose();
        var_e += a.norm_squared();
    }
    let svd = cov.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else { return f64::NAN };
    let mut s = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        s[(2, 2)] = -1.0;
    }
    let rotation = u * s * v_t;
    let trace: f64 =
        (svd.singular_values.component_mul(&Vector3::new(s[(0, 0)], s[(1, 1)], s[(2, 2)]))).sum();
    let scale = if var_e > 0.0 { trace / var_e } else { 1.0 };
    let sum: f64 = estimate
        .iter()
        .zip(truth)
        .map(|(e, t)| ((rotation * (e.coords - me)) * scale + mt - t.coords).norm())
        .sum();
    sum / n
}

/// Bone proportion error of Eq. 30: the mean absolute difference of the 14
/// proportions (spine = 1) from the ground truth's.
///
/// # Panics
///
/// If the slices differ in length or are empty.
pub fn proportion_error(estimate: &[f64], truth: &[f64]) -> f64 {
    assert!(estimate.len() == truth.len() && !truth.is_empty(), "proportions must match");
    estimate.iter().zip(truth).map(|(a, b)| (a - b).abs()).sum::<f64>() / truth.len() as f64
}

/// Bone length error of Eq. 31: `(1/n) sum |(d_gt / d_s) L_i - L^gt_i|`, the
/// lengths recovered at the supposed depth `d_s` rescaled to the true root depth
/// `d_gt`. In the unit of `truth`.
///
/// # Panics
///
/// If the slices differ in length or are empty.
pub fn bone_length_error(estimate: &[f64], truth: &[f64], d_s: f64, d_gt: f64) -> f64 {
    assert!(estimate.len() == truth.len() && !truth.is_empty(), "lengths must match");
    let scale = d_gt / d_s;
    estimate.iter().zip(truth).map(|(l, g)| (l * scale - g).abs()).sum::<f64>() / truth.len() as f64
}

/// The ground-truth body orientation of Eqs. 32-33, `F = down x left` with down
/// `(0, 1, 0)` in the camera frame and `left = P3 - P6 + P9 - P12` (shoulders
/// and hips), and whether it is scored: Eq. 34 counts a frame only when `F` is
/// more than 5 degrees from the camera's Z axis.
///
/// Returns `(F.x, scored)`; with joints in the model's order (`skeleton::Joint`).
pub fn true_orientation(joints: &[Point3<f64>; 15]) -> (f64, bool) {
    let left = (joints[3] - joints[6]) + (joints[9] - joints[12]);
    let f = Vector3::new(0.0, 1.0, 0.0).cross(&left);
    let n = f.norm();
    if n < 1e-12 {
        return (0.0, false);
    }
    let cos_z = (f.z / n).abs();
    (f.x, cos_z < 5f64.to_radians().cos())
}
