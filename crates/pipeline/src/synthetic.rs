//! A procedurally animated skeleton for tests, benchmarks and the demo: a person
//! walking in place, turning, and raising an arm, with realistic proportions.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use skeleton::{Joint, NUM_BONES, NUM_JOINTS, Pose3};

/// Bone lengths of the synthetic person, metres, in bone order (close to the
/// Human3.6M subject S1's, with a face-point Head).
pub const LENGTHS_M: [f64; NUM_BONES] =
    [0.48, 0.22, 0.15, 0.28, 0.25, 0.15, 0.28, 0.25, 0.13, 0.44, 0.45, 0.13, 0.44, 0.45];

/// Frames per second of [`motion`].
pub const FPS: f64 = 50.0;

/// Frame `k` of the motion, in the camera frame (x right, y down, z forward),
/// metres: the Waist about `depth_m` in front of the camera. The person walks in
/// place (legs and arms swing, knees bend), turns slowly left and right (yaw
/// within +-60 degrees of facing the camera), leans a little, and raises the left
/// arm every few seconds.
pub fn frame(k: usize, depth_m: f64) -> Pose3 {
    let t = k as f64 / FPS;
    let l = LENGTHS_M;
    let step = 2.0 * std::f64::consts::PI * 0.9 * t;
    let yaw = 60f64.to_radians() * (0.35 * t).sin();
    let lean = 8f64.to_radians() * (1.0 + (0.5 * t).sin()) * 0.5;
    let raise = (0.5 - 0.5 * (0.6 * t).cos()).powi(2);
    // Body frame: x the person's left, y up, z front.
    let mut b = [Vector3::zeros(); NUM_JOINTS];
    let dir = |forward: f64, down: f64| Vector3::new(0.0, -down, forward).normalize();
    let neck = l[0] * Vector3::new(0.0, lean.cos(), lean.sin());
    b[Joint::Neck.index()] = neck;
    b[Joint::Head.index()] = neck + l[1] * Vector3::new(0.0, 0.8, 0.6);
    for (side, sign) in [(0usize, 1.0f64), (1, -1.0)] {
        let (sh, el, wr) = if side == 0 {
            (Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist)
        } else {
            (Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist)
        };
        let shoulder = neck + l[2] * Vector3::new(sign, -0.15, 0.0).normalize();
        let swing = 0.35 * (step * sign).sin();
        // The left arm lifts sideways and up with `raise`.
        let lift = if side == 0 { raise * 1.4 } else { 0.0 };
        let upper = Vector3::new(sign * (0.15 + lift.sin()), -lift.cos(), swing).normalize();
        let elbow = shoulder + l[3] * upper;
        let bend = 0.5 + 0.3 * (step * sign).cos().max(0.0);
        let fore =
            (upper * bend.cos() + Vector3::new(0.0, 0.3, 1.0).normalize() * bend.sin()).normalize();
        b[sh.index()] = shoulder;
        b[el.index()] = elbow;
        b[wr.index()] = elbow + l[4] * fore;
    }
    for (side, sign) in [(0usize, 1.0f64), (1, -1.0)] {
        let (hip, knee, ankle) = if side == 0 {
            (Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle)
        } else {
            (Joint::RightHip, Joint::RightKnee, Joint::RightAnkle)
        };
        let h = l[8] * Vector3::new(sign, -0.15, 0.0).normalize();
        let phase = step + if side == 0 { 0.0 } else { std::f64::consts::PI };
        let thigh = 0.45 * phase.sin();
        let knee_bend = 0.6 * (0.5 + 0.5 * (phase + 1.2).sin());
        let k = h + l[9] * dir(thigh.sin(), thigh.cos());
        let shin = thigh - knee_bend;
        b[hip.index()] = h;
        b[knee.index()] = k;
        b[ankle.index()] = k + l[10] * dir(shin.sin(), shin.cos());
    }
    let to_camera = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    let turn = Rotation3::from_axis_angle(&Vector3::y_axis(), yaw);
    let waist = Vector3::new(0.15 * (0.2 * t).sin(), 0.1, depth_m + 0.1 * (0.15 * t).sin());
    Pose3 { positions_m: b.map(|v| Point3::from(to_camera * (turn * v) + waist)) }
}

/// `frames` frames of the motion.
pub fn motion(frames: usize, depth_m: f64) -> Vec<Pose3> {
    (0..frames).map(|k| frame(k, depth_m)).collect()
}
