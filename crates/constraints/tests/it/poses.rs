//! Hand-built poses: a body-frame skeleton placed in front of a camera.

use camera::{Camera, Intrinsics};
use nalgebra::{Matrix3, Point2, Point3, Rotation3, Vector3};
use skeleton::{Joint, Keypoint, NUM_JOINTS, Pose2, Pose3};

/// How the test skeleton stands.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Stance {
    /// Turn about the body's up axis, degrees: 0 faces the camera, +90 faces the
    /// image's +x (the person's front is the camera's +x).
    pub yaw_deg: f64,
    /// Forward lean of the spine, degrees.
    pub lean_deg: f64,
    /// Forward inclination of the thighs from vertical, degrees.
    pub thigh_deg: f64,
    /// Backward inclination of the shins from vertical, degrees (knee flexion is
    /// `thigh_deg + shin_deg`, the knee pointing forward).
    pub shin_deg: f64,
    /// Left elbow flexion with the upper arm raised sideways, degrees (forearm
    /// forward).
    pub left_elbow_deg: f64,
}

impl Default for Stance {
    fn default() -> Self {
        Self { yaw_deg: 30.0, lean_deg: 5.0, thigh_deg: 20.0, shin_deg: 20.0, left_elbow_deg: 90.0 }
    }
}

/// The pose in the camera frame (metres), waist 4 m in front of the camera.
///
/// Body frame: x the person's left, y up, z front (right-handed: left x up =
/// front). Facing the camera, left is the camera's +x, up its -y, front its -z.
pub(crate) fn pose(s: Stance) -> Pose3 {
    let mut b = [Vector3::zeros(); NUM_JOINTS];
    let set = |b: &mut [Vector3<f64>; NUM_JOINTS], j: Joint, v: Vector3<f64>| b[j.index()] = v;
    let lean = s.lean_deg.to_radians();
    let neck = Vector3::new(0.0, 0.5 * lean.cos(), 0.5 * lean.sin());
    set(&mut b, Joint::Neck, neck);
    set(&mut b, Joint::Head, neck + Vector3::new(0.0, 0.2, 0.06));
    for (sh, el, wr, x) in [
        (Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist, 0.18),
        (Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist, -0.18),
    ] {
        let shoulder = neck + Vector3::new(x, 0.0, 0.0);
        set(&mut b, sh, shoulder);
        if x > 0.0 {
            // Raised sideways, forearm bent forward.
            let elbow = shoulder + Vector3::new(0.28, 0.0, 0.0);
            let a = s.left_elbow_deg.to_radians();
            set(&mut b, el, elbow);
            set(&mut b, wr, elbow + 0.25 * Vector3::new(a.cos(), 0.0, a.sin()));
        } else {
            // Hanging, slightly bent forward.
            let elbow = shoulder + Vector3::new(0.0, -0.28, 0.0);
            set(&mut b, el, elbow);
            set(&mut b, wr, elbow + 0.25 * Vector3::new(0.0, -0.8f64.cos(), 0.8f64.sin()));
        }
    }
    let (thigh, shin) = (s.thigh_deg.to_radians(), s.shin_deg.to_radians());
    for (hip, knee, ankle, x) in [
        (Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle, 0.1),
        (Joint::RightHip, Joint::RightKnee, Joint::RightAnkle, -0.1),
    ] {
        let h = Vector3::new(x, 0.0, 0.0);
        let k = h + 0.45 * Vector3::new(0.0, -thigh.cos(), thigh.sin());
        set(&mut b, hip, h);
        set(&mut b, knee, k);
        set(&mut b, ankle, k + 0.45 * Vector3::new(0.0, -shin.cos(), -shin.sin()));
    }
    let to_camera = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    let yaw = Rotation3::from_axis_angle(&Vector3::y_axis(), s.yaw_deg.to_radians());
    let offset = Vector3::new(0.0, 0.0, 4.0);
    Pose3 { positions_m: b.map(|v| Point3::from(to_camera * (yaw * v) + offset)) }
}

pub(crate) fn camera() -> Camera {
    Camera::pinhole(Intrinsics::new(1000.0, 1000.0, 500.0, 500.0, 1000, 1000).unwrap())
}

/// The pose's projection, every joint with confidence 1.
pub(crate) fn project(pose: &Pose3) -> Pose2 {
    let cam = camera();
    let mut p = Pose2::default();
    for j in Joint::ALL {
        let px: Point2<f64> = cam.project(&pose.get(j)).unwrap();
        p.joints[j.index()] = Keypoint::new(px, 1.0);
    }
    p
}
