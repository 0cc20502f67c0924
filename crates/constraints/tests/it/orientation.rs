//! The orientation classifier (Eq. 11) on hand-built 2D poses.

use constraints::{OrientationWeights, orientation_score};
use skeleton::{Joint, Pose2};

use crate::poses::{Stance, pose, project};

#[test]
fn a_person_facing_image_right_scores_positive_and_left_negative() {
    // Yaw +90: the person's front is the camera's +x (image right).
    for (yaw, sign) in [(90.0, 1.0), (60.0, 1.0), (-60.0, -1.0), (-90.0, -1.0)] {
        let p = project(&pose(Stance { yaw_deg: yaw, ..Stance::default() }));
        let r = orientation_score(&p, &OrientationWeights::default()).unwrap();
        assert!(r * sign > 0.3, "yaw {yaw}: r = {r}");
    }
}

#[test]
fn the_sign_means_which_side_is_deeper() {
    // Eq. 25: r > 0 means the left shoulder is farther than the right.
    for yaw in [-80.0, -45.0, 45.0, 80.0] {
        let p3 = pose(Stance { yaw_deg: yaw, ..Stance::default() });
        let r = orientation_score(&project(&p3), &OrientationWeights::default()).unwrap();
        let deeper = p3.get(Joint::LeftShoulder).z - p3.get(Joint::RightShoulder).z;
        assert!(r * deeper > 0.0, "yaw {yaw}: r = {r}, left - right depth = {deeper}");
    }
}

#[test]
fn missing_joints_drop_their_terms() {
    let full = project(&pose(Stance { yaw_deg: 90.0, ..Stance::default() }));
    let mut partial = full;
    partial.joints[Joint::Head.index()] = None;
    let weights = OrientationWeights::default();
    let (a, b) = (
        orientation_score(&full, &weights).unwrap(),
        orientation_score(&partial, &weights).unwrap(),
    );
    assert!(b < a && b > 0.0, "{a} {b}");
    assert_eq!(orientation_score(&Pose2::default(), &weights), None);
}
