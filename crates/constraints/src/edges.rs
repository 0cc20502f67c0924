//! The G2O-Pose loss terms (Eqs. 21-27) as graphopt edges on the joints.
//!
//! Every vertex is a joint position, a `nalgebra::Vector3<f64>` in the camera
//! frame (metres). graphopt minimizes `sum e^T Omega e`; the paper writes its
//! costs with a factor 1/2 on the squared terms (Eqs. 22, 23) and none on the
//! softplus terms, so here the squared terms use `e` directly and a softplus
//! cost `S` becomes `e = sqrt(2 S)` ([`Softplus::residual`]): every term is twice
//! the paper's, and the paper's relative weights are kept. Each edge also has a
//! `weight` (its information), 1 in the paper, which the paper never states
//! (docs/constraints.md).

use camera::Camera;
use graphopt::{Derivatives, Edge, Information, Jacobians, VertexId, Vertices};
use nalgebra::{Matrix3, Point2, Point3, Vector3};

use crate::softplus::Softplus;

/// The vertex type of a joint: its position in the camera frame, metres.
pub type JointVertex = Vector3<f64>;

fn point(v: &Vertices<'_>, id: VertexId) -> Vector3<f64> {
    *v.get::<JointVertex>(id)
}

/// `d unit(a - b) . w / d a` = `(I - u u^T) w / |a - b|` for `u = unit(a - b)`.
fn unit_dot_gradient(diff: &Vector3<f64>, w: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let n = diff.norm().max(1e-12);
    let u = diff / n;
    let g = (Matrix3::identity() - u * u.transpose()) * w / n;
    (u, g)
}

/// Reprojection (Eq. 22): `e = project(P) - observed`, pixels, through the
/// camera model (with its distortion), weighted by the keypoint's confidence
/// times `weight`. Without an observation (a missed keypoint) the edge
/// contributes nothing.
///
/// A point at `z < MIN_DEPTH` (behind or at the camera) is projected as if at
/// `MIN_DEPTH`, so the residual stays finite and large and the optimizer backs off.
#[derive(Clone, Debug)]
pub struct Reprojection {
    vertex: [VertexId; 1],
    /// The camera (camera-frame points to pixels).
    pub camera: Camera,
    /// The detected pixel and its confidence, or `None`.
    pub observed: Option<(Point2<f64>, f64)>,
    /// The weight on top of the confidence. Paper: 1.
    pub weight: f64,
}

/// The smallest depth [`Reprojection`] projects at, metres.
pub const MIN_DEPTH: f64 = 1e-3;

impl Reprojection {
    /// A reprojection edge on `joint`.
    pub fn new(
        joint: VertexId,
        camera: Camera,
        observed: Option<(Point2<f64>, f64)>,
        weight: f64,
    ) -> Self {
        Self { vertex: [joint], camera, observed, weight }
    }

    fn clamped(p: &Vector3<f64>) -> (Point3<f64>, bool) {
        if p.z >= MIN_DEPTH {
            (Point3::from(*p), false)
        } else {
            (Point3::new(p.x, p.y, MIN_DEPTH), true)
        }
    }
}

impl Edge for Reprojection {
    fn dim(&self) -> usize {
        2
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertex
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out.fill(0.0);
        if let Some((obs, _)) = self.observed {
            let (p, _) = Self::clamped(&point(v, self.vertex[0]));
            if let Some(px) = self.camera.project(&p) {
                out[0] = px.x - obs.x;
                out[1] = px.y - obs.y;
            }
        }
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        self.residual_and_jacobians(v, &mut [0.0; 2], jac)
    }
    fn residual_and_jacobians(
        &self,
        v: &Vertices<'_>,
        out: &mut [f64],
        jac: &mut Jacobians<'_>,
    ) -> Derivatives {
        out.fill(0.0);
        if let Some((obs, _)) = self.observed {
            let (p, clamped) = Self::clamped(&point(v, self.vertex[0]));
            if let Some((px, mut j)) = self.camera.project_with_jacobian(&p) {
                out[0] = px.x - obs.x;
                out[1] = px.y - obs.y;
                if clamped {
                    j.column_mut(2).fill(0.0);
                }
                jac.set(0, &j);
            }
        }
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(self.observed.map_or(0.0, |(_, c)| c * self.weight))
    }
}

/// Bone length (Eq. 23): `e = |P_k - P_l| - L`, metres.
#[derive(Clone, Debug)]
pub struct BoneLength {
    vertices: [VertexId; 2],
    /// The bone's length `L`, metres.
    pub length: f64,
    /// Paper: 1.
    pub weight: f64,
    /// Gives the optimizer the stretched bone's curvature
    /// ([`Edge::second_order`]): `w max(e, 0) (I - u u^T) / |d|` with `d` the
    /// bone, `u` its direction, `+` on the two joints' own blocks and `-`
    /// between them. Without it Gauss–Newton sees no stiffness across the
    /// bone, so a joint whose bone is held stretched by its keypoint's ray
    /// overshoots along that ray. Default (and the paper's g2o): `false`.
    pub second_order: bool,
}

impl BoneLength {
    /// A bone between two joints.
    pub fn new(a: VertexId, b: VertexId, length: f64, weight: f64) -> Self {
        Self { vertices: [a, b], length, weight, second_order: false }
    }
}

impl Edge for BoneLength {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertices
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out[0] = (point(v, self.vertices[0]) - point(v, self.vertices[1])).norm() - self.length;
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        self.residual_and_jacobians(v, &mut [0.0], jac)
    }
    fn residual_and_jacobians(
        &self,
        v: &Vertices<'_>,
        out: &mut [f64],
        jac: &mut Jacobians<'_>,
    ) -> Derivatives {
        let d = point(v, self.vertices[0]) - point(v, self.vertices[1]);
        let n = d.norm();
        out[0] = n - self.length;
        let u = d / n.max(1e-12);
        jac.vertex_mut(0).copy_from_slice(u.as_slice());
        jac.vertex_mut(1).copy_from_slice((-u).as_slice());
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(self.weight)
    }
    fn provides_second_order(&self) -> bool {
        self.second_order
    }
    fn second_order(
        &self,
        v: &Vertices<'_>,
        weighted_residual: &[f64],
        k: usize,
        l: usize,
        out: &mut [f64],
    ) -> bool {
        // Only a stretched bone's term is positive semi-definite.
        if !self.second_order || weighted_residual[0] <= 0.0 {
            return false;
        }
        let d = point(v, self.vertices[0]) - point(v, self.vertices[1]);
        let n = d.norm();
        if n < 1e-12 {
            return false;
        }
        let u = d / n;
        let c = weighted_residual[0] / n * if k == l { 1.0 } else { -1.0 };
        for j in 0..3 {
            for i in 0..3 {
                let identity = if i == j { 1.0 } else { 0.0 };
                out[i + 3 * j] = c * (identity - u[i] * u[j]);
            }
        }
        true
    }
}

/// A depth order between two joints through `S2` (Eq. 20):
/// `cost = S2(r (P_a.z - P_b.z))`, `e = sqrt(2 cost)`.
///
/// With the orientation score `r` of Eq. 11 this is four of the paper's terms:
/// [`DepthOrder::upper_body`] (`E_O1`, Eq. 25), [`DepthOrder::lower_body`]
/// (`E_O2`, Eq. 26), and the arm suppression `E_arm` of Eq. 20 for each arm
/// ([`DepthOrder::left_arm`], [`DepthOrder::right_arm`]).
#[derive(Clone, Debug)]
pub struct DepthOrder {
    vertices: [VertexId; 2],
    /// The orientation score `r` (Eq. 11), updated every frame.
    pub r: f64,
    /// Paper: [`Softplus::paper_s2`].
    pub loss: Softplus,
    /// Paper: 1.
    pub weight: f64,
}

impl DepthOrder {
    /// `S2(r (a.z - b.z))`.
    pub fn new(a: VertexId, b: VertexId, r: f64, loss: Softplus, weight: f64) -> Self {
        Self { vertices: [a, b], r, loss, weight }
    }
    /// `E_O1` (Eq. 25): `S2(r (P3.z - P6.z))`, left shoulder deeper when `r > 0`.
    pub fn upper_body(left_shoulder: VertexId, right_shoulder: VertexId, r: f64) -> Self {
        Self::new(left_shoulder, right_shoulder, r, Softplus::paper_s2(), 1.0)
    }
    /// `E_O2` (Eq. 26): `S2(r (P9.z - P12.z))`, left hip deeper when `r > 0`.
    pub fn lower_body(left_hip: VertexId, right_hip: VertexId, r: f64) -> Self {
        Self::new(left_hip, right_hip, r, Softplus::paper_s2(), 1.0)
    }
    /// `E_arm`, left (Eq. 20): `x = r (P4.z - P3.z)`, the left elbow deeper than
    /// the left shoulder when `r > 0` (elbows outside the shoulders).
    pub fn left_arm(left_elbow: VertexId, left_shoulder: VertexId, r: f64) -> Self {
        Self::new(left_elbow, left_shoulder, r, Softplus::paper_s2(), 1.0)
    }
    /// `E_arm`, right (Eq. 20): `x = r (P6.z - P7.z)`.
    pub fn right_arm(right_shoulder: VertexId, right_elbow: VertexId, r: f64) -> Self {
        Self::new(right_shoulder, right_elbow, r, Softplus::paper_s2(), 1.0)
    }
}

impl Edge for DepthOrder {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertices
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let x = self.r * (point(v, self.vertices[0]).z - point(v, self.vertices[1]).z);
        out[0] = self.loss.residual(x).0;
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        self.residual_and_jacobians(v, &mut [0.0], jac)
    }
    fn residual_and_jacobians(
        &self,
        v: &Vertices<'_>,
        out: &mut [f64],
        jac: &mut Jacobians<'_>,
    ) -> Derivatives {
        let x = self.r * (point(v, self.vertices[0]).z - point(v, self.vertices[1]).z);
        let (e, de) = self.loss.residual(x);
        out[0] = e;
        jac.vertex_mut(0)[2] = de * self.r;
        jac.vertex_mut(1)[2] = -(de * self.r);
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(self.weight)
    }
}

/// The order of two joints along a direction (not in the paper):
/// `S2(axis . (a - b))`, which pushes `a` to lie farther than `b` along
/// `axis`. The caller sets `axis`, a unit vector held constant in a solve, for
/// each frame; a zero `axis` makes the term constant. The lifter pushes each
/// elbow out from its shoulder along the hips' axis
/// (`pipeline::Terms::elbow_lateral`).
#[derive(Clone, Debug)]
pub struct AxisOrder {
    vertices: [VertexId; 2],
    /// The direction, camera frame; updated every frame.
    pub axis: Vector3<f64>,
    /// The loss of the difference along `axis`.
    pub loss: Softplus,
    /// The term's weight.
    pub weight: f64,
}

impl AxisOrder {
    /// `S2(axis . (a - b))`.
    pub fn new(a: VertexId, b: VertexId, axis: Vector3<f64>, loss: Softplus, weight: f64) -> Self {
        Self { vertices: [a, b], axis, loss, weight }
    }

    fn x(&self, v: &Vertices<'_>) -> f64 {
        self.axis.dot(&(point(v, self.vertices[0]) - point(v, self.vertices[1])))
    }
}

impl Edge for AxisOrder {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertices
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out[0] = self.loss.residual(self.x(v)).0;
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        self.residual_and_jacobians(v, &mut [0.0], jac)
    }
    fn residual_and_jacobians(
        &self,
        v: &Vertices<'_>,
        out: &mut [f64],
        jac: &mut Jacobians<'_>,
    ) -> Derivatives {
        let (e, de) = self.loss.residual(self.x(v));
        out[0] = e;
        jac.vertex_mut(0).copy_from_slice((self.axis * de).as_slice());
        jac.vertex_mut(1).copy_from_slice((self.axis * -de).as_slice());
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(self.weight)
    }
}

/// `a - b` held square to a direction (not in the paper):
/// `S(axis . (a - b)) + S(-axis . (a - b))` for a softplus `S`, a smooth
/// penalty on the offset along `axis` either way, quadratic near 0 and near
/// `|x|` far from it. Two residuals, one per side. The caller sets `axis`, a
/// unit vector held constant in a solve, for each frame; a zero `axis` makes
/// the term constant. The lifter holds the spine square to the hips' axis
/// (`pipeline::Terms::spine_square`).
#[derive(Clone, Debug)]
pub struct SquareToAxis {
    vertices: [VertexId; 2],
    /// The direction, camera frame; updated every frame.
    pub axis: Vector3<f64>,
    /// The loss of each side.
    pub loss: Softplus,
    /// The term's weight.
    pub weight: f64,
}

impl SquareToAxis {
    /// `S(x) + S(-x)`, `x = axis . (a - b)`.
    pub fn new(a: VertexId, b: VertexId, axis: Vector3<f64>, loss: Softplus, weight: f64) -> Self {
        Self { vertices: [a, b], axis, loss, weight }
    }

    fn x(&self, v: &Vertices<'_>) -> f64 {
        self.axis.dot(&(point(v, self.vertices[0]) - point(v, self.vertices[1])))
    }
}

impl Edge for SquareToAxis {
    fn dim(&self) -> usize {
        2
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertices
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let x = self.x(v);
        out[0] = self.loss.residual(x).0;
        out[1] = self.loss.residual(-x).0;
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        self.residual_and_jacobians(v, &mut [0.0; 2], jac)
    }
    fn residual_and_jacobians(
        &self,
        v: &Vertices<'_>,
        out: &mut [f64],
        jac: &mut Jacobians<'_>,
    ) -> Derivatives {
        let x = self.x(v);
        let ((e0, d0), (e1, d1)) = (self.loss.residual(x), self.loss.residual(-x));
        (out[0], out[1]) = (e0, e1);
        // Row-major, one row per side.
        for (k, sign) in [(0, 1.0), (1, -1.0)] {
            let block = jac.vertex_mut(k);
            for c in 0..3 {
                block[c] = sign * d0 * self.axis[c];
                block[3 + c] = sign * -d1 * self.axis[c];
            }
        }
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(self.weight)
    }
}

/// Shoulder–hip parallelism `E_A` (Eq. 27):
/// `cost = S2(unit(P3 - P6) . unit(P9 - P12) - t5)`, `t5 = 0.9`, over (left
/// shoulder, right shoulder, left hip, right hip). The paper optimizes only the
/// shoulders under it: fix the hips (they are solved with the legs first).
#[derive(Clone, Debug)]
pub struct ShoulderHipParallel {
    vertices: [VertexId; 4],
    /// `t5`. Paper: 0.9.
    pub t5: f64,
    /// Paper: [`Softplus::paper_s2`].
    pub loss: Softplus,
    /// Paper: 1.
    pub weight: f64,
}

impl ShoulderHipParallel {
    /// The paper's `E_A` on (left shoulder, right shoulder, left hip, right hip).
    pub fn new(ls: VertexId, rs: VertexId, lh: VertexId, rh: VertexId) -> Self {
        Self { vertices: [ls, rs, lh, rh], t5: 0.9, loss: Softplus::paper_s2(), weight: 1.0 }
    }

    fn x(&self, v: &Vertices<'_>) -> (f64, [Vector3<f64>; 2]) {
        let [ls, rs, lh, rh] = self.vertices.map(|id| point(v, id));
        let (su, sv) = (ls - rs, lh - rh);
        let u = su / su.norm().max(1e-12);
        let w = sv / sv.norm().max(1e-12);
        (u.dot(&w) - self.t5, [su, sv])
    }
}

impl Edge for ShoulderHipParallel {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertices
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out[0] = self.loss.residual(self.x(v).0).0;
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let (x, [su, sv]) = self.x(v);
        let de = self.loss.residual(x).1;
        let w = sv / sv.norm().max(1e-12);
        let (u, gu) = unit_dot_gradient(&su, &w);
        let (_, gv) = unit_dot_gradient(&sv, &u);
        for (k, g) in [(0, gu), (1, -gu), (2, gv), (3, -gv)] {
            jac.vertex_mut(k).copy_from_slice((g * de).as_slice());
        }
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(self.weight)
    }
}

/// Leg suppression `E_Rleg` (Eqs. 17-18): `cost = S1(f)`,
/// `f = (unit(knee - hip) . unit(hip - other hip))^2`, over (knee, hip, other
/// hip): penalizes a thigh that leaves the perpendicular of the hip line by more
/// than 10 degrees (`t4 = cos^2 80 deg`). The paper treats the hips as known: fix
/// them in the solve that uses this edge.
#[derive(Clone, Debug)]
pub struct LegSuppression {
    vertices: [VertexId; 3],
    /// Paper: [`Softplus::paper_s1`].
    pub loss: Softplus,
    /// Paper: 1.
    pub weight: f64,
}

impl LegSuppression {
    /// `E_Rleg` for the knee of `hip`'s leg; `other_hip` gives the hip line.
    pub fn new(knee: VertexId, hip: VertexId, other_hip: VertexId) -> Self {
        Self { vertices: [knee, hip, other_hip], loss: Softplus::paper_s1(), weight: 1.0 }
    }
}

impl Edge for LegSuppression {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertices
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let [k, h, o] = self.vertices.map(|id| point(v, id));
        let s = (k - h).normalize().dot(&(h - o).normalize());
        out[0] = self.loss.residual(s * s).0;
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let [k, h, o] = self.vertices.map(|id| point(v, id));
        let (thigh, hips) = (k - h, h - o);
        let b = hips / hips.norm().max(1e-12);
        let (a, ga) = unit_dot_gradient(&thigh, &b);
        let (_, gb) = unit_dot_gradient(&hips, &a);
        let s = a.dot(&b);
        let de = self.loss.residual(s * s).1 * 2.0 * s;
        // ds/dk = ga, ds/dh = -ga + gb, ds/do = -gb.
        jac.vertex_mut(0).copy_from_slice((ga * de).as_slice());
        jac.vertex_mut(1).copy_from_slice(((gb - ga) * de).as_slice());
        jac.vertex_mut(2).copy_from_slice((-gb * de).as_slice());
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(self.weight)
    }
}
