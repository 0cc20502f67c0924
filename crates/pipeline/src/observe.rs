//! Making 2D inputs from known 3D joints.

use camera::Camera;
use nalgebra::Point3;
use skeleton::{Keypoint, NUM_JOINTS, Pose2};

/// The 2D pose `camera` sees of 15 joints given in its frame (any length unit):
/// every joint in front of the camera at its projected pixel with confidence 1,
/// the others missing. For inputs made from known 3D: synthetic motion or
/// ground truth.
pub fn observe(camera: &Camera, joints: &[Point3<f64>; NUM_JOINTS]) -> Pose2 {
    let mut out = Pose2::default();
    for (slot, p) in out.joints.iter_mut().zip(joints) {
        *slot = camera.project(p).and_then(|px| Keypoint::new(px, 1.0));
    }
    out
}
