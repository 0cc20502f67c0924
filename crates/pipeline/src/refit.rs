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
use constraints::{BoneLength, JointVertex, Reprojection};
use graphopt::{
    Derivatives, Edge, EdgeId, Graph, Information, Jacobians, LinearSolver, VertexId, Vertices,
    Workspace,
};
use nalgebra::{Matrix3, Vector3};
use skeleton::{Bone, Joint, NUM_BONES, NUM_JOINTS, Pose2};

use crate::lifter::Frame;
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
/// and the 14 bones, built once per clip.
struct FrameGraph {
    graph: Graph,
    workspace: Workspace,
    vertex: [VertexId; NUM_JOINTS],
    reprojection: [EdgeId; NUM_JOINTS],
    anchor: [EdgeId; NUM_JOINTS],
}

impl FrameGraph {
    fn new(
        camera: &Camera,
        lengths: &[f64; NUM_BONES],
        params: &Params,
        anchor: f64,
    ) -> Result<Self, graphopt::Error> {
        let f = 0.5 * (camera.intrinsics().fx() + camera.intrinsics().fy());
        let wr = params.terms.reprojection * (params.supposed_depth_m / f).powi(2);
        let spine = lengths[Bone::SPINE.index()];
        let delta = params.refit_cauchy_spine * spine * params.terms.reprojection.sqrt();
        let mut graph = Graph::new();
        let vertex = Joint::ALL.map(|_| graph.add_vertex(Vector3::new(0.0, 0.0, 1.0)));
        let mut reprojection = [EdgeId::from_index(0); NUM_JOINTS];
        let mut anchors = [EdgeId::from_index(0); NUM_JOINTS];
        for j in Joint::ALL {
            let v = vertex[j.index()];
            let e = graph.add_edge(Reprojection::new(v, *camera, None, wr))?;
            if delta > 0.0 {
                graph.set_kernel(e, Some(graphopt::Kernel::Cauchy { delta }));
            }
            reprojection[j.index()] = e;
            anchors[j.index()] =
                graph.add_edge(Anchor { vertex: [v], target: Vector3::zeros(), weight: anchor })?;
            if let (Some(bone), Some(parent)) = (j.bone(), j.parent()) {
                let mut b = BoneLength::new(
                    v,
                    vertex[parent.index()],
                    lengths[bone.index()],
                    params.terms.bone_length,
                );
                b.second_order = params.solver_bone_curvature;
                graph.add_edge(b)?;
            }
        }
        let workspace = Workspace::new(&graph, LinearSolver::Auto)?;
        Ok(Self { graph, workspace, vertex, reprojection, anchor: anchors })
    }

    /// Refits `frame`'s pose to `keypoints`; a failed solve keeps the pose.
    fn refit(&mut self, frame: &mut Frame, keypoints: &Pose2, solver: &graphopt::Params) {
        let Some(pose) = frame.pose.as_mut() else { return };
        for j in Joint::ALL {
            let at = pose.get(j).coords;
            if let Some(x) = self.graph.vertex_mut::<JointVertex>(self.vertex[j.index()]) {
                *x = at;
            }
            if let Some(e) = self.graph.edge_mut::<Reprojection>(self.reprojection[j.index()]) {
                e.observed = keypoints.get(j).map(|k| (k.pixel(), k.confidence()));
            }
            if let Some(e) = self.graph.edge_mut::<Anchor>(self.anchor[j.index()]) {
                e.target = at;
            }
        }
        if self.workspace.optimize(&mut self.graph, solver).is_err() {
            return;
        }
        let solved = Joint::ALL.map(|j| self.graph.vertex::<JointVertex>(self.vertex[j.index()]));
        if solved.iter().all(|p| p.is_some_and(|p| p.iter().all(|x| x.is_finite()))) {
            for (j, p) in solved.iter().enumerate() {
                if let Some(p) = p {
                    pose.positions_m[j] = (**p).into();
                }
            }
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
/// ([`crate::scene::exact_lengths`]). A clip whose frame graph cannot be
/// built (it always can: fifteen joints and their edges) is left as it is.
pub fn refit_clip(
    frames: &mut [Frame],
    keypoints: &[Pose2],
    camera: &Camera,
    lengths: &[f64; NUM_BONES],
    params: &Params,
    noise_px: Option<f64>,
) {
    let Some(anchor) = anchor_weight(params, noise_px) else { return };
    if frames.iter().all(|f| f.pose.is_none()) {
        return;
    }
    let Ok(mut g) = FrameGraph::new(camera, lengths, params, anchor) else { return };
    let solver = graphopt::Params {
        max_iterations: REFIT_ITERATIONS,
        rel_cost_tol: params.solver_rel_tol,
        check_final_jacobians: false,
        ..graphopt::Params::default()
    };
    for (frame, kp) in frames.iter_mut().zip(keypoints) {
        g.refit(frame, kp, &solver);
        if params.exact_bone_lengths
            && let Some(pose) = frame.pose.as_mut()
        {
            crate::scene::exact_lengths(pose, lengths);
        }
    }
}
