//! The streaming lifter: Algorithm 1, Steps 2-7, one frame at a time.

use camera::{Camera, Intersections, Ray};
use constraints::{
    ArmRules, AxisOrder, BoneLength, Correction, DepthOrder, LegRules, LegSuppression, NeckRules,
    OrientationWeights, Reprojection, ShoulderHipParallel, Side, SquareToAxis, TorsoBox,
    correct_arm, correct_head, correct_leg, correct_neck, correct_wrist, correct_wrist_in_torso,
    orientation_score,
};
use graphopt::{
    Derivatives, Edge, EdgeId, Graph, Information, Jacobians, LinearSolver, VertexId, Vertices,
    Workspace,
};
use nalgebra::{Point3, Vector3};
use skeleton::{Joint, NUM_BONES, NUM_JOINTS, Pose2, Pose3};

use crate::error::Error;
use crate::params::Params;

/// What happened in one stage's solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageReport {
    /// The final cost of the stage (graphopt's chi2 of its edges).
    pub cost: f64,
    /// LM iterations.
    pub iterations: usize,
    /// LM steps tried and rejected (graphopt's `Report::rejected_steps`).
    pub rejected_steps: usize,
}

/// Up to two joints a correction moved, with their new positions.
pub type MovedJoints = [Option<(Joint, Point3<f64>)>; 2];

/// The corrections of one frame (Steps 4 and 6), for counting (Table 5).
///
/// `moved` holds, for each correction in field order (left leg, right leg, neck,
/// left arm, right arm), the new positions of the joints it moved, before the
/// solve that follows; with each `Correction::Corrected { previous }` they give
/// the pose before and after the correction (Eq. 36).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corrections {
    /// New positions of the moved joints, per correction.
    pub moved: [MovedJoints; 5],
    /// Left leg.
    pub left_leg: Correction,
    /// Right leg.
    pub right_leg: Correction,
    /// Neck.
    pub neck: Correction,
    /// Left arm.
    pub left_arm: Correction,
    /// Right arm.
    pub right_arm: Correction,
    /// Head, after the upper-body solve (`Params::corrections.head_front`; not
    /// in the paper, and not among `moved`).
    pub head: Correction,
    /// Left and right ankle moved to their deeper solution
    /// (`Params::corrections.ankle_deeper`; not in the paper).
    pub ankles: [bool; 2],
    /// Left and right wrist moved to the front of the Neck
    /// (`Params::corrections.wrist_front`; not in the paper).
    pub wrists: [bool; 2],
    /// Left and right wrist taken out of the torso
    /// (`Params::corrections.wrist_in_torso`; not in the paper).
    pub wrists_in_torso: [bool; 2],
    /// Left and right ankle moved above the floor under the clip
    /// ([`crate::scene::floor_ankles`]) or, in a stream, under the frames so
    /// far ([`crate::scene::FloorFollower`]; `Params::floor_ankles_pitch_deg`;
    /// not in the paper).
    pub floor_ankles: [bool; 2],
}

impl Default for Corrections {
    fn default() -> Self {
        Self {
            moved: [[None; 2]; 5],
            left_leg: Correction::Kept,
            right_leg: Correction::Kept,
            neck: Correction::Kept,
            left_arm: Correction::Kept,
            right_arm: Correction::Kept,
            head: Correction::Kept,
            ankles: [false; 2],
            wrists: [false; 2],
            wrists_in_torso: [false; 2],
            floor_ankles: [false; 2],
        }
    }
}

/// Per-frame diagnostics.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Diagnostics {
    /// The frame was solved (false for frames skipped by `interval` and gaps).
    pub solved: bool,
    /// Too few joints were detected: no pose for this frame.
    pub gap: bool,
    /// The pose was initialized afresh (first frame, or after a gap) instead of
    /// warm-started from the previous frame.
    pub reinitialized: bool,
    /// The estimated Waist depth changed by less than `T` since the first frame:
    /// the regime the paper validates (it stops outside it; this lifter goes on).
    pub in_regime: bool,
    /// The estimated depth change since the first frame, metres at the supposed
    /// depth's scale (from the 2D torso size, Eq. 5).
    pub depth_change_m: f64,
    /// The orientation score `r` of Eq. 11 (0 when it cannot be computed).
    pub orientation: f64,
    /// The corrections made.
    pub corrections: Corrections,
    /// The leg solve (Step 5).
    pub legs: StageReport,
    /// The upper-body solve (Step 7).
    pub upper: StageReport,
    /// The RMS distance, pixels, between the detected keypoints and the
    /// projection of the solved pose, before the output rules (the Head, the
    /// ankles, exact bone lengths), which keep every pixel but where a bone
    /// cannot reach its ray (0 for frames not solved).
    pub reprojection_px: f64,
    /// The 2D jumped (`Params::jump_reinit`): the frame was initialized afresh.
    pub jump: bool,
    /// The warm-started solve reprojected worse than
    /// `Params::retry_reprojection_px`, and the frame was solved again from a
    /// fresh initialization (`reinitialized` says whether that result was kept).
    pub retried: bool,
    /// Left/right labels swapped back by `Params::swap_correction`: arms, legs.
    pub swaps: [bool; 2],
    /// The solve failed numerically twice (warm and fresh): the frame is a gap.
    pub failed: bool,
    /// Which parts of the pose, legs and upper body, [`crate::lift_clip`] took
    /// from its backward pass, whose solve of that part ended at a lower cost.
    pub backward: [bool; 2],
    /// [`crate::lift_clip`] took the mean of its two passes' poses, whose
    /// solves fit the frame about equally well ([`Params::blend_cost_ratio`]).
    pub blended: bool,
}

/// One lifted frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// The 3D pose in the camera frame, metres at the scale where the Waist is
    /// about `supposed_depth_m` away; `None` for a gap.
    pub pose: Option<Pose3>,
    /// What the lifter did.
    pub diagnostics: Diagnostics,
}

/// The new positions, in `pose`, of the joints a correction moved.
fn moved(c: &Correction, pose: &Pose3) -> MovedJoints {
    match c {
        Correction::Corrected { previous, .. } => {
            previous.map(|p| p.map(|(j, _)| (j, pose.get(j))))
        }
        _ => [None; 2],
    }
}

/// The outcome of Steps 4-7 from one start.
#[derive(Clone, Copy, Debug)]
struct Solved {
    corrections: Corrections,
    legs: StageReport,
    upper: StageReport,
    reprojection_px: f64,
    /// The median over the detected joints of their pixel distance to the
    /// projection: what the retry judges, since the reprojection kernel leaves
    /// an outlying keypoint unfit on purpose, and one such keypoint would
    /// otherwise dominate the RMS.
    median_px: f64,
}

/// A prior on a joint's depth: `e = z - target`, metres.
#[derive(Clone, Debug)]
struct DepthPrior {
    vertex: [VertexId; 1],
    target: f64,
    weight: f64,
}

impl Edge for DepthPrior {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertex
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out[0] = v.get::<Vector3<f64>>(self.vertex[0]).z - self.target;
    }
    fn jacobians(&self, _: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        jac.vertex_mut(0).copy_from_slice(&[0.0, 0.0, 1.0]);
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(self.weight)
    }
}

/// Every coordinate of `p` is finite.
fn finite(p: &Point3<f64>) -> bool {
    p.x.is_finite() && p.y.is_finite() && p.z.is_finite()
}

/// The `S2` of the depth-order terms with `beta` per metre from the parameters.
fn depth_order_loss(p: &Params) -> constraints::Softplus {
    constraints::Softplus::Falling { gamma: 100.0, beta: p.terms.depth_order_beta_per_m }
}

/// A stage's own edges beyond its joints' reprojection and bone edges.
struct Extra {
    /// Depth-order edges whose `r` is the frame's orientation score.
    depth_orders: Vec<EdgeId>,
    /// The Waist depth prior.
    waist_prior: Option<EdgeId>,
    /// The deeper-when-below terms: edge, joint, parent.
    deeper_below: Vec<(EdgeId, Joint, Joint)>,
    /// The elbows-out terms: edge, and the sign of the hips' axis (+1 left).
    lateral: Vec<(EdgeId, f64)>,
    /// The spine-square-to-the-hips term.
    square: Option<EdgeId>,
}

/// One of the two per-frame graphs with its cached solver structure.
#[derive(Debug)]
struct Stage {
    graph: Graph,
    workspace: Workspace,
    /// The joints of this graph, in vertex order.
    joints: &'static [Joint],
    /// Joint -> vertex, for the joints in this graph.
    vertex: [Option<VertexId>; NUM_JOINTS],
    /// Joint -> reprojection edge, for the free joints.
    reprojection: [Option<EdgeId>; NUM_JOINTS],
    /// Depth-order edges whose `r` changes every frame.
    depth_orders: Vec<EdgeId>,
    /// The Waist depth prior (legs only).
    waist_prior: Option<EdgeId>,
    /// The terms pushing a joint lower in the image than its parent to lie
    /// deeper (`terms.knee_deeper` in the legs, `terms.elbow_deeper` in the
    /// upper body): edge, joint, parent; each frame's `r` is 1 when the joint
    /// is lower in the image than its parent, else 0.
    deeper_below: Vec<(EdgeId, Joint, Joint)>,
    /// The terms pushing each elbow out from its shoulder along the hips'
    /// axis (`terms.elbow_lateral`, upper body): edge, and the axis's sign,
    /// +1 for the left elbow; [`Lifter::solve`] sets the axis from the hips.
    lateral: Vec<(EdgeId, f64)>,
    /// The term holding the spine square to the hips' axis
    /// (`terms.spine_square`, upper body); [`Lifter::solve`] sets the axis.
    square: Option<EdgeId>,
    /// The damping of the first step this stage's last solve accepted
    /// (`Params::solver_warm_damping`, `Params::stream_start_damping`).
    accepted_lambda: Option<f64>,
}

/// How a stage's solve takes its damping from the stage's last solve: the
/// fractions of its accepted damping that a rejected step rises to
/// (`Params::solver_warm_damping`) and that the first step starts at
/// (`Params::stream_start_damping`, in a stream only).
#[derive(Clone, Copy, Debug)]
struct Damping {
    rejection: Option<f64>,
    start: Option<f64>,
}

pub(crate) const LEG_JOINTS: [Joint; 7] = [
    Joint::Waist,
    Joint::LeftHip,
    Joint::LeftKnee,
    Joint::LeftAnkle,
    Joint::RightHip,
    Joint::RightKnee,
    Joint::RightAnkle,
];
/// The joints of the upper-body solve: the Waist and hips first, fixed at their
/// leg-solve values (`UPPER_FIXED` of them), then the free joints.
pub(crate) const UPPER_JOINTS: [Joint; 11] = [
    Joint::Waist,
    Joint::LeftHip,
    Joint::RightHip,
    Joint::Neck,
    Joint::Head,
    Joint::LeftShoulder,
    Joint::LeftElbow,
    Joint::LeftWrist,
    Joint::RightShoulder,
    Joint::RightElbow,
    Joint::RightWrist,
];
pub(crate) const UPPER_FIXED: usize = 3;

/// The G2O-Pose lifter for one person seen by one camera: built once with the
/// person's bone lengths, then fed one 2D frame at a time ([`Lifter::lift`]).
///
/// Each frame is Steps 3-7 of Algorithm 1: the orientation score (Eq. 11), the
/// leg corrections, a solve of the legs, the neck and arm corrections, and a
/// solve of the upper body with the hips fixed, warm-started from the previous
/// frame. The two graphs are built once; a frame only updates their
/// observations, so the steady state allocates nothing.
#[derive(Debug)]
pub struct Lifter {
    camera: Camera,
    params: Params,
    lengths: [f64; NUM_BONES],
    legs: Stage,
    upper: Stage,
    previous: Option<Pose3>,
    /// The pose before `previous`, for the velocity of the warm start.
    before: Option<Pose3>,
    frames: usize,
    first_depth: Option<f64>,
    /// The depth the Waist is held at and initialized to (`supposed_depth_m`
    /// unless [`Lifter::set_depth`] moved it).
    depth_m: f64,
    last: Option<Frame>,
    /// The previous frame's 2D, after swap correction (swap and jump checks).
    previous_input: Option<Pose2>,
    /// The 2D of the frame before `previous_input`, for the swap check's prediction.
    before_input: Option<Pose2>,
    /// Per chain (arms, legs), frames in a row whose labels were swapped back.
    swap_runs: [u32; 2],
    solver: graphopt::Params,
    /// Only Steps 4-5: the upper body is neither corrected nor solved, and a
    /// frame's reprojection counts the leg joints ([`Lifter::legs_only`]).
    legs_only: bool,
}

impl Lifter {
    /// A lifter for bone lengths `lengths_m` (metres at the supposed depth, e.g.
    /// from [`crate::spine_length_at_depth`] and [`crate::bone_lengths`]).
    ///
    /// # Errors
    ///
    /// [`Error::BadParameter`] for invalid parameters or a bone length that is not
    /// positive.
    pub fn new(camera: Camera, lengths_m: [f64; NUM_BONES], params: Params) -> Result<Self, Error> {
        params.validate()?;
        if lengths_m.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(Error::BadParameter {
                name: "lengths_m",
                message: "every bone length must be positive".into(),
            });
        }
        let reprojection_weight = Self::reprojection_weight(&camera, &params);
        let legs = Self::leg_stage(&camera, &lengths_m, &params, reprojection_weight)?;
        let upper = Self::upper_stage(&camera, &lengths_m, &params, reprojection_weight)?;
        let solver = graphopt::Params {
            max_iterations: params.max_iterations,
            rel_cost_tol: params.solver_rel_tol,
            // The lifter's edges have finite Jacobians wherever their residuals
            // are, and a solve that fails is retried from a fresh start, so
            // the step a solve stops at is not linearized only to check them:
            // a third of the linearizations on clean 2D (docs/benchmarks.md).
            check_final_jacobians: false,
            rejection_curvature: params.solver_rejection_curvature,
            ..graphopt::Params::default()
        };
        let depth_m = params.supposed_depth_m;
        Ok(Self {
            camera,
            params,
            lengths: lengths_m,
            legs,
            upper,
            previous: None,
            before: None,
            frames: 0,
            first_depth: None,
            depth_m,
            last: None,
            previous_input: None,
            before_input: None,
            swap_runs: [0; 2],
            solver,
            legs_only: false,
        })
    }

    /// This lifter solving only the legs (the Waist, hips, knees and ankles)
    /// of each frame, as a full lifter would, the upper body left where it was
    /// initialized: for a pass that needs only the legs, at about half the
    /// cost ([`crate::reach_legs`]). The legs are a full lifter's but for
    /// two things that look past them: the leg rule's body front (Step 4) takes
    /// a Neck that was never solved, and a retry
    /// ([`Params::retry_reprojection_px`]) is judged on the leg joints alone;
    /// the warm starts carry the differences on.
    pub(crate) fn legs_only(mut self) -> Self {
        self.legs_only = true;
        self
    }

    /// Starts the next frame from `pose` instead of the previous result (or,
    /// with `None`, from a fresh initialization), e.g. a known first pose.
    pub fn seed(&mut self, pose: Option<Pose3>) {
        self.previous = pose;
        self.before = None;
    }

    /// Holds the Waist of the next frames at `depth_m` (and initializes it
    /// there) instead of the supposed depth: a clip whose person moves towards
    /// or away from the camera, at the scale of the bone lengths. A depth that
    /// is not a positive number is ignored.
    pub fn set_depth(&mut self, depth_m: f64) {
        if depth_m.is_finite() && depth_m > 0.0 {
            self.depth_m = depth_m;
        }
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The bone lengths, metres.
    pub fn lengths(&self) -> &[f64; NUM_BONES] {
        &self.lengths
    }

    /// The reprojection edges' weight: `terms.reprojection` on the pixel
    /// residual scaled to metres at the supposed depth, `(d_s / f)^2`.
    pub(crate) fn reprojection_weight(camera: &Camera, p: &Params) -> f64 {
        let f = 0.5 * (camera.intrinsics().fx() + camera.intrinsics().fy());
        p.terms.reprojection * (p.supposed_depth_m / f).powi(2)
    }

    /// A Cauchy kernel at `fraction` of the spine on each edge of
    /// `reprojection`; none when `fraction` is 0. The kernel acts on the
    /// weighted residual, whose square root is the residual in metres at the
    /// supposed depth times sqrt(terms.reprojection), and the spine is in
    /// those metres too.
    pub(crate) fn set_cauchy(
        graph: &mut Graph,
        reprojection: &[Option<EdgeId>; NUM_JOINTS],
        fraction: f64,
        spine: f64,
        p: &Params,
    ) {
        if fraction > 0.0 {
            let delta = fraction * spine * p.terms.reprojection.sqrt();
            for id in reprojection.iter().flatten() {
                graph.set_kernel(*id, Some(graphopt::Kernel::Cauchy { delta }));
            }
        }
    }

    pub(crate) fn add_joints(
        graph: &mut Graph,
        joints: &[Joint],
        vertex: &mut [Option<VertexId>; NUM_JOINTS],
    ) {
        for &j in joints {
            vertex[j.index()] = Some(graph.add_vertex(Vector3::new(0.0, 0.0, 1.0)));
        }
    }

    pub(crate) fn add_bones(
        graph: &mut Graph,
        vertex: &[Option<VertexId>; NUM_JOINTS],
        lengths: &[f64; NUM_BONES],
        bones: &[Joint],
        p: &Params,
    ) -> Result<(), Error> {
        for &child in bones {
            let (Some(bone), Some(parent)) = (child.bone(), child.parent()) else { continue };
            if let (Some(a), Some(b)) = (vertex[child.index()], vertex[parent.index()]) {
                let mut e = BoneLength::new(a, b, lengths[bone.index()], p.terms.bone_length);
                e.second_order = p.solver_bone_curvature;
                graph.add_edge(e)?;
            }
        }
        Ok(())
    }

    pub(crate) fn add_reprojections(
        graph: &mut Graph,
        stage_vertex: &[Option<VertexId>; NUM_JOINTS],
        joints: &[Joint],
        camera: &Camera,
        weight: f64,
    ) -> Result<[Option<EdgeId>; NUM_JOINTS], Error> {
        let mut out = [None; NUM_JOINTS];
        for &j in joints {
            if let Some(v) = stage_vertex[j.index()] {
                out[j.index()] = Some(graph.add_edge(Reprojection::new(v, *camera, None, weight))?);
            }
        }
        Ok(out)
    }

    /// A stage over `joints`, the first `fixed` of them fixed: vertices, a
    /// reprojection edge and the parent bone of every free joint, then the
    /// stage's own edges from `extra`, which returns the depth-order edges and
    /// the Waist prior, if any.
    fn stage(
        camera: &Camera,
        lengths: &[f64; NUM_BONES],
        p: &Params,
        wr: f64,
        joints: &'static [Joint],
        fixed: usize,
        extra: impl FnOnce(&mut Graph, &dyn Fn(Joint) -> VertexId) -> Result<Extra, Error>,
    ) -> Result<Stage, Error> {
        let mut graph = Graph::new();
        let mut vertex = [None; NUM_JOINTS];
        Self::add_joints(&mut graph, joints, &mut vertex);
        for j in &joints[..fixed] {
            if let Some(id) = vertex[j.index()] {
                graph.set_fixed(id, true);
            }
        }
        let free = &joints[fixed..];
        let reprojection = Self::add_reprojections(&mut graph, &vertex, free, camera, wr)?;
        let spine = lengths[skeleton::Bone::SPINE.index()];
        Self::set_cauchy(&mut graph, &reprojection, p.terms.reprojection_cauchy_spine, spine, p);
        // The Waist has no parent bone; every other free joint has one.
        Self::add_bones(&mut graph, &vertex, lengths, free, p)?;
        let v = |j: Joint| vertex[j.index()].unwrap_or(VertexId::from_index(0));
        let Extra { depth_orders, waist_prior, deeper_below, lateral, square } =
            extra(&mut graph, &v)?;
        let workspace = Workspace::new(&graph, LinearSolver::Auto)?;
        Ok(Stage {
            graph,
            workspace,
            joints,
            vertex,
            reprojection,
            depth_orders,
            waist_prior,
            deeper_below,
            lateral,
            square,
            accepted_lambda: None,
        })
    }

    /// For each of `joints`, with a positive `weight`, the depth-order loss
    /// `S2(r (z_joint - z_parent))` whose `r` [`Lifter::solve`] sets from the 2D:
    /// a joint lower in the image than its parent is pushed to lie deeper.
    fn deeper_below(
        graph: &mut Graph,
        v: &dyn Fn(Joint) -> VertexId,
        p: &Params,
        joints: [Joint; 2],
        weight: f64,
    ) -> Result<Vec<(EdgeId, Joint, Joint)>, Error> {
        let mut out = Vec::new();
        if weight <= 0.0 {
            return Ok(out);
        }
        for j in joints {
            let Some(parent) = j.parent() else { continue };
            let e = DepthOrder::new(v(j), v(parent), 0.0, depth_order_loss(p), weight);
            out.push((graph.add_edge(e)?, j, parent));
        }
        Ok(out)
    }

    fn leg_stage(
        camera: &Camera,
        lengths: &[f64; NUM_BONES],
        p: &Params,
        wr: f64,
    ) -> Result<Stage, Error> {
        Self::stage(camera, lengths, p, wr, &LEG_JOINTS, 0, |graph, v| {
            let mut o2 = DepthOrder::lower_body(v(Joint::LeftHip), v(Joint::RightHip), 0.0);
            o2.weight = p.terms.orientation;
            o2.loss = depth_order_loss(p);
            let depth_orders = vec![graph.add_edge(o2)?];
            for (knee, hip, other) in [
                (Joint::LeftKnee, Joint::LeftHip, Joint::RightHip),
                (Joint::RightKnee, Joint::RightHip, Joint::LeftHip),
            ] {
                let mut e = LegSuppression::new(v(knee), v(hip), v(other));
                e.weight = p.terms.leg_suppression;
                graph.add_edge(e)?;
            }
            let waist_prior = graph.add_edge(DepthPrior {
                vertex: [v(Joint::Waist)],
                target: p.supposed_depth_m,
                weight: p.terms.waist_depth,
            })?;
            let deeper_below = Self::deeper_below(
                graph,
                v,
                p,
                [Joint::LeftKnee, Joint::RightKnee],
                p.terms.knee_deeper,
            )?;
            Ok(Extra {
                depth_orders,
                waist_prior: Some(waist_prior),
                deeper_below,
                lateral: Vec::new(),
                square: None,
            })
        })
    }

    fn upper_stage(
        camera: &Camera,
        lengths: &[f64; NUM_BONES],
        p: &Params,
        wr: f64,
    ) -> Result<Stage, Error> {
        Self::stage(camera, lengths, p, wr, &UPPER_JOINTS, UPPER_FIXED, |graph, v| {
            let t = &p.terms;
            let edges = [
                (
                    DepthOrder::upper_body(v(Joint::LeftShoulder), v(Joint::RightShoulder), 0.0),
                    t.orientation,
                ),
                (
                    DepthOrder::left_arm(v(Joint::LeftElbow), v(Joint::LeftShoulder), 0.0),
                    t.arm_suppression,
                ),
                (
                    DepthOrder::right_arm(v(Joint::RightShoulder), v(Joint::RightElbow), 0.0),
                    t.arm_suppression,
                ),
            ];
            let mut depth_orders = Vec::new();
            for (mut e, w) in edges {
                e.weight = w;
                e.loss = depth_order_loss(p);
                depth_orders.push(graph.add_edge(e)?);
            }
            let mut a = ShoulderHipParallel::new(
                v(Joint::LeftShoulder),
                v(Joint::RightShoulder),
                v(Joint::LeftHip),
                v(Joint::RightHip),
            );
            a.weight = t.shoulder_hip;
            graph.add_edge(a)?;
            let deeper_below = Self::deeper_below(
                graph,
                v,
                p,
                [Joint::LeftElbow, Joint::RightElbow],
                t.elbow_deeper,
            )?;
            let mut lateral = Vec::new();
            if t.elbow_lateral > 0.0 {
                for (elbow, shoulder, sign) in [
                    (Joint::LeftElbow, Joint::LeftShoulder, 1.0),
                    (Joint::RightElbow, Joint::RightShoulder, -1.0),
                ] {
                    let (e, s) = (v(elbow), v(shoulder));
                    let loss = depth_order_loss(p);
                    let edge = AxisOrder::new(e, s, Vector3::zeros(), loss, t.elbow_lateral);
                    lateral.push((graph.add_edge(edge)?, sign));
                }
            }
            let square = if t.spine_square > 0.0 {
                let loss = depth_order_loss(p);
                let (n, w) = (v(Joint::Neck), v(Joint::Waist));
                let edge = SquareToAxis::new(n, w, Vector3::zeros(), loss, t.spine_square);
                Some(graph.add_edge(edge)?)
            } else {
                None
            };
            Ok(Extra { depth_orders, waist_prior: None, deeper_below, lateral, square })
        })
    }

    /// Lifts one 2D frame.
    ///
    /// Before solving, left/right label swaps are undone and a 2D jump starts
    /// the frame afresh; after a warm-started solve that reprojects badly the
    /// frame is solved again from a fresh start (docs/reliability.md). A frame
    /// whose solve fails numerically from both starts is a gap with
    /// `diagnostics.failed`; the lifter goes on with the next frame. A pose
    /// is never returned with a non-finite coordinate.
    ///
    /// # Errors
    ///
    /// None at present: numerical failures become gaps. The `Result` is kept
    /// so that a failure the lifter cannot absorb can be reported.
    pub fn lift(&mut self, frame: &Pose2) -> Result<Frame, Error> {
        let index = self.frames;
        self.frames += 1;
        if frame.detected() < self.params.min_joints {
            return Ok(self.gap(Diagnostics { gap: true, ..Diagnostics::default() }));
        }
        if !index.is_multiple_of(self.params.interval)
            && let Some(last) = self.last.filter(|l| l.pose.is_some())
        {
            let mut out = last;
            out.diagnostics.solved = false;
            return Ok(out);
        }
        let mut frame = *frame;
        let mut d = Diagnostics { solved: true, ..Diagnostics::default() };
        if let (Some(previous), Some(torso)) =
            (self.previous_input, crate::robust::torso_px(&frame))
        {
            // A jump first: after one, the previous frame says nothing about labels.
            if let Some(limit) = self.params.jump_reinit
                && crate::robust::jump(&frame, &previous, torso).is_some_and(|j| j > limit)
            {
                d.jump = true;
                self.previous = None;
                self.before = None;
                self.swap_runs = [0; 2];
            } else if self.params.swap_correction {
                // Judged against where the joints were heading: a constant-
                // velocity prediction from the two frames before, so that limbs
                // legitimately passing each other (legs mid-stride at 10 Hz)
                // are not taken for a swap.
                let reference = match self.before_input {
                    Some(b) => crate::robust::predict(&previous, &b),
                    None => previous,
                };
                d.swaps =
                    crate::robust::undo_swaps(&mut frame, &reference, torso, &mut self.swap_runs);
            }
        }
        self.before_input = if d.jump { None } else { self.previous_input };
        self.previous_input = Some(frame);
        // Depth regime, from the torso's 2D size (Eq. 5).
        if let Some(size) = self.torso_size(&frame) {
            let depth = self.lengths[0] / size;
            let first = *self.first_depth.get_or_insert(depth);
            d.depth_change_m = depth - first;
        }
        d.in_regime = d.depth_change_m.abs() < self.params.depth_threshold_m;

        // Step 3: orientation.
        let r = orientation_score(&frame, &OrientationWeights::default()).unwrap_or(0.0);
        d.orientation = r;

        // Step 2 (or warm start).
        let warm = match (self.previous, self.before) {
            (Some(p), Some(b)) => {
                let k = match self.params.causal {
                    true => self.params.stream_velocity_warm_start,
                    false => self.params.velocity_warm_start,
                };
                Some(Pose3 {
                    positions_m: std::array::from_fn(|j| {
                        p.positions_m[j] + (p.positions_m[j] - b.positions_m[j]) * k
                    }),
                })
            }
            (Some(p), None) => Some(p),
            (None, _) => None,
        };
        // A warm start, and a fresh one when there is none, it fails, or it
        // reprojects badly.
        let mut solved = warm.map(|start| self.solve_frame(&frame, r, start));
        let retry = match &solved {
            None | Some(Err(_)) => true,
            Some(Ok((_, s))) => {
                self.params.retry_reprojection_px.is_some_and(|limit| s.median_px > limit)
            }
        };
        if retry {
            d.retried = warm.is_some();
            let fresh = self.initial_pose(&frame, r);
            let again = self.solve_frame(&frame, r, fresh);
            let better = match (&solved, &again) {
                (_, Err(_)) => false,
                (None | Some(Err(_)), Ok(_)) => true,
                (Some(Ok((_, a))), Ok((_, b))) => b.median_px < a.median_px,
            };
            if better {
                solved = Some(again);
                d.reinitialized = true;
            }
        }
        let Some(Ok((pose, s))) = solved else {
            return Ok(self.gap(Diagnostics { gap: true, failed: true, ..d }));
        };
        d.corrections = s.corrections;
        d.legs = s.legs;
        d.upper = s.upper;
        d.reprojection_px = s.reprojection_px;
        self.before = if d.reinitialized { None } else { self.previous };
        self.previous = Some(pose);
        // The Head and ankle rules shape the output only: the warm start keeps
        // the solver's joints, so that a flip does not become a velocity.
        let mut pose = pose;
        if self.params.corrections.head_front {
            d.corrections.head = correct_head(&mut pose);
        }
        if self.params.corrections.wrist_in_torso {
            let torso = TorsoBox::default();
            for (k, side) in [Side::Left, Side::Right].into_iter().enumerate() {
                d.corrections.wrists_in_torso[k] =
                    correct_wrist_in_torso(&mut pose, side, &torso).changed();
            }
        }
        if self.params.corrections.wrist_front {
            for (k, side) in [Side::Left, Side::Right].into_iter().enumerate() {
                d.corrections.wrists[k] = correct_wrist(&mut pose, side).changed();
            }
        }
        if self.params.corrections.ankle_deeper {
            for (k, a) in [Joint::LeftAnkle, Joint::RightAnkle].into_iter().enumerate() {
                d.corrections.ankles[k] = crate::scene::deeper_leaf(&mut pose, a);
            }
        }
        if self.params.exact_bone_lengths {
            crate::scene::exact_lengths(&mut pose, &self.lengths);
        }
        let out = Frame { pose: Some(pose), diagnostics: d };
        self.last = Some(out);
        Ok(out)
    }

    /// A frame without a pose: the next frame starts afresh.
    fn gap(&mut self, diagnostics: Diagnostics) -> Frame {
        self.previous = None;
        self.before = None;
        self.previous_input = None;
        self.before_input = None;
        self.swap_runs = [0; 2];
        let out = Frame { pose: None, diagnostics };
        self.last = Some(out);
        out
    }

    /// Steps 4-7 from `pose`: the corrections and the two solves. Fails if a
    /// solve fails or the result is not finite.
    fn solve_frame(
        &mut self,
        frame: &Pose2,
        r: f64,
        mut pose: Pose3,
    ) -> Result<(Pose3, Solved), Error> {
        let mut corrections = Corrections::default();
        // Step 4: legs.
        let c = &self.params.corrections;
        if c.legs {
            corrections.left_leg = correct_leg(&mut pose, Side::Left, &LegRules::default());
            corrections.right_leg = correct_leg(&mut pose, Side::Right, &LegRules::default());
            corrections.moved[0] = moved(&corrections.left_leg, &pose);
            corrections.moved[1] = moved(&corrections.right_leg, &pose);
        }
        // Step 5: solve the legs.
        let warm = Damping {
            rejection: self.params.solver_warm_damping,
            start: self.params.stream_start_damping.filter(|_| self.params.causal),
        };
        let legs =
            Self::solve(&mut self.legs, &mut pose, frame, r, &self.solver, warm, self.depth_m)?;
        if self.legs_only {
            if LEG_JOINTS.iter().any(|&j| !finite(&pose.get(j))) {
                return Err(Error::BadParameter { name: "pose", message: "not finite".into() });
            }
            let (reprojection_px, median_px) = self.reprojection_px(frame, &pose, &LEG_JOINTS);
            let upper = StageReport::default();
            return Ok((pose, Solved { corrections, legs, upper, reprojection_px, median_px }));
        }
        // Step 6: neck and arms.
        let c = &self.params.corrections;
        if c.neck {
            let rules = NeckRules { margin: c.neck_margin, ..NeckRules::default() };
            corrections.neck = correct_neck(&mut pose, &rules);
            corrections.moved[2] = moved(&corrections.neck, &pose);
        }
        if c.arms {
            corrections.left_arm = correct_arm(&mut pose, Side::Left, &ArmRules::default());
            corrections.right_arm = correct_arm(&mut pose, Side::Right, &ArmRules::default());
            corrections.moved[3] = moved(&corrections.left_arm, &pose);
            corrections.moved[4] = moved(&corrections.right_arm, &pose);
        }
        // Step 7: solve the upper body with the hips fixed.
        let upper =
            Self::solve(&mut self.upper, &mut pose, frame, r, &self.solver, warm, self.depth_m)?;
        if !pose.positions_m.iter().all(finite) {
            return Err(Error::BadParameter { name: "pose", message: "not finite".into() });
        }
        let (reprojection_px, median_px) = self.reprojection_px(frame, &pose, &Joint::ALL);
        Ok((pose, Solved { corrections, legs, upper, reprojection_px, median_px }))
    }

    /// The RMS and the median pixel distance between the detected `joints`
    /// and the pose's projection.
    fn reprojection_px(&self, frame: &Pose2, pose: &Pose3, joints: &[Joint]) -> (f64, f64) {
        let mut errors = [0.0f64; NUM_JOINTS];
        let mut n = 0usize;
        for &j in joints {
            if let Some(k) = frame.get(j) {
                errors[n] = self
                    .camera
                    .project(&pose.get(j))
                    .map_or(f64::INFINITY, |p| (p - k.pixel()).norm());
                n += 1;
            }
        }
        let errors = &mut errors[..n];
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / n.max(1) as f64).sqrt();
        errors.sort_unstable_by(f64::total_cmp);
        let median = match n {
            0 => 0.0,
            _ if n % 2 == 1 => errors[n / 2],
            _ => 0.5 * (errors[n / 2 - 1] + errors[n / 2]),
        };
        (rms, median)
    }

    /// Loads `pose` and `frame` into a stage, solves, and writes the result back.
    fn solve(
        stage: &mut Stage,
        pose: &mut Pose3,
        frame: &Pose2,
        r: f64,
        params: &graphopt::Params,
        warm: Damping,
        depth: f64,
    ) -> Result<StageReport, Error> {
        for &j in stage.joints {
            if let Some(v) = stage.vertex[j.index()]
                && let Some(x) = stage.graph.vertex_mut::<Vector3<f64>>(v)
            {
                *x = pose.get(j).coords;
            }
            if let Some(e) = stage.reprojection[j.index()]
                && let Some(edge) = stage.graph.edge_mut::<Reprojection>(e)
            {
                edge.observed = frame.get(j).map(|k| (k.pixel(), k.confidence()));
            }
        }
        for &e in &stage.depth_orders {
            if let Some(edge) = stage.graph.edge_mut::<DepthOrder>(e) {
                edge.r = r;
            }
        }
        for &(e, joint, parent) in &stage.deeper_below {
            let below = frame
                .get(joint)
                .zip(frame.get(parent))
                .is_some_and(|(c, p)| c.pixel().y > p.pixel().y);
            if let Some(edge) = stage.graph.edge_mut::<DepthOrder>(e) {
                edge.r = if below { 1.0 } else { 0.0 };
            }
        }
        if let Some(e) = stage.waist_prior
            && let Some(edge) = stage.graph.edge_mut::<DepthPrior>(e)
        {
            edge.target = depth;
        }
        if !stage.lateral.is_empty() || stage.square.is_some() {
            // The upper-body solve holds the hips where the legs' solve left
            // them, so their axis is a constant of the solve.
            let hips = pose.get(Joint::LeftHip) - pose.get(Joint::RightHip);
            let left = hips.try_normalize(1e-9).unwrap_or_else(Vector3::zeros);
            for &(e, sign) in &stage.lateral {
                if let Some(edge) = stage.graph.edge_mut::<AxisOrder>(e) {
                    edge.axis = left * sign;
                }
            }
            if let Some(edge) = stage.square.and_then(|e| stage.graph.edge_mut::<SquareToAxis>(e)) {
                edge.axis = left;
            }
        }
        let report = match stage.accepted_lambda {
            Some(l) if warm.rejection.is_some() || warm.start.is_some() => {
                let warm = graphopt::Params {
                    rejection_lambda: warm.rejection.map(|f| f * l),
                    initial_lambda: warm.start.map(|f| f * l),
                    ..params.clone()
                };
                stage.workspace.optimize(&mut stage.graph, &warm)?
            }
            _ => stage.workspace.optimize(&mut stage.graph, params)?,
        };
        if report.accepted_lambda.is_some() {
            stage.accepted_lambda = report.accepted_lambda;
        }
        for &j in stage.joints {
            if let Some(v) = stage.vertex[j.index()]
                && !stage.graph.is_fixed(v)
                && let Some(x) = stage.graph.vertex::<Vector3<f64>>(v)
            {
                pose.positions_m[j.index()] = Point3::from(*x);
            }
        }
        Ok(StageReport {
            cost: report.final_chi2,
            iterations: report.iterations,
            rejected_steps: report.rejected_steps,
        })
    }

    /// The normalized 2D torso size of Eq. 5 (the spine length at depth 1).
    fn torso_size(&self, frame: &Pose2) -> Option<f64> {
        crate::proportions::torso_size(frame, &self.camera)
    }

    /// Step 2: the initial pose of a sequence (or after a gap).
    ///
    /// With `ray_initialization`, the Waist goes on its ray at the supposed
    /// depth and every other joint, parent first, on its own ray at its bone
    /// length from its parent: of the two solutions, the hips and shoulders take
    /// the one the orientation score asks for (left deeper when `r > 0`), and
    /// every other joint the deeper one if it is lower in the image than its
    /// parent, else the nearer (a camera at or above chest height); the
    /// corrections then revisit the limbs. Without
    /// it, the paper's planar back-projection at the supposed depth.
    fn initial_pose(&self, frame: &Pose2, r: f64) -> Pose3 {
        let d = self.depth_m;
        let ray = |j: Joint| frame.get(j).and_then(|k| self.camera.back_project(&k.pixel()).ok());
        let mut p = [Point3::new(0.0, 0.0, d); NUM_JOINTS];
        let waist_ray = ray(Joint::Waist).or_else(|| Ray::through(&Point3::new(0.0, 0.0, 1.0)));
        if let Some(w) = waist_ray {
            p[0] = w.at(d / w.direction.z.max(1e-6));
        }
        for j in &Joint::ALL[1..] {
            let (Some(parent), Some(bone)) = (j.parent(), j.bone()) else { continue };
            let base = p[parent.index()];
            let length = self.lengths[bone.index()];
            let Some(ray) = ray(*j) else {
                // Undetected: hang below the parent; the bones and priors place it.
                p[j.index()] = base + Vector3::new(0.0, length, 0.0);
                continue;
            };
            if !self.params.ray_initialization {
                p[j.index()] = ray.at(d / ray.direction.z.max(1e-6));
                continue;
            }
            let below = frame
                .get(*j)
                .zip(frame.get(parent))
                .is_some_and(|(c, p)| c.pixel().y > p.pixel().y);
            let deeper = match j {
                Joint::LeftHip | Joint::LeftShoulder => r > 0.0,
                Joint::RightHip | Joint::RightShoulder => r < 0.0,
                // A camera at or above chest height sees what is lower in the
                // image farther away (docs/pipeline.md).
                _ => below,
            };
            let t = match ray.sphere_intersections(&base, length) {
                Intersections::Two(near, far) => {
                    if deeper {
                        far
                    } else {
                        near
                    }
                }
                Intersections::One(t) => t,
                // The ray passes farther than the bone: the closest point.
                Intersections::None => ray.direction.dot(&base.coords).max(1e-3),
            };
            p[j.index()] = ray.at(t);
        }
        Pose3 { positions_m: p }
    }
}

#[cfg(test)]
mod tests {
    use camera::{Camera, Intrinsics};

    use super::*;

    /// The pinhole camera the tests' synthetic walk is seen by.
    fn camera() -> Camera {
        Camera::pinhole(Intrinsics::new(1145.0, 1144.0, 500.0, 500.0, 1000, 1000).unwrap())
    }

    /// Lifts the synthetic walk with a full and a legs-only lifter, checking
    /// that only the full one solves an upper body: per frame, the largest
    /// distance between the two's leg joints.
    fn legs_apart(params: Params) -> Vec<f64> {
        let camera = camera();
        let lengths = crate::synthetic::LENGTHS_M;
        let mut full = Lifter::new(camera, lengths, params.clone()).unwrap();
        let mut legs = Lifter::new(camera, lengths, params).unwrap().legs_only();
        crate::synthetic::motion(200, 5.0)
            .iter()
            .map(|pose| {
                let frame = crate::observe(&camera, &pose.positions_m);
                let (a, b) = (full.lift(&frame).unwrap(), legs.lift(&frame).unwrap());
                let (Some(pa), Some(pb)) = (a.pose, b.pose) else { panic!("a gap in the walk") };
                assert!(a.diagnostics.upper.iterations > 0);
                assert_eq!(b.diagnostics.upper, StageReport::default());
                LEG_JOINTS.iter().map(|&j| (pa.get(j) - pb.get(j)).norm()).fold(0.0, f64::max)
            })
            .collect()
    }

    /// Without the two things that look past the legs (the leg rule's body
    /// front, which takes the Neck from the previous frame, and the retry,
    /// judged on other joints), a legs-only lifter lifts exactly a full
    /// lifter's legs, and does not solve the upper body.
    #[test]
    fn legs_only_lifts_the_same_legs() {
        let mut params = Params { retry_reprojection_px: None, ..Params::default() };
        params.corrections.legs = false;
        let apart = legs_apart(params);
        assert!(apart.iter().all(|&d| d == 0.0), "legs apart by up to {:?} m", apart);
    }

    /// With the defaults the leg rule sees a Neck that was never solved, and
    /// the warm starts carry each small difference on, the more so as each
    /// solve stops early (`solver_rel_tol`): on this walk the legs agree to
    /// 3.2 mm at the median and 2.5 cm in 90 % of the frames (at a tolerance
    /// of 1e-3, 0.01 mm and 9 mm in 95 %).
    #[test]
    fn legs_only_lifts_about_the_same_legs_by_default() {
        let mut apart = legs_apart(Params::default());
        let n = apart.len();
        apart.sort_by(f64::total_cmp);
        assert!(apart[n / 2] < 0.005, "{:?}", &apart[n / 2..]);
        assert!(apart[n * 9 / 10] < 0.03, "{:?}", &apart[n * 9 / 10..]);
        let mut tight = legs_apart(Params { solver_rel_tol: 1e-3, ..Params::default() });
        tight.sort_by(f64::total_cmp);
        assert!(tight[n / 2] < 1e-4 && tight[n * 95 / 100] < 0.02, "{:?}", &tight[n / 2..]);
    }

    /// The synthetic walk (200 frames at 5 m) lifted with `params`: its
    /// rejected LM steps summed over both stages, and its mean root-relative
    /// joint error, metres.
    fn walk_lifted(params: Params) -> (usize, f64) {
        let camera = camera();
        let walk = crate::synthetic::motion(200, 5.0);
        let mut lifter = Lifter::new(camera, crate::synthetic::LENGTHS_M, params).unwrap();
        let frames: Vec<Frame> = walk
            .iter()
            .map(|pose| lifter.lift(&crate::observe(&camera, &pose.positions_m)).unwrap())
            .collect();
        let stages = frames.iter().map(|f| [f.diagnostics.legs, f.diagnostics.upper]);
        let rejected = stages.flatten().map(|s| s.rejected_steps).sum();
        let per_frame = frames.iter().zip(&walk).map(|(f, truth)| {
            let Some(pose) = f.pose else { panic!("a gap in the walk") };
            let (root, true_root) = (pose.get(Joint::Waist), truth.get(Joint::Waist));
            let joints = Joint::ALL.iter();
            let sum: f64 =
                joints.map(|&j| ((pose.get(j) - root) - (truth.get(j) - true_root)).norm()).sum();
            sum / NUM_JOINTS as f64
        });
        let error_m = per_frame.sum::<f64>() / frames.len() as f64;
        (rejected, error_m)
    }

    /// `solver_warm_damping` spares rejected LM steps on the synthetic walk
    /// (1 322 cold, 666 warm, with Nielsen's rule alone after a rejection),
    /// and the walk is lifted about as well: its mean root-relative joint
    /// error is 46.9 mm cold and 47.7 warm. The poses are not the
    /// same: the damping decides where a solve that starts near the meeting
    /// point of a bone's two depth solutions ends up.
    #[test]
    fn warm_damping_spares_rejected_steps() {
        // Nielsen's rule alone after a rejection, as when this was measured.
        let nielsen = Params { solver_rejection_curvature: 0.0, ..Params::default() };
        let (r_cold, e_cold) = walk_lifted(Params { solver_warm_damping: None, ..nielsen.clone() });
        let (r_warm, e_warm) = walk_lifted(Params { solver_warm_damping: Some(0.25), ..nielsen });
        assert!(r_warm * 5 < r_cold * 4, "rejected steps: {r_cold} cold, {r_warm} warm");
        assert!(e_warm < 1.05 * e_cold, "error: {e_cold} m cold, {e_warm} m warm");
    }

    /// `stream_start_damping` spares a stream's rejected LM steps on the
    /// synthetic walk (318 without, 199 with), which it lifts about as well
    /// (mean root-relative joint error 46.4 and 45.9 mm); a whole clip's lifter
    /// (`causal` off) does not use it.
    #[test]
    fn a_stream_starts_damped() {
        let stream = Params::streaming();
        assert!(stream.stream_start_damping.is_some());
        let (r_off, e_off) = walk_lifted(Params { stream_start_damping: None, ..stream.clone() });
        let (r_on, e_on) = walk_lifted(stream.clone());
        assert!(r_on * 5 < r_off * 4, "rejected steps: {r_off} off, {r_on} on");
        assert!(e_on < 1.05 * e_off, "error: {e_off} m off, {e_on} m on");
        let clip = Params { causal: false, ..stream };
        let off = Params { stream_start_damping: None, ..clip.clone() };
        assert_eq!(walk_lifted(clip), walk_lifted(off));
        assert_eq!(Params::paper().stream_start_damping, None);
        for f in [0.0, -1.0, f64::NAN] {
            let bad = Params { stream_start_damping: Some(f), ..Params::default() };
            assert!(bad.validate().is_err(), "{f} accepted");
        }
    }

    /// `solver_rejection_curvature` spares rejected LM steps on the synthetic
    /// walk (666 with Nielsen's rule alone, 305 with the default 0.3), and the
    /// walk is lifted about as well (47.7 and 48.6 mm: the damping decides
    /// which depth solution a solve near a meeting point ends on).
    #[test]
    fn rejection_curvature_spares_rejected_steps() {
        let (r_off, e_off) =
            walk_lifted(Params { solver_rejection_curvature: 0.0, ..Params::default() });
        let (r_on, e_on) = walk_lifted(Params::default());
        assert!(r_on * 2 < r_off, "rejected steps: {r_off} without, {r_on} with");
        assert!(e_on < 1.03 * e_off, "error: {e_off} m without, {e_on} m with");
    }

    /// `solver_bone_curvature` spares rejected LM steps on the synthetic walk
    /// (666 without it, 441 with it, with Nielsen's rule alone after a
    /// rejection), and the walk is lifted as well (47.7 and 46.2 mm).
    #[test]
    fn bone_curvature_spares_rejected_steps() {
        let nielsen = Params { solver_rejection_curvature: 0.0, ..Params::default() };
        let (r_off, e_off) = walk_lifted(nielsen.clone());
        let (r_on, e_on) = walk_lifted(Params { solver_bone_curvature: true, ..nielsen });
        assert!(r_on * 3 < r_off * 2, "rejected steps: {r_off} without, {r_on} with");
        assert!(e_on < 1.02 * e_off, "error: {e_off} m without, {e_on} m with");
    }
}
