//! Contracts that implementors of [`crate::Edge`] can check in one line.

use crate::edge::{Derivatives, Edge, Jacobians, Vertices};
use crate::graph::Graph;
use crate::optimize::numeric_jacobians;

/// Where an analytic Jacobian disagrees with central differences.
#[derive(Clone, Debug, PartialEq)]
pub struct JacobianMismatch {
    /// Which of the edge's vertices.
    pub vertex: usize,
    /// Residual row.
    pub row: usize,
    /// Tangent column.
    pub col: usize,
    /// The edge's value.
    pub analytic: f64,
    /// Central differences.
    pub numeric: f64,
}

impl std::fmt::Display for JacobianMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "d e[{}] / d x{}[{}]: analytic {} vs numeric {}",
            self.row, self.vertex, self.col, self.analytic, self.numeric
        )
    }
}

/// The offsets of `edge`'s Jacobian blocks in one row-major storage (one
/// more than its vertices, the last the length) and its vertices' tangent
/// dimensions.
fn jacobian_layout<E: Edge + ?Sized>(edge: &E, graph: &Graph) -> (Vec<usize>, Vec<usize>) {
    let dim = edge.dim();
    let dims: Vec<usize> =
        edge.vertices().iter().map(|id| graph.values[id.index()].dim()).collect();
    let mut offs = vec![0usize];
    for d in &dims {
        offs.push(offs.last().copied().unwrap_or(0) + dim * d);
    }
    (offs, dims)
}

/// Checks `edge`'s analytic Jacobians against central differences at the
/// current values of `graph`'s vertices, entry by entry, with the tolerance
/// `|a - n| <= tol * max(1, |n|)`. Every vertex is differentiated, fixed or not.
///
/// Returns `Ok(false)` for an edge that asks for numeric derivatives (there is
/// nothing to check) and `Ok(true)` when every entry agrees.
///
/// # Errors
///
/// The first mismatching entry.
///
/// # Panics
///
/// If the edge names a vertex not in `graph`.
pub fn check_jacobians<E: Edge + ?Sized>(
    edge: &E,
    graph: &Graph,
    tol: f64,
) -> Result<bool, JacobianMismatch> {
    let dim = edge.dim();
    let (offs, dims) = jacobian_layout(edge, graph);
    let len = offs.last().copied().unwrap_or(0);
    let mut analytic = vec![0.0; len];
    let vertices = Vertices::new(&graph.values);
    let derivs = edge.jacobians(
        &vertices,
        &mut Jacobians { data: &mut analytic, offsets: &offs, dims: &dims, rows: dim },
    );
    if derivs == Derivatives::Numeric {
        return Ok(false);
    }
    let mut numeric = vec![0.0; len];
    let mut probes: Vec<_> = graph.values.iter().map(|v| v.clone_box()).collect();
    let mut scratch = vec![0.0; 2 * dim];
    numeric_jacobians(edge, &graph.values, &mut probes, &[], &offs, &mut numeric, &mut scratch);
    for (k, id) in edge.vertices().iter().enumerate() {
        let d = graph.values[id.index()].dim();
        for row in 0..dim {
            for col in 0..d {
                let i = offs[k] + row * d + col;
                let (a, n) = (analytic[i], numeric[i]);
                let diff = (a - n).abs();
                if diff.is_nan() || diff > tol * n.abs().max(1.0) {
                    return Err(JacobianMismatch { vertex: k, row, col, analytic: a, numeric: n });
                }
            }
        }
    }
    Ok(true)
}

/// Where an edge's [`Edge::residual_and_jacobians`] differs from its
/// [`Edge::residual`] and [`Edge::jacobians`].
#[derive(Clone, Debug, PartialEq)]
pub struct CombinedMismatch {
    /// `"residual"`, `"jacobian"` or `"derivatives"` (one says analytic, the
    /// other numeric).
    pub what: &'static str,
    /// The entry: residual row, or index in the edge's Jacobian storage.
    pub index: usize,
    /// The value from the separate calls.
    pub separate: f64,
    /// The value from the combined call.
    pub combined: f64,
}

impl std::fmt::Display for CombinedMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} [{}]: separate {} vs combined {}",
            self.what, self.index, self.separate, self.combined
        )
    }
}

/// Checks that `edge`'s [`Edge::residual_and_jacobians`] writes, to the bit,
/// the residual of [`Edge::residual`] and the Jacobians of
/// [`Edge::jacobians`] at the current values of `graph`'s vertices (the
/// optimizer evaluates trial steps with the one and linearizes with the
/// other). Jacobian entries are compared only where the edge is analytic.
///
/// # Errors
///
/// The first entry that differs.
///
/// # Panics
///
/// If the edge names a vertex not in `graph`.
pub fn check_combined<E: Edge + ?Sized>(edge: &E, graph: &Graph) -> Result<(), CombinedMismatch> {
    let dim = edge.dim();
    let (offs, dims) = jacobian_layout(edge, graph);
    let len = offs.last().copied().unwrap_or(0);
    let vertices = Vertices::new(&graph.values);
    let (mut r1, mut j1) = (vec![0.0; dim], vec![0.0; len]);
    edge.residual(&vertices, &mut r1);
    let d1 = edge.jacobians(
        &vertices,
        &mut Jacobians { data: &mut j1, offsets: &offs, dims: &dims, rows: dim },
    );
    let (mut r2, mut j2) = (vec![0.0; dim], vec![0.0; len]);
    let d2 = edge.residual_and_jacobians(
        &vertices,
        &mut r2,
        &mut Jacobians { data: &mut j2, offsets: &offs, dims: &dims, rows: dim },
    );
    let differs = |a: f64, b: f64| a.to_bits() != b.to_bits();
    if let Some(i) = (0..dim).find(|&i| differs(r1[i], r2[i])) {
        return Err(CombinedMismatch {
            what: "residual",
            index: i,
            separate: r1[i],
            combined: r2[i],
        });
    }
    if d1 != d2 {
        let code = |d: Derivatives| if d == Derivatives::Analytic { 0.0 } else { 1.0 };
        let (separate, combined) = (code(d1), code(d2));
        return Err(CombinedMismatch { what: "derivatives", index: 0, separate, combined });
    }
    if d1 == Derivatives::Analytic
        && let Some(i) = (0..len).find(|&i| differs(j1[i], j2[i]))
    {
        return Err(CombinedMismatch {
            what: "jacobian",
            index: i,
            separate: j1[i],
            combined: j2[i],
        });
    }
    Ok(())
}

/// Where an edge's [`Edge::second_order`] disagrees with central differences.
#[derive(Clone, Debug, PartialEq)]
pub struct SecondOrderMismatch {
    /// The pair of the edge's vertices `(k, l)`.
    pub vertices: (usize, usize),
    /// The entry `(row, column)` of the `dim(x_k) x dim(x_l)` block.
    pub entry: (usize, usize),
    /// The edge's value.
    pub analytic: f64,
    /// Central differences of the gradient `J^T Omega e`, less `J^T Omega J`.
    pub numeric: f64,
}

impl std::fmt::Display for SecondOrderMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "second order of x{} x{} [{}, {}]: analytic {} vs numeric {}",
            self.vertices.0,
            self.vertices.1,
            self.entry.0,
            self.entry.1,
            self.analytic,
            self.numeric
        )
    }
}

/// Checks `edge`'s [`Edge::second_order`] blocks against central differences
/// of its gradient `J^T Omega e` (from its analytic Jacobians) less the
/// Gauss–Newton part `J^T Omega J`, at the current values of `graph`'s
/// vertices, with the tolerance `|a - n| <= tol * max(1, |n|)`. Only the
/// pairs for which the edge provides a block are compared.
///
/// Returns `Ok(false)` when the edge provides no block here (or does not
/// [provide them](Edge::provides_second_order) at all, or asks for numeric
/// Jacobians), and `Ok(true)` when every block it provides agrees.
///
/// # Errors
///
/// The first mismatching entry.
///
/// # Panics
///
/// If the edge names a vertex not in `graph`.
pub fn check_second_order<E: Edge + ?Sized>(
    edge: &E,
    graph: &Graph,
    tol: f64,
) -> Result<bool, SecondOrderMismatch> {
    const STEP: f64 = 1e-6;
    if !edge.provides_second_order() {
        return Ok(false);
    }
    let dim = edge.dim();
    let ids = edge.vertices();
    let (offs, dims) = jacobian_layout(edge, graph);
    // The weighted residual and the Jacobian at a view; `None` for numeric ones.
    let linearize = |view: &Vertices<'_>| -> Option<(Vec<f64>, Vec<f64>)> {
        let mut r = vec![0.0; dim];
        edge.residual(view, &mut r);
        let mut wr = vec![0.0; dim];
        edge.information().apply(&r, &mut wr);
        let mut jac = vec![0.0; offs.last().copied().unwrap_or(0)];
        let derivs = edge.jacobians(
            view,
            &mut Jacobians { data: &mut jac, offsets: &offs, dims: &dims, rows: dim },
        );
        (derivs == Derivatives::Analytic).then_some((wr, jac))
    };
    // The gradient of vertex k's tangent coordinates, J_k^T Omega e.
    let gradient = |wr: &[f64], jac: &[f64], k: usize| -> Vec<f64> {
        let d = dims[k];
        (0..d).map(|c| (0..dim).map(|row| jac[offs[k] + row * d + c] * wr[row]).sum()).collect()
    };
    let base = Vertices::new(&graph.values);
    let Some((wr, jac)) = linearize(&base) else { return Ok(false) };
    let mut probe = graph.values.iter().map(|v| v.clone_box()).collect::<Vec<_>>();
    let mut provided = false;
    for (k, &dk) in dims.iter().enumerate() {
        for (l, &dl) in dims.iter().enumerate() {
            let mut block = vec![0.0; dk * dl];
            if !edge.second_order(&base, &wr, k, l, &mut block) {
                continue;
            }
            provided = true;
            let v = ids[l].index();
            for j in 0..dl {
                // Column j of x_l: d g_k / d x_l[j] by central differences.
                let mut sides = [vec![], vec![]];
                for (side, sign) in sides.iter_mut().zip([1.0, -1.0]) {
                    probe[v].copy_from(&*graph.values[v]);
                    let mut delta = vec![0.0; dl];
                    delta[j] = sign * STEP;
                    probe[v].oplus_dyn(&delta);
                    let view = Vertices { values: &graph.values, replaced: Some((v, &*probe[v])) };
                    let Some((wr, jac)) = linearize(&view) else { return Ok(false) };
                    *side = gradient(&wr, &jac, k);
                }
                // J_k^T Omega J_l[:, j].
                let column: Vec<f64> = (0..dim).map(|row| jac[offs[l] + row * dl + j]).collect();
                let mut weighted = vec![0.0; dim];
                edge.information().apply(&column, &mut weighted);
                for i in 0..dk {
                    let gn: f64 =
                        (0..dim).map(|row| jac[offs[k] + row * dk + i] * weighted[row]).sum();
                    let n = (sides[0][i] - sides[1][i]) / (2.0 * STEP) - gn;
                    let a = block[i + j * dk];
                    let diff = (a - n).abs();
                    if diff.is_nan() || diff > tol * n.abs().max(1.0) {
                        return Err(SecondOrderMismatch {
                            vertices: (k, l),
                            entry: (i, j),
                            analytic: a,
                            numeric: n,
                        });
                    }
                }
            }
        }
    }
    Ok(provided)
}

/// A small deterministic random generator (SplitMix64) for seeded test problems,
/// so that tests and benchmarks never depend on the clock or on a `rand` crate.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    /// A uniform `u64`.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// A synthetic pose graph with its ground truth.
#[derive(Debug)]
pub struct Synthetic<P> {
    /// The graph, initialized from the composed noisy odometry, first vertex fixed.
    pub graph: Graph,
    /// The vertices, in order.
    pub ids: Vec<crate::VertexId>,
    /// The true pose of each vertex.
    pub truth: Vec<P>,
}

/// The grid cell `(row, col)` of the `k`-th pose of a snake walk over `cols` columns.
fn snake_cell(k: usize, cols: usize) -> (usize, usize) {
    let (r, c) = (k / cols, k % cols);
    (r, if r % 2 == 0 { c } else { cols - 1 - c })
}

/// The measured pairs of a snake-walked grid: the `n - 1` odometry pairs
/// `(k - 1, k)` first, then one loop closure per pair of grid neighbours that are
/// not consecutive.
fn grid_pairs(rows: usize, cols: usize) -> Vec<(usize, usize)> {
    let n = rows * cols;
    let mut pairs: Vec<_> = (1..n).map(|k| (k - 1, k)).collect();
    let index: std::collections::BTreeMap<(usize, usize), usize> =
        (0..n).map(|k| (snake_cell(k, cols), k)).collect();
    for k in 0..n {
        let (r, c) = snake_cell(k, cols);
        for (dr, dc) in [(0, 1), (1, 0)] {
            if let Some(&j) = index.get(&(r + dr, c + dc))
                && j != k + 1
                && k != j + 1
            {
                pairs.push((k.min(j), k.max(j)));
            }
        }
    }
    pairs
}

/// Noisy measurements of `pairs` and the initial guess composed from the noisy
/// odometry (the first `truth.len() - 1` pairs).
fn measure<P: Copy>(
    truth: &[P],
    pairs: &[(usize, usize)],
    relative: impl Fn(&P, &P) -> P,
    compose: impl Fn(&P, &P) -> P,
    mut perturb: impl FnMut(&P) -> P,
) -> (Vec<P>, Vec<P>) {
    let measurements: Vec<P> =
        pairs.iter().map(|&(a, b)| perturb(&relative(&truth[a], &truth[b]))).collect();
    let mut guess = vec![truth[0]];
    for z in &measurements[..truth.len() - 1] {
        let last = guess[guess.len() - 1];
        guess.push(compose(&last, z));
    }
    (measurements, guess)
}

/// A `rows x cols` grid of 2D poses, walked as a snake (odometry edges), with
/// loop-closure edges between grid neighbours that are not consecutive.
/// Every measurement is the true relative pose perturbed by Gaussian noise of
/// standard deviation `sigma_t` (metres) and `sigma_r` (radians), and weighted by
/// the matching information `diag(1/sigma_t^2, 1/sigma_t^2, 1/sigma_r^2)`.
pub fn se2_grid(
    rows: usize,
    cols: usize,
    sigma_t: f64,
    sigma_r: f64,
    seed: u64,
) -> Synthetic<crate::Se2> {
    use crate::Se2;
    use crate::edges::EdgeSe2;
    use crate::math::{Matrix3, Vector3};
    let mut rng = Rng::new(seed);
    let truth: Vec<Se2> = (0..rows * cols)
        .map(|k| {
            let (r, c) = snake_cell(k, cols);
            Se2::new(c as f64, r as f64, 0.3 * (k as f64 * 0.7).sin())
        })
        .collect();
    let pairs = grid_pairs(rows, cols);
    let (measurements, guess) = measure(
        &truth,
        &pairs,
        |a, b| a.inverse().compose(b),
        Se2::compose,
        |z| {
            let xi = Vector3::new(
                sigma_t * rng.normal(),
                sigma_t * rng.normal(),
                sigma_r * rng.normal(),
            );
            z.compose(&Se2::exp(&xi))
        },
    );
    let (it, ir) = (1.0 / (sigma_t * sigma_t), 1.0 / (sigma_r * sigma_r));
    let info = Matrix3::from_diagonal(&Vector3::new(it, it, ir));
    let mut graph = Graph::new();
    let ids: Vec<_> = guess.iter().map(|p| graph.add_vertex(*p)).collect();
    graph.set_fixed(ids[0], true);
    for (&(a, b), z) in pairs.iter().zip(measurements) {
        let _ = graph.add_edge(EdgeSe2::new(ids[a], ids[b], z, info));
    }
    Synthetic { graph, ids, truth }
}

/// The 3D analogue of [`se2_grid`]: a `rows x cols` grid of poses with varying
/// orientation, noise `sigma_t` on translation and `sigma_r` on the rotation
/// vector, and information for g2o's SE3:QUAT error (whose rotation part is half
/// the rotation vector, hence `4 / sigma_r^2`).
pub fn se3_grid(
    rows: usize,
    cols: usize,
    sigma_t: f64,
    sigma_r: f64,
    seed: u64,
) -> Synthetic<crate::Se3> {
    use crate::Se3;
    use crate::edges::EdgeSe3;
    use crate::math::{Matrix6, UnitQuaternion, Vector3, Vector6};
    let mut rng = Rng::new(seed);
    let truth: Vec<Se3> = (0..rows * cols)
        .map(|k| {
            let (r, c) = snake_cell(k, cols);
            let f = k as f64;
            let q =
                UnitQuaternion::from_euler_angles(0.2 * f.sin(), 0.3 * (f * 0.5).cos(), 0.4 * f);
            Se3::from_parts(q, Vector3::new(c as f64, r as f64, 0.1 * (f * 0.3).sin()))
        })
        .collect();
    let pairs = grid_pairs(rows, cols);
    let (measurements, guess) = measure(
        &truth,
        &pairs,
        |a, b| a.inverse().compose(b),
        Se3::compose,
        |z| {
            let (t, r) = (sigma_t, sigma_r);
            let xi = Vector6::new(
                t * rng.normal(),
                t * rng.normal(),
                t * rng.normal(),
                r * rng.normal(),
                r * rng.normal(),
                r * rng.normal(),
            );
            z.compose(&Se3::exp(&xi))
        },
    );
    let (it, ir) = (1.0 / (sigma_t * sigma_t), 4.0 / (sigma_r * sigma_r));
    let info = Matrix6::from_diagonal(&Vector6::new(it, it, it, ir, ir, ir));
    let mut graph = Graph::new();
    let ids: Vec<_> = guess.iter().map(|p| graph.add_vertex(*p)).collect();
    graph.set_fixed(ids[0], true);
    for (&(a, b), z) in pairs.iter().zip(measurements) {
        let _ = graph.add_edge(EdgeSe3::new(ids[a], ids[b], z, info));
    }
    Synthetic { graph, ids, truth }
}

/// An edge observing an R^3 point through a unit-focal perspective projection:
/// `e = (x / z, y / z) - observed` (dimensionless image coordinates).
#[derive(Clone, Debug)]
pub struct PerspectiveEdge {
    vertex: [crate::VertexId; 1],
    /// The observed normalized image point.
    pub observed: [f64; 2],
    /// Weight of the squared error.
    pub weight: f64,
}

impl PerspectiveEdge {
    /// An edge observing `vertex` at the normalized image point `observed`.
    pub fn new(vertex: crate::VertexId, observed: [f64; 2], weight: f64) -> Self {
        Self { vertex: [vertex], observed, weight }
    }
}

impl Edge for PerspectiveEdge {
    fn dim(&self) -> usize {
        2
    }
    fn vertices(&self) -> &[crate::VertexId] {
        &self.vertex
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let p = v.get::<crate::math::Vector3<f64>>(self.vertex[0]);
        out[0] = p.x / p.z - self.observed[0];
        out[1] = p.y / p.z - self.observed[1];
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let p = v.get::<crate::math::Vector3<f64>>(self.vertex[0]);
        let iz = 1.0 / p.z;
        let j = jac.vertex_mut(0);
        j.copy_from_slice(&[iz, 0.0, -p.x * iz * iz, 0.0, iz, -p.y * iz * iz]);
        Derivatives::Analytic
    }
    fn information(&self) -> crate::Information<'_> {
        crate::Information::Scalar(self.weight)
    }
}

/// An edge holding two R^3 points at a distance: `e = |a - b| - length`.
#[derive(Clone, Debug)]
pub struct DistanceEdge {
    vertices: [crate::VertexId; 2],
    /// The target distance.
    pub length: f64,
    /// Weight of the squared error.
    pub weight: f64,
}

impl DistanceEdge {
    /// An edge holding `a` and `b` at `length`.
    pub fn new(a: crate::VertexId, b: crate::VertexId, length: f64, weight: f64) -> Self {
        Self { vertices: [a, b], length, weight }
    }
}

impl Edge for DistanceEdge {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[crate::VertexId] {
        &self.vertices
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let a = v.get::<crate::math::Vector3<f64>>(self.vertices[0]);
        let b = v.get::<crate::math::Vector3<f64>>(self.vertices[1]);
        out[0] = (a - b).norm() - self.length;
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let a = v.get::<crate::math::Vector3<f64>>(self.vertices[0]);
        let b = v.get::<crate::math::Vector3<f64>>(self.vertices[1]);
        let d = a - b;
        let u = d / d.norm().max(1e-12);
        jac.vertex_mut(0).copy_from_slice(u.as_slice());
        jac.vertex_mut(1).copy_from_slice((-u).as_slice());
        Derivatives::Analytic
    }
    fn information(&self) -> crate::Information<'_> {
        crate::Information::Scalar(self.weight)
    }
}

/// A problem the size of one frame of human pose lifting, without any human
/// model: `n` points in R^3 joined as a tree (`parent(k) = (k - 1) / 2`) by
/// [`DistanceEdge`]s, each observed by a [`PerspectiveEdge`], plus one distance
/// edge between the first and last points and a weak depth prior on point 0,
/// which fixes the scale: `2n + 1` edges. With `n = 15` that is 45 unknowns and
/// 31 edges. The initial guess is the truth perturbed by `noise` metres.
pub fn point_tree(n: usize, noise: f64, seed: u64) -> Synthetic<crate::math::Vector3<f64>> {
    use crate::math::Vector3;
    let mut rng = Rng::new(seed);
    let mut truth = Vec::with_capacity(n);
    for k in 0..n {
        let base = if k == 0 { Vector3::new(0.0, 0.0, 4.0) } else { truth[(k - 1) / 2] };
        let dir = Vector3::new(rng.normal(), rng.normal(), 0.5 * rng.normal()).normalize();
        truth.push(base + dir * (0.25 + 0.2 * rng.uniform()));
    }
    let mut graph = Graph::new();
    let ids: Vec<_> = truth
        .iter()
        .map(|p| {
            graph.add_vertex(p + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * noise)
        })
        .collect();
    for (k, p) in truth.iter().enumerate() {
        let observed = [p.x / p.z, p.y / p.z];
        let _ = graph.add_edge(PerspectiveEdge { vertex: [ids[k]], observed, weight: 1e4 });
        if k > 0 {
            let parent = (k - 1) / 2;
            let length = (p - truth[parent]).norm();
            let _ = graph.add_edge(DistanceEdge {
                vertices: [ids[k], ids[parent]],
                length,
                weight: 1e2,
            });
        }
    }
    let _ = graph.add_edge(DistanceEdge {
        vertices: [ids[0], ids[n - 1]],
        length: (truth[0] - truth[n - 1]).norm(),
        weight: 1e2,
    });
    let _ = graph.add_edge(DepthPrior { vertex: [ids[0]], depth: truth[0].z, weight: 1.0 });
    Synthetic { graph, ids, truth }
}

/// A weak prior on the `z` coordinate of an R^3 point.
#[derive(Clone, Debug)]
struct DepthPrior {
    vertex: [crate::VertexId; 1],
    depth: f64,
    weight: f64,
}

impl Edge for DepthPrior {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[crate::VertexId] {
        &self.vertex
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out[0] = v.get::<crate::math::Vector3<f64>>(self.vertex[0]).z - self.depth;
    }
    fn jacobians(&self, _v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        jac.vertex_mut(0).copy_from_slice(&[0.0, 0.0, 1.0]);
        Derivatives::Analytic
    }
    fn information(&self) -> crate::Information<'_> {
        crate::Information::Scalar(self.weight)
    }
}

/// A harder version of a pose graph: Gaussian noise of `sigma` radians on every
/// [`crate::edges::EdgeSe2`] and [`crate::edges::EdgeSe3`] rotation measurement
/// (about each axis, for SE(3)), then the guess re-composed along the odometry
/// edges `(k, k + 1)` from the first vertex. This is how Carlone et al. built
/// M3500a, b and c from M3500 (sigma 0.1, 0.2 and 0.3 rad): graphs whose
/// odometry start lies far from the optimum's basin. Returns the number of edges
/// perturbed.
pub fn noisy_rotations(graph: &mut Graph, sigma: f64, seed: u64) -> usize {
    use crate::edges::{EdgeSe2, EdgeSe3};
    use crate::math::{UnitQuaternion, Vector3};
    use crate::{EdgeId, Se2, Se3};
    let mut rng = Rng::new(seed);
    let mut perturbed = 0;
    let mut odometry2 = Vec::new();
    let mut odometry3 = Vec::new();
    for e in 0..graph.edge_count() {
        let id = EdgeId::from_index(e);
        if let Some(edge) = graph.edge_mut::<EdgeSe2>(id) {
            let z = &mut edge.measurement;
            *z = Se2::new(z.translation.x, z.translation.y, z.angle() + sigma * rng.normal());
            perturbed += 1;
            let (i, j) = edge.vertices_pair();
            if j.index() == i.index() + 1 {
                odometry2.push((i, j, edge.measurement));
            }
        } else if let Some(edge) = graph.edge_mut::<EdgeSe3>(id) {
            let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * sigma;
            let z = &mut edge.measurement;
            z.rotation *= UnitQuaternion::from_scaled_axis(noise);
            perturbed += 1;
            let (i, j) = edge.vertices_pair();
            if j.index() == i.index() + 1 {
                odometry3.push((i, j, edge.measurement));
            }
        }
    }
    odometry2.sort_by_key(|&(i, _, _)| i.index());
    for (i, j, z) in odometry2 {
        if let Some(&xi) = graph.vertex::<Se2>(i)
            && let Some(xj) = graph.vertex_mut::<Se2>(j)
        {
            *xj = xi.compose(&z);
        }
    }
    odometry3.sort_by_key(|&(i, _, _)| i.index());
    for (i, j, z) in odometry3 {
        if let Some(&xi) = graph.vertex::<Se3>(i)
            && let Some(xj) = graph.vertex_mut::<Se3>(j)
        {
            *xj = xi.compose(&z);
        }
    }
    perturbed
}
