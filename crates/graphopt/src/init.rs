//! Initial values for pose graphs: the file's guess, a spanning tree of composed
//! measurements, or the chordal relaxation.
//!
//! A pose graph's optimum is only as good as the basin its start lies in. g2o
//! files usually carry raw odometry as the guess, and some carry no vertices at
//! all. [`initialize`] sets the SE(2) and SE(3) vertices of a graph from its
//! [`EdgeSe2`] and [`EdgeSe3`] between-edges, in one of three ways ([`Init`]).
//!
//! Every connected component (of the between-edges) is anchored: at its fixed
//! vertices if it has any, else at its first vertex. Anchors keep their values;
//! the gauge is not changed (no vertex is fixed or freed here).
//!
//! The chordal relaxation follows Carlone, Tron, Daniilidis and Dellaert,
//! "Initialization techniques for 3D SLAM: a survey on rotation estimation and
//! its use in pose graph optimization" (ICRA 2015), as GTSAM's `InitializePose3`:
//!
//! 1. rotations: `min sum_ij w_ij |R_j - R_i Z_ij|_F^2` over unconstrained 3x3
//!    (or, in the plane, 2-vectors `(cos, sin)`), a linear least-squares problem,
//!    then each `R_i` projected to the nearest rotation (SVD; in the plane,
//!    normalized). The weight `w_ij` is the mean of the diagonal of the edge's
//!    rotational information, so an edge's anisotropy is ignored;
//! 2. translations with the rotations held: `min sum_ij |R_i^T (t_j - t_i) - t_ij|^2`
//!    weighted by the edge's translational information block, again linear.
//!
//! Both linear problems are graphs of `R^N` vertices solved by one Gauss–Newton
//! step of this crate's own optimizer (sparse Cholesky with the block AMD
//! ordering), which is exact for a linear problem.

use std::collections::VecDeque;

use crate::edge::{Derivatives, Edge, Information, Jacobians, Vertices};
use crate::edges::{EdgeSe2, EdgeSe3};
use crate::error::Error;
use crate::graph::{Graph, VertexId};
use crate::math::{
    Matrix2, Matrix3, SMatrix, SVector, UnitComplex, UnitQuaternion, Vector2, Vector3,
};
use crate::optimize::{Algorithm, Params, optimize};
use crate::se2::Se2;
use crate::se3::Se3;

/// How [`initialize`] sets a pose graph's vertices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Init {
    /// Keep every given vertex; compose measurements breadth-first from the given
    /// ones into the vertices that were not given.
    #[default]
    AsGiven,
    /// Recompute every vertex but the anchors by composing measurements along a
    /// breadth-first spanning tree from the anchors (odometry composition, for a
    /// chain).
    SpanningTree,
    /// The chordal relaxation of the rotations, then the translations (module
    /// documentation).
    Chordal,
}

/// What [`initialize`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct Initialized {
    /// Vertices whose value was set.
    pub vertices_set: usize,
    /// Connected components of the between-edges (isolated pose vertices count).
    pub components: usize,
    /// The vertices kept as anchors.
    pub anchors: Vec<VertexId>,
}

/// Sets the SE(2) and SE(3) vertices of `graph` as `init` says.
///
/// `given[v]` tells whether vertex `v`'s current value is meaningful (a g2o file
/// that names a vertex only in edges gives none); it matters for
/// [`Init::AsGiven`] and for choosing anchors (a given vertex is preferred when a
/// component has no fixed vertex). An empty slice means every vertex is given.
/// Vertices of other types, and edges other than [`EdgeSe2`] and [`EdgeSe3`],
/// are left alone.
///
/// # Errors
///
/// [`Error::LinearSolver`] if the relaxation's linear system cannot be set up,
/// [`Error::NonFinite`] if a measurement is not finite.
///
/// # Examples
///
/// ```
/// use graphopt::{Graph, Se2, edges::EdgeSe2, init::{Init, initialize}};
/// use nalgebra::Matrix3;
///
/// // Three poses, all at the origin; the edges say each is one metre ahead.
/// let mut graph = Graph::new();
/// let ids: Vec<_> = (0..3).map(|_| graph.add_vertex(Se2::identity())).collect();
/// graph.set_fixed(ids[0], true);
/// for k in 0..2 {
///     graph.add_edge(EdgeSe2::new(ids[k], ids[k + 1], Se2::new(1.0, 0.0, 0.0), Matrix3::identity()))?;
/// }
/// initialize(&mut graph, Init::Chordal, &[])?;
/// let last = graph.vertex::<Se2>(ids[2]).ok_or("missing")?;
/// assert!((last.translation.x - 2.0).abs() < 1e-9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn initialize(graph: &mut Graph, init: Init, given: &[bool]) -> Result<Initialized, Error> {
    let mut report = Initialized { vertices_set: 0, components: 0, anchors: Vec::new() };
    let se2 = betweens::<Se2>(graph);
    initialize_kind(graph, &se2, init, given, &mut report)?;
    let se3 = betweens::<Se3>(graph);
    initialize_kind(graph, &se3, init, given, &mut report)?;
    Ok(report)
}

/// One between-measurement `X_i^-1 X_j = z`.
struct Between<P: Pose> {
    i: usize,
    j: usize,
    z: P,
    info: P::Info,
}

/// What initialization needs of SE(2) and SE(3).
trait Pose: crate::Vertex + Copy {
    type Info: Copy;
    /// The between-edge of this pose type, if `edge` is one.
    fn between(edge: &dyn Edge) -> Option<Between<Self>>;
    fn compose(&self, other: &Self) -> Self;
    fn inverse(&self) -> Self;
    /// The chordal relaxation: sets every non-seed vertex of `values`.
    fn chordal(
        values: &mut [Option<Self>],
        edges: &[Between<Self>],
        seeds: &[bool],
    ) -> Result<(), Error>;
}

fn betweens<P: Pose>(graph: &Graph) -> Vec<Between<P>> {
    graph.edges().filter_map(P::between).collect()
}

fn initialize_kind<P: Pose>(
    graph: &mut Graph,
    edges: &[Between<P>],
    init: Init,
    given: &[bool],
    report: &mut Initialized,
) -> Result<(), Error> {
    let n = graph.vertex_count();
    let is_given = |v: usize| given.get(v).copied().unwrap_or(true);
    let mut values: Vec<Option<P>> =
        (0..n).map(|v| graph.vertex::<P>(VertexId::from_index(v)).copied()).collect();
    let pairs: Vec<(usize, usize)> = edges.iter().map(|b| (b.i, b.j)).collect();
    let members: Vec<bool> = values.iter().map(Option::is_some).collect();
    let mut seeds = vec![false; n];
    for comp in components(&members, &pairs) {
        report.components += 1;
        let fixed: Vec<usize> =
            comp.iter().copied().filter(|&v| graph.is_fixed(VertexId::from_index(v))).collect();
        let anchors = if fixed.is_empty() {
            vec![comp.iter().copied().find(|&v| is_given(v)).unwrap_or(comp[0])]
        } else {
            fixed
        };
        for &a in &anchors {
            seeds[a] = true;
            report.anchors.push(VertexId::from_index(a));
        }
        if init == Init::AsGiven {
            for &v in &comp {
                seeds[v] |= is_given(v);
            }
        }
    }
    // The tree first: for the chordal start it gives the vertices a value the
    // relaxation would leave undetermined (none, in a connected graph).
    let mut set = vec![false; n];
    for (v, parent, e) in spanning_tree(&seeds, &pairs) {
        let b = &edges[e];
        let (Some(p), true) = (values[parent], values[v].is_some()) else { continue };
        values[v] = Some(if b.j == v { p.compose(&b.z) } else { p.compose(&b.z.inverse()) });
        set[v] = true;
    }
    if init == Init::Chordal {
        P::chordal(&mut values, edges, &seeds)?;
        for (v, s) in set.iter_mut().enumerate() {
            *s |= values[v].is_some() && !seeds[v];
        }
    }
    for (v, value) in values.into_iter().enumerate() {
        if let (true, Some(value)) = (set[v], value)
            && let Some(slot) = graph.vertex_mut::<P>(VertexId::from_index(v))
        {
            *slot = value;
            report.vertices_set += 1;
        }
    }
    Ok(())
}

/// The connected components of the member vertices under `pairs`, each sorted
/// ascending, in order of their first vertex.
fn components(members: &[bool], pairs: &[(usize, usize)]) -> Vec<Vec<usize>> {
    let n = members.len();
    let adjacency = adjacency(n, pairs);
    let mut seen = vec![false; n];
    let mut out = Vec::new();
    for start in 0..n {
        if !members[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        let mut comp = vec![start];
        let mut k = 0;
        while k < comp.len() {
            for &(w, _) in &adjacency[comp[k]] {
                if members[w] && !seen[w] {
                    seen[w] = true;
                    comp.push(w);
                }
            }
            k += 1;
        }
        comp.sort_unstable();
        out.push(comp);
    }
    out
}

/// For each vertex, its neighbours and the edge joining them.
fn adjacency(n: usize, pairs: &[(usize, usize)]) -> Vec<Vec<(usize, usize)>> {
    let mut adjacency = vec![Vec::new(); n];
    for (e, &(i, j)) in pairs.iter().enumerate() {
        if i != j {
            adjacency[i].push((j, e));
            adjacency[j].push((i, e));
        }
    }
    adjacency
}

/// Breadth-first from every seed at once: `(vertex, parent, edge)` for each
/// vertex reached, in the order it is reached (a parent always comes first).
fn spanning_tree(seeds: &[bool], pairs: &[(usize, usize)]) -> Vec<(usize, usize, usize)> {
    let n = seeds.len();
    let adjacency = adjacency(n, pairs);
    let mut reached = seeds.to_vec();
    let mut queue: VecDeque<usize> = (0..n).filter(|&v| seeds[v]).collect();
    let mut out = Vec::new();
    while let Some(v) = queue.pop_front() {
        for &(w, e) in &adjacency[v] {
            if !reached[w] {
                reached[w] = true;
                out.push((w, v, e));
                queue.push_back(w);
            }
        }
    }
    out
}

/// A linear residual over two `R^D` vertices, `r = A_j x_j - A_i x_i - c`, with a
/// full information: both steps of the relaxation are graphs of these.
#[derive(Debug)]
struct Linear<const D: usize> {
    vertices: [VertexId; 2],
    a_i: SMatrix<f64, D, D>,
    a_j: SMatrix<f64, D, D>,
    c: SVector<f64, D>,
    info: SMatrix<f64, D, D>,
}

impl<const D: usize> Edge for Linear<D> {
    fn dim(&self) -> usize {
        D
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertices
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let xi = v.get::<SVector<f64, D>>(self.vertices[0]);
        let xj = v.get::<SVector<f64, D>>(self.vertices[1]);
        let r = self.a_j * xj - self.a_i * xi - self.c;
        out.copy_from_slice(r.as_slice());
    }
    fn jacobians(&self, _v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        jac.set(0, &(-self.a_i));
        jac.set(1, &self.a_j);
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Full(self.info.as_slice())
    }
}

/// Solves a linear least-squares graph of `R^D` vertices, `seeds` fixed at
/// `start`, everything else starting at zero; returns each vertex's solution.
fn solve_linear<const D: usize>(
    start: &[Option<SVector<f64, D>>],
    seeds: &[bool],
    edges: impl Iterator<Item = Linear<D>>,
) -> Result<Vec<Option<SVector<f64, D>>>, Error> {
    let mut graph = Graph::new();
    let mut ids = vec![None; start.len()];
    for (v, x) in start.iter().enumerate() {
        if let Some(x) = x {
            let id = graph.add_vertex(if seeds[v] { *x } else { SVector::<f64, D>::zeros() });
            graph.set_fixed(id, seeds[v]);
            ids[v] = Some(id);
        }
    }
    for mut e in edges {
        let (Some(i), Some(j)) = (ids[e.vertices[0].index()], ids[e.vertices[1].index()]) else {
            continue;
        };
        e.vertices = [i, j];
        graph.add_edge(e)?;
    }
    if graph.vertex_count() == 0 {
        return Ok(vec![None; start.len()]);
    }
    // Linear: one Gauss-Newton step from anywhere is the solution.
    let params = Params {
        algorithm: Algorithm::GaussNewton,
        max_iterations: 1,
        gradient_tol: 0.0,
        ..Params::default()
    };
    optimize(&mut graph, &params)?;
    Ok(ids
        .iter()
        .map(|id| id.and_then(|id| graph.vertex::<SVector<f64, D>>(id).copied()))
        .collect())
}

/// The rotation nearest to `m` in the Frobenius norm.
fn nearest_rotation(m: &Matrix3<f64>) -> Option<UnitQuaternion<f64>> {
    let svd = m.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let mut d = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = u * d * v_t;
    r.iter().all(|x| x.is_finite()).then(|| {
        UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r))
    })
}

/// Rotation weight: the mean of the diagonal of the rotational information block.
fn rotation_weight<const N: usize>(info: &SMatrix<f64, N, N>, from: usize) -> f64 {
    let k = N - from;
    let w = (from..N).map(|i| info[(i, i)]).sum::<f64>() / k as f64;
    if w.is_finite() { w.max(0.0) } else { 0.0 }
}

impl Pose for Se2 {
    type Info = Matrix3<f64>;
    fn between(edge: &dyn Edge) -> Option<Between<Self>> {
        let any: &dyn std::any::Any = edge;
        let e = any.downcast_ref::<EdgeSe2>()?;
        let (i, j) = e.vertices_pair();
        Some(Between { i: i.index(), j: j.index(), z: e.measurement, info: e.information })
    }
    fn compose(&self, other: &Self) -> Self {
        Se2::compose(self, other)
    }
    fn inverse(&self) -> Self {
        Se2::inverse(self)
    }
    fn chordal(
        values: &mut [Option<Self>],
        edges: &[Between<Self>],
        seeds: &[bool],
    ) -> Result<(), Error> {
        // Rotations as (cos, sin): R_j = R_i Z is z_j = z_i * z, linear in z_i.
        let start: Vec<Option<Vector2<f64>>> =
            values.iter().map(|p| p.map(|p| Vector2::new(p.rotation.re, p.rotation.im))).collect();
        let rotation_edges = edges.iter().map(|b| {
            let (c, s) = (b.z.rotation.re, b.z.rotation.im);
            Linear::<2> {
                vertices: [VertexId::from_index(b.i), VertexId::from_index(b.j)],
                a_i: Matrix2::new(c, -s, s, c),
                a_j: Matrix2::identity(),
                c: Vector2::zeros(),
                info: Matrix2::identity() * rotation_weight(&b.info, 2),
            }
        });
        let rotations = solve_linear(&start, seeds, rotation_edges)?;
        for (v, r) in rotations.iter().enumerate() {
            if let (Some(r), Some(p), false) = (r, values[v].as_mut(), seeds[v])
                && r.norm() > 1e-9
                && r.iter().all(|x| x.is_finite())
            {
                p.rotation = UnitComplex::from_cos_sin_unchecked(r.x / r.norm(), r.y / r.norm());
            }
        }
        translations::<Self, 2>(
            values,
            edges,
            seeds,
            |p| (p.rotation.to_rotation_matrix().into_inner(), p.translation),
            |b| (b.z.translation, b.info.fixed_view::<2, 2>(0, 0).into_owned()),
            |p, t| p.translation = t,
        )
    }
}

impl Pose for Se3 {
    type Info = crate::math::Matrix6<f64>;
    fn between(edge: &dyn Edge) -> Option<Between<Self>> {
        let any: &dyn std::any::Any = edge;
        let e = any.downcast_ref::<EdgeSe3>()?;
        let (i, j) = e.vertices_pair();
        Some(Between { i: i.index(), j: j.index(), z: e.measurement, info: e.information })
    }
    fn compose(&self, other: &Self) -> Self {
        Se3::compose(self, other)
    }
    fn inverse(&self) -> Self {
        Se3::inverse(self)
    }
    fn chordal(
        values: &mut [Option<Self>],
        edges: &[Between<Self>],
        seeds: &[bool],
    ) -> Result<(), Error> {
        // Rotations as unconstrained 3x3 matrices. `R_j = R_i Z` holds row by
        // row, `r_j = Z^T r_i` for each row `r` as a column, so the 9-unknown
        // problem per vertex is three independent 3-unknown ones with one matrix.
        let matrices: Vec<Option<Matrix3<f64>>> = values
            .iter()
            .map(|p| p.map(|p| p.rotation.to_rotation_matrix().into_inner()))
            .collect();
        let mut estimate: Vec<Matrix3<f64>> = vec![Matrix3::zeros(); values.len()];
        for row in 0..3 {
            let start: Vec<Option<Vector3<f64>>> =
                matrices.iter().map(|m| m.map(|m| m.row(row).transpose())).collect();
            let rotation_edges = edges.iter().map(|b| Linear::<3> {
                vertices: [VertexId::from_index(b.i), VertexId::from_index(b.j)],
                a_i: b.z.rotation.to_rotation_matrix().into_inner().transpose(),
                a_j: Matrix3::identity(),
                c: Vector3::zeros(),
                info: Matrix3::identity() * rotation_weight(&b.info, 3),
            });
            let rows = solve_linear(&start, seeds, rotation_edges)?;
            for (v, r) in rows.iter().enumerate() {
                if let Some(r) = r {
                    estimate[v].set_row(row, &r.transpose());
                }
            }
        }
        for (v, m) in estimate.iter().enumerate() {
            if let (Some(p), false) = (values[v].as_mut(), seeds[v])
                && let Some(q) = nearest_rotation(m)
            {
                p.rotation = q;
            }
        }
        translations::<Self, 3>(
            values,
            edges,
            seeds,
            |p| (p.rotation.to_rotation_matrix().into_inner(), p.translation),
            |b| (b.z.translation, b.info.fixed_view::<3, 3>(0, 0).into_owned()),
            |p, t| p.translation = t,
        )
    }
}

/// Step 2 of the relaxation, for either pose type: the translations with the
/// rotations held, `min sum |R_i^T (t_j - t_i) - t_ij|^2` weighted by the edge's
/// translational information block; sets every non-seed vertex.
fn translations<P: Pose, const D: usize>(
    values: &mut [Option<P>],
    edges: &[Between<P>],
    seeds: &[bool],
    parts: impl Fn(&P) -> (SMatrix<f64, D, D>, SVector<f64, D>),
    measured: impl Fn(&Between<P>) -> (SVector<f64, D>, SMatrix<f64, D, D>),
    set: impl Fn(&mut P, SVector<f64, D>),
) -> Result<(), Error> {
    let start: Vec<Option<SVector<f64, D>>> =
        values.iter().map(|p| p.map(|p| parts(&p).1)).collect();
    let linear = edges.iter().filter_map(|b| {
        let ri = parts(&values[b.i]?).0.transpose();
        let (t, info) = measured(b);
        Some(Linear::<D> {
            vertices: [VertexId::from_index(b.i), VertexId::from_index(b.j)],
            a_i: ri,
            a_j: ri,
            c: t,
            info,
        })
    });
    let solution = solve_linear(&start, seeds, linear)?;
    for (v, t) in solution.iter().enumerate() {
        if let (Some(t), Some(p), false) = (t, values[v].as_mut(), seeds[v])
            && t.iter().all(|x| x.is_finite())
        {
            set(p, *t);
        }
    }
    Ok(())
}
