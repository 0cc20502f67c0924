//! The scene the paper does not use: one floor under the person, seen by a
//! static camera, under gravity (issue 14, docs/pipeline.md).
//!
//! [`deeper_leaf`] puts a leaf joint on the deeper of its two depth solutions
//! (the lifter's ankle rule, `corrections.ankle_deeper`). [`Floor`] is a plane in
//! the camera frame, and [`choose_legs`] re-chooses each leg's depth branches
//! (the knee's two solutions about the hip, then the ankle's two about the
//! knee) by foot contact with a given floor, the knee hinge and a switching
//! cost; `cargo xtask eval --oracle-floor` uses it with the true floor to
//! measure what a floor could give (docs/pipeline.md: under 2 mm on top of the
//! ankle rule). [`floor_ankles`] is the one floor rule of the default: a whole
//! clip's ankles that lie under the floor its unambiguous ankles place move to
//! their other depth solution. Every candidate keeps each
//! joint on its camera ray and each bone's length, so the 2D projection is
//! unchanged. [`farthest_depth`] is the farthest a skeleton reaches every
//! ray, and [`depth_track`] the Waist's depth over a whole clip from it, which
//! [`crate::lift_clip`] holds each frame at: a person who walks towards the
//! camera comes nearer instead of tilting every bone (docs/pipeline.md).

use camera::{Intersections, Ray, dual_point};
use constraints::{LegRules, Side, is_leg_reversed, leg_joints};
use nalgebra::{Point2, Point3, Unit, Vector2, Vector3};
use skeleton::{Joint, Pose3};

/// A plane in the camera frame: the points `X` with `up . X = offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Floor {
    /// The plane's normal, pointing away from the floor (up).
    pub up: Unit<Vector3<f64>>,
    /// `up . X` of the floor's points, metres (minus the camera's height above
    /// the floor).
    pub offset: f64,
}

impl Floor {
    /// Height of `p` above the floor, metres.
    pub fn height(&self, p: &Point3<f64>) -> f64 {
        self.up.dot(&p.coords) - self.offset
    }

    /// The camera's height above the floor, metres (the camera centre is the
    /// origin).
    pub fn camera_height(&self) -> f64 {
        -self.offset
    }

    /// The camera's pitch: degrees its optical axis points below level.
    pub fn pitch_deg(&self) -> f64 {
        (-self.up.z).clamp(-1.0, 1.0).asin().to_degrees()
    }

    /// The camera's roll: degrees from the image's up (`-y`) to the floor's
    /// up, positive towards the image's right (`+x`).
    pub fn roll_deg(&self) -> f64 {
        self.up.x.atan2(-self.up.y).to_degrees()
    }
}

/// The floor's up direction in the frame of a camera mounted `pitch_deg`
/// below level and rolled by `roll_deg` ([`Floor::pitch_deg`],
/// [`Floor::roll_deg`]): `(cos p sin r, -cos p cos r, -sin p)`.
pub fn mounting_up(pitch_deg: f64, roll_deg: f64) -> Unit<Vector3<f64>> {
    let (p, r) = (pitch_deg.to_radians(), roll_deg.to_radians());
    Unit::new_normalize(Vector3::new(p.cos() * r.sin(), -p.cos() * r.cos(), -p.sin()))
}

/// The up direction a clip's poses suggest, for a camera without roll: the
/// mean of their unit torso directions (Waist to Neck), without its `x`
/// component. On Human3.6M's truth it is 4.9° off the floor's normal at the
/// median and 12° at the 90th percentile per sequence and camera, from the
/// lifted poses more (docs/pipeline.md, "The floor and the camera's
/// height"): a rough pitch, not one to scale by. `None` without a pose.
pub fn torso_up<'a>(poses: impl IntoIterator<Item = &'a Pose3>) -> Option<Unit<Vector3<f64>>> {
    let mut sum = Vector3::zeros();
    for p in poses {
        let v = p.get(Joint::Neck) - p.get(Joint::Waist);
        let n = v.norm();
        if n > 1e-9 && n.is_finite() {
            sum += v / n;
        }
    }
    sum.x = 0.0;
    Unit::try_new(sum, 1e-9)
}

/// The ankle joint's height above the floor as a fraction of the spine (Waist
/// to Neck) of a person standing: Drillis and Contini's ankle at `0.039 H`
/// against the spine's `0.288 H` ([`crate::default_proportions`]).
pub const ANKLE_HEIGHT_SPINE: f64 = 0.039 / 0.288;

/// The quantile of the frames' lower-ankle heights that [`floor_under`]
/// takes as the ankles' contact height.
pub const FLOOR_ANKLE_QUANTILE: f64 = 0.25;

/// The fewest frames showing an ankle from which [`floor_under`] places a
/// floor.
pub const MIN_FLOOR_FRAMES: usize = 10;

/// The floor with normal `up` under a clip's poses: each frame's lower ankle
/// (of those `shown`) has a height along `up`, the floor lies
/// [`ANKLE_HEIGHT_SPINE`] `* spine_m` below the [`FLOOR_ANKLE_QUANTILE`] of
/// those heights. A person stands, walks or sits with a foot on the floor in
/// most frames; a jump, a raised foot or a noisy frame lies above the
/// quantile, and only the lowest quarter of frames can pull it down. `None`
/// with fewer than [`MIN_FLOOR_FRAMES`] such frames or a height that is not
/// finite.
pub fn floor_under<'a>(
    poses: impl IntoIterator<Item = (&'a Pose3, [bool; 2])>,
    up: Unit<Vector3<f64>>,
    spine_m: f64,
) -> Option<Floor> {
    let mut heights: Vec<f64> =
        poses.into_iter().filter_map(|(pose, shown)| lower_ankle(pose, shown, &up)).collect();
    heights.sort_by(f64::total_cmp);
    floor_over(&heights, up, spine_m)
}

/// The height along `up` of the lower of `pose`'s ankles that are `shown`
/// (left, right); `None` when none is, or its height is not finite.
fn lower_ankle(pose: &Pose3, shown: [bool; 2], up: &Unit<Vector3<f64>>) -> Option<f64> {
    [Joint::LeftAnkle, Joint::RightAnkle]
        .iter()
        .zip(shown)
        .filter(|(_, s)| *s)
        .map(|(j, _)| up.dot(&pose.get(*j).coords))
        .filter(|h| h.is_finite())
        .reduce(f64::min)
}

/// The floor of [`floor_under`] from its frames' lower-ankle heights in
/// ascending order.
fn floor_over(sorted: &[f64], up: Unit<Vector3<f64>>, spine_m: f64) -> Option<Floor> {
    if sorted.len() < MIN_FLOOR_FRAMES || !spine_m.is_finite() {
        return None;
    }
    let contact = crate::proportions::quantile_sorted(sorted, FLOOR_ANKLE_QUANTILE)?;
    Some(Floor { up, offset: contact - ANKLE_HEIGHT_SPINE * spine_m })
}

/// [`floor_under`] a lifted clip: each of `frames` with the keypoints it was
/// lifted from, an ankle shown where its keypoint is detected.
pub fn floor_under_clip(
    frames: &[crate::Frame],
    keypoints: &[skeleton::Pose2],
    up: Unit<Vector3<f64>>,
    spine_m: f64,
) -> Option<Floor> {
    let poses = frames.iter().zip(keypoints).filter_map(|(f, k)| {
        let shown = [Joint::LeftAnkle, Joint::RightAnkle].map(|j| k.get(j).is_some());
        f.pose.as_ref().map(|p| (p, shown))
    });
    floor_under(poses, up, spine_m)
}

/// An ankle whose two depth solutions about its knee lie at most this far
/// apart, metres, places the floor in [`floor_ankles`]: where they nearly meet
/// (the shin square to the camera ray) its height is the same on either, so a
/// wrong depth side cannot pull the floor down.
pub const FLOOR_ANKLE_AMBIGUITY_M: f64 = 0.1;

/// How far below the floor, metres, an ankle may lie before [`floor_ankles`]
/// moves it to its other solution.
pub const FLOOR_ANKLE_MARGIN_M: f64 = 0.05;

/// What [`floor_ankles`] did to a clip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloorAnkles {
    /// The floor under the clip's unambiguous ankles.
    pub floor: Floor,
    /// How many ankles it moved, over all frames.
    pub moved: usize,
}

/// Ankles above the floor (not in the paper; docs/pipeline.md, "Ankles above
/// the floor"): in a whole lifted clip, each ankle that lies deeper than its
/// knee and more than [`FLOOR_ANKLE_MARGIN_M`] below the floor moves to its
/// depth flip about the knee when that lies higher, and the frame's
/// `corrections.floor_ankles` says so. The ankle rule
/// (`corrections.ankle_deeper`) puts every ankle deeper than its knee, right
/// for a camera above the knees that looks down along a standing shin, wrong
/// for a shin that lies along the floor towards the camera (sitting on it):
/// there the deeper solution lies under the floor.
///
/// The floor has normal `up` and lies under the ankles that
/// [`FLOOR_ANKLE_AMBIGUITY_M`] calls unambiguous (of those detected in
/// `keypoints`), as [`floor_under`] places it. Each ankle moves alone, a leaf:
/// its pixel and its shin's length are kept. `None`, and nothing moved, when
/// fewer than [`MIN_FLOOR_FRAMES`] frames show such an ankle.
pub fn floor_ankles(
    frames: &mut [crate::Frame],
    keypoints: &[skeleton::Pose2],
    up: Unit<Vector3<f64>>,
    spine_m: f64,
) -> Option<FloorAnkles> {
    let poses = frames.iter().zip(keypoints).filter_map(|(f, k)| {
        let pose = f.pose.as_ref()?;
        Some((pose, unambiguous_ankles(pose, k)))
    });
    let floor = floor_under(poses, up, spine_m)?;
    let moved = frames.iter_mut().map(|f| ankles_above(f, &floor)).sum();
    Some(FloorAnkles { floor, moved })
}

/// The most frames whose ankles [`FloorFollower`] keeps (a minute at 50 frames
/// per second): after them its floor stays where they put it.
pub const FLOOR_FOLLOWER_FRAMES: usize = 3000;

/// [`floor_ankles`] for a stream: each frame's ankles against the floor under
/// the unambiguous ankles of the frames so far, its own included, once
/// [`MIN_FLOOR_FRAMES`] frames have shown one; no floor and nothing moved
/// before that. After the last frame of a clip (of at most
/// [`FLOOR_FOLLOWER_FRAMES`] frames that show such an ankle) its floor is the
/// one [`floor_ankles`] places under the whole clip. Its memory is allocated
/// once.
#[derive(Clone, Debug)]
pub struct FloorFollower {
    up: Unit<Vector3<f64>>,
    spine_m: f64,
    /// Each frame's lower unambiguous ankle height along `up`, ascending.
    heights: Vec<f64>,
}

impl FloorFollower {
    /// A follower with the floor's normal `up`, for a person of spine `spine_m`.
    pub fn new(up: Unit<Vector3<f64>>, spine_m: f64) -> Self {
        Self { up, spine_m, heights: Vec::with_capacity(FLOOR_FOLLOWER_FRAMES) }
    }

    /// Adds `frame` (lifted from `keypoints`) and moves its ankles that lie
    /// under the floor so far; returns how many it moved.
    pub fn push(&mut self, frame: &mut crate::Frame, keypoints: &skeleton::Pose2) -> usize {
        if let Some(pose) = &frame.pose
            && self.heights.len() < FLOOR_FOLLOWER_FRAMES
            && let Some(h) = lower_ankle(pose, unambiguous_ankles(pose, keypoints), &self.up)
        {
            let at = self.heights.partition_point(|&x| x < h);
            self.heights.insert(at, h);
        }
        match self.floor() {
            Some(floor) => ankles_above(frame, &floor),
            None => 0,
        }
    }

    /// The floor so far: as [`floor_under`] places it under the frames' lower
    /// unambiguous ankles.
    pub fn floor(&self) -> Option<Floor> {
        floor_over(&self.heights, self.up, self.spine_m)
    }
}

/// Which of a pose's ankles (left, right) are detected in `keypoints` and
/// lie within [`FLOOR_ANKLE_AMBIGUITY_M`] of their other solution.
fn unambiguous_ankles(pose: &Pose3, keypoints: &skeleton::Pose2) -> [bool; 2] {
    [Joint::LeftAnkle, Joint::RightAnkle].map(|a| {
        keypoints.get(a).is_some()
            && a.parent().is_some_and(|knee| {
                solutions_apart(&pose.get(a), &pose.get(knee))
                    .is_some_and(|d| d <= FLOOR_ANKLE_AMBIGUITY_M)
            })
    })
}

/// Moves each ankle of `frame` that lies deeper than its knee and more than
/// [`FLOOR_ANKLE_MARGIN_M`] under `floor` to its flip about the knee when that
/// lies higher, marking it; returns how many moved.
fn ankles_above(frame: &mut crate::Frame, floor: &Floor) -> usize {
    let Some(pose) = &mut frame.pose else { return 0 };
    let mut moved = 0;
    for (k, ankle) in [Joint::LeftAnkle, Joint::RightAnkle].into_iter().enumerate() {
        let Some(knee) = ankle.parent() else { continue };
        let (a, b) = (pose.get(ankle), pose.get(knee));
        let height = floor.height(&a);
        let under = height.is_finite() && height < -FLOOR_ANKLE_MARGIN_M;
        if !under || (a - b).dot(&a.coords) <= 0.0 {
            continue;
        }
        if let Some(flip) = dual_point(&a, &b).filter(|d| floor.height(d) > height) {
            pose.positions_m[ankle.index()] = flip;
            frame.diagnostics.corrections.floor_ankles[k] = true;
            moved += 1;
        }
    }
    moved
}

/// The distance between a joint's two solutions on its camera ray at its
/// distance from `parent`: twice the joint's offset from the ray's point
/// nearest `parent`. `None` at the camera centre.
fn solutions_apart(joint: &Point3<f64>, parent: &Point3<f64>) -> Option<f64> {
    let ray = Ray::through(joint)?;
    Some(2.0 * (joint - parent).dot(&ray.direction).abs())
}

/// Weights of [`choose_legs`], metres of floor distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegChoice {
    /// The lower ankle's distance from the floor counts up to this much: a foot
    /// in the air (a step, sitting with a leg raised) costs no more.
    pub contact_cap_m: f64,
    /// A joint this far below the floor starts to cost.
    pub below_tolerance_m: f64,
    /// Cost per metre below the floor beyond the tolerance.
    pub below_weight: f64,
    /// Cost of a leg that breaks the knee hinge or the thigh rule (3.3.1).
    pub reversed_cost: f64,
    /// Cost of changing a leg's branches from the lifter's: the margin the
    /// floor evidence must beat.
    pub switch_cost: f64,
}

impl Default for LegChoice {
    fn default() -> Self {
        Self {
            contact_cap_m: 0.15,
            below_tolerance_m: 0.03,
            below_weight: 3.0,
            reversed_cost: 0.05,
            switch_cost: 0.02,
        }
    }
}

/// A leg's branch candidates `(knee, ankle)`: index 0 is the pose's own, then
/// the ankle flipped about the knee, then the knee flipped about the hip with
/// the ankle's two solutions at its shin length from the new knee. Missing
/// entries are `None`.
pub fn leg_candidates(pose: &Pose3, side: Side) -> [Option<(Point3<f64>, Point3<f64>)>; 4] {
    let [h, k, a] = leg_joints(side).map(|j| pose.get(j));
    let shin = (a - k).norm();
    let mut out = [None; 4];
    out[0] = Some((k, a));
    out[1] = dual_point(&a, &k).map(|b| (k, b));
    if let (Some(d), Some(ray)) = (dual_point(&k, &h), Ray::through(&a)) {
        match ray.sphere_intersections(&d, shin) {
            Intersections::Two(near, far) => {
                out[2] = Some((d, ray.at(near)));
                out[3] = Some((d, ray.at(far)));
            }
            Intersections::One(t) => out[2] = Some((d, ray.at(t))),
            Intersections::None => {}
        }
    }
    out
}

/// Re-chooses both legs' depth branches of `pose` against `floor`: of the 16
/// combinations of [`leg_candidates`], the one whose lower ankle is nearest the
/// floor (capped), with no joint below it, legs that keep the rules of 3.3.1,
/// and the fewest changes. Returns which legs changed (left, right).
pub fn choose_legs(pose: &mut Pose3, floor: &Floor, w: &LegChoice) -> [bool; 2] {
    let sides = [Side::Left, Side::Right];
    let cands = sides.map(|s| leg_candidates(pose, s));
    let rules = LegRules::default();
    // Per leg and candidate: (below-floor and rule cost, ankle height).
    let mut leg_cost = [[None; 4]; 2];
    for (l, side) in sides.iter().enumerate() {
        let [_, knee, ankle] = leg_joints(*side);
        for (c, cand) in cands[l].iter().enumerate() {
            let Some((k, a)) = cand else { continue };
            let (hk, ha) = (floor.height(k), floor.height(a));
            let below = |h: f64| w.below_weight * (-h - w.below_tolerance_m).max(0.0);
            let mut trial = *pose;
            trial.positions_m[knee.index()] = *k;
            trial.positions_m[ankle.index()] = *a;
            let reversed =
                if is_leg_reversed(&trial, *side, &rules) { w.reversed_cost } else { 0.0 };
            let switch = if c == 0 { 0.0 } else { w.switch_cost };
            leg_cost[l][c] = Some((below(hk) + below(ha) + reversed + switch, ha));
        }
    }
    let mut best = (f64::INFINITY, 0, 0);
    for (cl, left) in leg_cost[0].iter().enumerate() {
        let Some((costl, hl)) = left else { continue };
        for (cr, right) in leg_cost[1].iter().enumerate() {
            let Some((costr, hr)) = right else { continue };
            let cost = costl + costr + hl.min(*hr).abs().min(w.contact_cap_m);
            if cost < best.0 {
                best = (cost, cl, cr);
            }
        }
    }
    let mut changed = [false; 2];
    for (l, side) in sides.iter().enumerate() {
        let c = if l == 0 { best.1 } else { best.2 };
        if c == 0 {
            continue;
        }
        if let Some((k, a)) = cands[l][c] {
            let [_, knee, ankle] = leg_joints(*side);
            pose.positions_m[knee.index()] = k;
            pose.positions_m[ankle.index()] = a;
            changed[l] = true;
        }
    }
    changed
}

/// Moves `child` (a leaf joint) to the deeper of its two solutions on its
/// camera ray at its bone length from its parent, if it lies nearer than its
/// parent along that ray. Returns whether it moved.
pub fn deeper_leaf(pose: &mut Pose3, child: Joint) -> bool {
    let Some(parent) = child.parent() else { return false };
    let (c, p) = (pose.get(child), pose.get(parent));
    let Some(ray) = Ray::through(&c) else { return false };
    if (c - p).dot(&ray.direction) >= 0.0 {
        return false;
    }
    match dual_point(&c, &p) {
        Some(d) => {
            pose.positions_m[child.index()] = d;
            true
        }
        None => false,
    }
}

/// Sets every bone of `pose` to exactly `lengths`, parent first: each joint
/// moves along its camera ray to the point at its bone length from its (moved)
/// parent nearest to where it was, which keeps its pixel; where the ray passes
/// farther from the parent than the bone reaches, the joint goes to its bone
/// length from the parent in the direction it had, off its ray by the least
/// needed.
pub fn exact_lengths(pose: &mut Pose3, lengths: &[f64; skeleton::NUM_BONES]) {
    for j in &Joint::ALL[1..] {
        let (Some(parent), Some(bone)) = (j.parent(), j.bone()) else { continue };
        let (c, p) = (pose.get(*j), pose.get(parent));
        let length = lengths[bone.index()];
        let on_ray = Ray::through(&c).and_then(|ray| match ray.sphere_intersections(&p, length) {
            Intersections::Two(a, b) => {
                let (a, b) = (ray.at(a), ray.at(b));
                Some(if (a - c).norm() <= (b - c).norm() { a } else { b })
            }
            Intersections::One(t) => Some(ray.at(t)),
            Intersections::None => None,
        });
        let new = on_ray.or_else(|| {
            let d = c - p;
            let n = d.norm();
            (n > 1e-12).then(|| p + d * (length / n))
        });
        if let Some(new) = new {
            pose.positions_m[j.index()] = new;
        }
    }
}

/// Smooths a lifted clip in place: each posed frame's root and root-relative
/// joints become their Gaussian-weighted average (standard deviation `sigma_s`
/// seconds at `fps`) over the frames within `2 sigma_s` of it, then each bone
/// is set back to its length along its smoothed direction, parent first.
///
/// With `outliers` (`Params::clip_smoothing_outliers`) the average is robust:
/// each joint's, by three reweightings with Cauchy weights
/// `w / (1 + (r / c)^2)`, `r` the joint's distance from its current average
/// and `c` that multiple of the clip's residual scale ([`residual_scale_m`]).
/// A frame whose limb took the other depth branch is then not averaged into
/// its neighbours, while scatter at the clip's own scale is averaged as
/// before.
///
/// A run of frames ends at a gap and at a re-initialized frame (a jump or a
/// fresh start: another person, or a cut), so no average spans two runs.
/// Jitter in the 2D becomes depth jitter in the lift, a few pixels of it tens
/// of millimetres (docs/pipeline.md); the average takes it out. Smoothed joints
/// no longer project exactly onto their keypoints. `sigma_s <= 0` leaves the
/// frames alone.
pub fn smooth_clip(
    frames: &mut [crate::Frame],
    fps: f64,
    sigma_s: f64,
    outliers: Option<f64>,
    lengths: &[f64; skeleton::NUM_BONES],
) {
    let Some(weights) = gaussian(fps, sigma_s) else { return };
    let scale = outliers.and_then(|k| residual_scale(frames, &weights).map(|s| k * s));
    for run in runs(frames) {
        smooth_run(&mut frames[run], &weights, scale, lengths);
    }
}

/// The lifted clip's residual scale under the Gaussian smoothing of
/// [`smooth_clip`] at `sigma_s`, metres: the median, over every root-relative
/// joint of every posed frame, of its distance from its plain average over the
/// frame's window (within its run), divided by 1.538, the median norm of a
/// standard 3D Gaussian: isotropic scatter of `s` per coordinate on each
/// root-relative joint reads about `s`, and scatter of `s` on every joint, the
/// root's too, about 1.34 `s`. `None` when smoothing is off or no frame is
/// posed.
pub fn residual_scale_m(frames: &[crate::Frame], fps: f64, sigma_s: f64) -> Option<f64> {
    residual_scale(frames, &gaussian(fps, sigma_s)?)
}

/// [`residual_scale_m`] with the window's weights.
fn residual_scale(frames: &[crate::Frame], weights: &[f64]) -> Option<f64> {
    let reach = weights.len() - 1;
    let mut r = Vec::new();
    for run in runs(frames) {
        let relative: Vec<_> = frames[run]
            .iter()
            .filter_map(|f| f.pose.as_ref())
            .map(|q| std::array::from_fn::<_, { skeleton::NUM_JOINTS }, _>(|j| root_relative(q, j)))
            .collect();
        for (i, p) in relative.iter().enumerate() {
            let (lo, hi) = (i.saturating_sub(reach), (i + reach + 1).min(relative.len()));
            for j in 1..skeleton::NUM_JOINTS {
                let (mut acc, mut total) = (Vector3::zeros(), 0.0);
                for (k, q) in relative.iter().enumerate().take(hi).skip(lo) {
                    let w = weights[k.abs_diff(i)];
                    acc += w * q[j];
                    total += w;
                }
                r.push((p[j] - acc / total).norm());
            }
        }
    }
    if r.is_empty() {
        return None;
    }
    let mid = r.len() / 2;
    let (_, m, _) = r.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m / MEDIAN_NORM_3D)
}

/// The median norm of a 3D standard Gaussian vector (the square root of the
/// chi-square median with 3 degrees of freedom, 2.366).
const MEDIAN_NORM_3D: f64 = 1.538;

/// The runs of consecutive posed frames of `frames` ([`same_run`]), in order.
fn runs(frames: &[crate::Frame]) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    while start < frames.len() {
        if frames[start].pose.is_none() {
            start += 1;
            continue;
        }
        let mut end = start + 1;
        while end < frames.len() && same_run(&frames[end - 1], &frames[end]) {
            end += 1;
        }
        out.push(start..end);
        start = end;
    }
    out
}

/// Smooths a whole 2D clip before it is lifted: each detected keypoint moves
/// to the Gaussian-weighted average of the same joint's keypoints within two
/// standard deviations (`sigma_s`, seconds, at `fps`), each weighted also by
/// its confidence. A window ends at a frame where the joint was not detected,
/// so an occlusion or a cut is never averaged across. Confidences are kept.
/// `sigma_s <= 0` leaves the frames alone.
pub fn smooth_keypoints(frames: &mut [skeleton::Pose2], fps: f64, sigma_s: f64) {
    let Some(weights) = gaussian(fps, sigma_s) else { return };
    for j in 0..skeleton::NUM_JOINTS {
        let column: Vec<Option<skeleton::Keypoint>> = frames.iter().map(|f| f.joints[j]).collect();
        for (i, f) in frames.iter_mut().enumerate() {
            let Some(k) = column[i] else { continue };
            let before = |d: usize| i.checked_sub(d).and_then(|a| column[a]);
            let after = |d: usize| column.get(i + d).copied().flatten();
            f.joints[j] = window_mean(k, &weights, before, after);
        }
    }
}

/// The Gaussian- and confidence-weighted mean of keypoint `k` (weight
/// `weights[0]`) and the same joint's keypoints `d` frames before it and
/// after it (`weights[d]`), each side stopping at its first missing one; `k`'s
/// confidence is kept.
fn window_mean(
    k: skeleton::Keypoint,
    weights: &[f64],
    before: impl Fn(usize) -> Option<skeleton::Keypoint>,
    after: impl Fn(usize) -> Option<skeleton::Keypoint>,
) -> Option<skeleton::Keypoint> {
    let (mut acc, mut total) = (Vector2::zeros(), 0.0);
    let mut add = |w: f64, q: &skeleton::Keypoint| {
        acc += w * q.confidence() * q.pixel().coords;
        total += w * q.confidence();
    };
    add(weights[0], &k);
    for (d, w) in weights.iter().enumerate().skip(1) {
        match before(d) {
            Some(q) => add(*w, &q),
            None => break,
        }
    }
    for (d, w) in weights.iter().enumerate().skip(1) {
        match after(d) {
            Some(q) => add(*w, &q),
            None => break,
        }
    }
    skeleton::Keypoint::new(Point2::from(acc / total), k.confidence())
}

/// What [`prepare_keypoints`] found and did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeypointSmoothing {
    /// The clip's measured jitter ([`keypoint_jitter_px`]).
    pub jitter_px: Option<f64>,
    /// The smoothing's standard deviation, seconds, if it ran.
    pub sigma_s: Option<f64>,
}

/// Smooths a whole 2D clip ([`smooth_keypoints`] at
/// `params.keypoint_smoothing_s`) when its measured jitter is at least
/// `params.keypoint_jitter_px`; clean 2D is left alone. With
/// [`crate::Params::causal`] the clip is smoothed as a stream smooths it
/// ([`follow_keypoints`]): the jitter measured on its warm-up
/// ([`warm_up_of`]), each frame from itself and the frames before it.
pub fn prepare_keypoints(
    frames: &mut [skeleton::Pose2],
    fps: f64,
    params: &crate::Params,
) -> KeypointSmoothing {
    if params.causal {
        let (follower, k) = follow_keypoints(warm_up_of(frames), fps, params);
        if let Some(mut f) = follower {
            frames.iter_mut().for_each(|frame| f.push(frame));
        }
        return k;
    }
    let jitter_px = keypoint_jitter_px(frames);
    let on = params.keypoint_smoothing_s > 0.0
        && jitter_px.is_some_and(|j| j >= params.keypoint_jitter_px);
    if on {
        smooth_keypoints(frames, fps, params.keypoint_smoothing_s);
    }
    KeypointSmoothing { jitter_px, sigma_s: on.then_some(params.keypoint_smoothing_s) }
}

/// A stream's keypoint smoothing: a [`KeypointFollower`] at
/// `params.keypoint_smoothing_s` when the jitter of its `warm_up` frames
/// (raw, in order) is at least `params.keypoint_jitter_px`, and what was
/// measured. The follower has seen none of the frames: push the warm-up
/// through it first.
pub fn follow_keypoints(
    warm_up: &[skeleton::Pose2],
    fps: f64,
    params: &crate::Params,
) -> (Option<KeypointFollower>, KeypointSmoothing) {
    let jitter_px = keypoint_jitter_px(warm_up);
    let follower = jitter_px
        .filter(|j| *j >= params.keypoint_jitter_px)
        .and_then(|_| KeypointFollower::new(fps, params.keypoint_smoothing_s));
    let sigma_s = follower.is_some().then_some(params.keypoint_smoothing_s);
    (follower, KeypointSmoothing { jitter_px, sigma_s })
}

/// Keypoint smoothing for streams: [`smooth_keypoints`] with its window cut
/// at the frame itself, so that it needs no frame after the one it smooths
/// and delays nothing. Each detected keypoint pushed moves to the Gaussian-
/// and confidence-weighted average of the same joint's keypoints over the
/// last two standard deviations, back to the last frame that missed the
/// joint. It holds the last `2 sigma` raw frames in a buffer sized once; a
/// push allocates nothing. The half window lags a moving joint by about
/// 0.8 `sigma`, which is why it runs only on jittery 2D
/// ([`follow_keypoints`]): on Human3.6M with 5 px of noise a stream written
/// on arrival went from 126.4 to 91.5 mm (docs/pipeline.md).
#[derive(Clone, Debug)]
pub struct KeypointFollower {
    weights: Vec<f64>,
    /// The raw frames before the next, oldest first: at most
    /// `weights.len() - 1`.
    history: std::collections::VecDeque<skeleton::Pose2>,
}

impl KeypointFollower {
    /// A follower at `sigma_s` seconds for `fps` frames per second; `None`
    /// when either is not a positive number.
    pub fn new(fps: f64, sigma_s: f64) -> Option<Self> {
        let weights = gaussian(fps, sigma_s)?;
        let history = std::collections::VecDeque::with_capacity(weights.len());
        Some(Self { weights, history })
    }

    /// Smooths the next frame in place from it and the frames pushed before
    /// it (their raw keypoints); confidences are kept.
    pub fn push(&mut self, frame: &mut skeleton::Pose2) {
        let raw = *frame;
        let n = self.history.len();
        for (j, slot) in frame.joints.iter_mut().enumerate() {
            let Some(k) = raw.joints[j] else { continue };
            let before = |d: usize| n.checked_sub(d).and_then(|a| self.history[a].joints[j]);
            *slot = window_mean(k, &self.weights, before, |_| None);
        }
        if self.weights.len() > 1 {
            if n + 1 >= self.weights.len() {
                self.history.pop_front();
            }
            self.history.push_back(raw);
        }
    }
}

/// The 2D clip's frame-to-frame jitter, pixels: a robust standard deviation
/// of white noise on each coordinate, from the second differences of every
/// joint over three consecutive detections (`x[t-1] - 2 x[t] + x[t+1]`, whose
/// noise part has variance `6 sigma^2`): their median absolute value over
/// `0.6745 sqrt(6)`. Motion adds to it, little at video rates. `None` without
/// three consecutive detections of any joint.
pub fn keypoint_jitter_px(frames: &[skeleton::Pose2]) -> Option<f64> {
    let mut d = Vec::new();
    for w in frames.windows(3) {
        for j in 0..skeleton::NUM_JOINTS {
            if let (Some(a), Some(b), Some(c)) = (w[0].joints[j], w[1].joints[j], w[2].joints[j]) {
                let s = a.pixel().coords - 2.0 * b.pixel().coords + c.pixel().coords;
                d.push(s.x.abs());
                d.push(s.y.abs());
            }
        }
    }
    if d.is_empty() {
        return None;
    }
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m / (0.6745 * 6f64.sqrt()))
}

/// The 2D clip's keypoint noise, pixels, apart from its motion: the second
/// difference of a keypoint over one frame, `x(t-1) - 2 x(t) + x(t+1)`, and
/// over two, `x(t-2) - 2 x(t) + x(t+2)`, both have variance `6 s^2` from white
/// noise of `s` per coordinate, while smooth motion gives the second 16 times
/// the first's (four times the interval, squared). So `6 s^2 = (16 V1 - V2) /
/// 15`, with `V1` and `V2` the mean squares of each coordinate's differences,
/// each over its lower 90 % (a swap or a jump is not noise) and divided by
/// [`LOWER_90_MEAN_SQUARE`], so that Gaussian noise reads as itself. Unlike
/// [`keypoint_jitter_px`], a median, it reads whole-pixel detections at a high
/// frame rate, whose differences are mostly 0, as noisy, and a fast motion at
/// a low frame rate as clean. `None` without five consecutive detections of a
/// joint.
pub fn keypoint_noise_px(frames: &[skeleton::Pose2]) -> Option<f64> {
    let (mut d1, mut d2) = (Vec::new(), Vec::new());
    for w in frames.windows(5) {
        for j in 0..skeleton::NUM_JOINTS {
            let p: [Option<Vector2<f64>>; 5] =
                std::array::from_fn(|k| w[k].joints[j].map(|k| k.pixel().coords));
            let [Some(a), Some(b), Some(c), Some(d), Some(e)] = p else { continue };
            let one = b - 2.0 * c + d;
            let two = a - 2.0 * c + e;
            d1.extend([one.x * one.x, one.y * one.y]);
            d2.extend([two.x * two.x, two.y * two.y]);
        }
    }
    let lower_mean = |mut d: Vec<f64>| {
        d.sort_unstable_by(f64::total_cmp);
        let n = (d.len() * 9 / 10).max(1);
        d[..n].iter().sum::<f64>() / n as f64
    };
    if d1.is_empty() {
        return None;
    }
    let (v1, v2) = (lower_mean(d1), lower_mean(d2));
    Some(((16.0 * v1 - v2) / 15.0 / 6.0 / LOWER_90_MEAN_SQUARE).max(0.0).sqrt())
}

/// The mean square of a standard Gaussian's lower 90 % by square, the
/// chi-square (3 degrees) probability below the chi-square (1 degree) 90 %
/// quantile, over 0.9.
pub const LOWER_90_MEAN_SQUARE: f64 = 0.623_015;

/// Whether `next`, the frame after `previous`, continues its run: both posed,
/// and `next` not re-initialized (a jump or a fresh start: another person, or
/// a cut). No smoothing window spans two runs.
fn same_run(previous: &crate::Frame, next: &crate::Frame) -> bool {
    previous.pose.is_some() && next.pose.is_some() && !next.diagnostics.reinitialized
}

/// The Gaussian weights of offsets `0..=reach` frames for `sigma_s` at `fps`,
/// `reach` two standard deviations; `None` when smoothing is off.
fn gaussian(fps: f64, sigma_s: f64) -> Option<Vec<f64>> {
    if !(sigma_s > 0.0 && fps > 0.0 && sigma_s.is_finite() && fps.is_finite()) {
        return None;
    }
    let sigma = sigma_s * fps;
    let reach = (2.0 * sigma).ceil() as usize;
    Some((0..=reach).map(|k| (-0.5 * (k as f64 / sigma).powi(2)).exp()).collect())
}

/// [`smooth_clip`] over one run of posed frames, robust at Cauchy scale
/// `outlier_m` when given.
fn smooth_run(
    run: &mut [crate::Frame],
    weights: &[f64],
    outlier_m: Option<f64>,
    lengths: &[f64; skeleton::NUM_BONES],
) {
    let poses: Vec<Pose3> = run.iter().filter_map(|f| f.pose).collect();
    let n = poses.len();
    // The robust average's inputs, computed once per run and stored joint by
    // joint: the roots, then each other joint relative to its root.
    let columns: Vec<Vector3<f64>> = match outlier_m {
        Some(c) if c > 0.0 => (0..skeleton::NUM_JOINTS)
            .flat_map(|j| poses.iter().map(move |q| root_relative(q, j)))
            .collect(),
        _ => Vec::new(),
    };
    let reach = weights.len() - 1;
    let mut w = vec![0.0; weights.len() * 2];
    for (i, f) in run.iter_mut().enumerate() {
        let Some(pose) = &mut f.pose else { continue };
        let lo = i.saturating_sub(reach);
        let hi = (i + reach + 1).min(n);
        let window = (lo..hi).map(|k| (weights[k.abs_diff(i)], &poses[k]));
        pose.positions_m = match outlier_m {
            Some(c) if c > 0.0 => {
                let w = &mut w[..hi - lo];
                for (w, k) in w.iter_mut().zip(lo..hi) {
                    *w = weights[k.abs_diff(i)];
                }
                let column = |j: usize| &columns[j * n + lo..j * n + hi];
                robust_pose(w, column, &poses[lo], c, lengths)
                    .unwrap_or_else(|| weighted_pose(window, lengths))
            }
            _ => weighted_pose(window, lengths),
        };
    }
}

/// A pose's root (`j` 0), or its joint `j` relative to the root.
fn root_relative(q: &Pose3, j: usize) -> Vector3<f64> {
    match j {
        0 => q.positions_m[0].coords,
        _ => q.positions_m[j] - q.positions_m[0],
    }
}

/// Reweightings of [`robust_pose`]'s Cauchy average.
const ROBUST_ITERATIONS: usize = 3;

/// [`weighted_pose`] with each joint's average (the root's, and each other
/// joint's relative to the root, [`root_relative`]) made robust: from the
/// plain average, each pose's weight for the joint is divided by
/// `1 + (r / c)^2`, `r` its distance from the current average,
/// [`ROBUST_ITERATIONS`] times. `weights` are the window's poses' weights,
/// `column(j)` their values of joint `j`, and `first` the window's first pose
/// (for a degenerate bone direction); `None` when the weights sum to zero.
fn robust_pose<'a>(
    weights: &[f64],
    column: impl Fn(usize) -> &'a [Vector3<f64>],
    first: &Pose3,
    c: f64,
    lengths: &[f64; skeleton::NUM_BONES],
) -> Option<[Point3<f64>; skeleton::NUM_JOINTS]> {
    // Generic over the weight, so that it inlines into the loop.
    fn mean(
        weights: &[f64],
        ys: &[Vector3<f64>],
        weight: impl Fn(&Vector3<f64>) -> f64,
    ) -> Option<Vector3<f64>> {
        let (mut acc, mut total) = (Vector3::zeros(), 0.0);
        for (w, y) in weights.iter().zip(ys) {
            let w = w * weight(y);
            acc += w * y;
            total += w;
        }
        (total > 0.0).then(|| acc / total)
    }
    // `1 / (1 + (r / c)^2)` as `c^2 / (c^2 + r^2)`: one division, no root.
    let c2 = c * c;
    let mut average = [Vector3::zeros(); skeleton::NUM_JOINTS];
    for (j, a) in average.iter_mut().enumerate() {
        let ys = column(j);
        let mut m = mean(weights, ys, |_| 1.0)?;
        for _ in 0..ROBUST_ITERATIONS {
            let at = m;
            m = mean(weights, ys, |y| c2 / (c2 + (y - at).norm_squared())).unwrap_or(at);
        }
        *a = m;
    }
    let mut smoothed = [Point3::from(average[0]); skeleton::NUM_JOINTS];
    for (s, a) in smoothed.iter_mut().zip(&average).skip(1) {
        *s = Point3::from(average[0] + a);
    }
    to_lengths(&mut smoothed, first, lengths);
    Some(smoothed)
}

/// The weighted average of the root and of the root-relative joints of the
/// poses in `window`, with every bone then set to its length along its
/// averaged direction, parent first (a degenerate direction keeps the first
/// pose's).
fn weighted_pose<'a>(
    window: impl Iterator<Item = (f64, &'a Pose3)>,
    lengths: &[f64; skeleton::NUM_BONES],
) -> [Point3<f64>; skeleton::NUM_JOINTS] {
    const N: usize = skeleton::NUM_JOINTS;
    let mut acc = [Vector3::zeros(); N];
    let mut total = 0.0;
    let mut first = None;
    for (w, q) in window {
        first.get_or_insert(*q);
        let root = q.positions_m[0].coords;
        acc[0] += w * root;
        for (a, p) in acc.iter_mut().zip(&q.positions_m).skip(1) {
            *a += w * (p.coords - root);
        }
        total += w;
    }
    let Some(first) = first.filter(|_| total > 0.0) else { return [Point3::origin(); N] };
    let root = acc[0] / total;
    let mut smoothed = [Point3::from(root); N];
    for (s, a) in smoothed.iter_mut().zip(&acc).skip(1) {
        *s = Point3::from(root + a / total);
    }
    to_lengths(&mut smoothed, &first, lengths);
    smoothed
}

/// Sets every bone of `smoothed`, parent first, to its length along its
/// direction (a degenerate direction takes `first`'s).
fn to_lengths(
    smoothed: &mut [Point3<f64>; skeleton::NUM_JOINTS],
    first: &Pose3,
    lengths: &[f64; skeleton::NUM_BONES],
) {
    for j in &Joint::ALL[1..] {
        let (Some(parent), Some(bone)) = (j.parent(), j.bone()) else { continue };
        let d = smoothed[j.index()] - smoothed[parent.index()];
        let direction = if d.norm() > 1e-12 { d } else { first.get(*j) - first.get(parent) };
        let norm = direction.norm();
        if norm > 1e-12 {
            smoothed[j.index()] =
                smoothed[parent.index()] + direction * (lengths[bone.index()] / norm);
        }
    }
}

/// Fixed-lag smoothing for streams: each frame pushed comes back `lag` frames
/// later, smoothed like [`smooth_clip`] over the Gaussian window clipped to the
/// frames seen so far (at most `lag` after it, all of the window before it).
/// It holds the last `2 sigma + lag + 1` frames in a buffer sized once; a push
/// allocates nothing.
#[derive(Debug)]
pub struct FixedLag {
    lag: usize,
    weights: Vec<f64>,
    lengths: [f64; skeleton::NUM_BONES],
    /// The frames not yet returned and the window before them, oldest first.
    buffer: std::collections::VecDeque<crate::Frame>,
    capacity: usize,
    /// Frames pushed but not yet returned.
    pending: usize,
}

impl FixedLag {
    /// A smoother for frames at `fps` with the Gaussian of `sigma_s` seconds
    /// (0: off, frames come back unchanged, still `lag` late) and a lag of
    /// `lag` frames.
    pub fn new(fps: f64, sigma_s: f64, lag: usize, lengths: [f64; skeleton::NUM_BONES]) -> Self {
        let weights = gaussian(fps, sigma_s).unwrap_or_default();
        let reach = weights.len().saturating_sub(1);
        let capacity = reach + lag + 1;
        Self {
            lag,
            weights,
            lengths,
            buffer: std::collections::VecDeque::with_capacity(capacity),
            capacity,
            pending: 0,
        }
    }

    /// The lag, frames.
    pub fn lag(&self) -> usize {
        self.lag
    }

    /// Takes the next lifted frame; returns the frame `lag` frames before it,
    /// smoothed, once that many have been pushed.
    pub fn push(&mut self, frame: crate::Frame) -> Option<crate::Frame> {
        if self.buffer.len() == self.capacity {
            self.buffer.pop_front();
        }
        self.buffer.push_back(frame);
        self.pending += 1;
        (self.pending > self.lag).then(|| self.emit())
    }

    /// The frames still held, smoothed with what came after them, at the end of
    /// a stream.
    pub fn finish(&mut self) -> impl Iterator<Item = crate::Frame> + '_ {
        std::iter::from_fn(move || (self.pending > 0).then(|| self.emit()))
    }

    /// Returns the oldest pending frame, smoothed, and marks it returned.
    fn emit(&mut self) -> crate::Frame {
        let i = self.buffer.len() - self.pending;
        self.pending -= 1;
        let mut out = self.buffer[i];
        if out.pose.is_none() || self.weights.is_empty() {
            return out;
        }
        // The window around frame i, within its run.
        let reach = self.weights.len() - 1;
        let mut lo = i;
        while lo > i.saturating_sub(reach) && same_run(&self.buffer[lo - 1], &self.buffer[lo]) {
            lo -= 1;
        }
        let mut hi = i + 1;
        while hi < self.buffer.len()
            && hi <= i + reach
            && same_run(&self.buffer[hi - 1], &self.buffer[hi])
        {
            hi += 1;
        }
        let buffer = &self.buffer;
        let window = (lo..hi)
            .filter_map(|k| buffer[k].pose.as_ref().map(|p| (self.weights[k.abs_diff(i)], p)));
        let smoothed = weighted_pose(window, &self.lengths);
        if let Some(p) = &mut out.pose {
            p.positions_m = smoothed;
        }
        out
    }
}

/// The farthest depth of the Waist at which a skeleton with bones `lengths`
/// still reaches every detected joint's camera ray (each joint on the nearer
/// of its two solutions about its parent, which leaves its children the most
/// room), found by bisection between `lo` and `hi`: farther, some bone is too
/// short for the gap between its parent and its ray. A person is never
/// farther than this, and is there when some bone lies square to its ray. The
/// Neck–Head bone does not bind: where the Head keypoint sits (a face point, a
/// head top, an ear) differs between detectors more than the other joints do.
/// `None` without a Waist ray, or if even `lo` is too far.
pub fn farthest_depth(
    frame: &skeleton::Pose2,
    camera: &camera::Camera,
    lengths: &[f64; skeleton::NUM_BONES],
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let rays: [Option<Unit<Vector3<f64>>>; skeleton::NUM_JOINTS] = std::array::from_fn(|j| {
        frame
            .get(Joint::ALL[j])
            .and_then(|k| camera.back_project(&k.pixel()).ok())
            .map(|r| r.direction)
    });
    let waist = rays[0]?;
    let feasible = |z: f64| {
        let mut at: [Option<Vector3<f64>>; skeleton::NUM_JOINTS] = [None; skeleton::NUM_JOINTS];
        at[0] = Some(waist.into_inner() * (z / waist.z.max(1e-9)));
        for j in &Joint::ALL[1..] {
            // The Head is a leaf: skipping it leaves no child unplaced.
            if *j == Joint::Head {
                continue;
            }
            let (Some(parent), Some(bone)) = (j.parent(), j.bone()) else { continue };
            let (Some(base), Some(u)) = (at[parent.index()], rays[j.index()]) else { continue };
            let along = base.dot(&u);
            let gap2 = (base.norm_squared() - along * along).max(0.0);
            let l = lengths[bone.index()];
            if gap2 > l * l {
                return false;
            }
            at[j.index()] = Some(u.into_inner() * (along - (l * l - gap2).sqrt()).max(0.0));
        }
        true
    };
    if !(lo > 0.0 && lo < hi && feasible(lo)) {
        return None;
    }
    if feasible(hi) {
        return Some(hi);
    }
    let (mut near, mut far) = (lo, hi);
    while far - near > 1e-6 * hi {
        let mid = 0.5 * (near + far);
        if feasible(mid) {
            near = mid;
        } else {
            far = mid;
        }
    }
    Some(near)
}

/// Per frame of a whole clip, the depth at which [`crate::Lifter`] holds the
/// Waist ([`crate::Lifter::set_depth`]): the `params.depth_quantile` of
/// [`farthest_depth`] over the frames within `params.depth_window_s` seconds
/// either side (at `fps`), at the scale of `lengths`, then averaged over a
/// Gaussian window of `params.depth_smoothing_s` (within two standard
/// deviations; 0 is none). A person who walks
/// towards the camera grows in the image; held at one supposed depth the
/// lifter would tilt every bone into depth to shorten it (docs/pipeline.md).
/// A frame whose window has no depth takes the last earlier frame's (frames
/// before the first with one take that first one's); `None` if no frame has
/// one (no Waist anywhere, or bones far too short for the 2D).
pub fn depth_track(
    frames: &[skeleton::Pose2],
    camera: &camera::Camera,
    lengths: &[f64; skeleton::NUM_BONES],
    params: &crate::Params,
    fps: f64,
) -> Option<Vec<f64>> {
    let d = params.supposed_depth_m;
    // Only frames that show every joint but the Head count, unless no frame does.
    let any_full = frames.iter().any(shows_body);
    let far: Vec<Option<f64>> = frames
        .iter()
        .map(|f| {
            if any_full && !shows_body(f) {
                return None;
            }
            farthest_depth(f, camera, lengths, 0.05 * d, 20.0 * d)
        })
        .collect();
    let half = (params.depth_window_s * fps).round().max(0.0) as usize;
    let mut out: Vec<Option<f64>> = vec![None; frames.len()];
    let mut window = Vec::with_capacity(2 * half + 1);
    for (i, o) in out.iter_mut().enumerate() {
        window.clear();
        let range = i.saturating_sub(half)..(i + half + 1).min(frames.len());
        window.extend(far[range].iter().flatten().copied());
        *o = crate::proportions::quantile_of(&mut window, params.depth_quantile);
    }
    let first = out.iter().flatten().next().copied()?;
    let mut last = first;
    let track: Vec<f64> = out
        .into_iter()
        .map(|o| {
            if let Some(z) = o {
                last = z;
            }
            last
        })
        .collect();
    let Some(weights) = gaussian(fps, params.depth_smoothing_s) else { return Some(track) };
    let reach = weights.len() - 1;
    Some(
        (0..track.len())
            .map(|i| {
                let range = i.saturating_sub(reach)..(i + reach + 1).min(track.len());
                let (sum, total) = range.fold((0.0, 0.0), |(s, t), k| {
                    let w = weights[k.abs_diff(i)];
                    (s + w * track[k], t + w)
                });
                sum / total
            })
            .collect(),
    )
}

/// The frames with a person that `g2opose lift --input - --to jsonl` holds
/// for Step 1 before it lifts any (its `--warmup`), and that
/// [`crate::lift_clip`] gives [`DepthFollower::warm_up`] with
/// [`crate::Params::causal`], so that `cargo xtask eval --mode
/// streaming` measures what a stream does.
pub const WARMUP_FRAMES: usize = 50;

/// A clip's warm-up as a stream of it has it: its first [`WARMUP_FRAMES`]
/// (all of a shorter clip).
pub fn warm_up_of<T>(frames: &[T]) -> &[T] {
    &frames[..WARMUP_FRAMES.min(frames.len())]
}

/// Whether a frame shows every joint but the Head, the frames whose
/// [`farthest_depth`] a depth track trusts: a frame that misses a joint leaves
/// its bone unbound and reaches too far.
fn shows_body(frame: &skeleton::Pose2) -> bool {
    Joint::ALL.iter().all(|&j| j == Joint::Head || frame.get(j).is_some())
}

/// The streaming form of [`depth_track`], for a lifter that cannot look
/// ahead (`g2opose lift --to jsonl`, `cargo xtask eval --mode streaming`):
/// each frame's depth from that frame and the ones before it only. The
/// `params.depth_quantile` of [`farthest_depth`] over the last
/// `params.depth_window_s` seconds, then averaged over the last two standard
/// deviations of a Gaussian of `params.depth_smoothing_s` (the half of
/// [`depth_track`]'s window that has happened). A frame whose window has no
/// depth keeps the depth before it. Only frames that show every joint but the
/// Head count once one has been seen; the earlier ones count until then and
/// leave the window when it does. Measured on Human3.6M against the streaming
/// lifter held at the supposed depth, and against [`depth_track`]'s centred
/// window, in docs/pipeline.md.
///
/// A stream holds its first frames before it lifts any (Step 1 needs them):
/// [`DepthFollower::warm_up`] gives those frames the depths a clip of them
/// would have, which spares the first frames a window of one frame (whose
/// largest farthest depth lies nearer than a full window's, and under Eq. 37
/// the first frame's depth sets the scale of all).
///
/// Buffers are sized once in [`DepthFollower::new`]; a push allocates nothing.
#[derive(Debug)]
pub struct DepthFollower {
    camera: camera::Camera,
    lengths: [f64; skeleton::NUM_BONES],
    params: crate::Params,
    fps: f64,
    /// Each frame's farthest depth in the window, newest last.
    far: std::collections::VecDeque<Option<f64>>,
    window: usize,
    /// The track before its smoothing, newest last.
    raw: std::collections::VecDeque<f64>,
    weights: Vec<f64>,
    scratch: Vec<f64>,
    seen_body: bool,
    last: Option<f64>,
}

impl DepthFollower {
    /// A follower for frames at `fps` seen by `camera`, with bones `lengths`;
    /// `None` when `params` holds the Waist at one depth
    /// ([`crate::Params::tracks_depth`]) or `fps` is not positive.
    pub fn new(
        camera: &camera::Camera,
        lengths: &[f64; skeleton::NUM_BONES],
        params: &crate::Params,
        fps: f64,
    ) -> Option<Self> {
        if !(params.tracks_depth() && fps.is_finite() && fps > 0.0) {
            return None;
        }
        let window = (params.depth_window_s * fps).round().max(0.0) as usize + 1;
        let weights = gaussian(fps, params.depth_smoothing_s).unwrap_or_else(|| vec![1.0]);
        Some(Self {
            camera: *camera,
            lengths: *lengths,
            params: params.clone(),
            fps,
            far: std::collections::VecDeque::with_capacity(window),
            window,
            raw: std::collections::VecDeque::with_capacity(weights.len()),
            scratch: Vec::with_capacity(window),
            weights,
            seen_body: false,
            last: None,
        })
    }

    /// Starts the follower on `frames`, held before any of them is lifted
    /// (a stream's warm-up): each is pushed, and the depths returned for them
    /// are [`depth_track`]'s over them all, as for a clip of those frames;
    /// `None` where that clip has none.
    pub fn warm_up(&mut self, frames: &[skeleton::Pose2]) -> Option<Vec<f64>> {
        for f in frames {
            self.push(f);
        }
        depth_track(frames, &self.camera, &self.lengths, &self.params, self.fps)
    }

    /// The depth at which to hold `frame`'s Waist, at the scale of the
    /// lengths; `None` until some frame has given one.
    pub fn push(&mut self, frame: &skeleton::Pose2) -> Option<f64> {
        let body = shows_body(frame);
        if body && !self.seen_body {
            self.seen_body = true;
            self.far.iter_mut().for_each(|f| *f = None);
        }
        let d = self.params.supposed_depth_m;
        let far = (body || !self.seen_body)
            .then(|| farthest_depth(frame, &self.camera, &self.lengths, 0.05 * d, 20.0 * d))
            .flatten();
        if self.far.len() == self.window {
            self.far.pop_front();
        }
        self.far.push_back(far);
        self.scratch.clear();
        self.scratch.extend(self.far.iter().flatten().copied());
        if let Some(z) =
            crate::proportions::quantile_of(&mut self.scratch, self.params.depth_quantile)
        {
            self.last = Some(z);
        }
        let z = self.last?;
        if self.raw.len() == self.weights.len() {
            self.raw.pop_front();
        }
        self.raw.push_back(z);
        let (sum, total) = self
            .raw
            .iter()
            .rev()
            .zip(&self.weights)
            .fold((0.0, 0.0), |(s, t), (z, w)| (s + w * z, t + w));
        Some(sum / total)
    }
}
