//! The 15 joints and 14 bones of the paper's model (Figure 1).

/// Number of joints of the model.
pub const NUM_JOINTS: usize = 15;
/// Number of bones of the model.
pub const NUM_BONES: usize = 14;

/// A joint of the paper's 15-joint model, numbered as in its Figure 1.
///
/// Left and right are the person's own, not the image's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum Joint {
    /// 0: the pelvis centre, the root.
    Waist = 0,
    /// 1: the base of the neck (between the shoulders).
    Neck,
    /// 2: the head point; which point of the head depends on the input layout
    /// and [`crate::HeadPoint`] (docs/keypoints.md).
    Head,
    /// 3.
    LeftShoulder,
    /// 4.
    LeftElbow,
    /// 5.
    LeftWrist,
    /// 6.
    RightShoulder,
    /// 7.
    RightElbow,
    /// 8.
    RightWrist,
    /// 9.
    LeftHip,
    /// 10.
    LeftKnee,
    /// 11.
    LeftAnkle,
    /// 12.
    RightHip,
    /// 13.
    RightKnee,
    /// 14.
    RightAnkle,
}

impl Joint {
    /// Every joint, in index order.
    pub const ALL: [Joint; NUM_JOINTS] = [
        Joint::Waist,
        Joint::Neck,
        Joint::Head,
        Joint::LeftShoulder,
        Joint::LeftElbow,
        Joint::LeftWrist,
        Joint::RightShoulder,
        Joint::RightElbow,
        Joint::RightWrist,
        Joint::LeftHip,
        Joint::LeftKnee,
        Joint::LeftAnkle,
        Joint::RightHip,
        Joint::RightKnee,
        Joint::RightAnkle,
    ];

    /// The joint's index, 0 to 14.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The joint with this index.
    pub fn from_index(index: usize) -> Option<Joint> {
        Joint::ALL.get(index).copied()
    }

    /// The joint's name, e.g. `"LeftShoulder"`.
    pub fn name(self) -> &'static str {
        NAMES[self.index()]
    }

    /// The parent joint in the kinematic tree (`None` for the Waist).
    pub fn parent(self) -> Option<Joint> {
        use Joint::*;
        Some(match self {
            Waist => return None,
            Neck | LeftHip | RightHip => Waist,
            Head | LeftShoulder | RightShoulder => Neck,
            LeftElbow => LeftShoulder,
            LeftWrist => LeftElbow,
            RightElbow => RightShoulder,
            RightWrist => RightElbow,
            LeftKnee => LeftHip,
            LeftAnkle => LeftKnee,
            RightKnee => RightHip,
            RightAnkle => RightKnee,
        })
    }

    /// The same joint on the other side of the body (the Waist, Neck and Head
    /// are their own mirror).
    pub fn mirror(self) -> Joint {
        use Joint::*;
        match self {
            Waist | Neck | Head => self,
            LeftShoulder => RightShoulder,
            LeftElbow => RightElbow,
            LeftWrist => RightWrist,
            RightShoulder => LeftShoulder,
            RightElbow => LeftElbow,
            RightWrist => LeftWrist,
            LeftHip => RightHip,
            LeftKnee => RightKnee,
            LeftAnkle => RightAnkle,
            RightHip => LeftHip,
            RightKnee => LeftKnee,
            RightAnkle => LeftAnkle,
        }
    }

    /// The bone from this joint's parent to it (`None` for the Waist).
    pub fn bone(self) -> Option<Bone> {
        Bone::from_index(self.index().checked_sub(1)?)
    }
}

pub(crate) const NAMES: [&str; NUM_JOINTS] = [
    "Waist",
    "Neck",
    "Head",
    "LeftShoulder",
    "LeftElbow",
    "LeftWrist",
    "RightShoulder",
    "RightElbow",
    "RightWrist",
    "LeftHip",
    "LeftKnee",
    "LeftAnkle",
    "RightHip",
    "RightKnee",
    "RightAnkle",
];

/// A bone of the model: bone `k` joins joint `k + 1` to its parent, so the
/// spine (Waist–Neck), against which the proportions are measured, is bone 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Bone(u8);

impl Bone {
    /// The spine, Waist–Neck: the reference of the bone proportions.
    pub const SPINE: Bone = Bone(0);

    /// Every bone, in index order.
    pub fn all() -> impl ExactSizeIterator<Item = Bone> {
        (0..NUM_BONES as u8).map(Bone)
    }

    /// The bone with this index, 0 to 13.
    pub fn from_index(index: usize) -> Option<Bone> {
        (index < NUM_BONES).then_some(Bone(index as u8))
    }

    /// The bone's index, 0 to 13.
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The joint at the end of the bone away from the root.
    pub fn child(self) -> Joint {
        Joint::ALL[self.index() + 1]
    }

    /// The joint at the end of the bone towards the root.
    pub fn parent(self) -> Joint {
        match self.child().parent() {
            Some(p) => p,
            None => Joint::Waist,
        }
    }

    /// The bone's name, e.g. `"LeftUpperArm"`.
    pub fn name(self) -> &'static str {
        BONE_NAMES[self.index()]
    }

    /// The same bone on the other side of the body.
    pub fn mirror(self) -> Bone {
        match self.child().mirror().bone() {
            Some(b) => b,
            None => self,
        }
    }
}

const BONE_NAMES: [&str; NUM_BONES] = [
    "Spine",
    "HeadNeck",
    "LeftClavicle",
    "LeftUpperArm",
    "LeftForearm",
    "RightClavicle",
    "RightUpperArm",
    "RightForearm",
    "LeftPelvis",
    "LeftThigh",
    "LeftShin",
    "RightPelvis",
    "RightThigh",
    "RightShin",
];
