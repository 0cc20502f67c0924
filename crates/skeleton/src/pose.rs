//! 2D and 3D poses of the 15-joint model.

use nalgebra::{Point2, Point3};

use crate::error::Error;
use crate::joint::{Bone, Joint, NUM_BONES, NUM_JOINTS};

/// A detected 2D joint: a pixel position and the detector's confidence.
///
/// # Invariants
///
/// The pixel is finite and the confidence is finite and positive; a joint the
/// detector did not see is not a `Keypoint` but a `None` in [`Pose2`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Keypoint {
    pixel: Point2<f64>,
    confidence: f64,
}

impl Keypoint {
    /// A keypoint at `pixel` (column, row; origin at the top-left corner), or
    /// `None` if a coordinate or the confidence is not finite or the confidence
    /// is not positive.
    pub fn new(pixel: Point2<f64>, confidence: f64) -> Option<Self> {
        let finite = pixel.x.is_finite() && pixel.y.is_finite() && confidence.is_finite();
        (finite && confidence > 0.0).then_some(Self { pixel, confidence })
    }

    /// The position in pixels.
    pub fn pixel(&self) -> Point2<f64> {
        self.pixel
    }

    /// The detector's confidence, positive.
    pub fn confidence(&self) -> f64 {
        self.confidence
    }
}

/// A 2D pose in pixels: one optional [`Keypoint`] per joint of the model.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Pose2 {
    /// Indexed by [`Joint::index`]; `None` where the joint was not detected.
    pub joints: [Option<Keypoint>; NUM_JOINTS],
}

impl Pose2 {
    /// The keypoint of a joint, if detected.
    pub fn get(&self, joint: Joint) -> Option<&Keypoint> {
        self.joints[joint.index()].as_ref()
    }

    /// How many joints were detected.
    pub fn detected(&self) -> usize {
        self.joints.iter().flatten().count()
    }

    /// The 2D length of each bone in pixels, where both ends were detected.
    pub fn bone_lengths_px(&self) -> [Option<f64>; NUM_BONES] {
        let mut out = [None; NUM_BONES];
        for bone in Bone::all() {
            if let (Some(a), Some(b)) = (self.get(bone.parent()), self.get(bone.child())) {
                out[bone.index()] = Some((a.pixel - b.pixel).norm());
            }
        }
        out
    }
}

/// A 3D pose: the position of every joint in the camera frame (x right, y down,
/// z forward), in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose3 {
    /// Indexed by [`Joint::index`].
    pub positions_m: [Point3<f64>; NUM_JOINTS],
}

impl Pose3 {
    /// The position of a joint, in metres.
    pub fn get(&self, joint: Joint) -> Point3<f64> {
        self.positions_m[joint.index()]
    }

    /// The length of each bone, in metres.
    pub fn bone_lengths_m(&self) -> [f64; NUM_BONES] {
        bone_lengths(&self.positions_m)
    }
}

/// The length of each bone of a pose given as 15 points, in the points' unit.
pub fn bone_lengths(points: &[Point3<f64>; NUM_JOINTS]) -> [f64; NUM_BONES] {
    let mut out = [0.0; NUM_BONES];
    for bone in Bone::all() {
        out[bone.index()] = (points[bone.parent().index()] - points[bone.child().index()]).norm();
    }
    out
}

/// Bone proportions: each length divided by the spine's (so the spine is 1).
///
/// # Errors
///
/// [`Error::DegenerateSpine`] if the spine length is not positive and finite.
pub fn proportions(lengths: &[f64; NUM_BONES]) -> Result<[f64; NUM_BONES], Error> {
    let spine = lengths[Bone::SPINE.index()];
    if !spine.is_finite() || spine <= 0.0 {
        return Err(Error::DegenerateSpine(spine));
    }
    Ok(lengths.map(|l| l / spine))
}
