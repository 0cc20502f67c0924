//! Reverse-joint detection and correction (Section 3.3): rules that tell a
//! limb bent the impossible way, and the successive search over depth flips
//! (dual points, Eq. 13) of Figure 4 that repairs it.
//!
//! Every candidate of the search keeps the 2D projection of every joint (each
//! moved joint stays on its camera ray) and the limb's bone lengths.

use camera::{Intersections, Ray, dual_point};
use nalgebra::{Point3, Vector3};
use skeleton::{Joint, Pose3};

/// A side of the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The person's left.
    Left,
    /// The person's right.
    Right,
}

/// The candidates of Figure 4 for a limb L-C-A (root L, middle C, end A), in
/// the order they are tried.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Candidate {
    /// L-C-B: the end flipped in depth about the middle.
    FlipEnd,
    /// L-D-E: the middle flipped about the root, the end at its bone length from
    /// the new middle on its ray, the nearer of the two solutions.
    FlipMiddleNear,
    /// L-D-F: as `FlipMiddleNear`, the farther solution.
    FlipMiddleFar,
}

/// What a correction did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Correction {
    /// The joints satisfied the rules and were left alone.
    Kept,
    /// The rules were violated and a candidate that satisfies them was applied.
    Corrected {
        /// Which candidate (for the neck: always [`Candidate::FlipEnd`]).
        candidate: Candidate,
        /// The joints moved, with their previous positions (unused slots `None`).
        previous: [Option<(Joint, Point3<f64>)>; 2],
    },
    /// The rules were violated but no candidate satisfied them; left alone.
    Unresolved,
}

impl Correction {
    /// Whether the pose was changed.
    pub fn changed(&self) -> bool {
        matches!(self, Correction::Corrected { .. })
    }
}

/// Thresholds of the leg rules (3.3.1). The paper gives none of them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegRules {
    /// Rule 1: the thigh is reversed if its unit vector's component towards the
    /// back of the body exceeds this. Default: `0.5` (30 degrees behind the
    /// frontal plane).
    pub max_thigh_backward: f64,
    /// Rule 2 applies only to a knee bent by more than this. Default: 20.
    pub min_bend_deg: f64,
    /// Rule 2: the knee is reversed if the unit bend vector's component towards
    /// the front exceeds this (the paper: an acute angle, 0). Default: `0.0`.
    pub max_bend_forward: f64,
}

impl Default for LegRules {
    fn default() -> Self {
        Self { max_thigh_backward: 0.5, min_bend_deg: 20.0, max_bend_forward: 0.0 }
    }
}

/// Thresholds of the arm rule (3.3.2 (2)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmRules {
    /// The largest angle between the arm normal (upper arm x forearm) and the
    /// body's down (left arm) or up (right arm). Paper: 105.
    pub max_normal_angle_deg: f64,
    /// The rule applies only to an elbow bent by more than this (a straight arm
    /// has no normal). Default: 20.
    pub min_bend_deg: f64,
}

impl Default for ArmRules {
    fn default() -> Self {
        Self { max_normal_angle_deg: 105.0, min_bend_deg: 20.0 }
    }
}

/// The neck confidence `b = b_alpha + b_beta` of Eqs. 14-16.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeckRules {
    /// `t1` of Eq. 15. Paper: `cos 80 deg`.
    pub t1: f64,
    /// `t2` of Eq. 16, the lower limit of `beta`. The paper's 30 degrees (the only
    /// value for which Eq. 16 is zero at its stated 30-degree boundary).
    pub t2_deg: f64,
    /// `t3` of Eq. 16: `beta > t3 + 90` is penalized. 120 degrees puts the
    /// boundary at the paper's 210.
    pub t3_deg: f64,
    /// `b_beta` inside the limits. Paper: 0.15.
    pub inside: f64,
    /// The flip is adopted only if it raises `b` by more than this. Paper: 0
    /// (any increase).
    pub margin: f64,
}

impl Default for NeckRules {
    fn default() -> Self {
        Self {
            t1: 80f64.to_radians().cos(),
            t2_deg: 30.0,
            t3_deg: 120.0,
            inside: 0.15,
            margin: 0.0,
        }
    }
}

fn unit(v: Vector3<f64>) -> Option<Vector3<f64>> {
    let n = v.norm();
    (n > 1e-12).then(|| v / n)
}

/// `(Neck -> Waist, RHip -> LHip)` as unit vectors: the body's down and left.
fn body_axes(pose: &Pose3) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let down = unit(pose.get(Joint::Waist) - pose.get(Joint::Neck))?;
    let left = unit(pose.get(Joint::LeftHip) - pose.get(Joint::RightHip))?;
    Some((down, left))
}

/// The front of the body, Eq. 12 as its text defines it:
/// `V_front = V0 x V_{12,9}`, `V0` the unit vector Neck to Waist and `V_{12,9}`
/// Right Hip to Left Hip (the equation's `V_{9,12}` points backwards;
/// docs/constraints.md).
pub fn front(pose: &Pose3) -> Option<Vector3<f64>> {
    let (down, left) = body_axes(pose)?;
    unit(down.cross(&left))
}

/// A leg's joints, hip first: hip, knee, ankle.
pub fn leg_joints(side: Side) -> [Joint; 3] {
    match side {
        Side::Left => [Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle],
        Side::Right => [Joint::RightHip, Joint::RightKnee, Joint::RightAnkle],
    }
}

fn arm_joints(side: Side) -> [Joint; 3] {
    match side {
        Side::Left => [Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist],
        Side::Right => [Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist],
    }
}

/// Whether a leg breaks rule 1 (thigh too far back) or rule 2 (knee bent
/// forward) of 3.3.1, given the hip, knee and ankle and the body's front.
fn leg_reversed(
    front: &Vector3<f64>,
    hip: &Point3<f64>,
    knee: &Point3<f64>,
    ankle: &Point3<f64>,
    rules: &LegRules,
) -> bool {
    let (Some(thigh), Some(shin)) = (unit(knee - hip), unit(ankle - knee)) else { return false };
    if -thigh.dot(front) > rules.max_thigh_backward {
        return true;
    }
    let bend = shin - thigh;
    // |shin - thigh| = 2 sin(angle / 2).
    if bend.norm() > 2.0 * (0.5 * rules.min_bend_deg.to_radians()).sin()
        && let Some(b) = unit(bend)
    {
        return b.dot(front) > rules.max_bend_forward;
    }
    false
}

/// Whether a leg of `pose` breaks the rules of 3.3.1.
pub fn is_leg_reversed(pose: &Pose3, side: Side, rules: &LegRules) -> bool {
    let Some(f) = front(pose) else { return false };
    let [h, k, a] = leg_joints(side).map(|j| pose.get(j));
    leg_reversed(&f, &h, &k, &a, rules)
}

/// Whether an arm breaks the rule of 3.3.2 (2): the normal of the left arm more
/// than 105 degrees from the body's down, of the right arm from its up.
fn arm_reversed(
    side: Side,
    down: &Vector3<f64>,
    s: &Point3<f64>,
    e: &Point3<f64>,
    w: &Point3<f64>,
    rules: &ArmRules,
) -> bool {
    let (Some(upper), Some(lower)) = (unit(e - s), unit(w - e)) else { return false };
    if (lower - upper).norm() <= 2.0 * (0.5 * rules.min_bend_deg.to_radians()).sin() {
        return false;
    }
    let Some(normal) = unit(upper.cross(&lower)) else { return false };
    let reference = match side {
        Side::Left => *down,
        Side::Right => -*down,
    };
    normal.dot(&reference) < rules.max_normal_angle_deg.to_radians().cos()
}

/// Whether an arm of `pose` breaks the rule of 3.3.2 (2).
pub fn is_arm_reversed(pose: &Pose3, side: Side, rules: &ArmRules) -> bool {
    let Some((down, _)) = body_axes(pose) else { return false };
    let [s, e, w] = arm_joints(side).map(|j| pose.get(j));
    arm_reversed(side, &down, &s, &e, &w, rules)
}

/// The successive search of Figure 4 on the limb `root - middle - end`: tries
/// L-C-B, L-D-E, L-D-F and applies the first that `ok` accepts.
fn search(
    pose: &mut Pose3,
    [root, middle, end]: [Joint; 3],
    ok: impl Fn(&Point3<f64>, &Point3<f64>) -> bool,
) -> Correction {
    let (l, c, a) = (pose.get(root), pose.get(middle), pose.get(end));
    let lower = (a - c).norm();
    // (which, new middle, new end) for each candidate of Figure 4.
    type Trial = Option<(Candidate, Point3<f64>, Point3<f64>)>;
    let mut candidates: [Trial; 3] = [None; 3];
    if let Some(b) = dual_point(&a, &c) {
        candidates[0] = Some((Candidate::FlipEnd, c, b));
    }
    if let (Some(d), Some(ray)) = (dual_point(&c, &l), Ray::through(&a)) {
        match ray.sphere_intersections(&d, lower) {
            Intersections::Two(near, far) => {
                candidates[1] = Some((Candidate::FlipMiddleNear, d, ray.at(near)));
                candidates[2] = Some((Candidate::FlipMiddleFar, d, ray.at(far)));
            }
            Intersections::One(t) => {
                candidates[1] = Some((Candidate::FlipMiddleNear, d, ray.at(t)))
            }
            Intersections::None => {}
        }
    }
    for (candidate, new_middle, new_end) in candidates.into_iter().flatten() {
        if ok(&new_middle, &new_end) {
            let previous_middle = (new_middle != c).then_some((middle, c));
            pose.positions_m[middle.index()] = new_middle;
            pose.positions_m[end.index()] = new_end;
            return Correction::Corrected {
                candidate,
                previous: [Some((end, a)), previous_middle],
            };
        }
    }
    Correction::Unresolved
}

/// Detects and corrects a reversed leg (3.3.1): if the leg breaks a rule, the
/// first of L-C-B, L-D-E, L-D-F (hip, knee, ankle) that satisfies both is applied.
pub fn correct_leg(pose: &mut Pose3, side: Side, rules: &LegRules) -> Correction {
    let Some(f) = front(pose) else { return Correction::Kept };
    let joints = leg_joints(side);
    let hip = pose.get(joints[0]);
    if !leg_reversed(&f, &hip, &pose.get(joints[1]), &pose.get(joints[2]), rules) {
        return Correction::Kept;
    }
    search(pose, joints, |knee, ankle| !leg_reversed(&f, &hip, knee, ankle, rules))
}

/// Detects and corrects a reversed arm (3.3.2 (2)) with the same search over
/// (shoulder, elbow, wrist).
pub fn correct_arm(pose: &mut Pose3, side: Side, rules: &ArmRules) -> Correction {
    let Some((down, _)) = body_axes(pose) else { return Correction::Kept };
    let joints = arm_joints(side);
    let shoulder = pose.get(joints[0]);
    if !arm_reversed(side, &down, &shoulder, &pose.get(joints[1]), &pose.get(joints[2]), rules) {
        return Correction::Kept;
    }
    search(pose, joints, |elbow, wrist| !arm_reversed(side, &down, &shoulder, elbow, wrist, rules))
}

/// The neck confidence `b = b_alpha + b_beta` (Eqs. 14-16) of a pose with its
/// Neck at `neck`.
///
/// - `b_alpha = (1 - exp(cos(alpha) - t1)) / (exp(1 - t1) - 1)` (Eq. 15), `alpha`
///   the angle between the spine and the hip line (as lines: `cos alpha >= 0`).
/// - `b_beta` (Eq. 16) of `beta`, the angle from the mean thigh direction to the
///   spine measured through the front of the body, about the hip line: 180
///   degrees standing, 90 sitting, near 0 folded forward. Below `t2` it is
///   `(1 - cos beta) / (1 - cos t2) - 1`, above `t3 + 90` it is
///   `(1 + cos(beta - 90)) / (1 + cos t3) - 1`, else `inside`.
///
/// `None` if the hips, knees or spine are degenerate.
pub fn neck_confidence(pose: &Pose3, neck: &Point3<f64>, rules: &NeckRules) -> Option<f64> {
    let waist = pose.get(Joint::Waist);
    let spine = unit(neck - waist)?;
    let left = unit(pose.get(Joint::LeftHip) - pose.get(Joint::RightHip))?;
    let cos_alpha = spine.dot(&left).abs();
    let b_alpha = (1.0 - (cos_alpha - rules.t1).exp()) / ((1.0 - rules.t1).exp() - 1.0);
    let thigh_l = unit(pose.get(Joint::LeftKnee) - pose.get(Joint::LeftHip))?;
    let thigh_r = unit(pose.get(Joint::RightKnee) - pose.get(Joint::RightHip))?;
    let thigh = unit(thigh_l + thigh_r)?;
    // Rotating about the body's right (-left) takes its down to its front.
    let sin = (-left).dot(&thigh.cross(&spine));
    let beta = sin.atan2(thigh.dot(&spine)).to_degrees().rem_euclid(360.0);
    let b_beta = if beta < rules.t2_deg {
        (1.0 - beta.to_radians().cos()) / (1.0 - rules.t2_deg.to_radians().cos()) - 1.0
    } else if beta > rules.t3_deg + 90.0 {
        (1.0 + (beta - 90.0).to_radians().cos()) / (1.0 + rules.t3_deg.to_radians().cos()) - 1.0
    } else {
        rules.inside
    };
    Some(b_alpha + b_beta)
}

/// Moves `joint` of `pose` to `flipped`, its depth flip about its parent, and
/// says so: the correction of the Neck and of the leaf rules.
fn adopt_flip(pose: &mut Pose3, joint: Joint, flipped: Point3<f64>) -> Correction {
    let previous = pose.get(joint);
    pose.positions_m[joint.index()] = flipped;
    Correction::Corrected {
        candidate: Candidate::FlipEnd,
        previous: [Some((joint, previous)), None],
    }
}

/// The Neck correction by increasing confidence (3.3.2 (1)): the Neck's depth
/// flip about the Waist is adopted when its confidence [`neck_confidence`] is
/// higher than the current Neck's.
pub fn correct_neck(pose: &mut Pose3, rules: &NeckRules) -> Correction {
    let (neck, waist) = (pose.get(Joint::Neck), pose.get(Joint::Waist));
    let (Some(current), Some(flipped)) =
        (neck_confidence(pose, &neck, rules), dual_point(&neck, &waist))
    else {
        return Correction::Kept;
    };
    match neck_confidence(pose, &flipped, rules) {
        Some(b) if b > current + rules.margin => adopt_flip(pose, Joint::Neck, flipped),
        _ => Correction::Kept,
    }
}

/// The Head correction by the body's front (not in the paper; docs/pipeline.md):
/// a face point (nose, eyes) lies on the front side of the Neck, so of the
/// Head's two solutions about the Neck the one farther forward along the
/// body's [`front`] is taken, in front of the Neck or not. On Human3.6M's
/// truth that is the true one in 97-100 % of the frames where the side
/// matters, per subject, where flipping only a Head behind the Neck
/// (as [`correct_wrist`] does a wrist) would right 81-96 % of the wrong ones.
/// The Head is a leaf of the skeleton, so the flip moves nothing else, and it
/// keeps the Head's 2D projection and bone length.
pub fn correct_head(pose: &mut Pose3) -> Correction {
    leaf_to_front(pose, Joint::Head, false)
}

/// The leaf joint `leaf` (the Head or a wrist) flipped about its parent when
/// its flip lies farther forward along the body's [`front`], measured from the
/// Neck; with `behind_only`, only when the leaf lies behind the Neck:
/// [`correct_head`] and [`correct_wrist`].
fn leaf_to_front(pose: &mut Pose3, leaf: Joint, behind_only: bool) -> Correction {
    let (Some(f), Some(parent)) = (front(pose), leaf.parent()) else {
        return Correction::Kept;
    };
    let (at, base, neck) = (pose.get(leaf), pose.get(parent), pose.get(Joint::Neck));
    let forward = (at - neck).dot(&f);
    if behind_only && forward >= 0.0 {
        return Correction::Kept;
    }
    match dual_point(&at, &base) {
        Some(flipped) if (flipped - neck).dot(&f) > forward => adopt_flip(pose, leaf, flipped),
        _ => Correction::Kept,
    }
}

/// The wrist correction by the body's front (not in the paper; docs/pipeline.md):
/// a hand works in front of the chest. When the wrist of `side` lies behind the
/// Neck along the body's [`front`] and its depth flip about the elbow lies
/// farther forward, the flip is adopted. The wrist is a leaf of the skeleton,
/// so the flip moves nothing else, and it keeps the wrist's 2D projection and
/// forearm length.
pub fn correct_wrist(pose: &mut Pose3, side: Side) -> Correction {
    leaf_to_front(pose, arm_joints(side)[2], true)
}

/// The torso as a box in the body's frame, for [`correct_wrist_in_torso`]:
/// from the Waist up the spine to the Neck, and `half_depth` of the spine's
/// length in front of and behind the spine, `half_width` of it to either side.
/// The body's left is the mean of the shoulders' and the hips' axes, square to
/// the spine; its front is left x up, as [`front`]'s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorsoBox {
    /// Half the box's depth along the body's front, over the spine's length.
    /// Default: `0.25` (about 12 cm for a 0.5 m spine).
    pub half_depth: f64,
    /// Half the box's width along the body's left, over the spine's length.
    /// Default: `0.3` (about 15 cm).
    pub half_width: f64,
}

impl Default for TorsoBox {
    fn default() -> Self {
        Self { half_depth: 0.25, half_width: 0.3 }
    }
}

impl TorsoBox {
    /// Whether `p` lies inside the box of `pose`'s torso; `false` where the
    /// spine or the body's left is degenerate.
    pub fn contains(&self, pose: &Pose3, p: &Point3<f64>) -> bool {
        let waist = pose.get(Joint::Waist);
        let spine = pose.get(Joint::Neck) - waist;
        let across = (pose.get(Joint::LeftShoulder) - pose.get(Joint::RightShoulder))
            + (pose.get(Joint::LeftHip) - pose.get(Joint::RightHip));
        let (Some(up), length) = (unit(spine), spine.norm()) else { return false };
        let Some(left) = unit(across - up * across.dot(&up)) else { return false };
        let r = (p - waist) / length;
        (0.0..1.0).contains(&r.dot(&up))
            && r.dot(&left.cross(&up)).abs() < self.half_depth
            && r.dot(&left).abs() < self.half_width
    }
}

/// The wrist taken out of the torso (not in the paper; docs/pipeline.md): a
/// hand cannot be inside the chest. When the wrist of `side` lies inside the
/// torso's [`TorsoBox`] and its depth flip about the elbow does not, the flip
/// is adopted. The wrist is a leaf of the skeleton, so the flip moves nothing
/// else, and it keeps the wrist's 2D projection and forearm length. On
/// Human3.6M's truth the flip of the true wrist about its true elbow lies in
/// the box, and the wrist does not, in 12-14 % of the frames where the side
/// matters; the true wrist lies in it in 1.4-1.6 %.
pub fn correct_wrist_in_torso(pose: &mut Pose3, side: Side, torso: &TorsoBox) -> Correction {
    let [_, e, w] = arm_joints(side);
    let (elbow, wrist) = (pose.get(e), pose.get(w));
    if !torso.contains(pose, &wrist) {
        return Correction::Kept;
    }
    match dual_point(&wrist, &elbow) {
        Some(flipped) if !torso.contains(pose, &flipped) => adopt_flip(pose, w, flipped),
        _ => Correction::Unresolved,
    }
}
