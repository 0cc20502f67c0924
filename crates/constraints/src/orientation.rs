//! The orientation classifier of Section 3.2 (Eqs. 7-11) on a 2D pose.

use nalgebra::Vector2;
use skeleton::{Joint, Pose2};

/// The weights of Eq. 11. Paper: `w1 = w4 = w5 = 1`, `w2 = w3 = 0.5`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientationWeights {
    /// Head direction `L1`.
    pub w1: f64,
    /// Right arm bend `L6,7`.
    pub w2: f64,
    /// Left arm bend `L3,4`.
    pub w3: f64,
    /// Right leg bend `L12,13`.
    pub w4: f64,
    /// Left leg bend `L9,10`.
    pub w5: f64,
}

impl Default for OrientationWeights {
    fn default() -> Self {
        Self { w1: 1.0, w2: 0.5, w3: 0.5, w4: 1.0, w5: 1.0 }
    }
}

/// The orientation score `r` of Eq. 11:
/// `r = w1 L1x + w2 L6,7x + w3 L3,4x - w4 L12,13x - w5 L9,10x`,
/// where `L1` is the unit 2D vector Neck to Head and `La,b = -La + Lb` the bend of
/// a limb from its upper unit vector `La` to its lower one `Lb` (Eqs. 7-10; the
/// vectors of Table 1). `r > 0`: the body faces the image's +x, so its left side
/// is farther from the camera than its right (Eqs. 25-26).
///
/// The head points forward, arms bend forward and legs backward, hence the signs.
/// A term whose joints are not all detected drops out; `None` if all do.
pub fn orientation_score(pose: &Pose2, weights: &OrientationWeights) -> Option<f64> {
    let unit = |a: Joint, b: Joint| -> Option<Vector2<f64>> {
        let d = pose.get(b)?.pixel() - pose.get(a)?.pixel();
        let n = d.norm();
        (n > 1e-9).then(|| d / n)
    };
    let bend = |a: Joint, b: Joint, c: Joint| Some(unit(b, c)? - unit(a, b)?);
    use Joint::*;
    let terms = [
        (weights.w1, unit(Neck, Head)),
        (weights.w2, bend(RightShoulder, RightElbow, RightWrist)),
        (weights.w3, bend(LeftShoulder, LeftElbow, LeftWrist)),
        (-weights.w4, bend(RightHip, RightKnee, RightAnkle)),
        (-weights.w5, bend(LeftHip, LeftKnee, LeftAnkle)),
    ];
    let mut any = false;
    let mut r = 0.0;
    for (w, v) in terms {
        if let Some(v) = v {
            any = true;
            r += w * v.x;
        }
    }
    any.then_some(r)
}
