//! Integration tests of pipeline: the synthetic end-to-end run, determinism,
//! streaming without allocation, parameters, gaps, the batch helper, and the
//! scene rules.

mod alloc;
mod lifting;
mod refit;
mod robustness;
mod scene;
mod step1;

use camera::{Camera, Intrinsics};
use nalgebra::Vector3;
use skeleton::{Joint, Pose2, Pose3};

/// A camera like Human3.6M's (1000 x 1000 px, about 47 degrees).
pub(crate) fn camera() -> Camera {
    Camera::pinhole(Intrinsics::new(1145.0, 1144.0, 500.0, 500.0, 1000, 1000).unwrap())
}

/// The projection of a 3D pose, every joint with confidence 1.
pub(crate) fn project(camera: &Camera, pose: &Pose3) -> Pose2 {
    pipeline::observe(camera, &pose.positions_m)
}

/// Eq. 37 MPJPE in millimetres (root-aligned, scaled by true over supposed depth).
pub(crate) fn mpjpe_mm(estimate: &Pose3, truth: &Pose3, supposed_depth: f64) -> f64 {
    let scale = truth.get(Joint::Waist).z / supposed_depth;
    let (e0, t0) = (estimate.get(Joint::Waist), truth.get(Joint::Waist));
    Joint::ALL[1..]
        .iter()
        .map(|&j| ((estimate.get(j) - e0) * scale - (truth.get(j) - t0)).norm())
        .sum::<f64>()
        / 14.0
        * 1000.0
}

pub(crate) fn posed(p: Pose3) -> pipeline::Frame {
    pipeline::Frame { pose: Some(p), diagnostics: pipeline::Diagnostics::default() }
}

/// `truth` with every joint moved by seeded Gaussian noise of `sigma_m` per axis.
pub(crate) fn jittered(truth: &[Pose3], sigma_m: f64, seed: u64) -> Vec<pipeline::Frame> {
    let mut rng = graphopt::testing::Rng::new(seed);
    truth
        .iter()
        .map(|t| {
            let mut p = *t;
            for q in &mut p.positions_m {
                *q += sigma_m * Vector3::new(rng.normal(), rng.normal(), rng.normal());
            }
            posed(p)
        })
        .collect()
}
