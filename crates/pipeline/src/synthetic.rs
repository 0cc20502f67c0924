//! A procedurally animated skeleton for tests, benchmarks and the demo: a person
//! walking in place, turning, and raising an arm, with realistic proportions;
//! and a person sitting on the floor ([`seated_on_floor`]).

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

/// A person sitting on the floor 3.5 m before a camera 1.2 m above it and
/// pitched `pitch_deg` below level, in frame `i` of a clip (swaying 2 cm from
/// side to side): the right leg
/// stretched along the floor towards the camera, the left leg along the floor
/// to the side, square to the camera's rays (so that its ankle's two depth
/// solutions meet), both ankles their height above the floor.
pub fn seated_on_floor(i: usize, pitch_deg: f64) -> Pose3 {
    let spine = LENGTHS_M[0];
    let ankle = crate::scene::ANKLE_HEIGHT_SPINE * spine;
    let sway = 0.02 * (i as f64 * 0.3).sin();
    // World: x right, y up, z away from the camera; the floor at y = 0.
    let w = |x: f64, y: f64, z: f64| Vector3::new(x + sway, y, z);
    let mut world = [Vector3::zeros(); 15];
    let set = |world: &mut [Vector3<f64>; 15], j: Joint, v: Vector3<f64>| world[j.index()] = v;
    set(&mut world, Joint::Waist, w(0.0, 0.15, 3.5));
    set(&mut world, Joint::Neck, w(0.0, 0.15 + spine, 3.55));
    set(&mut world, Joint::Head, w(0.0, 0.15 + spine + 0.2, 3.5));
    for (sign, [sh, el, wr]) in [
        (-1.0, [Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist]),
        (1.0, [Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist]),
    ] {
        let x = sign * 0.18;
        set(&mut world, sh, w(x, 0.15 + spine, 3.55));
        set(&mut world, el, w(x * 1.1, 0.15 + spine - 0.28, 3.5));
        set(&mut world, wr, w(x * 1.1, 0.15 + spine - 0.4, 3.3));
    }
    set(&mut world, Joint::LeftHip, w(-0.13, 0.12, 3.5));
    set(&mut world, Joint::RightHip, w(0.13, 0.12, 3.5));
    // Left leg to the side, its shin square to the ray through its ankle (the
    // camera at (0, 1.2, 0)); right leg towards the camera; both along the floor.
    let knee = w(-0.55, 0.1, 3.5);
    let shin = LENGTHS_M[10];
    let (dy, camera) = (ankle - knee.y, Vector3::new(0.0, 1.2, 0.0));
    let at = |t: f64| {
        knee + Vector3::new(t.cos(), 0.0, t.sin()) * (shin * shin - dy * dy).sqrt()
            + Vector3::y() * dy
    };
    // (a - k).(a - c) goes from positive (away from the camera) to negative
    // (towards it) as the shin turns through the side.
    let (mut lo, mut hi) = (std::f64::consts::FRAC_PI_2, 1.5 * std::f64::consts::PI);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if (at(mid) - knee).dot(&(at(mid) - camera)) > 0.0 { lo = mid } else { hi = mid }
    }
    set(&mut world, Joint::LeftKnee, knee);
    set(&mut world, Joint::LeftAnkle, at(lo));
    set(&mut world, Joint::RightKnee, w(0.13, 0.1, 3.08));
    set(&mut world, Joint::RightAnkle, w(0.13, ankle, 2.64));
    // Camera frame: y down, the camera 1.2 m up, pitched down about x.
    let pitch = Rotation3::from_axis_angle(&Vector3::x_axis(), pitch_deg.to_radians());
    Pose3 { positions_m: world.map(|v| Point3::from(pitch * Vector3::new(v.x, 1.2 - v.y, v.z))) }
}
