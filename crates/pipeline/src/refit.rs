//! The whole-clip refit (not in the paper; docs/pipeline.md): after the
//! whole-clip smoothing, each frame's joints are fitted once more to their
//! keypoints, held near the smoothed pose by a weak anchor and to their bones.
//!
//! The smoothing averages each joint over its window, so a smoothed joint no
//! longer projects onto its keypoint: on clean 2D that is a blur of the
//! motion and nothing else. The refit pulls each joint back towards its ray
//! (reprojection, the lifter's Cauchy kernel at a tighter scale), its bones
//! to their lengths, and everything towards the smoothed pose (the anchor),
//! which keeps every joint on the depth branch the smoothed clip chose. The
//! noisier the 2D, the less its keypoints can be trusted, so the anchor's
//! weight grows with the clip's measured keypoint noise
//! ([`crate::scene::keypoint_noise_px`]): `anchor (1 + (noise / noise_px)^2)`.

use camera::Camera;
use constraints::{JointVertex, Reprojection};
use graphopt::{
    Derivatives, Edge, EdgeId, Graph, Information, Jacobians, LinearSolver, VertexId, Vertices,
    Workspace,
};
use nalgebra::{Matrix3, Vector3};
use skeleton::{Bone, Joint, NUM_BONES, NUM_JOINTS, Pose2};

use crate::error::Error;
use crate::lifter::{Frame, Lifter};
use crate::params::Params;

/// LM iterations per frame: the smoothed pose is close to the refit one. On
/// ground truth (`--quick`) one iteration gave 65.30 mm, two 65.10, three
/// 65.06, at 1.6 times the time of two (docs/pipeline.md).
pub const REFIT_ITERATIONS: usize = 2;

/// `e = p - target`, metres: holds a joint near the smoothed pose.
#[derive(Clone, Debug)]
struct Anchor {
    vertex: [VertexId; 1],
    target: Vector3<f64>,
    weight: f64,
}

impl Edge for Anchor {
    fn dim(&self) -> usize {
        3
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertex
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let e = *v.get::<JointVertex>(self.vertex[0]) - self.target;
        out.copy_from_slice(e.as_slice());
    }
    fn jacobians(&self, _: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        jac.set(0, &Matrix3::identity());
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(self.weight)
    }
}

/// The anchor's weight for a clip whose keypoints have `noise_px` of noise
/// ([`Params::refit_anchor`], [`Params::refit_noise_px`]); `None` when the
/// refit is off.
pub fn anchor_weight(params: &Params, noise_px: Option<f64>) -> Option<f64> {
    let a = params.refit_anchor?;
    let j = noise_px.unwrap_or(0.0) / params.refit_noise_px;
    Some(a * (1.0 + j * j) * params.terms.reprojection)
}

/// One frame's graph: the 15 joints, each with its reprojection and anchor,
/// and the 14 bones, built once per clip with the lifter's own edges and
/// weights.
struct FrameGraph {
    graph: Graph,
    workspace: Workspace,
    vertex: [Option<VertexId>; NUM_JOINTS],
    reprojection: [Option<EdgeId>; NUM_JOINTS],
    anchor: [Option<EdgeId>; NUM_JOINTS],
}

impl FrameGraph {
    fn new(
        camera: &Camera,
        lengths: &[f64; NUM_BONES],
        params: &Params,
        anchor: f64,
    ) -> Result<Self, Error> {
        let wr = Lifter::reprojection_weight(camera, params);
        let mut graph = Graph::new();
        let mut vertex = [None; NUM_JOINTS];
        Lifter::add_joints(&mut graph, &Joint::ALL, &mut vertex);
        let reprojection = Lifter::add_reprojections(&mut graph, &vertex, &Joint::ALL, camera, wr)?;
        let spine = lengths[Bone::SPINE.index()];
        Lifter::set_cauchy(&mut graph, &reprojection, params.refit_cauchy_spine, spine, params);
        let mut anchors = [None; NUM_JOINTS];
        for (id, v) in anchors.iter_mut().zip(vertex) {
            if let Some(v) = v {
                let edge = Anchor { vertex: [v], target: Vector3::zeros(), weight: anchor };
                *id = Some(graph.add_edge(edge)?);
            }
        }
        Lifter::add_bones(&mut graph, &vertex, lengths, &Joint::ALL, params)?;
        let workspace = Workspace::new(&graph, LinearSolver::Auto)?;
        Ok(Self { graph, workspace, vertex, reprojection, anchor: anchors })
    }

    /// Refits `frame`'s pose to `keypoints`; a failed solve keeps the pose.
    fn refit(&mut self, frame: &mut Frame, keypoints: &Pose2, solver: &graphopt::Params) {
        let Some(pose) = frame.pose.as_mut() else { return };
        for j in Joint::ALL {
            let at = pose.get(j).coords;
            let i = j.index();
            if let Some(x) = self.vertex[i].and_then(|v| self.graph.vertex_mut::<JointVertex>(v)) {
                *x = at;
            }
            if let Some(e) =
                self.reprojection[i].and_then(|e| self.graph.edge_mut::<Reprojection>(e))
            {
                e.observed = keypoints.get(j).map(|k| (k.pixel(), k.confidence()));
            }
            if let Some(e) = self.anchor[i].and_then(|e| self.graph.edge_mut::<Anchor>(e)) {
                e.target = at;
            }
        }
        if self.workspace.optimize(&mut self.graph, solver).is_err() {
            return;
        }
        let solved = self.vertex.map(|v| v.and_then(|v| self.graph.vertex::<JointVertex>(v)));
        if solved.iter().all(|p| p.is_some_and(|p| p.iter().all(|x| x.is_finite()))) {
            for (j, p) in solved.iter().enumerate() {
                if let Some(p) = p {
                    pose.positions_m[j] = (**p).into();
                }
            }
        }
    }
}

/// [`refit_clip`] one frame at a time: for a stream, each frame as it leaves
/// the fixed-lag smoothing ([`crate::scene::FixedLag`]), with the keypoint
/// noise of its warm-up. Built once; a refit allocates nothing.
pub struct Refitter {
    graph: FrameGraph,
    solver: graphopt::Params,
    lengths: [f64; NUM_BONES],
    exact: bool,
}

impl std::fmt::Debug for Refitter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Refitter").field("lengths", &self.lengths).finish_non_exhaustive()
    }
}

impl Refitter {
    /// A refit through `camera` with the bone lengths `lengths` for 2D with
    /// `noise_px` of keypoint noise ([`crate::scene::keypoint_noise_px`]);
    /// `None` when `params` has no refit ([`Params::refit_anchor`]) or no
    /// smoothing to undo ([`Params::clip_smoothing_s`] 0).
    pub fn new(
        camera: &Camera,
        lengths: &[f64; NUM_BONES],
        params: &Params,
        noise_px: Option<f64>,
    ) -> Option<Self> {
        let anchor = anchor_weight(params, noise_px)?;
        if params.clip_smoothing_s <= 0.0 {
            return None;
        }
        let graph = FrameGraph::new(camera, lengths, params, anchor).ok()?;
        let solver = graphopt::Params {
            max_iterations: REFIT_ITERATIONS,
            rel_cost_tol: params.solver_rel_tol,
            check_final_jacobians: false,
            ..graphopt::Params::default()
        };
        Some(Self { graph, solver, lengths: *lengths, exact: params.exact_bone_lengths })
    }

    /// Refits a smoothed `frame` to its `keypoints`; a failed solve keeps the
    /// pose. With [`Params::exact_bone_lengths`] the bones are then made exact.
    pub fn refit(&mut self, frame: &mut Frame, keypoints: &Pose2) {
        self.graph.refit(frame, keypoints, &self.solver);
        if self.exact
            && let Some(pose) = frame.pose.as_mut()
        {
            crate::scene::exact_lengths(pose, &self.lengths);
        }
    }
}

/// Refits every posed frame of a smoothed whole clip to `keypoints` (the 2D
/// it was lifted from, frame for frame), through `camera`, with the clip's
/// bone lengths `lengths` ([`Params::refit_anchor`]; nothing when that is
/// `None`). `noise_px` is the clip's measured keypoint noise
/// ([`crate::scene::keypoint_noise_px`] of the raw 2D). A frame whose solve
/// fails keeps its pose. The bones are soft in the refit; with
/// [`Params::exact_bone_lengths`] each refit pose then gets them exact
/// ([`crate::scene::exact_lengths`]). The refit undoes the smoothing's blur,
/// so without the smoothing ([`Params::clip_smoothing_s`] 0) it does nothing.
/// A clip whose frame graph cannot be built (it always can: fifteen joints
/// and their edges) is left as it is.
pub fn refit_clip(
    frames: &mut [Frame],
    keypoints: &[Pose2],
    camera: &Camera,
    lengths: &[f64; NUM_BONES],
    params: &Params,
    noise_px: Option<f64>,
) {
    if frames.iter().all(|f| f.pose.is_none()) {
        return;
    }
    let Some(mut r) = Refitter::new(camera, lengths, params, noise_px) else { return };
    for (frame, kp) in frames.iter_mut().zip(keypoints) {
        r.refit(frame, kp);
    }
}
