//! Every parameter of the lifter, with the paper's defaults and their sources.

use serde::{Deserialize, Serialize};

use crate::error::Error;

/// All parameters of the G2O-Pose lifter. Defaults are the paper's where it
/// gives one, otherwise the decision recorded in docs/pipeline.md.
/// Loadable from and savable to RON ([`Params::from_ron`], [`Params::to_ron`]);
/// missing fields take their defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// The supposed depth of the Waist, `d_s`, metres (Section 3.1.2). Paper: 5.
    pub supposed_depth_m: f64,
    /// The depth-change threshold `T`, metres (Algorithm 1): frames whose
    /// estimated Waist depth moved more than this from the first frame are
    /// flagged out of the validated regime (the paper stops there; we keep
    /// going). Paper: 0.3.
    pub depth_threshold_m: f64,
    /// Solve every `interval`-th frame (the paper uses 4); other frames repeat
    /// the last solved pose. Default: 1.
    pub interval: usize,
    /// The outlier threshold `alpha` of Eq. 4 on the summed absolute deviation of
    /// an action's proportions. The paper gives no value. Default: 0.5.
    pub proportion_outlier: f64,
    /// Recover proportions as the ratio of per-view maxima `max l_i / max l_0`
    /// (true) or literally as Eq. 1, the maximum of per-frame ratios (false),
    /// which a foreshortened spine inflates (paper notes, point 2). Default: true.
    pub proportion_ratio_of_maxima: bool,
    /// The spine length at the supposed depth is this quantile of the per-frame
    /// values of Eq. 5 (the paper averages them; a foreshortened spine makes the
    /// mean short, docs/pipeline.md). `None`: the paper's mean. Default: 0.9.
    pub spine_quantile: Option<f64>,
    /// With `proportion_ratio_of_maxima`, the per-view statistic of the 2D bone
    /// lengths: this quantile over frames (1 is Eq. 1's maximum, which detector
    /// noise inflates; docs/pipeline.md). Default: 0.8.
    pub proportion_quantile: f64,
    /// Per action, take each bone's proportion from the view where it is largest
    /// (least foreshortened) instead of averaging the views as Eq. 2 does.
    /// Measured on S1, S5 and S6 with ground-truth 2D (docs/pipeline.md).
    /// Default: true.
    pub proportion_view_max: bool,
    /// Average each bone's proportion with its mirror (the human skeleton is
    /// symmetric). Default: true.
    pub symmetric_proportions: bool,
    /// A population's bone proportions (spine 1, as [`crate::recover_proportions`]
    /// returns them) that a one-view Step 1 may only exceed: each bone is the
    /// larger of the two. 2D lengths only ever underestimate a bone, and one
    /// clip seen from one side underestimates its widths and legs by 5-35 %
    /// (docs/pipeline.md). With several views of an action some view sees each
    /// bone nearly side-on, and the prior is not applied: there it measured
    /// worse for some subjects. Not in the paper. Only for 2D in the prior's
    /// own keypoint convention: a detector's keypoints are not a
    /// motion-capture skeleton's joint centres, and on the Stacked Hourglass
    /// detections even the subject's own true proportions measured worse than
    /// Step 1. `cargo xtask eval` gives each subject the mean of the other
    /// subjects' true proportions. Default: `None`.
    pub proportion_prior: Option<[f64; skeleton::NUM_BONES]>,
    /// Before a whole clip is lifted ([`crate::reach_legs`]): lift its legs
    /// once forward, and raise both thighs so that, in this quantile of the frames,
    /// the lifted hip lies within the thigh's length of the knee's camera ray.
    /// Step 1 sees a thigh side-on less often than the spine it is measured
    /// against, so its thighs come out short; a short thigh cannot reach the
    /// knee's ray where the leg stands square to it, and on Human3.6M the
    /// legs were the bones whose lengths mattered most (their true proportions
    /// alone: 77.2 -> 67.6 mm; docs/pipeline.md). Not in the paper; `None` is
    /// off. Default: 0.99.
    pub thigh_reach_quantile: Option<f64>,
    /// In the same pass ([`crate::reach_legs`]): raise both shins so that, in
    /// this quantile of the frames, the knee's ray (at its point nearest the
    /// lifted knee) lies within the shin's length of the ankle's ray. Only
    /// the legs: the pass has no upper body. Chosen leaving subjects out on
    /// Human3.6M over 0.5-0.99 (docs/results.md, session 22). Not in the
    /// paper; `None` is off. Default: 0.9.
    pub shin_reach_quantile: Option<f64>,
    /// In the same pass ([`crate::reach_legs`]): raise both pelvis bones
    /// (Waist to hip) so that, in this quantile of the frames, the Waist's
    /// ray (at its point nearest the lifted Waist) lies within the bone's
    /// length of each hip's ray. The hips' width foreshortens whenever the
    /// person turns, so one view's Step 1 returns it short: on the Stacked
    /// Hourglass detections, one clip's pelvis at 0.74 of the truth's against
    /// 0.78 from four views, and the per-clip error 5 mm above the pooled one
    /// (docs/pipeline.md, "The pelvis"). Chosen leaving subjects out on
    /// Human3.6M over 0.8-0.99 (docs/results.md, session 27). Not in the
    /// paper; `None` is off. Default: 0.9.
    pub pelvis_reach_quantile: Option<f64>,
    /// Raise limb proportions to anthropometric lower bounds (Winter's segment
    /// lengths with a margin; not in the paper): a clip that never shows a limb
    /// side-on foreshortens it in every frame (docs/pipeline.md). Default: on.
    pub proportion_bounds: bool,
    /// Output every bone at exactly its length (`scene::exact_lengths`: each
    /// joint, parent first, slides along its ray to its bone length; not in the
    /// paper, whose bones are a soft term). Without it a bone strays up to 49 %
    /// from its length in some frames on Human3.6M; with it none strays, for
    /// 0.2 mm of MPJPE (docs/pipeline.md). The solver's state, and the warm
    /// start, keep the soft bones. Default: on.
    pub exact_bone_lengths: bool,
    /// For whole clips (files; not the streaming `Lifter`, which never looks
    /// ahead): the standard deviation, seconds, of the Gaussian window of
    /// [`crate::scene::smooth_clip`] that callers run over the lifted clip. 0 is
    /// off. Chosen leaving subjects out on Human3.6M, the largest value better
    /// than no smoothing on every tuning subject and input (docs/pipeline.md).
    /// Default: 0.2.
    pub clip_smoothing_s: f64,
    /// The whole-clip smoothing's robust average ([`crate::scene::smooth_clip`]):
    /// each joint's average over its window gives less weight to the frames
    /// where the joint lies far from it, by Cauchy weights whose scale is this
    /// many times the clip's residual scale
    /// ([`crate::scene::residual_scale_m`]: the median distance of a
    /// root-relative joint from its plain average, over 1.538). A limb on its
    /// mirrored depth branch in a few frames of a window is then not averaged
    /// into the frames around them. Large multiples leave everything but such
    /// flips to the plain average; the scale follows the clip, so a jittery
    /// lift is averaged about as before. `None` is the plain Gaussian average.
    /// Not in the paper. Chosen leaving subjects out on Human3.6M
    /// (docs/pipeline.md): ground truth 71.5 -> 71.0 mm, the detections
    /// +0.1. Default: 40.
    pub clip_smoothing_outliers: Option<f64>,
    /// The standard deviation, seconds, of the Gaussian window of
    /// [`crate::scene::smooth_keypoints`], which callers run over a jittery
    /// 2D clip before Step 1 and the lift ([`crate::scene::prepare_keypoints`]),
    /// and, for a stream ([`Params::causal`]), of its half before each frame
    /// ([`crate::scene::KeypointFollower`]). 0 is off. Chosen leaving
    /// subjects out on Human3.6M with 5 px of noise (115.6 → 107.2 mm, every
    /// subject better; docs/pipeline.md). Default: 0.1.
    pub keypoint_smoothing_s: f64,
    /// The 2D jitter ([`crate::scene::keypoint_jitter_px`]) from which a clip's
    /// keypoints are smoothed, pixels: below it the 2D is clean enough that
    /// smoothing it only blurs the motion (on motion-capture 2D it cost up to
    /// 3 mm, on 2 px of noise it was even). Default: 3.
    pub keypoint_jitter_px: f64,
    /// For whole clips: after the whole-clip smoothing, refit each frame's
    /// joints to their keypoints, their bones and, with this weight (against
    /// reprojection's 1, both in metres at the supposed depth), the smoothed
    /// pose ([`crate::refit::refit_clip`]). The smoothing blurs each joint off
    /// its ray; on clean 2D the refit gives the detail back, and the anchor
    /// keeps the smoothed clip's depth branches. `None` is off. Not in the
    /// paper. Chosen leaving subjects out on Human3.6M (docs/pipeline.md).
    /// Default: 0.003.
    pub refit_anchor: Option<f64>,
    /// The keypoint noise, pixels, at which the refit's anchor weighs twice
    /// [`Params::refit_anchor`]: the anchor is `refit_anchor (1 + (n /
    /// refit_noise_px)^2)` for a clip whose keypoints have `n` of noise
    /// ([`crate::scene::keypoint_noise_px`]), so noisy keypoints pull less.
    /// Default: 0.19.
    pub refit_noise_px: f64,
    /// The refit's Cauchy scale on reprojection, as a fraction of the spine
    /// (like [`Terms::reprojection_cauchy_spine`], tighter: a joint the
    /// smoothing moved far from its ray, a limb the smoothing averaged
    /// across two branches, is barely pulled). 0 is a plain square.
    /// Default: 0.005.
    pub refit_cauchy_spine: f64,
    /// For whole clips ([`crate::lift_clip`]; not the streaming `Lifter`): lift
    /// the clip a second time backwards in time and take each frame's legs and
    /// upper body from the pass whose solve of them ended at the lower cost (not
    /// in the paper). A limb that takes the wrong depth branch where its two solutions
    /// meet stays there until they meet again; the backward pass meets the same
    /// points from the other side and makes other mistakes, and the cost (its
    /// soft terms: depth order, suppression, orientation) tells them apart more
    /// often than not. Every Human3.6M subject and input better (ground truth
    /// 97.9 → 93.0 mm; docs/pipeline.md), for twice the lifting time. Off with
    /// `interval` above 1. Default: on.
    pub both_directions: bool,
    /// Where a whole clip's two passes ([`Params::both_directions`]) differ on
    /// a part of a frame (legs, upper body) and, on every part where they
    /// differ, the higher of their solves' final costs is within this fraction
    /// of the lower, the frame is the mean of the two poses, its bones set back
    /// to their lengths, instead of the lower-cost pass's (not in the paper).
    /// Two solves that fit the frame about equally well are two guesses of a
    /// branch the frame cannot tell, and their mean lies nearer the truth than
    /// the one a small cost difference picks, as the robust clip smoothing
    /// found for a limb's two branches ([`Params::clip_smoothing_outliers`]).
    /// `None` keeps the lower-cost pass in every frame. Chosen leaving subjects
    /// out on Human3.6M over 0.05, 0.1 and 0.25 (docs/pipeline.md): ground
    /// truth 65.14 -> 64.71 mm, `noise:5` 72.40 -> 72.09, the detections
    /// 127.57 -> 127.73. Default: 0.25.
    pub blend_cost_ratio: Option<f64>,
    /// After the lift, each ankle that lies deeper than its knee and under the
    /// floor moves to its depth flip about the knee (not in the paper;
    /// docs/pipeline.md, "Ankles above the floor"): in a whole clip under the
    /// clip's floor ([`crate::scene::floor_ankles`]), in a stream under the
    /// frames' so far ([`crate::scene::FloorFollower`]). The floor's normal
    /// is that of a camera pitched this many degrees below level, without
    /// roll, unless the camera's mounting is known (`g2opose lift
    /// --camera-pitch`), and its height comes from the ankles. `None`: off.
    /// Default: 20.
    pub floor_ankles_pitch_deg: Option<f64>,
    /// For whole clips ([`crate::lift_clip`]; not the streaming `Lifter`): hold
    /// each frame's Waist at the depth where the person is, instead of at
    /// `supposed_depth_m` (not in the paper, which assumes the person stays at
    /// one depth and stops where they leave it). A person who comes 20 %
    /// nearer looks 20 % larger; held at one depth, the lifter tilts every bone
    /// into depth to shorten it. The depth is the `depth_quantile` of
    /// [`crate::scene::farthest_depth`], the farthest the bones reach every
    /// ray, over this many seconds either side of the frame
    /// ([`crate::scene::depth_track`]), at the scale of the bone lengths. 0 is
    /// off. Chosen with `depth_quantile` leaving subjects out on Human3.6M
    /// (docs/pipeline.md): ground truth 93.0 → 85.8 mm. Default: 1.
    pub depth_window_s: f64,
    /// The quantile of the farthest depths in the window of `depth_window_s`.
    /// The person is never farther than a frame's farthest depth and is there
    /// where some bone lies square to its ray; yet a depth too near makes every
    /// bone tilt into depth, which nothing in the solve undoes, while one too
    /// far leaves bones short of their rays, which the reprojection pulls back
    /// in. Measured, the larger quantiles were better on every input, and 1,
    /// the window's largest, leaving subjects out. Default: 1.
    pub depth_quantile: f64,
    /// The standard deviation, seconds, of the Gaussian window that averages
    /// the depth track (see `depth_window_s`) after the quantile: the window's
    /// largest steps wherever the pose lets another bone lie square to its ray,
    /// and each step tilts the bones. 0 is none. Chosen leaving subjects out
    /// (docs/pipeline.md). Default: 1.
    pub depth_smoothing_s: f64,
    /// Lift a clip as a stream must, from the frames so far: each frame's
    /// depth from that frame and the ones before it only
    /// ([`crate::scene::DepthFollower`], after a warm-up of
    /// [`crate::scene::WARMUP_FRAMES`] lifted as a clip), not from the window
    /// either side (`depth_window_s`), and the legs' reach from the warm-up
    /// alone ([`crate::reach_legs`]), and a jittery clip's keypoints smoothed
    /// over the frames before each ([`crate::scene::prepare_keypoints`]),
    /// and the [`crate::Lifter`]'s warm starts take
    /// [`Params::stream_velocity_warm_start`] and their solves
    /// [`Params::stream_start_damping`]. `g2opose lift --to jsonl`
    /// does so whatever this says; with it [`crate::lift_clip`] and
    /// [`crate::reach_legs`] do too, so that `cargo xtask eval --mode
    /// streaming` measures the stream. Default: off ([`Params::streaming`]:
    /// on).
    pub causal: bool,
    /// Term weights and switches.
    pub terms: Terms,
    /// Which corrections run.
    pub corrections: Corrections,
    /// Solver iterations per stage. Default: 10.
    pub max_iterations: usize,
    /// A stage's solve stops when an LM step lowers its cost by less than this
    /// fraction (graphopt's `rel_cost_tol`). Default: 3e-2: a warm-started
    /// frame needs millimetres, not machine precision, and stopping there is
    /// both faster and, left subjects out, more accurate than 1e-3 (the
    /// default until session 21; docs/pipeline.md, "Solver effort").
    pub solver_rel_tol: f64,
    /// When a stage's first, nearly undamped LM step is rejected, the damping
    /// rises at once to this fraction of the damping at which the stage's
    /// previous solve accepted its first step (graphopt's
    /// `Params::rejection_lambda`), not by Nielsen's doubling from graphopt's
    /// `tau`. `None` doubles from `tau` in every frame, as this lifter did
    /// before. Default: `Some(0.25)`. It makes
    /// streaming on ground-truth 2D about 1.4 times as fast, since the doubling
    /// was most of the rejected steps (docs/benchmarks.md). It moves no
    /// subject by more than a millimetre on Human3.6M (docs/results.md). Off in
    /// [`Params::paper`].
    pub solver_warm_damping: Option<f64>,
    /// In a stream ([`Params::causal`]), a stage's LM starts at this fraction
    /// of the damping at which the stage's previous solve accepted its first
    /// step (graphopt's `Params::initial_lambda`), not nearly undamped: a
    /// stream's warm start is a frame behind, and the undamped steps from it
    /// were rejected often: 1.66 + 2.02 rejected steps per frame on the
    /// detections (legs + upper body) against 3.13 + 3.64 accepted, each a
    /// factorization and a cost pass; 1.00 + 1.25 with this start. `None`
    /// starts at graphopt's `tau`, as a whole clip does. Chosen leaving
    /// subjects out on Human3.6M streams over
    /// `None` / 0.25 / 0.5 / 0.75: 0.5 in eight folds of ten, 0.75 in two;
    /// the detections' stream takes 7.8 % fewer instructions (8 % less time),
    /// and the accuracy moves within a millimetre (ground
    /// truth 76.29 -> 75.93 mm, the detections 149.23 -> 148.46, `noise:5`
    /// 86.34 -> 86.07). A whole clip, left subjects out, was no better with
    /// it (docs/results.md, session 28). Default: `Some(0.5)`; off in
    /// [`Params::paper`].
    pub stream_start_damping: Option<f64>,
    /// After a rejected LM step, the damping rises at least to this multiple
    /// of the curvature of the stage's model along that step (graphopt's
    /// `Params::rejection_curvature`), so that the next try is shorter at
    /// once. Nielsen's doubling alone, from a damping far below that
    /// curvature, tried the same step up to six more times. 0 leaves it to
    /// Nielsen's rule, as in [`Params::paper`]. Default: 0.3, with the
    /// accuracy of 0 within the noise of where the solves end, and rejected
    /// steps per frame on the detections 8.5 → 3.7 (docs/pipeline.md,
    /// "Rejected steps shortened by their curvature").
    pub solver_rejection_curvature: f64,
    /// The stages' solves see each stretched bone's curvature (constraints'
    /// `BoneLength::second_order`, Newton's term that Gauss–Newton drops), so
    /// that a joint held off its bone's sphere by its keypoint does not
    /// overshoot along its ray. It changes the steps, not the cost's minimum.
    /// On clean 2D it is a speed option: streaming on Human3.6M's ground truth
    /// 1.29 times as fast (a tenth as many rejected LM steps), as accurate
    /// within half a millimetre. On the detections it is no faster and about
    /// a millimetre worse on four subjects of five, which is why it is off
    /// (docs/pipeline.md, "The bones' curvature"). Default: `false`.
    pub solver_bone_curvature: bool,
    /// The warm start of a frame is the previous pose moved on by this fraction
    /// of its last change (a constant-velocity prediction; 0 is the paper's
    /// plain warm start). A limb that swings through the image plane, where its
    /// two depth solutions meet, then carries on onto the right one instead of
    /// taking either (docs/pipeline.md). Default: 1.
    pub velocity_warm_start: f64,
    /// [`Params::velocity_warm_start`] for a stream ([`Params::causal`]:
    /// `g2opose lift --to jsonl`, `cargo xtask eval --mode streaming`). A
    /// whole clip's backward pass and smoothing mend what the full velocity
    /// carries onto a wrong branch, and there it measures best; a stream has
    /// neither, and a detector's jitter, carried on as velocity, throws its
    /// warm starts off. Chosen leaving subjects out on Human3.6M streams over
    /// 0 / 0.25 / 0.5 / 0.75 / 1: 0, the paper's plain warm start, in every
    /// fold (the detections 155.0 -> 149.2 mm, `noise:5` 90.4 -> 86.3, ground
    /// truth 75.8 -> 76.3, in 20 % fewer LM iterations; docs/results.md,
    /// session 27). Default: 0.
    pub stream_velocity_warm_start: f64,
    /// A frame with fewer detected joints is a gap. Default: 8.
    pub min_joints: usize,
    /// Initialize each joint on its camera ray at its bone length from its
    /// parent (true) rather than the paper's planar back-projection at `d_s`
    /// (false). Default: true (docs/pipeline.md).
    pub ray_initialization: bool,
    /// Re-initialize instead of warm-starting when the median 2D displacement
    /// of the joints seen in this and the previous frame exceeds this many
    /// torso sizes: a cut, or another person taking the detection. `None`:
    /// never. Default: 1.5 (docs/reliability.md).
    pub jump_reinit: Option<f64>,
    /// When a warm-started frame ends with a median reprojection error over
    /// its joints above this many pixels, solve it again from a fresh
    /// initialization and keep the result whose median is lower. The median,
    /// not the RMS, because the reprojection kernel leaves an outlying
    /// keypoint unfit on purpose. `None`: never. Default: 20
    /// (docs/reliability.md).
    pub retry_reprojection_px: Option<f64>,
    /// Undo left/right label swaps of the 2D detector, per arm and leg chain,
    /// judged against the previous frame (docs/reliability.md). Default: true.
    pub swap_correction: bool,
}

/// Weights of the loss terms of Eq. 21. A weight of zero switches the term off
/// (for the ablation of Figure 16).
///
/// Reprojection residuals are measured in metres at the supposed depth (pixels
/// divided by `f / d_s`), so every weight compares like with like; the paper
/// gives no weights (paper notes, point 6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Terms {
    /// `E_R`, Eq. 22. Default: 1.
    pub reprojection: f64,
    /// The scale of a Cauchy kernel on each reprojection residual `E_R`, as a
    /// fraction of the spine's length (Step 1's Waist–Neck), so that it is a
    /// share of the person's size in the image, as a detector's errors are
    /// (the paper has no kernel). A keypoint this far off its projection
    /// counts half as much as in least squares, one three times as far a
    /// tenth, so that a detector's outliers (a wrist found on the other arm, a
    /// shoulder on the collar) no longer drag their bones onto the wrong
    /// branch. 0 is plain least squares, as in `Params::paper`. Default: 0.05
    /// (about 5 px on a person 400 px tall), chosen by leaving subjects out
    /// over 0.03 / 0.04 / 0.05 (docs/pipeline.md).
    pub reprojection_cauchy_spine: f64,
    /// `E_L`, Eq. 23. Default: 10 (bones ten times stiffer than reprojection).
    pub bone_length: f64,
    /// `E_O1`, `E_O2`, Eqs. 25-26. Default: 0.1, chosen leaving subjects out
    /// after the knee and elbow terms over 0.01 / 0.03 / 0.05 / 0.1 (all ten
    /// folds; docs/results.md): once those terms hold the knees and elbows, a
    /// firmer orientation helps the hips and shoulders. `Params::paper` keeps
    /// [`Terms::PAPER_ORIENTATION`].
    pub orientation: f64,
    /// `E_A`, Eq. 27. Default: 3e-2.
    pub shoulder_hip: f64,
    /// `E_Rleg`, Eqs. 17-18. Default: 3e-2.
    pub leg_suppression: f64,
    /// `E_arm`, Eq. 20. Default: 3e-3.
    pub arm_suppression: f64,
    /// `beta` of the `S2` loss in the depth-order terms (`E_O1`, `E_O2`,
    /// `E_arm`), per metre of `r * depth difference`. The paper's `beta = 10` with
    /// `x` in metres, a gentle slope that keeps pushing the depth order the
    /// orientation asks for. A sharp hinge (`1e4`, the paper's value in
    /// millimetres) was 15 mm worse on every training subject over whole
    /// sequences (docs/pipeline.md). Default: 10.
    pub depth_order_beta_per_m: f64,
    /// A prior holding the Waist at `d_s` (the paper has none; without it the
    /// body slides along the rays, paper notes, point 1). Default: 1.
    pub waist_depth: f64,
    /// A knee lower in the image than its hip is pushed to lie deeper than
    /// it, through the depth-order loss `S2` (not in the paper): a camera
    /// above the knees looks down along the thigh. On Human3.6M's truth such
    /// a knee is the deeper in 71-73 % of the frames where the side matters;
    /// as a soft term it decides where the knee's two solutions meet and
    /// seldom overrules the 2D elsewhere (docs/pipeline.md). 0 switches it
    /// off; `Params::paper` has it off. Default: 3e-2, chosen by leaving
    /// subjects out over 0.01 / 0.03 / 0.1 / 0.3.
    pub knee_deeper: f64,
    /// The same term for an elbow lower in the image than its shoulder, in
    /// the upper-body solve (not in the paper): on Human3.6M's truth such an
    /// elbow is the deeper in 62-63 % of the frames where the side matters,
    /// where the lifter had it deeper in half (docs/pipeline.md). 0 switches
    /// it off; `Params::paper` has it off. Default: 1e-2, chosen by leaving
    /// subjects out over 0.003 / 0.01 / 0.03.
    pub elbow_deeper: f64,
    /// Each elbow is pushed out from its shoulder along the hips' axis (the
    /// left elbow to the person's left, the right to the right), through the
    /// depth-order loss `S2` on the elbow's offset along that axis
    /// (`constraints::AxisOrder`; not in the paper). Of an elbow's two depth
    /// solutions about its shoulder, the one farther out along the hips' axis
    /// is the true one in 69-78 % of Human3.6M's truth frames where the side
    /// matters, and in 63-72 % near the point where they meet, where the elbow
    /// deeper when lower is right in 52-62 % (docs/pipeline.md). The hips are
    /// fixed in the upper-body solve, so the axis is too. 0 switches it off;
    /// `Params::paper` has it off. Default: 1e-2, chosen by leaving subjects
    /// out over 0.003 / 0.01 / 0.03.
    pub elbow_lateral: f64,
    /// The spine (Waist to Neck) is held square to the hips' axis, through
    /// the depth-order loss `S2` on the Neck's offset from the Waist along
    /// that axis, either way (`constraints::SquareToAxis`; not in the paper).
    /// Of the Neck's two depth solutions about the Waist, the one whose spine
    /// lies more nearly square to the true hips' axis is the true one in
    /// 70-86 % of Human3.6M's truth frames where the side matters
    /// (docs/pipeline.md). The hips are fixed in the upper-body solve, so the
    /// axis is too. 0 switches it off; `Params::paper` has it off. Default:
    /// 3e-2, chosen by leaving subjects out over 0.003 / 0.01 / 0.03 / 0.1.
    pub spine_square: f64,
}

/// Which reverse-joint corrections of Section 3.3 run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Corrections {
    /// Legs, 3.3.1. Default: on.
    pub legs: bool,
    /// Neck, 3.3.2 (1). Default: on.
    pub neck: bool,
    /// The Neck flip is adopted only if it raises the confidence `b` of Eq. 14
    /// by more than this (the paper: any increase, 0). Default: 0.
    pub neck_margin: f64,
    /// Arms, 3.3.2 (2). Default: on.
    pub arms: bool,
    /// After the upper-body solve, put the Head on the more forward of its two
    /// solutions about the Neck ([`constraints::correct_head`]; not in the
    /// paper). Right for a face point (`HeadPoint::Face`), the default Head,
    /// not for a head top (docs/pipeline.md). Default: on.
    pub head_front: bool,
    /// After the solves, put each ankle on the deeper of its two solutions about
    /// its knee (not in the paper): a camera above the knees sees the shin
    /// running away from it. On Human3.6M's ground truth the ankle lies deeper
    /// than its knee in 80-92 % of the frames where the side matters, where the
    /// lifter alone got 69 % right (docs/pipeline.md). Wrong for a camera at
    /// floor level looking up. Default: on.
    pub ankle_deeper: bool,
    /// After the solves, put each wrist on the front side of the Neck's
    /// frontal plane when its depth flip about the elbow lies farther forward
    /// ([`constraints::correct_wrist`]; not in the paper): hands work in front
    /// of the chest. On Human3.6M's ground truth, of a wrist's two solutions
    /// about its true elbow, the one less far behind the Neck is the true one
    /// in 86-95 % of the frames where one of them lies behind
    /// (docs/pipeline.md). Default: on.
    pub wrist_front: bool,
    /// After the solves, before [`Corrections::wrist_front`], take each wrist
    /// out of the torso: a wrist inside the torso's box whose depth flip about
    /// the elbow lies outside it is flipped
    /// ([`constraints::correct_wrist_in_torso`] with the default
    /// [`constraints::TorsoBox`]; not in the paper): a hand cannot be inside
    /// the chest (docs/pipeline.md). Default: on.
    pub wrist_in_torso: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            supposed_depth_m: 5.0,
            depth_threshold_m: 0.3,
            interval: 1,
            proportion_outlier: 0.5,
            proportion_ratio_of_maxima: true,
            symmetric_proportions: true,
            proportion_bounds: true,
            proportion_prior: None,
            thigh_reach_quantile: Some(0.99),
            shin_reach_quantile: Some(0.9),
            pelvis_reach_quantile: Some(0.9),
            exact_bone_lengths: true,
            clip_smoothing_s: 0.2,
            clip_smoothing_outliers: Some(40.0),
            keypoint_smoothing_s: 0.1,
            keypoint_jitter_px: 3.0,
            refit_anchor: Some(0.003),
            refit_noise_px: 0.19,
            refit_cauchy_spine: 0.005,
            both_directions: true,
            blend_cost_ratio: Some(0.25),
            floor_ankles_pitch_deg: Some(20.0),
            depth_window_s: 1.0,
            depth_quantile: 1.0,
            depth_smoothing_s: 1.0,
            causal: false,
            proportion_quantile: 0.8,
            proportion_view_max: true,
            spine_quantile: Some(0.9),
            terms: Terms::default(),
            corrections: Corrections::default(),
            max_iterations: 10,
            solver_rel_tol: 3e-2,
            solver_warm_damping: Some(0.25),
            stream_start_damping: Some(0.5),
            solver_rejection_curvature: 0.3,
            solver_bone_curvature: false,
            velocity_warm_start: 1.0,
            stream_velocity_warm_start: 0.0,
            min_joints: 8,
            ray_initialization: true,
            jump_reinit: Some(1.5),
            retry_reprojection_px: Some(20.0),
            swap_correction: true,
        }
    }
}

impl Terms {
    /// The orientation weight of `Params::paper`: the one chosen for the
    /// paper's terms alone (docs/pipeline.md), which `--mode paper` reproduces.
    pub const PAPER_ORIENTATION: f64 = 3e-2;
}

impl Default for Terms {
    fn default() -> Self {
        Self {
            reprojection: 1.0,
            reprojection_cauchy_spine: 0.05,
            bone_length: 10.0,
            orientation: 1e-1,
            shoulder_hip: 3e-2,
            leg_suppression: 3e-2,
            arm_suppression: 3e-3,
            depth_order_beta_per_m: 10.0,
            waist_depth: 1.0,
            knee_deeper: 3e-2,
            elbow_deeper: 1e-2,
            elbow_lateral: 1e-2,
            spine_square: 3e-2,
        }
    }
}

impl Default for Corrections {
    fn default() -> Self {
        Self {
            legs: true,
            neck: true,
            neck_margin: 0.0,
            arms: true,
            head_front: true,
            ankle_deeper: true,
            wrist_front: true,
            wrist_in_torso: true,
        }
    }
}

impl Params {
    /// The solver tolerance at which `--mode paper` was measured (the default
    /// until session 21), so that its numbers still reproduce.
    pub const PAPER_SOLVER_REL_TOL: f64 = 1e-3;

    /// The paper's Algorithm 1 as this project reads it (docs/pipeline.md):
    /// the defaults with every rule beyond the paper switched off (the Head,
    /// ankle and wrist rules, the knee and elbow terms and the orientation
    /// weight chosen with them, the anthropometric bounds, exact bone
    /// lengths, the thighs' reach, whole-clip smoothing, the backward pass, the
    /// ankles above the floor, the depth track, the warm damping, the
    /// reprojection kernel), so the paper can be reproduced.
    /// Where the paper is silent or wrong its decisions stay (the Waist prior,
    /// the weights, the ray initialization); `cargo xtask eval --mode paper`.
    pub fn paper() -> Self {
        Self::default().without_extensions()
    }

    /// These parameters with every rule beyond the paper switched off (see
    /// [`Params::paper`]) and the orientation weight back at
    /// [`Terms::PAPER_ORIENTATION`], the one chosen for the paper's terms alone
    /// (so the ablation's paper steps end at `--mode paper`, and its
    /// `+orientation` step restores this weight); the rest, the paper's terms
    /// and corrections, as they are.
    pub fn without_extensions(&self) -> Self {
        let mut p = self.clone();
        p.corrections.head_front = false;
        p.corrections.ankle_deeper = false;
        p.corrections.wrist_front = false;
        p.corrections.wrist_in_torso = false;
        p.terms.knee_deeper = 0.0;
        p.terms.elbow_deeper = 0.0;
        p.terms.elbow_lateral = 0.0;
        p.terms.spine_square = 0.0;
        p.terms.reprojection_cauchy_spine = 0.0;
        p.terms.orientation = Terms::PAPER_ORIENTATION;
        p.proportion_bounds = false;
        p.proportion_prior = None;
        p.thigh_reach_quantile = None;
        p.shin_reach_quantile = None;
        p.pelvis_reach_quantile = None;
        p.exact_bone_lengths = false;
        p.clip_smoothing_s = 0.0;
        p.clip_smoothing_outliers = None;
        p.keypoint_smoothing_s = 0.0;
        p.refit_anchor = None;
        p.both_directions = false;
        p.blend_cost_ratio = None;
        p.floor_ankles_pitch_deg = None;
        p.depth_window_s = 0.0;
        p.solver_warm_damping = None;
        p.stream_start_damping = None;
        p.solver_rejection_curvature = 0.0;
        p.solver_rel_tol = Self::PAPER_SOLVER_REL_TOL;
        p.stream_velocity_warm_start = p.velocity_warm_start;
        p
    }

    /// The streaming lifter with every rule of [`Params::default`] but the
    /// backward pass, which needs the frames after the one it shapes; the
    /// keypoint smoothing, the depth track and the legs' reach come from the
    /// frames so far ([`Params::causal`]), and
    /// `clip_smoothing_s` and the refit after it are those of a stream
    /// written late (`g2opose lift --to jsonl --lag`, `cargo xtask eval
    /// --lag`; [`crate::scene::FixedLag`], [`crate::refit::Refitter`]),
    /// without which a stream's lifted frames are neither smoothed nor refit.
    /// Its warm starts take [`Params::stream_velocity_warm_start`] and
    /// [`Params::stream_start_damping`].
    pub fn streaming() -> Self {
        Self { both_directions: false, causal: true, ..Self::default() }
    }

    /// Whether [`crate::lift_clip`] lifts a clip backward too:
    /// [`Params::both_directions`], with every frame solved (`interval` 1).
    pub fn lifts_backward(&self) -> bool {
        self.both_directions && self.interval == 1
    }

    /// Whether [`crate::lift_clip`] holds each frame's Waist at its own depth
    /// ([`Params::depth_window_s`] above 0).
    pub fn tracks_depth(&self) -> bool {
        self.depth_window_s > 0.0
    }

    /// Checks every range.
    ///
    /// # Errors
    ///
    /// [`Error::BadParameter`] naming the first bad one.
    pub fn validate(&self) -> Result<(), Error> {
        let bad =
            |name, message: &str| Err(Error::BadParameter { name, message: message.to_string() });
        if !(self.supposed_depth_m.is_finite() && self.supposed_depth_m > 0.0) {
            return bad("supposed_depth_m", "must be positive");
        }
        if !(self.depth_threshold_m.is_finite() && self.depth_threshold_m > 0.0) {
            return bad("depth_threshold_m", "must be positive");
        }
        if !(0.0..=1.0).contains(&self.proportion_quantile) {
            return bad("proportion_quantile", "must be between 0 and 1");
        }
        if let Some(q) = self.spine_quantile
            && !(0.0..=1.0).contains(&q)
        {
            return bad("spine_quantile", "must be between 0 and 1");
        }
        for (name, q) in [
            ("thigh_reach_quantile", self.thigh_reach_quantile),
            ("shin_reach_quantile", self.shin_reach_quantile),
            ("pelvis_reach_quantile", self.pelvis_reach_quantile),
        ] {
            if let Some(q) = q
                && !(q > 0.0 && q <= 1.0)
            {
                return bad(name, "must be above 0 and at most 1");
            }
        }
        if let Some(prior) = &self.proportion_prior
            && !prior.iter().all(|p| p.is_finite() && *p > 0.0)
        {
            return bad("proportion_prior", "every proportion must be a positive number");
        }
        if let Some(p) = self.floor_ankles_pitch_deg
            && !(p.is_finite() && (-90.0..=90.0).contains(&p))
        {
            return bad("floor_ankles_pitch_deg", "must be between -90 and 90 degrees");
        }
        for (name, v) in [
            ("velocity_warm_start", self.velocity_warm_start),
            ("stream_velocity_warm_start", self.stream_velocity_warm_start),
        ] {
            if !(v.is_finite() && (0.0..=2.0).contains(&v)) {
                return bad(name, "must be between 0 and 2");
            }
        }
        if !(self.clip_smoothing_s.is_finite() && (0.0..=10.0).contains(&self.clip_smoothing_s)) {
            return bad("clip_smoothing_s", "must be between 0 and 10 seconds");
        }
        if self.blend_cost_ratio.is_some_and(|r| !(r.is_finite() && r >= 0.0)) {
            return bad("blend_cost_ratio", "must be a number at least 0");
        }
        if self.clip_smoothing_outliers.is_some_and(|k| !(k.is_finite() && k > 0.0)) {
            return bad("clip_smoothing_outliers", "must be a positive number");
        }
        if self.refit_anchor.is_some_and(|a| !(a.is_finite() && a > 0.0)) {
            return bad("refit_anchor", "must be a positive number");
        }
        if !(self.refit_noise_px.is_finite() && self.refit_noise_px > 0.0) {
            return bad("refit_noise_px", "must be a positive number of pixels");
        }
        if !(self.refit_cauchy_spine.is_finite() && self.refit_cauchy_spine >= 0.0) {
            return bad("refit_cauchy_spine", "must be a non-negative number");
        }
        if !(self.keypoint_smoothing_s.is_finite()
            && (0.0..=10.0).contains(&self.keypoint_smoothing_s))
        {
            return bad("keypoint_smoothing_s", "must be between 0 and 10 seconds");
        }
        if !(self.depth_window_s.is_finite() && (0.0..=60.0).contains(&self.depth_window_s)) {
            return bad("depth_window_s", "must be between 0 and 60 seconds");
        }
        if !(0.0..=1.0).contains(&self.depth_quantile) {
            return bad("depth_quantile", "must be between 0 and 1");
        }
        if !(self.depth_smoothing_s.is_finite() && (0.0..=60.0).contains(&self.depth_smoothing_s)) {
            return bad("depth_smoothing_s", "must be between 0 and 60 seconds");
        }
        if !(self.keypoint_jitter_px.is_finite() && self.keypoint_jitter_px >= 0.0) {
            return bad("keypoint_jitter_px", "must be a non-negative number of pixels");
        }
        if self.interval == 0 {
            return bad("interval", "must be at least 1");
        }
        if !(self.solver_rel_tol.is_finite() && self.solver_rel_tol >= 0.0) {
            return bad("solver_rel_tol", "must be a non-negative number");
        }
        for (name, f) in [
            ("solver_warm_damping", self.solver_warm_damping),
            ("stream_start_damping", self.stream_start_damping),
        ] {
            if f.is_some_and(|f| !(f.is_finite() && f > 0.0)) {
                return bad(name, "must be a positive number");
            }
        }
        if !(self.solver_rejection_curvature.is_finite() && self.solver_rejection_curvature >= 0.0)
        {
            return bad("solver_rejection_curvature", "must be a non-negative number");
        }
        if self.max_iterations == 0 {
            return bad("max_iterations", "must be at least 1");
        }
        if let Some(j) = self.jump_reinit
            && !(j.is_finite() && j > 0.0)
        {
            return bad("jump_reinit", "must be positive");
        }
        if let Some(r) = self.retry_reprojection_px
            && !(r.is_finite() && r >= 0.0)
        {
            return bad("retry_reprojection_px", "must be a non-negative number of pixels");
        }
        let t = &self.terms;
        for (name, w) in [
            ("terms.reprojection", t.reprojection),
            ("terms.reprojection_cauchy_spine", t.reprojection_cauchy_spine),
            ("terms.bone_length", t.bone_length),
            ("terms.orientation", t.orientation),
            ("terms.shoulder_hip", t.shoulder_hip),
            ("terms.leg_suppression", t.leg_suppression),
            ("terms.arm_suppression", t.arm_suppression),
            ("terms.waist_depth", t.waist_depth),
            ("terms.knee_deeper", t.knee_deeper),
            ("terms.elbow_deeper", t.elbow_deeper),
            ("terms.elbow_lateral", t.elbow_lateral),
            ("terms.spine_square", t.spine_square),
            ("terms.depth_order_beta_per_m", t.depth_order_beta_per_m),
        ] {
            if !(w.is_finite() && w >= 0.0) {
                return bad(name, "must be a non-negative number");
            }
        }
        Ok(())
    }

    /// Parses RON; missing fields take their defaults.
    ///
    /// # Errors
    ///
    /// [`Error::Ron`] for malformed RON or an unknown field, [`Error::BadParameter`]
    /// for a value out of range.
    pub fn from_ron(text: &str) -> Result<Self, Error> {
        let p: Params = ron::from_str(text).map_err(|e| Error::Ron(e.to_string()))?;
        p.validate()?;
        Ok(p)
    }

    /// Writes RON.
    ///
    /// # Errors
    ///
    /// [`Error::Ron`] if serialization fails.
    pub fn to_ron(&self) -> Result<String, Error> {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .map_err(|e| Error::Ron(e.to_string()))
    }
}
