//! Every layout adapter pins its joint order on a hand-made frame.

use nalgebra::{Point2, Point3};
use skeleton::{Error, HeadPoint, Joint, Layout, RawKeypoint};

/// Where a model joint should come from, written from each format's published
/// order independently of the crate's tables.
#[derive(Clone, Copy, Debug)]
enum Src {
    K(usize),
    Mid(usize, usize),
}
use Src::{K, Mid};

/// Expected sources in model joint order: Waist, Neck, Head, LShoulder, LElbow,
/// LWrist, RShoulder, RElbow, RWrist, LHip, LKnee, LAnkle, RHip, RKnee, RAnkle.
fn expected(layout: Layout, head: HeadPoint) -> [Src; 15] {
    match layout {
        Layout::Coco17 => [
            Mid(11, 12),
            Mid(5, 6),
            K(0),
            K(5),
            K(7),
            K(9),
            K(6),
            K(8),
            K(10),
            K(11),
            K(13),
            K(15),
            K(12),
            K(14),
            K(16),
        ],
        Layout::OpenPoseBody25 => [
            K(8),
            K(1),
            K(0),
            K(5),
            K(6),
            K(7),
            K(2),
            K(3),
            K(4),
            K(12),
            K(13),
            K(14),
            K(9),
            K(10),
            K(11),
        ],
        Layout::OpenPoseCoco18 => [
            Mid(8, 11),
            K(1),
            K(0),
            K(5),
            K(6),
            K(7),
            K(2),
            K(3),
            K(4),
            K(11),
            K(12),
            K(13),
            K(8),
            K(9),
            K(10),
        ],
        Layout::MediaPipe33 => [
            Mid(23, 24),
            Mid(11, 12),
            K(0),
            K(11),
            K(13),
            K(15),
            K(12),
            K(14),
            K(16),
            K(23),
            K(25),
            K(27),
            K(24),
            K(26),
            K(28),
        ],
        // Pose2Sim's BODY_25B: 0-16 COCO-17, 17 Neck, 18 HeadTop, 19-24 feet.
        Layout::OpenPoseBody25B => [
            Mid(11, 12),
            K(17),
            if head == HeadPoint::Face { K(0) } else { K(18) },
            K(5),
            K(7),
            K(9),
            K(6),
            K(8),
            K(10),
            K(11),
            K(13),
            K(15),
            K(12),
            K(14),
            K(16),
        ],
        Layout::Halpe26 => [
            K(19),
            K(18),
            if head == HeadPoint::Face { K(0) } else { K(17) },
            K(5),
            K(7),
            K(9),
            K(6),
            K(8),
            K(10),
            K(11),
            K(13),
            K(15),
            K(12),
            K(14),
            K(16),
        ],
        Layout::H36m17 => [
            K(0),
            K(8),
            if head == HeadPoint::Face { K(9) } else { K(10) },
            K(11),
            K(12),
            K(13),
            K(14),
            K(15),
            K(16),
            K(4),
            K(5),
            K(6),
            K(1),
            K(2),
            K(3),
        ],
        Layout::StackedHourglass16 => [
            K(0),
            K(8),
            K(9),
            K(10),
            K(11),
            K(12),
            K(13),
            K(14),
            K(15),
            K(4),
            K(5),
            K(6),
            K(1),
            K(2),
            K(3),
        ],
        Layout::Model15 => [
            K(0),
            K(1),
            K(2),
            K(3),
            K(4),
            K(5),
            K(6),
            K(7),
            K(8),
            K(9),
            K(10),
            K(11),
            K(12),
            K(13),
            K(14),
        ],
    }
}

/// A frame in which every keypoint has its own position and confidence.
fn frame(layout: Layout) -> Vec<RawKeypoint> {
    (0..layout.keypoint_count())
        .map(|i| RawKeypoint {
            x: 100.0 + 7.0 * i as f64,
            y: 50.0 + 13.0 * i as f64,
            confidence: 0.5 + 0.01 * i as f64,
        })
        .collect()
}

fn position(f: Src, frame: &[RawKeypoint]) -> (Point2<f64>, f64) {
    match f {
        K(i) => (Point2::new(frame[i].x, frame[i].y), frame[i].confidence),
        Mid(a, b) => (
            Point2::new(0.5 * (frame[a].x + frame[b].x), 0.5 * (frame[a].y + frame[b].y)),
            frame[a].confidence.min(frame[b].confidence),
        ),
    }
}

#[test]
fn every_layout_maps_every_joint_to_the_right_keypoint() {
    for layout in Layout::ALL {
        for head in [HeadPoint::Face, HeadPoint::Top] {
            let f = frame(layout);
            let pose = layout.to_pose2(&f, head).unwrap();
            for (joint, source) in Joint::ALL.iter().zip(expected(layout, head)) {
                let (pixel, confidence) = position(source, &f);
                let got =
                    pose.get(*joint).unwrap_or_else(|| panic!("{layout:?}: {joint:?} missing"));
                assert_eq!(got.pixel(), pixel, "{layout:?} {head:?}: {joint:?}");
                assert_eq!(got.confidence(), confidence, "{layout:?} {head:?}: {joint:?}");
            }
            assert_eq!(pose.detected(), 15);
        }
    }
}

#[test]
fn names_say_left_and_right_where_the_model_does() {
    // For each layout, the keypoint that feeds each lateral joint is named with
    // that side: a left/right swap in a table or a name list fails here.
    for layout in Layout::ALL {
        let names = layout.keypoint_names();
        for joint in Joint::ALL {
            let side = match joint.name() {
                n if n.starts_with("Left") => "l",
                n if n.starts_with("Right") => "r",
                _ => continue,
            };
            let K(i) = expected(layout, HeadPoint::Face)[joint.index()] else { continue };
            let name = names[i].to_lowercase();
            assert!(name.starts_with(side), "{layout:?}: {joint:?} comes from {:?}", names[i]);
        }
    }
}

#[test]
fn missing_keypoints_fall_back_or_leave_a_gap() {
    // BODY_25 with the neck and nose missing (OpenPose writes 0, 0, 0).
    let mut f = frame(Layout::OpenPoseBody25);
    f[1] = RawKeypoint { x: 0.0, y: 0.0, confidence: 0.0 };
    f[0] = RawKeypoint { x: 0.0, y: 0.0, confidence: 0.0 };
    let pose = Layout::OpenPoseBody25.to_pose2(&f, HeadPoint::Face).unwrap();
    // Neck falls back to the shoulder midpoint, Head to the eye midpoint.
    assert_eq!(pose.get(Joint::Neck).unwrap().pixel(), position(Mid(2, 5), &f).0);
    assert_eq!(pose.get(Joint::Head).unwrap().pixel(), position(Mid(15, 16), &f).0);
    // Without a left wrist the model's LeftWrist is missing, not invented.
    f[7].confidence = 0.0;
    let pose = Layout::OpenPoseBody25.to_pose2(&f, HeadPoint::Face).unwrap();
    assert!(pose.get(Joint::LeftWrist).is_none());
    assert_eq!(pose.detected(), 14);
    // A COCO waist needs both hips.
    let mut f = frame(Layout::Coco17);
    f[12].confidence = 0.0;
    let pose = Layout::Coco17.to_pose2(&f, HeadPoint::Face).unwrap();
    assert!(pose.get(Joint::Waist).is_none());
    assert!(pose.get(Joint::RightHip).is_none());
}

#[test]
fn head_top_falls_back_to_the_face_where_there_is_no_top() {
    let f = frame(Layout::Coco17);
    let face = Layout::Coco17.to_pose2(&f, HeadPoint::Face).unwrap();
    let top = Layout::Coco17.to_pose2(&f, HeadPoint::Top).unwrap();
    assert_eq!(face.get(Joint::Head), top.get(Joint::Head));
    assert!(Layout::H36m17.describe(Joint::Head, HeadPoint::Top).contains("Head"));
    assert_eq!(Layout::H36m17.describe(Joint::Head, HeadPoint::Face), "Neck/Nose");
    assert_eq!(
        Layout::Coco17.describe(Joint::Waist, HeadPoint::Face),
        "midpoint of left_hip and right_hip"
    );
}

#[test]
fn bad_frames_are_errors() {
    let f = frame(Layout::Coco17);
    assert_eq!(
        Layout::Coco17.to_pose2(&f[..16], HeadPoint::Face),
        Err(Error::WrongCount { layout: "COCO-17", expected: 17, got: 16 })
    );
    let mut bad = f.clone();
    bad[4].x = f64::NAN;
    assert_eq!(Layout::Coco17.to_pose2(&bad, HeadPoint::Face), Err(Error::NonFinite { index: 4 }));
    let mut bad = f.clone();
    bad[2].confidence = f64::NAN;
    assert_eq!(Layout::Coco17.to_pose2(&bad, HeadPoint::Face), Err(Error::NonFinite { index: 2 }));
    // A NaN coordinate of a missing keypoint is just missing.
    let mut ok = f;
    ok[4] = RawKeypoint { x: f64::NAN, y: f64::NAN, confidence: 0.0 };
    assert!(Layout::Coco17.to_pose2(&ok, HeadPoint::Face).is_ok());
}

#[test]
fn layouts_are_found_by_keypoint_count() {
    let found = |n| Layout::with_count(n).collect::<Vec<_>>();
    assert_eq!(found(25), [Layout::OpenPoseBody25, Layout::OpenPoseBody25B]);
    assert_eq!(found(18), [Layout::OpenPoseCoco18]);
    assert_eq!(found(17), [Layout::Coco17, Layout::H36m17]);
    assert_eq!(found(33), [Layout::MediaPipe33]);
    assert_eq!(found(26), [Layout::Halpe26]);
    assert_eq!(found(16), [Layout::StackedHourglass16]);
    assert!(found(19).is_empty());
}

#[test]
fn h36m_motion_capture_maps_to_the_model() {
    let points: Vec<Point3<f64>> =
        (0..17).map(|i| Point3::new(i as f64, 2.0 * i as f64, 0.5)).collect();
    let model = Layout::H36m17.to_points3(&points, HeadPoint::Face).unwrap();
    for (joint, source) in Joint::ALL.iter().zip(expected(Layout::H36m17, HeadPoint::Face)) {
        let K(i) = source else { unreachable!() };
        assert_eq!(model[joint.index()], points[i], "{joint:?}");
    }
    let coco: Vec<Point3<f64>> = (0..17).map(|i| Point3::new(i as f64, 0.0, 0.0)).collect();
    let model = Layout::Coco17.to_points3(&coco, HeadPoint::Face).unwrap();
    assert_eq!(model[Joint::Waist.index()], Point3::new(11.5, 0.0, 0.0));
    assert!(Layout::H36m17.to_points3(&coco[..3], HeadPoint::Face).is_err());
}
