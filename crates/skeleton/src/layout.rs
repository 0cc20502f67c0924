//! Adapters from the keypoint layouts of real 2D detectors and datasets to the
//! 15-joint model. docs/keypoints.md explains every mapping decision.

use nalgebra::{Point2, Point3};

use crate::error::Error;
use crate::joint::{Joint, NUM_JOINTS};
use crate::pose::{Keypoint, Pose2};

/// Which point of the head the model's Head joint is.
///
/// The paper does not say. With ground truth, its orientation classifier
/// (Eq. 11) works with a face point and is at chance with the top of the head
/// (docs/keypoints.md), and every common detector has a nose but few have a head
/// top, so `Face` is the default.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HeadPoint {
    /// The nose (or the nearest face point the layout has).
    #[default]
    Face,
    /// The top of the head, where the layout has one.
    Top,
}

/// A keypoint as a detector writes it: pixel coordinates and a confidence, `0`
/// (or less) for a joint it did not find (OpenPose writes `0, 0, 0`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RawKeypoint {
    /// Column, pixels.
    pub x: f64,
    /// Row, pixels.
    pub y: f64,
    /// Detector confidence; `<= 0` means missing.
    pub confidence: f64,
}

/// A keypoint layout of a detector or dataset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Layout {
    /// COCO-17 (MMPose, detectron2, YOLO-pose, ...).
    Coco17,
    /// OpenPose BODY_25.
    OpenPoseBody25,
    /// OpenPose BODY_25B (the model Pose2Sim uses): COCO-17's order, then neck,
    /// head top and the feet; 25 keypoints like BODY_25, in another order, with
    /// no MidHip.
    OpenPoseBody25B,
    /// OpenPose COCO-18 (COCO-17 plus a neck, in OpenPose's order).
    OpenPoseCoco18,
    /// MediaPipe Pose, 33 landmarks.
    MediaPipe33,
    /// Halpe-26 (AlphaPose).
    Halpe26,
    /// The 17 Human3.6M joints of Martinez et al. and VideoPose3D.
    H36m17,
    /// The 16 Stacked Hourglass (MPII) joints of ../shared/data/h36m/detections,
    /// in that folder's storage order.
    StackedHourglass16,
    /// The model's own 15 joints in [`Joint::ALL`] order (the identity), for
    /// keypoints that are already in the model's terms.
    Model15,
}

/// Where a model joint comes from in a layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// One keypoint of the layout.
    Keypoint(usize),
    /// The midpoint of two keypoints; its confidence is the smaller of theirs.
    Midpoint(usize, usize),
}

impl Layout {
    /// Every layout.
    pub const ALL: [Layout; 9] = [
        Layout::Coco17,
        Layout::OpenPoseBody25,
        Layout::OpenPoseBody25B,
        Layout::OpenPoseCoco18,
        Layout::MediaPipe33,
        Layout::Halpe26,
        Layout::H36m17,
        Layout::StackedHourglass16,
        Layout::Model15,
    ];

    /// The layout's name.
    pub fn name(self) -> &'static str {
        match self {
            Layout::Coco17 => "COCO-17",
            Layout::OpenPoseBody25 => "OpenPose BODY_25",
            Layout::OpenPoseBody25B => "OpenPose BODY_25B",
            Layout::OpenPoseCoco18 => "OpenPose COCO-18",
            Layout::MediaPipe33 => "MediaPipe Pose 33",
            Layout::Halpe26 => "Halpe-26",
            Layout::H36m17 => "Human3.6M 17",
            Layout::StackedHourglass16 => "Stacked Hourglass 16",
            Layout::Model15 => "g2opose 15 joints",
        }
    }

    /// The names of the layout's keypoints, in its order.
    pub fn keypoint_names(self) -> &'static [&'static str] {
        match self {
            Layout::Coco17 => &COCO17,
            Layout::OpenPoseBody25 => &BODY25,
            Layout::OpenPoseBody25B => &BODY25B,
            Layout::OpenPoseCoco18 => &COCO18,
            Layout::MediaPipe33 => &MEDIAPIPE33,
            Layout::Halpe26 => &HALPE26,
            Layout::H36m17 => &H36M17,
            Layout::StackedHourglass16 => &SH16,
            Layout::Model15 => &crate::joint::NAMES,
        }
    }

    /// The number of keypoints.
    pub fn keypoint_count(self) -> usize {
        self.keypoint_names().len()
    }

    /// The layouts with `count` keypoints (COCO-17 and Human3.6M 17 share 17).
    pub fn with_count(count: usize) -> impl Iterator<Item = Layout> {
        Layout::ALL.into_iter().filter(move |l| l.keypoint_count() == count)
    }

    /// Where each model joint comes from: a list of sources tried in order, the
    /// first whose keypoints are all present wins.
    pub fn sources(self, joint: Joint, head: HeadPoint) -> &'static [Source] {
        use Source::{Keypoint as K, Midpoint as M};
        let table: [&'static [Source]; NUM_JOINTS] = match self {
            // 0 nose 1 leye 2 reye 3 lear 4 rear 5 lsho 6 rsho 7 lelb 8 relb 9 lwri
            // 10 rwri 11 lhip 12 rhip 13 lknee 14 rknee 15 lank 16 rank.
            Layout::Coco17 => [
                &[M(11, 12)],
                &[M(5, 6)],
                &[K(0), M(1, 2), M(3, 4)],
                &[K(5)],
                &[K(7)],
                &[K(9)],
                &[K(6)],
                &[K(8)],
                &[K(10)],
                &[K(11)],
                &[K(13)],
                &[K(15)],
                &[K(12)],
                &[K(14)],
                &[K(16)],
            ],
            // 0 nose 1 neck 2 rsho 3 relb 4 rwri 5 lsho 6 lelb 7 lwri 8 midhip 9 rhip
            // 10 rknee 11 rank 12 lhip 13 lknee 14 lank 15 reye 16 leye 17 rear 18 lear
            // 19-24 feet.
            Layout::OpenPoseBody25 => [
                &[K(8), M(9, 12)],
                &[K(1), M(2, 5)],
                &[K(0), M(15, 16), M(17, 18)],
                &[K(5)],
                &[K(6)],
                &[K(7)],
                &[K(2)],
                &[K(3)],
                &[K(4)],
                &[K(12)],
                &[K(13)],
                &[K(14)],
                &[K(9)],
                &[K(10)],
                &[K(11)],
            ],
            // 0 nose 1 neck 2 rsho 3 relb 4 rwri 5 lsho 6 lelb 7 lwri 8 rhip 9 rknee
            // 10 rank 11 lhip 12 lknee 13 lank 14 reye 15 leye 16 rear 17 lear.
            Layout::OpenPoseCoco18 => [
                &[M(8, 11)],
                &[K(1), M(2, 5)],
                &[K(0), M(14, 15), M(16, 17)],
                &[K(5)],
                &[K(6)],
                &[K(7)],
                &[K(2)],
                &[K(3)],
                &[K(4)],
                &[K(11)],
                &[K(12)],
                &[K(13)],
                &[K(8)],
                &[K(9)],
                &[K(10)],
            ],
            // 0 nose 2 leye 5 reye 7 lear 8 rear 11 lsho 12 rsho 13 lelb 14 relb
            // 15 lwri 16 rwri 23 lhip 24 rhip 25 lknee 26 rknee 27 lank 28 rank.
            Layout::MediaPipe33 => [
                &[M(23, 24)],
                &[M(11, 12)],
                &[K(0), M(2, 5), M(7, 8)],
                &[K(11)],
                &[K(13)],
                &[K(15)],
                &[K(12)],
                &[K(14)],
                &[K(16)],
                &[K(23)],
                &[K(25)],
                &[K(27)],
                &[K(24)],
                &[K(26)],
                &[K(28)],
            ],
            // COCO-17's first 17, then 17 neck, 18 head top, 19-24 feet; no hip
            // centre, so the Waist is the midpoint of the hips.
            Layout::OpenPoseBody25B => {
                let coco = Layout::Coco17.sources(joint, head);
                return match joint {
                    Joint::Neck => &[K(17), M(5, 6)],
                    Joint::Head => match head {
                        HeadPoint::Face => &[K(0), M(1, 2), M(3, 4), K(18)],
                        HeadPoint::Top => &[K(18), K(0), M(1, 2), M(3, 4)],
                    },
                    _ => coco,
                };
            }
            // COCO-17's first 17, then 17 head top, 18 neck, 19 hip, 20-25 feet:
            // COCO-17's table with its own Waist, Neck and Head.
            Layout::Halpe26 => {
                let coco = Layout::Coco17.sources(joint, head);
                return match joint {
                    Joint::Waist => &[K(19), M(11, 12)],
                    Joint::Neck => &[K(18), M(5, 6)],
                    Joint::Head => match head {
                        HeadPoint::Face => &[K(0), M(1, 2), M(3, 4), K(17)],
                        HeadPoint::Top => &[K(17), K(0), M(1, 2), M(3, 4)],
                    },
                    _ => coco,
                };
            }
            // 0 hip 1 rhip 2 rknee 3 rfoot 4 lhip 5 lknee 6 lfoot 7 spine 8 thorax
            // 9 neck/nose 10 head 11 lsho 12 lelb 13 lwri 14 rsho 15 relb 16 rwri.
            Layout::H36m17 => [
                &[K(0)],
                &[K(8)],
                match head {
                    HeadPoint::Face => &[K(9)],
                    HeadPoint::Top => &[K(10)],
                },
                &[K(11)],
                &[K(12)],
                &[K(13)],
                &[K(14)],
                &[K(15)],
                &[K(16)],
                &[K(4)],
                &[K(5)],
                &[K(6)],
                &[K(1)],
                &[K(2)],
                &[K(3)],
            ],
            // 0 hip 1 rhip 2 rknee 3 rfoot 4 lhip 5 lknee 6 lfoot 7 SH_Spine 8 thorax
            // 9 SH_HeadTop 10 lsho 11 lelb 12 lwri 13 rsho 14 relb 15 rwri. The
            // detector has no face point, so Head is the head top either way.
            Layout::StackedHourglass16 => [
                &[K(0)],
                &[K(8)],
                &[K(9)],
                &[K(10)],
                &[K(11)],
                &[K(12)],
                &[K(13)],
                &[K(14)],
                &[K(15)],
                &[K(4)],
                &[K(5)],
                &[K(6)],
                &[K(1)],
                &[K(2)],
                &[K(3)],
            ],
            Layout::Model15 => [
                &[K(0)],
                &[K(1)],
                &[K(2)],
                &[K(3)],
                &[K(4)],
                &[K(5)],
                &[K(6)],
                &[K(7)],
                &[K(8)],
                &[K(9)],
                &[K(10)],
                &[K(11)],
                &[K(12)],
                &[K(13)],
                &[K(14)],
            ],
        };
        table[joint.index()]
    }

    /// A sentence saying where `joint` comes from, for reports.
    pub fn describe(self, joint: Joint, head: HeadPoint) -> String {
        let names = self.keypoint_names();
        let parts: Vec<String> = self
            .sources(joint, head)
            .iter()
            .map(|s| match *s {
                Source::Keypoint(i) => names[i].to_string(),
                Source::Midpoint(a, b) => format!("midpoint of {} and {}", names[a], names[b]),
            })
            .collect();
        parts.join(", else ")
    }

    /// Converts one frame of keypoints in this layout to a [`Pose2`].
    ///
    /// A keypoint with a confidence of zero or less is missing; a model joint is
    /// missing when every source in its list has a missing keypoint.
    ///
    /// # Errors
    ///
    /// [`Error::WrongCount`] if `keypoints` does not have [`Layout::keypoint_count`]
    /// entries, [`Error::NonFinite`] for a NaN or infinite coordinate of a
    /// present keypoint or a NaN confidence.
    pub fn to_pose2(self, keypoints: &[RawKeypoint], head: HeadPoint) -> Result<Pose2, Error> {
        self.check_count(keypoints.len())?;
        for (index, k) in keypoints.iter().enumerate() {
            if k.confidence.is_nan()
                || (k.confidence > 0.0 && !(k.x.is_finite() && k.y.is_finite()))
            {
                return Err(Error::NonFinite { index });
            }
        }
        let present = |i: usize| {
            let k = keypoints[i];
            (k.confidence > 0.0).then_some(k)
        };
        let mut pose = Pose2::default();
        for joint in Joint::ALL {
            pose.joints[joint.index()] = self.sources(joint, head).iter().find_map(|s| match *s {
                Source::Keypoint(i) => {
                    present(i).and_then(|k| Keypoint::new(Point2::new(k.x, k.y), k.confidence))
                }
                Source::Midpoint(a, b) => {
                    let (a, b) = (present(a)?, present(b)?);
                    let mid = Point2::new(0.5 * (a.x + b.x), 0.5 * (a.y + b.y));
                    Keypoint::new(mid, a.confidence.min(b.confidence))
                }
            });
        }
        Ok(pose)
    }

    /// Converts 3D points in this layout (e.g. motion capture) to the model's
    /// 15 joints, using each joint's first source.
    ///
    /// # Errors
    ///
    /// [`Error::WrongCount`] if `points` does not have [`Layout::keypoint_count`] entries.
    pub fn to_points3(
        self,
        points: &[Point3<f64>],
        head: HeadPoint,
    ) -> Result<[Point3<f64>; NUM_JOINTS], Error> {
        self.check_count(points.len())?;
        Ok(Joint::ALL.map(|joint| match self.sources(joint, head)[0] {
            Source::Keypoint(i) => points[i],
            Source::Midpoint(a, b) => nalgebra::center(&points[a], &points[b]),
        }))
    }

    fn check_count(self, got: usize) -> Result<(), Error> {
        if got == self.keypoint_count() {
            Ok(())
        } else {
            Err(Error::WrongCount { layout: self.name(), expected: self.keypoint_count(), got })
        }
    }
}

const COCO17: [&str; 17] = [
    "nose",
    "left_eye",
    "right_eye",
    "left_ear",
    "right_ear",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
];

const BODY25: [&str; 25] = [
    "Nose",
    "Neck",
    "RShoulder",
    "RElbow",
    "RWrist",
    "LShoulder",
    "LElbow",
    "LWrist",
    "MidHip",
    "RHip",
    "RKnee",
    "RAnkle",
    "LHip",
    "LKnee",
    "LAnkle",
    "REye",
    "LEye",
    "REar",
    "LEar",
    "LBigToe",
    "LSmallToe",
    "LHeel",
    "RBigToe",
    "RSmallToe",
    "RHeel",
];

const BODY25B: [&str; 25] = [
    "Nose",
    "LEye",
    "REye",
    "LEar",
    "REar",
    "LShoulder",
    "RShoulder",
    "LElbow",
    "RElbow",
    "LWrist",
    "RWrist",
    "LHip",
    "RHip",
    "LKnee",
    "RKnee",
    "LAnkle",
    "RAnkle",
    "Neck",
    "HeadTop",
    "LBigToe",
    "LSmallToe",
    "LHeel",
    "RBigToe",
    "RSmallToe",
    "RHeel",
];

const COCO18: [&str; 18] = [
    "Nose",
    "Neck",
    "RShoulder",
    "RElbow",
    "RWrist",
    "LShoulder",
    "LElbow",
    "LWrist",
    "RHip",
    "RKnee",
    "RAnkle",
    "LHip",
    "LKnee",
    "LAnkle",
    "REye",
    "LEye",
    "REar",
    "LEar",
];

const MEDIAPIPE33: [&str; 33] = [
    "nose",
    "left_eye_inner",
    "left_eye",
    "left_eye_outer",
    "right_eye_inner",
    "right_eye",
    "right_eye_outer",
    "left_ear",
    "right_ear",
    "mouth_left",
    "mouth_right",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
    "left_pinky",
    "right_pinky",
    "left_index",
    "right_index",
    "left_thumb",
    "right_thumb",
    "left_hip",
    "right_hip",
    "left_knee",
    "right_knee",
    "left_ankle",
    "right_ankle",
    "left_heel",
    "right_heel",
    "left_foot_index",
    "right_foot_index",
];

const HALPE26: [&str; 26] = [
    "Nose",
    "LEye",
    "REye",
    "LEar",
    "REar",
    "LShoulder",
    "RShoulder",
    "LElbow",
    "RElbow",
    "LWrist",
    "RWrist",
    "LHip",
    "RHip",
    "LKnee",
    "RKnee",
    "LAnkle",
    "RAnkle",
    "Head",
    "Neck",
    "Hip",
    "LBigToe",
    "RBigToe",
    "LSmallToe",
    "RSmallToe",
    "LHeel",
    "RHeel",
];

const H36M17: [&str; 17] = [
    "Hip",
    "RHip",
    "RKnee",
    "RFoot",
    "LHip",
    "LKnee",
    "LFoot",
    "Spine",
    "Thorax",
    "Neck/Nose",
    "Head",
    "LShoulder",
    "LElbow",
    "LWrist",
    "RShoulder",
    "RElbow",
    "RWrist",
];

const SH16: [&str; 16] = [
    "Hip",
    "RHip",
    "RKnee",
    "RFoot",
    "LHip",
    "LKnee",
    "LFoot",
    "SH_Spine",
    "Thorax",
    "SH_HeadTop",
    "LShoulder",
    "LElbow",
    "LWrist",
    "RShoulder",
    "RElbow",
    "RWrist",
];
