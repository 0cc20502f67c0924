//! Each correction rule on hand-built poses: a reversed joint is corrected, a
//! correct one is left alone, and every moved joint keeps its pixel.

use camera::dual_point;
use constraints::{
    ArmRules, Candidate, Correction, LegRules, NeckRules, Side, TorsoBox, correct_arm,
    correct_head, correct_leg, correct_neck, correct_wrist, correct_wrist_in_torso, front,
    is_arm_reversed, is_leg_reversed,
};
use nalgebra::Point3;
use proptest::prelude::*;
use skeleton::{Joint, Pose3};

use crate::poses::{Stance, camera, pose};

#[track_caller]
fn same_pose(a: &Pose3, b: &Pose3, tol: f64) {
    for j in Joint::ALL {
        assert!((a.get(j) - b.get(j)).norm() <= tol, "{j:?}: {} vs {}", a.get(j), b.get(j));
    }
}

/// Every joint of `after` projects to the pixel of the same joint of `before`.
#[track_caller]
fn same_pixels(before: &Pose3, after: &Pose3) {
    let cam = camera();
    for j in Joint::ALL {
        let (a, b) = (cam.project(&before.get(j)).unwrap(), cam.project(&after.get(j)).unwrap());
        assert!((a - b).norm() < 1e-6, "{j:?} moved in the image: {a} vs {b}");
    }
}

#[test]
fn the_front_points_out_of_the_chest() {
    for yaw in [-60.0, 0.0, 30.0, 90.0] {
        let p = pose(Stance { yaw_deg: yaw, ..Stance::default() });
        let f = front(&p).unwrap();
        // The chest (neck) is in front of the line through the shoulders... check
        // against the construction: front is (sin yaw, 0, -cos yaw) in the camera.
        let expected = nalgebra::Vector3::new(yaw.to_radians().sin(), 0.0, -yaw.to_radians().cos());
        assert!((f - expected).norm() < 0.1, "yaw {yaw}: {f}");
    }
}

#[test]
fn a_correct_leg_is_left_alone() {
    for yaw in [-60.0, -20.0, 0.0, 30.0, 60.0] {
        for (thigh, shin) in [(0.0, 0.0), (15.0, 15.0), (40.0, 40.0), (0.0, 70.0), (80.0, 10.0)] {
            let knee = (thigh, shin);
            let mut p = pose(Stance {
                yaw_deg: yaw,
                thigh_deg: thigh,
                shin_deg: shin,
                ..Stance::default()
            });
            let before = p;
            for side in [Side::Left, Side::Right] {
                assert!(
                    !is_leg_reversed(&p, side, &LegRules::default()),
                    "yaw {yaw} knee {knee:?} {side:?}"
                );
                assert_eq!(correct_leg(&mut p, side, &LegRules::default()), Correction::Kept);
            }
            same_pose(&p, &before, 0.0);
        }
    }
}

#[test]
fn a_knee_bent_forward_is_corrected() {
    for yaw in [-40.0, 0.0, 35.0] {
        // A vertical thigh with the shin bent back (a kick back): the ankle's depth
        // flip about the knee bends the knee forward.
        let truth =
            pose(Stance { yaw_deg: yaw, thigh_deg: 0.0, shin_deg: 60.0, ..Stance::default() });
        let mut p = truth;
        let flipped =
            dual_point(&truth.get(Joint::LeftAnkle), &truth.get(Joint::LeftKnee)).unwrap();
        p.positions_m[Joint::LeftAnkle.index()] = flipped;
        assert!(is_leg_reversed(&p, Side::Left, &LegRules::default()), "yaw {yaw}");
        let c = correct_leg(&mut p, Side::Left, &LegRules::default());
        assert!(
            matches!(c, Correction::Corrected { candidate: Candidate::FlipEnd, .. }),
            "yaw {yaw}: {c:?}"
        );
        same_pose(&p, &truth, 1e-9);
        same_pixels(&truth, &p);
    }
}

#[test]
fn a_thigh_thrown_backwards_is_corrected_by_flipping_the_knee() {
    let truth =
        pose(Stance { yaw_deg: 30.0, thigh_deg: 15.0, shin_deg: 15.0, ..Stance::default() });
    let mut p = truth;
    // The knee flipped about the hip, and the ankle kept at its bone length on
    // its ray: the whole leg swings backwards.
    let (hip, knee, ankle) =
        (truth.get(Joint::RightHip), truth.get(Joint::RightKnee), truth.get(Joint::RightAnkle));
    let d = dual_point(&knee, &hip).unwrap();
    let ray = camera::Ray::through(&ankle).unwrap();
    let e = match ray.sphere_intersections(&d, (ankle - knee).norm()) {
        camera::Intersections::Two(near, far) => {
            // The ankle position farther from the truth makes the reversed leg.
            let (a, b) = (ray.at(near), ray.at(far));
            if (a - ankle).norm() > (b - ankle).norm() { a } else { b }
        }
        other => panic!("{other:?}"),
    };
    p.positions_m[Joint::RightKnee.index()] = d;
    p.positions_m[Joint::RightAnkle.index()] = e;
    assert!(is_leg_reversed(&p, Side::Right, &LegRules::default()));
    let c = correct_leg(&mut p, Side::Right, &LegRules::default());
    assert!(c.changed(), "{c:?}");
    assert!(!is_leg_reversed(&p, Side::Right, &LegRules::default()));
    same_pixels(&truth, &p);
    // Bone lengths are kept.
    for (a, b) in [(Joint::RightHip, Joint::RightKnee), (Joint::RightKnee, Joint::RightAnkle)] {
        let (before, after) = ((truth.get(a) - truth.get(b)).norm(), (p.get(a) - p.get(b)).norm());
        assert!((before - after).abs() < 1e-9);
    }
}

#[test]
fn a_neck_flipped_behind_the_waist_is_corrected() {
    // Bent well forward on straight legs: the neck's depth flip leans the spine
    // backwards past the 210-degree limit of Eq. 16.
    for yaw in [-20.0, 0.0, 20.0] {
        let truth = pose(Stance {
            yaw_deg: yaw,
            lean_deg: 45.0,
            thigh_deg: 0.0,
            shin_deg: 0.0,
            ..Stance::default()
        });
        let mut p = truth;
        assert_eq!(correct_neck(&mut p, &NeckRules::default()), Correction::Kept, "yaw {yaw}");
        let flipped = dual_point(&truth.get(Joint::Neck), &truth.get(Joint::Waist)).unwrap();
        p.positions_m[Joint::Neck.index()] = flipped;
        let c = correct_neck(&mut p, &NeckRules::default());
        assert!(c.changed(), "yaw {yaw}: {c:?}");
        assert!((p.get(Joint::Neck) - truth.get(Joint::Neck)).norm() < 1e-9);
        same_pixels(&truth, &p);
    }
}

#[test]
fn a_correct_arm_is_left_alone_and_a_reversed_elbow_corrected() {
    // The upper arm raised sideways in the image plane, the forearm towards the
    // camera: its depth flip points it backwards, an elbow bent the wrong way.
    let truth = pose(Stance { yaw_deg: 0.0, left_elbow_deg: 90.0, ..Stance::default() });
    for side in [Side::Left, Side::Right] {
        assert!(!is_arm_reversed(&truth, side, &ArmRules::default()), "{side:?}");
    }
    let mut p = truth;
    assert_eq!(correct_arm(&mut p, Side::Left, &ArmRules::default()), Correction::Kept);
    // The wrist flipped in depth about the elbow: the forearm points backwards.
    let flipped = dual_point(&truth.get(Joint::LeftWrist), &truth.get(Joint::LeftElbow)).unwrap();
    p.positions_m[Joint::LeftWrist.index()] = flipped;
    assert!(is_arm_reversed(&p, Side::Left, &ArmRules::default()));
    let c = correct_arm(&mut p, Side::Left, &ArmRules::default());
    match c {
        Correction::Corrected { candidate, previous } => {
            assert_eq!(candidate, Candidate::FlipEnd);
            assert_eq!(previous[0].map(|(j, _)| j), Some(Joint::LeftWrist));
            assert!((previous[0].unwrap().1 - flipped).norm() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
    same_pose(&p, &truth, 1e-9);
    same_pixels(&truth, &p);
}

#[test]
fn degenerate_poses_are_left_alone() {
    let mut p = Pose3 { positions_m: [Point3::new(0.0, 0.0, 4.0); 15] };
    assert_eq!(correct_leg(&mut p, Side::Left, &LegRules::default()), Correction::Kept);
    assert_eq!(correct_arm(&mut p, Side::Right, &ArmRules::default()), Correction::Kept);
    assert_eq!(correct_neck(&mut p, &NeckRules::default()), Correction::Kept);
}

proptest! {
    /// Of the Head's two solutions about the Neck, the rule ends at the one
    /// farther forward along the body's front, from either of them, with its
    /// pixel and bone length kept; a face in front of the Neck whose flip lies
    /// behind it is kept.
    #[test]
    fn the_head_rule_takes_the_more_forward_of_its_two_solutions(
        yaw in -90.0f64..90.0,
        lean_deg in -20.0f64..40.0,
        forward in 0.0f64..0.15,
        bow in 0.0f64..0.3,
    ) {
        let mut p = pose(Stance { yaw_deg: yaw, lean_deg, ..Stance::default() });
        let (neck, f) = (p.get(Joint::Neck), front(&p).unwrap());
        let up = (p.get(Joint::Neck) - p.get(Joint::Waist)).normalize();
        let face = neck + (0.2 - bow) * up + (forward + bow) * f;
        let Some(flip) = dual_point(&face, &neck) else { return Ok(()) };
        let ahead = |x: Point3<f64>| (x - neck).dot(&f);
        let want = if ahead(flip) > ahead(face) { flip } else { face };
        if ahead(flip) < 0.0 {
            prop_assert_eq!(want, face);
        }
        for start in [face, flip] {
            p.positions_m[Joint::Head.index()] = start;
            let before = p;
            let changed = correct_head(&mut p).changed();
            let head = p.get(Joint::Head);
            prop_assert!((head - want).norm() < 1e-9, "yaw {yaw}: {head} against {want}");
            prop_assert_eq!(changed, (start - want).norm() > 1e-9);
            prop_assert!(((head - neck).norm() - (start - neck).norm()).abs() < 1e-9);
            same_pixels(&before, &p);
        }
    }
}

/// A Head in front of the Neck is flipped too when its flip lies farther
/// forward (a head bowed towards the camera), which the rule before did not.
#[test]
fn the_head_rule_flips_a_head_in_front_when_its_flip_is_farther_forward() {
    let mut flipped_in_front = 0;
    for yaw in [-60.0, -20.0, 0.0, 30.0, 75.0] {
        for bow in [0.0, 0.1, 0.2] {
            let mut p = pose(Stance { yaw_deg: yaw, ..Stance::default() });
            let (neck, f) = (p.get(Joint::Neck), front(&p).unwrap());
            let up = (p.get(Joint::Neck) - p.get(Joint::Waist)).normalize();
            let face = neck + (0.2 - bow) * up + (0.02 + bow) * f;
            let Some(flip) = dual_point(&face, &neck) else { continue };
            let ahead = |x: Point3<f64>| (x - neck).dot(&f);
            let (near, far) = if ahead(flip) < ahead(face) { (flip, face) } else { (face, flip) };
            if ahead(near) > 0.0 {
                p.positions_m[Joint::Head.index()] = near;
                assert!(correct_head(&mut p).changed(), "yaw {yaw} bow {bow}");
                assert!((p.get(Joint::Head) - far).norm() < 1e-9, "yaw {yaw} bow {bow}");
                flipped_in_front += 1;
            }
        }
    }
    assert!(flipped_in_front >= 2, "only {flipped_in_front} heads had both solutions in front");
}

/// The pose of `stance` with the wrist of `side` at `forearm` from its elbow
/// (body-independent camera-frame offset), and the wrist joint.
fn with_wrist(stance: Stance, side: Side, forearm: nalgebra::Vector3<f64>) -> (Pose3, Joint) {
    let (elbow, wrist) = match side {
        Side::Left => (Joint::LeftElbow, Joint::LeftWrist),
        Side::Right => (Joint::RightElbow, Joint::RightWrist),
    };
    let mut p = pose(stance);
    p.positions_m[wrist.index()] = p.get(elbow) + forearm;
    (p, wrist)
}

/// A leaf rule moved nothing but `leaf`, and that along its own ray (the same
/// pixel) at its own bone length.
#[track_caller]
fn only_the_leaf_moved(before: &Pose3, after: &Pose3, leaf: Joint) {
    for j in Joint::ALL.into_iter().filter(|&j| j != leaf) {
        assert_eq!(after.get(j), before.get(j), "{j:?} moved");
    }
    same_pixels(before, after);
    let parent = leaf.parent().unwrap();
    let length = |q: &Pose3| (q.get(leaf) - q.get(parent)).norm();
    assert!((length(after) - length(before)).abs() < 1e-9, "{leaf:?}'s bone changed length");
}

prop_compose! {
    /// A stance, a side and a 0.25 m forearm in any direction.
    fn any_forearm()(
        yaw in -90.0..90.0f64,
        lean in -10.0..40.0f64,
        left in any::<bool>(),
        dir in (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
            .prop_map(|(x, y, z)| nalgebra::Vector3::new(x, y, z))
            .prop_filter("a direction", |v| v.norm() > 0.1),
    ) -> (Stance, Side, nalgebra::Vector3<f64>) {
        let side = if left { Side::Left } else { Side::Right };
        (Stance { yaw_deg: yaw, lean_deg: lean, ..Stance::default() }, side, dir.normalize() * 0.25)
    }
}

proptest! {
    /// Whatever the arm, the wrist rule moves only the wrist, along its own
    /// ray at its own forearm length, never backwards along the body's front,
    /// and only a wrist that was behind the Neck; applied twice, it changes
    /// nothing more.
    #[test]
    fn the_wrist_rule_only_brings_a_wrist_forward_along_its_ray(
        (stance, side, forearm) in any_forearm(),
    ) {
        let (mut p, wrist) = with_wrist(stance, side, forearm);
        let before = p;
        let f = front(&p).unwrap();
        let neck = p.get(Joint::Neck);
        let c = correct_wrist(&mut p, side);
        only_the_leaf_moved(&before, &p, wrist);
        let forward = |q: &Pose3| (q.get(wrist) - neck).dot(&f);
        prop_assert!(forward(&p) >= forward(&before));
        if c.changed() {
            prop_assert!(forward(&before) < 0.0);
            prop_assert!(forward(&p) > forward(&before));
        }
        let again = p;
        prop_assert_eq!(correct_wrist(&mut p, side), Correction::Kept);
        same_pose(&p, &again, 0.0);
    }
}

#[test]
fn the_wrist_rule_brings_a_hand_behind_the_chest_back_in_front() {
    let mut flipped = 0;
    for yaw in [-60.0, -20.0, 0.0, 30.0, 60.0] {
        let stance = Stance { yaw_deg: yaw, ..Stance::default() };
        // The right forearm reaching forward and down: the hand in front.
        let f = front(&pose(stance)).unwrap();
        let down = (pose(stance).get(Joint::Waist) - pose(stance).get(Joint::Neck)).normalize();
        let (mut p, wrist) = with_wrist(stance, Side::Right, 0.25 * (0.8 * f + 0.6 * down));
        let right = p;
        assert_eq!(correct_wrist(&mut p, Side::Right), Correction::Kept, "yaw {yaw}");
        let behind = dual_point(&p.get(wrist), &p.get(Joint::RightElbow)).unwrap();
        if (behind - p.get(Joint::Neck)).dot(&f) >= 0.0 {
            continue; // both solutions in front of the chest: nothing to decide
        }
        p.positions_m[wrist.index()] = behind;
        assert!(correct_wrist(&mut p, Side::Right).changed(), "yaw {yaw}");
        same_pose(&p, &right, 1e-9);
        flipped += 1;
    }
    assert!(flipped >= 3, "only {flipped} poses had a hand behind the chest to flip");
}

proptest! {
    /// Whatever the arm, the torso rule moves only the wrist, along its own
    /// ray at its own forearm length, and only out of the torso's box: a
    /// corrected wrist was inside and is outside; a kept one was outside, or
    /// its flip was inside too. Applied twice, it changes nothing more.
    #[test]
    fn the_torso_rule_takes_only_a_wrist_inside_the_chest_out(
        (stance, side, forearm) in any_forearm(),
    ) {
        let (mut p, wrist) = with_wrist(stance, side, forearm);
        let before = p;
        let torso = TorsoBox::default();
        let c = correct_wrist_in_torso(&mut p, side, &torso);
        only_the_leaf_moved(&before, &p, wrist);
        let inside = torso.contains(&before, &before.get(wrist));
        match c {
            Correction::Corrected { .. } => {
                prop_assert!(inside);
                prop_assert!(!torso.contains(&p, &p.get(wrist)));
            }
            Correction::Kept => prop_assert!(!inside),
            Correction::Unresolved => {
                prop_assert!(inside);
                same_pose(&p, &before, 0.0);
            }
        }
        let again = p;
        prop_assert!(!correct_wrist_in_torso(&mut p, side, &torso).changed());
        same_pose(&p, &again, 0.0);
    }
}

#[test]
fn the_torso_rule_brings_a_hand_through_the_chest_back_out() {
    let torso = TorsoBox::default();
    let mut restored = 0;
    for yaw in [-60.0, -30.0, 0.0, 20.0, 45.0] {
        let stance = Stance { yaw_deg: yaw, ..Stance::default() };
        let p0 = pose(stance);
        let f = front(&p0).unwrap();
        let down = (p0.get(Joint::Waist) - p0.get(Joint::Neck)).normalize();
        let inward = (p0.get(Joint::Neck) - p0.get(Joint::RightShoulder)).normalize();
        // The right forearm across the belly, in front of it: the hand
        // outside the torso, its mirror through the elbow's depth inside.
        let grid = [0.4, 0.6, 0.8].into_iter().flat_map(|a| {
            [0.3, 0.5, 0.7].into_iter().flat_map(move |b| [0.3, 0.6].map(|c| (a, b, c)))
        });
        for (a, b, c) in grid {
            let dir = (a * inward + b * f + c * down).normalize();
            let (mut p, wrist) = with_wrist(stance, Side::Right, 0.25 * dir);
            let right = p;
            let through = dual_point(&p.get(wrist), &p.get(Joint::RightElbow)).unwrap();
            if torso.contains(&p, &p.get(wrist)) || !torso.contains(&p, &through) {
                continue; // the hand on the belly, or both outside: nothing to decide
            }
            assert_eq!(correct_wrist_in_torso(&mut p, Side::Right, &torso), Correction::Kept);
            p.positions_m[wrist.index()] = through;
            assert!(correct_wrist_in_torso(&mut p, Side::Right, &torso).changed(), "yaw {yaw}");
            same_pose(&p, &right, 1e-9);
            restored += 1;
        }
    }
    assert!(restored >= 10, "only {restored} poses put a hand's mirror inside the chest");
}
