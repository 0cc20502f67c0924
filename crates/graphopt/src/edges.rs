//! Built-in edges: SE(2) and SE(3) relative-pose ("between") edges and priors,
//! with g2o's own error definitions, so that chi2 means what it means in g2o.

use crate::edge::{Derivatives, Edge, Information, Jacobians, Vertices};
use crate::graph::VertexId;
use crate::math::{Matrix3, Matrix6};
use crate::se2::{Se2, wrap_error};
use crate::se3::Se3;

/// g2o's `EDGE_SE2`: `e = toVector(Z^-1 (X_i^-1 X_j))`, the angle wrapped to
/// `(-pi, pi]`; information over `[x, y, theta]`.
#[derive(Clone, Debug)]
pub struct EdgeSe2 {
    vertices: [VertexId; 2],
    /// The measured motion from `X_i` to `X_j`.
    pub measurement: Se2,
    /// The 3x3 information.
    pub information: Matrix3<f64>,
}

impl EdgeSe2 {
    /// The two vertices `(i, j)`.
    pub fn vertices_pair(&self) -> (VertexId, VertexId) {
        (self.vertices[0], self.vertices[1])
    }

    /// An edge from `i` to `j` measuring `X_i^-1 X_j = measurement`.
    pub fn new(i: VertexId, j: VertexId, measurement: Se2, information: Matrix3<f64>) -> Self {
        Self { vertices: [i, j], measurement, information }
    }
}

impl Edge for EdgeSe2 {
    fn dim(&self) -> usize {
        3
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertices
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let xi = v.get::<Se2>(self.vertices[0]);
        let xj = v.get::<Se2>(self.vertices[1]);
        let e = self.measurement.inverse().compose(&xi.inverse().compose(xj));
        out.copy_from_slice(wrap_error(e.to_vector()).as_slice());
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let xi = v.get::<Se2>(self.vertices[0]);
        let xj = v.get::<Se2>(self.vertices[1]);
        let b = xi.inverse().compose(xj);
        let e = self.measurement.inverse().compose(&b);
        let jr = e.error_right_jacobian();
        // X_i exp(xi) gives E exp(-Ad(B^-1) xi).
        let ji = -jr * b.inverse().adjoint();
        jac.set(0, &ji);
        jac.set(1, &jr);
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Full(self.information.as_slice())
    }
}

/// A prior on an SE(2) vertex: `e = toVector(Z^-1 X)`, angle wrapped.
#[derive(Clone, Debug)]
pub struct EdgeSe2Prior {
    vertex: [VertexId; 1],
    /// The prior value.
    pub measurement: Se2,
    /// The 3x3 information.
    pub information: Matrix3<f64>,
}

impl EdgeSe2Prior {
    /// A prior pulling `vertex` towards `measurement`.
    pub fn new(vertex: VertexId, measurement: Se2, information: Matrix3<f64>) -> Self {
        Self { vertex: [vertex], measurement, information }
    }
}

impl Edge for EdgeSe2Prior {
    fn dim(&self) -> usize {
        3
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertex
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let x = v.get::<Se2>(self.vertex[0]);
        let e = self.measurement.inverse().compose(x);
        out.copy_from_slice(wrap_error(e.to_vector()).as_slice());
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let x = v.get::<Se2>(self.vertex[0]);
        let e = self.measurement.inverse().compose(x);
        jac.set(0, &e.error_right_jacobian());
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Full(self.information.as_slice())
    }
}

/// g2o's `EDGE_SE3:QUAT`: `e = [t, q.xyz]` of `E = Z^-1 X_i^-1 X_j` with the
/// quaternion sign chosen so that `q.w >= 0`; information over
/// `[x, y, z, qx, qy, qz]`.
///
/// This is not the SO(3) log-map error that GTSAM and factrs use: near zero the
/// rotation part is half the rotation vector, so the same information weighs
/// rotations a quarter as much. See the crate docs.
#[derive(Clone, Debug)]
pub struct EdgeSe3 {
    vertices: [VertexId; 2],
    /// The measured motion from `X_i` to `X_j`.
    pub measurement: Se3,
    /// The 6x6 information.
    pub information: Matrix6<f64>,
}

impl EdgeSe3 {
    /// The two vertices `(i, j)`.
    pub fn vertices_pair(&self) -> (VertexId, VertexId) {
        (self.vertices[0], self.vertices[1])
    }

    /// An edge from `i` to `j` measuring `X_i^-1 X_j = measurement`.
    pub fn new(i: VertexId, j: VertexId, measurement: Se3, information: Matrix6<f64>) -> Self {
        Self { vertices: [i, j], measurement, information }
    }
}

impl Edge for EdgeSe3 {
    fn dim(&self) -> usize {
        6
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertices
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let xi = v.get::<Se3>(self.vertices[0]);
        let xj = v.get::<Se3>(self.vertices[1]);
        let e = self.measurement.inverse().compose(&xi.inverse().compose(xj));
        out.copy_from_slice(e.to_g2o_error().as_slice());
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let xi = v.get::<Se3>(self.vertices[0]);
        let xj = v.get::<Se3>(self.vertices[1]);
        let b = xi.inverse().compose(xj);
        let e = self.measurement.inverse().compose(&b);
        let jr = e.g2o_error_right_jacobian();
        let ji = -jr * b.inverse().adjoint();
        jac.set(0, &ji);
        jac.set(1, &jr);
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Full(self.information.as_slice())
    }
}

/// A prior on an SE(3) vertex: `e = [t, q.xyz]` of `Z^-1 X`, `q.w >= 0`.
#[derive(Clone, Debug)]
pub struct EdgeSe3Prior {
    vertex: [VertexId; 1],
    /// The prior value.
    pub measurement: Se3,
    /// The 6x6 information.
    pub information: Matrix6<f64>,
}

impl EdgeSe3Prior {
    /// A prior pulling `vertex` towards `measurement`.
    pub fn new(vertex: VertexId, measurement: Se3, information: Matrix6<f64>) -> Self {
        Self { vertex: [vertex], measurement, information }
    }
}

impl Edge for EdgeSe3Prior {
    fn dim(&self) -> usize {
        6
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertex
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let x = v.get::<Se3>(self.vertex[0]);
        let e = self.measurement.inverse().compose(x);
        out.copy_from_slice(e.to_g2o_error().as_slice());
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let x = v.get::<Se3>(self.vertex[0]);
        let e = self.measurement.inverse().compose(x);
        jac.set(0, &e.g2o_error_right_jacobian());
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Full(self.information.as_slice())
    }
}
