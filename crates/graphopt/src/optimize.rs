//! Levenberg–Marquardt and Gauss–Newton over a [`Graph`].

use std::time::{Duration, Instant};

use crate::edge::{Derivatives, Jacobians, Vertices};
use crate::error::{Error, NonFiniteKind};
use crate::graph::Graph;
use crate::kernel::{robust_cost, robust_weight, robustify};
use crate::linear::{Backend, Block, BlockPattern, DENSE_MAX_DIM, LinearSolver, LinearSolverKind};
use crate::vertex::DynVertex;

/// The iteration scheme.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Algorithm {
    /// Levenberg–Marquardt with Nielsen's damping update, as g2o's
    /// `OptimizationAlgorithmLevenberg`:
    /// solve `(H + lambda I) delta = -g`; with the gain ratio
    /// `rho = (F(x) - F(x + delta)) / (delta^T (lambda delta - g))`,
    /// accept if `rho > 0` and set `lambda *= max(1/3, 1 - (2 rho - 1)^3)`, `nu = 2`;
    /// otherwise reject, `lambda *= nu`, `nu *= 2` (and at least
    /// [`Params::rejection_lambda`]).
    /// The initial `lambda` is `tau * max(diag H)`.
    #[default]
    LevenbergMarquardt,
    /// Gauss–Newton: `H delta = -g`, every step accepted. A singular `H` (an
    /// unconstrained gauge) is damped by `1e-9 * max(diag H)`, growing tenfold
    /// until the factorization succeeds, and counted in the report.
    GaussNewton,
    /// Powell's dogleg, as GTSAM's `DoglegOptimizer` and Ceres' `DOGLEG`: a trust
    /// region of radius `Delta` over the tangent step. Each linearization solves
    /// the Gauss–Newton step `h_gn` (`H h_gn = -g`) and the Cauchy point
    /// `h_sd = -(g^T g / g^T H g) g`; the step is `h_gn` if it fits in the region,
    /// else the steepest-descent step cut at `Delta` if even `h_sd` does not, else
    /// the point where the segment from `h_sd` to `h_gn` leaves the region. With
    /// the gain ratio `rho` of actual to predicted decrease, the step is accepted
    /// if `rho > 0`; `Delta` triples (at least to `3 |h|`) if `rho > 0.75` and halves if
    /// `rho < 0.25`. A rejected step only shrinks `Delta`: the two candidate
    /// steps are kept, so no new factorization is needed. The first `Delta` is
    /// [`Params::trust_radius`], or the first Gauss–Newton step's length.
    Dogleg,
}

/// Options of [`optimize`]. Every field has a documented default.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// Default: [`Algorithm::LevenbergMarquardt`].
    pub algorithm: Algorithm,
    /// Stop after this many iterations (a report, not an error). Default: `100`.
    pub max_iterations: usize,
    /// Stop when the cost falls below this. Default: `0.0`.
    pub abs_cost_tol: f64,
    /// Stop when an accepted step lowers the cost by less than this fraction.
    /// Default: `1e-6`.
    pub rel_cost_tol: f64,
    /// Stop when `|delta| <= step_tol * (|x| + step_tol)`, `x` the tangent
    /// increments so far. Default: `1e-10`.
    pub step_tol: f64,
    /// Stop when `max |g_i| <= gradient_tol`. Default: `1e-12`.
    pub gradient_tol: f64,
    /// LM: initial `lambda = tau * max(diag H)`. Default: `1e-10`.
    ///
    /// g2o uses `1e-5`; on the standard pose graphs that damps the soft, long
    /// chain modes so much that LM needs 29 iterations on M3500 where `1e-10`
    /// needs 6 (docs/graphopt.md has the measurement). A step that raises the
    /// cost is still rejected and `lambda` grows by Nielsen's rule, so a poor
    /// start costs iterations, not correctness.
    pub tau: f64,
    /// LM: after a rejected step, `lambda` rises at least to this. `None` (the
    /// default) leaves it to Nielsen's rule alone.
    ///
    /// For a sequence of like problems, such as a tracker's frames: pass the
    /// damping at which the previous solve accepted its first step
    /// ([`Report::accepted_lambda`]), or a fraction of it. Each solve still
    /// tries the nearly undamped step first (`tau`), but when that step is
    /// rejected, it goes straight to a damping known to work. Otherwise it would
    /// climb there by doubling, one rejected step (a factorization and a cost)
    /// at a time. In the pose lifter's solves that climb was most of the work:
    /// about 15 rejected steps per frame against 5 accepted
    /// (docs/benchmarks.md).
    pub rejection_lambda: Option<f64>,
    /// LM: the first step's damping is at least this, where `tau` alone
    /// would start lower. `None` (the default) starts at `tau * max(diag H)`.
    ///
    /// For a sequence of like problems, with [`Params::rejection_lambda`]:
    /// a fraction of the damping at which the previous solve accepted its
    /// first step ([`Report::accepted_lambda`]), so that a solve whose nearly
    /// undamped step would be rejected does not try it. In the pose lifter's
    /// streams, a start at half that damping cut the rejected steps per frame
    /// from 3.7 to 2.3 (docs/benchmarks.md). A start too high costs accepted
    /// steps: each is shorter than it could be.
    pub initial_lambda: Option<f64>,
    /// LM: after a rejected step `delta`, `lambda` rises at least to this
    /// multiple of the model's curvature along it,
    /// `mu = delta^T H delta / delta^T delta` (from the solve itself:
    /// `(-g^T delta) / |delta|^2 - lambda`). 0 (the default) leaves it to
    /// Nielsen's rule alone, as g2o.
    ///
    /// While `lambda` is far below the curvature of the step's directions,
    /// the damped step hardly changes with it: Nielsen's doubling from a small
    /// `lambda` tries the same rejected step again and again before it begins
    /// to shorten (on the pose lifter's detections, runs of seven rejected
    /// steps in a row, each a factorization and a cost, with the step's length
    /// unchanged to three digits through the first four). With `k` here, the
    /// next try is shorter along `delta` at once, by about `1 / (1 + k)`.
    /// For small problems whose rejections come from stiff terms (the pose
    /// lifter's frames, `k = 0.3`); a pose graph's soft long chains converge
    /// far more slowly with it from a poor start, so leave it 0 there
    /// (docs/graphopt.md has both measurements).
    pub rejection_curvature: f64,
    /// LM and dogleg: give up after this many consecutive rejected steps.
    /// Default: `10`.
    pub max_rejections: usize,
    /// Dogleg: the initial trust-region radius over the tangent step. `None`
    /// (the default) starts at the first Gauss–Newton step's length, so that a
    /// good model is trusted at once; GTSAM starts at `1.0`.
    pub trust_radius: Option<f64>,
    /// Default: [`LinearSolver::Auto`].
    pub linear_solver: LinearSolver,
    /// LM: linearize the step after which a solve stops, so that a state whose
    /// Jacobian is not finite is rejected as one whose residual is not
    /// (default: `true`). Nothing else uses that linearization. With `false`
    /// the step is accepted on its cost alone, and the state returned may have
    /// a non-finite Jacobian, which the next solve from it reports at iteration
    /// 0. For short warm-started solves it is a large share of the work: one
    /// linearization in three of the pose lifter's, whose edges have finite
    /// Jacobians wherever their residuals are finite (docs/benchmarks.md).
    pub check_final_jacobians: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            algorithm: Algorithm::default(),
            max_iterations: 100,
            abs_cost_tol: 0.0,
            rel_cost_tol: 1e-6,
            step_tol: 1e-10,
            gradient_tol: 1e-12,
            tau: 1e-10,
            rejection_lambda: None,
            initial_lambda: None,
            rejection_curvature: 0.0,
            max_rejections: 10,
            trust_radius: None,
            linear_solver: LinearSolver::Auto,
            check_final_jacobians: true,
        }
    }
}

/// LM's damping and its growth factor after a rejected step: Nielsen's rule,
/// then at least [`Params::rejection_lambda`].
fn raised(lambda: f64, nu: f64, params: &Params) -> (f64, f64) {
    let raised = lambda * nu;
    let floor = params.rejection_lambda.filter(|l| l.is_finite()).unwrap_or(0.0);
    (raised.max(floor), nu * 2.0)
}

/// [`Params::rejection_curvature`] times the curvature of the model along a
/// `step` solved from `(H + lambda I) step = -gradient`: `step^T H step /
/// |step|^2`, which is `(-gradient^T step) / |step|^2 - lambda`; 0 when it is
/// not a positive finite number.
pub(crate) fn curvature_floor(step: &[f64], gradient: &[f64], lambda: f64, params: &Params) -> f64 {
    let k = params.rejection_curvature;
    if !(k > 0.0 && k.is_finite()) {
        return 0.0;
    }
    let (gd, dd) =
        step.iter().zip(gradient).fold((0.0, 0.0), |(gd, dd), (d, g)| (gd + d * g, dd + d * d));
    let mu = -gd / dd - lambda;
    if mu.is_finite() && mu > 0.0 { k * mu } else { 0.0 }
}

/// Why the optimizer stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Termination {
    /// The cost fell below [`Params::abs_cost_tol`].
    AbsoluteCost,
    /// An accepted step gained less than [`Params::rel_cost_tol`].
    RelativeCost,
    /// The step fell below [`Params::step_tol`].
    StepSize,
    /// The gradient fell below [`Params::gradient_tol`].
    Gradient,
    /// [`Params::max_iterations`] was reached.
    MaxIterations,
    /// LM: [`Params::max_rejections`] steps in a row raised the cost: the state
    /// is (numerically) a local minimum.
    NoImprovement,
    /// Every vertex is fixed, or no edge touches a free vertex.
    NothingToOptimize,
}

/// What an optimization did.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// `sum e^T Omega e` before (no robust kernel: g2o's `chi2`).
    pub initial_chi2: f64,
    /// `sum e^T Omega e` after.
    pub final_chi2: f64,
    /// The minimized cost `sum rho(e^T Omega e)` before.
    pub initial_cost: f64,
    /// The minimized cost after.
    pub final_cost: f64,
    /// Linearizations performed (accepted steps, for LM).
    pub iterations: usize,
    /// Steps tried and rejected: LM steps that raised the cost or reached a
    /// non-finite state, and Gauss-Newton steps halved because they reached a
    /// non-finite state.
    pub rejected_steps: usize,
    /// Factorizations that failed and were retried with more damping.
    pub failed_factorizations: usize,
    /// Why it stopped.
    pub termination: Termination,
    /// LM: the damping `lambda` of the first accepted step (`None` if no step
    /// was accepted, and for the other algorithms); see
    /// [`Params::rejection_lambda`].
    pub accepted_lambda: Option<f64>,
    /// Which linear solver ran.
    pub linear_solver: LinearSolverKind,
    /// Wall time of the whole call, including structure analysis if it ran.
    pub elapsed: Duration,
}

/// Cached structure and buffers for optimizing one graph repeatedly.
///
/// Building it analyzes the graph (which vertices are free, the block pattern of
/// `H`, the fill-reducing ordering and the symbolic factorization); each call of
/// [`Workspace::optimize`] then allocates nothing. If the graph's structure
/// changed (a vertex or edge added, a vertex fixed or freed) the workspace
/// rebuilds itself.
#[derive(Debug)]
pub struct Workspace {
    identity: (u64, u64),
    solver_choice: LinearSolver,
    /// Free index of each vertex, `u32::MAX` if fixed.
    free_index: Vec<u32>,
    /// Vertex index of each free vertex.
    free_vertices: Vec<u32>,
    pattern: BlockPattern,
    /// Per edge: start into `jac_offsets` (m + 1 entries) and into `pairs`.
    edge_jac: Vec<usize>,
    jac_offsets: Vec<usize>,
    /// Tangent dimension of each edge's vertices, indexed like `jac_offsets`.
    vertex_dims: Vec<usize>,
    edge_pairs: Vec<usize>,
    pairs: Vec<Pair>,
    /// Relevant edges (touching at least one free vertex).
    active_edges: Vec<u32>,
    pub(crate) blocks: Vec<f64>,
    diag_pos: Vec<usize>,
    pub(crate) diag: Vec<f64>,
    pub(crate) gradient: Vec<f64>,
    /// `blocks`, `diag` and `gradient` at the state before an LM trial step,
    /// swapped back when the step is rejected instead of linearizing again.
    saved: [Vec<f64>; 3],
    step: Vec<f64>,
    residual: Vec<f64>,
    weighted: Vec<f64>,
    jacobian: Vec<f64>,
    weighted_jacobian: Vec<f64>,
    /// Per edge: [`Edge::provides_second_order`].
    second_order_edges: Vec<bool>,
    /// One Hessian block of [`Edge::second_order`].
    second_order: Vec<f64>,
    probe_residual: Vec<f64>,
    backups: Vec<Box<dyn DynVertex>>,
    probes: Vec<Box<dyn DynVertex>>,
    pub(crate) backend: Backend,
}

/// A pair of an edge's vertices whose block `J_row^T Omega J_col` goes to `block`.
#[derive(Clone, Copy, Debug)]
struct Pair {
    row: u16,
    col: u16,
    block: u32,
}

/// Optimizes `graph` in place.
///
/// This builds a [`Workspace`] each call; to optimize the same graph many times
/// (e.g. once per video frame), keep a [`Workspace`] and call
/// [`Workspace::optimize`].
///
/// # Errors
///
/// [`Error::EmptyGraph`] for a graph without vertices, [`Error::NonFinite`] if
/// an edge's residual or Jacobian is NaN or infinite at an accepted state (the
/// graph is left at the last finite state).
///
/// # Examples
///
/// ```
/// use graphopt::{Graph, Params, Se2, edges::EdgeSe2, optimize};
/// use nalgebra::Matrix3;
///
/// let mut graph = Graph::new();
/// let a = graph.add_vertex(Se2::identity());
/// let b = graph.add_vertex(Se2::new(0.5, 0.1, 0.2));
/// graph.set_fixed(a, true);
/// graph.add_edge(EdgeSe2::new(a, b, Se2::new(1.0, 0.0, 0.0), Matrix3::identity()))?;
/// let report = optimize(&mut graph, &Params::default())?;
/// assert!(report.final_chi2 < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn optimize(graph: &mut Graph, params: &Params) -> Result<Report, Error> {
    let start = Instant::now();
    let mut ws = Workspace::new(graph, params.linear_solver)?;
    let mut report = ws.optimize(graph, params)?;
    report.elapsed = start.elapsed();
    Ok(report)
}

impl Workspace {
    /// Analyzes `graph`'s structure for the given linear solver.
    ///
    /// # Errors
    ///
    /// [`Error::EmptyGraph`] for a graph without vertices, [`Error::LinearSolver`] if
    /// faer cannot order or analyze its structure.
    pub fn new(graph: &Graph, solver: LinearSolver) -> Result<Self, Error> {
        if graph.vertex_count() == 0 {
            return Err(Error::EmptyGraph);
        }
        let nv = graph.vertex_count();
        let mut free_index = vec![u32::MAX; nv];
        let mut free_vertices = Vec::new();
        let mut offsets = vec![0usize];
        for (v, (free, &fixed)) in free_index.iter_mut().zip(&graph.fixed).enumerate() {
            if !fixed {
                *free = free_vertices.len() as u32;
                free_vertices.push(v as u32);
                offsets.push(offsets.last().copied().unwrap_or(0) + graph.values[v].dim());
            }
        }
        let nf = free_vertices.len();

        // Blocks: diagonal ones first, then off-diagonal ones in order of appearance.
        let mut blocks = Vec::new();
        let mut len = 0usize;
        let mut diagonal = Vec::with_capacity(nf);
        for f in 0..nf {
            let d = offsets[f + 1] - offsets[f];
            diagonal.push(blocks.len() as u32);
            blocks.push(Block { row: f as u32, col: f as u32, start: len });
            len += d * d;
        }
        let mut off_diag = std::collections::BTreeMap::<(u32, u32), u32>::new();
        let mut edge_jac = Vec::with_capacity(graph.edge_count() + 1);
        let mut jac_offsets = Vec::new();
        let mut vertex_dims = Vec::new();
        let mut edge_pairs = Vec::with_capacity(graph.edge_count() + 1);
        let mut pairs = Vec::new();
        let mut active_edges = Vec::new();
        let (mut max_dim, mut max_jac, mut max_vertex_dim) = (0usize, 0usize, 0usize);
        for (e, edge) in graph.edges.iter().enumerate() {
            let dim = edge.dim();
            let ids = edge.vertices();
            edge_jac.push(jac_offsets.len());
            edge_pairs.push(pairs.len());
            let mut acc = 0usize;
            jac_offsets.push(0);
            for id in ids {
                let d = graph.values[id.index()].dim();
                acc += dim * d;
                jac_offsets.push(acc);
                vertex_dims.push(d);
            }
            vertex_dims.push(0);
            max_dim = max_dim.max(dim);
            max_vertex_dim = ids
                .iter()
                .map(|id| graph.values[id.index()].dim())
                .fold(max_vertex_dim, usize::max);
            max_jac = max_jac.max(acc);
            let mut any_free = false;
            for (k, a) in ids.iter().enumerate() {
                let fa = free_index[a.index()];
                if fa == u32::MAX {
                    continue;
                }
                any_free = true;
                for (l, b) in ids.iter().enumerate().skip(k) {
                    let fb = free_index[b.index()];
                    if fb == u32::MAX {
                        continue;
                    }
                    let (row, col, r, c) = if fa <= fb { (k, l, fa, fb) } else { (l, k, fb, fa) };
                    let block = if r == c {
                        diagonal[r as usize]
                    } else {
                        *off_diag.entry((r, c)).or_insert_with(|| {
                            let dr = offsets[r as usize + 1] - offsets[r as usize];
                            let dc = offsets[c as usize + 1] - offsets[c as usize];
                            blocks.push(Block { row: r, col: c, start: len });
                            len += dr * dc;
                            (blocks.len() - 1) as u32
                        })
                    };
                    pairs.push(Pair { row: row as u16, col: col as u16, block });
                }
            }
            if any_free {
                active_edges.push(e as u32);
            }
        }
        edge_jac.push(jac_offsets.len());
        edge_pairs.push(pairs.len());

        let pattern = BlockPattern { offsets, blocks, diagonal, len };
        let n = pattern.dim();
        let kind = match solver {
            LinearSolver::Dense => LinearSolverKind::Dense,
            LinearSolver::Sparse => LinearSolverKind::Sparse,
            LinearSolver::Auto if n <= DENSE_MAX_DIM => LinearSolverKind::Dense,
            LinearSolver::Auto => LinearSolverKind::Sparse,
        };
        let backend = Backend::new(&pattern, kind).map_err(Error::LinearSolver)?;
        let diag_pos = pattern.diagonal_positions();
        let backups = free_vertices.iter().map(|&v| graph.values[v as usize].clone_box()).collect();
        let probes = graph.values.iter().map(|v| v.clone_box()).collect();
        Ok(Self {
            identity: graph.identity(),
            solver_choice: solver,
            free_index,
            free_vertices,
            saved: [vec![0.0; pattern.len], vec![0.0; n], vec![0.0; n]],
            blocks: vec![0.0; pattern.len],
            pattern,
            edge_jac,
            jac_offsets,
            vertex_dims,
            edge_pairs,
            pairs,
            active_edges,
            diag: vec![0.0; n],
            diag_pos,
            gradient: vec![0.0; n],
            step: vec![0.0; n],
            residual: vec![0.0; max_dim],
            weighted: vec![0.0; max_dim],
            jacobian: vec![0.0; max_jac],
            weighted_jacobian: vec![0.0; max_jac],
            second_order_edges: graph.edges.iter().map(|e| e.provides_second_order()).collect(),
            second_order: vec![0.0; max_vertex_dim * max_vertex_dim],
            probe_residual: vec![0.0; 2 * max_dim],
            backups,
            probes,
            backend,
        })
    }

    /// The number of scalar unknowns.
    pub fn dim(&self) -> usize {
        self.pattern.dim()
    }

    /// The linear solver this workspace uses.
    pub fn linear_solver(&self) -> LinearSolverKind {
        self.backend.kind()
    }

    /// Optimizes `graph` in place, reusing the cached structure.
    ///
    /// # Errors
    ///
    /// As [`optimize`].
    pub fn optimize(&mut self, graph: &mut Graph, params: &Params) -> Result<Report, Error> {
        let start = Instant::now();
        if graph.identity() != self.identity {
            *self = Workspace::new(graph, self.solver_choice)?;
        }
        let mut report = match params.algorithm {
            Algorithm::LevenbergMarquardt => self.levenberg_marquardt(graph, params)?,
            Algorithm::GaussNewton => self.gauss_newton(graph, params)?,
            Algorithm::Dogleg => self.dogleg(graph, params)?,
        };
        report.elapsed = start.elapsed();
        Ok(report)
    }

    fn empty_report(&self, chi2: f64, cost: f64, termination: Termination) -> Report {
        Report {
            initial_chi2: chi2,
            final_chi2: chi2,
            initial_cost: cost,
            final_cost: cost,
            iterations: 0,
            rejected_steps: 0,
            failed_factorizations: 0,
            termination,
            accepted_lambda: None,
            linear_solver: self.backend.kind(),
            elapsed: Duration::ZERO,
        }
    }

    fn levenberg_marquardt(&mut self, graph: &mut Graph, params: &Params) -> Result<Report, Error> {
        let (mut chi2, mut cost) = self.linearize(graph, 0)?;
        let mut report = self.empty_report(chi2, cost, Termination::MaxIterations);
        if self.dim() == 0 || self.active_edges.is_empty() {
            report.termination = Termination::NothingToOptimize;
            return Ok(report);
        }
        let max_diag = self.diag.iter().fold(0.0f64, |m, &d| m.max(d.abs()));
        let start = params.initial_lambda.filter(|l| l.is_finite()).unwrap_or(0.0);
        let mut lambda = (params.tau * max_diag.max(1e-12)).max(start);
        let mut nu = 2.0;
        let mut x_norm = 0.0f64;
        let mut iteration = 0;
        loop {
            if let Some(t) = self.converged(cost, iteration, params) {
                report.termination = t;
                break;
            }
            iteration += 1;
            let mut rejections = 0;
            let mut accepted = false;
            let mut stop = None;
            while rejections < params.max_rejections {
                for (s, g) in self.step.iter_mut().zip(&self.gradient) {
                    *s = -g;
                }
                if !self.backend.solve(&self.diag, lambda, &mut self.step) {
                    report.failed_factorizations += 1;
                    (lambda, nu) = raised(lambda, nu, params);
                    rejections += 1;
                    continue;
                }
                let step_norm = self.step.iter().map(|s| s * s).sum::<f64>().sqrt();
                if step_norm <= params.step_tol * (x_norm + params.step_tol) {
                    stop = Some(Termination::StepSize);
                    break;
                }
                let predicted: f64 =
                    self.step.iter().zip(&self.gradient).map(|(d, g)| d * (lambda * d - g)).sum();
                // The trial point's cost alone decides; only an accepted step is
                // linearized (rejections outnumber accepted steps two to one in
                // the lifter's solves; docs/benchmarks.md). The system of the
                // state before is kept, in case the linearization fails.
                // A step predicted not to lower the cost is rejected unseen,
                // and a trial's cost is summed only while it can still be
                // accepted: with `predicted > 0`, `rho > 0` is `new_cost < cost`.
                self.save_and_apply(graph);
                let trial = if predicted > 0.0 { self.cost(graph, cost) } else { None };
                if let Some((new_chi2, new_cost)) = trial {
                    let rho = (cost - new_cost) / predicted;
                    if new_cost.is_finite() && rho > 0.0 {
                        let gain = (cost - new_cost) / cost.max(f64::MIN_POSITIVE);
                        // Unless asked to check its Jacobians, a step after
                        // which the solve stops is not linearized: nothing
                        // would use its system.
                        let last = if gain < params.rel_cost_tol {
                            Some(Termination::RelativeCost)
                        } else if new_cost <= params.abs_cost_tol {
                            Some(Termination::AbsoluteCost)
                        } else if iteration >= params.max_iterations {
                            Some(Termination::MaxIterations)
                        } else {
                            None
                        };
                        let skip = last.is_some() && !params.check_final_jacobians;
                        let linearized = if skip {
                            Some((new_chi2, new_cost))
                        } else {
                            self.swap_system();
                            let known = Some((new_chi2, new_cost));
                            let l = self.linearize_at(graph, iteration, known).ok();
                            if l.is_none() {
                                // A non-finite Jacobian: the step is rejected after all.
                                self.swap_system();
                            }
                            l
                        };
                        if let Some((new_chi2, new_cost)) = linearized {
                            report.accepted_lambda.get_or_insert(lambda);
                            lambda *= (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3));
                            nu = 2.0;
                            x_norm += step_norm;
                            accepted = true;
                            (chi2, cost) = (new_chi2, new_cost);
                            // Linearized, the state is checked as before every
                            // iteration: its gradient first.
                            if skip || last == Some(Termination::RelativeCost) {
                                stop = last;
                            }
                            break;
                        }
                    }
                }
                // Rejected (or not finite): back to the previous state, whose
                // system the backend still holds.
                self.restore(graph);
                report.rejected_steps += 1;
                rejections += 1;
                let floor = curvature_floor(&self.step, &self.gradient, lambda, params);
                (lambda, nu) = raised(lambda, nu, params);
                lambda = lambda.max(floor);
            }
            if accepted {
                report.iterations = iteration;
            }
            if let Some(t) = stop {
                report.termination = t;
                break;
            }
            if !accepted {
                report.termination = Termination::NoImprovement;
                break;
            }
        }
        report.final_chi2 = chi2;
        report.final_cost = cost;
        Ok(report)
    }

    fn gauss_newton(&mut self, graph: &mut Graph, params: &Params) -> Result<Report, Error> {
        const GN_MAX_HALVINGS: usize = 30;
        let (mut chi2, mut cost) = self.linearize(graph, 0)?;
        let mut report = self.empty_report(chi2, cost, Termination::MaxIterations);
        if self.dim() == 0 || self.active_edges.is_empty() {
            report.termination = Termination::NothingToOptimize;
            return Ok(report);
        }
        let mut x_norm = 0.0f64;
        for iteration in 1..=params.max_iterations {
            if cost <= params.abs_cost_tol {
                report.termination = Termination::AbsoluteCost;
                break;
            }
            if self.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs())) <= params.gradient_tol {
                report.termination = Termination::Gradient;
                break;
            }
            let max_diag = self.diag.iter().fold(0.0f64, |m, &d| m.max(d.abs())).max(1e-12);
            let mut lambda = 0.0;
            loop {
                for (s, g) in self.step.iter_mut().zip(&self.gradient) {
                    *s = -g;
                }
                if self.backend.solve(&self.diag, lambda, &mut self.step) {
                    break;
                }
                report.failed_factorizations += 1;
                lambda = if lambda == 0.0 { 1e-9 * max_diag } else { lambda * 10.0 };
                if lambda > 1e12 * max_diag {
                    report.termination = Termination::NoImprovement;
                    report.final_chi2 = chi2;
                    report.final_cost = cost;
                    return Ok(report);
                }
            }
            let step_norm = self.step.iter().map(|s| s * s).sum::<f64>().sqrt();
            if step_norm <= params.step_tol * (x_norm + params.step_tol) {
                report.termination = Termination::StepSize;
                break;
            }
            x_norm += step_norm;
            self.save_and_apply(graph);
            let previous = cost;
            // A step into NaN or infinity is halved until the state is finite
            // again (Gauss-Newton has no damping to raise); after
            // `GN_MAX_HALVINGS` the last finite state is kept and the error
            // names the edge.
            let mut halvings = 0;
            loop {
                match self.linearize(graph, iteration) {
                    Ok(v) => {
                        (chi2, cost) = v;
                        break;
                    }
                    Err(e) => {
                        self.restore(graph);
                        if halvings == GN_MAX_HALVINGS {
                            return Err(e);
                        }
                        halvings += 1;
                        report.rejected_steps += 1;
                        self.step.iter_mut().for_each(|s| *s *= 0.5);
                        self.save_and_apply(graph);
                    }
                }
            }
            report.iterations = iteration;
            if ((previous - cost) / previous.max(f64::MIN_POSITIVE)).abs() < params.rel_cost_tol {
                report.termination = Termination::RelativeCost;
                break;
            }
        }
        report.final_chi2 = chi2;
        report.final_cost = cost;
        Ok(report)
    }

    fn dogleg(&mut self, graph: &mut Graph, params: &Params) -> Result<Report, Error> {
        let (mut chi2, mut cost) = self.linearize(graph, 0)?;
        let mut report = self.empty_report(chi2, cost, Termination::MaxIterations);
        if self.dim() == 0 || self.active_edges.is_empty() {
            report.termination = Termination::NothingToOptimize;
            return Ok(report);
        }
        let n = self.dim();
        let mut gauss_newton = vec![0.0; n];
        let mut steepest = vec![0.0; n];
        let mut hg = vec![0.0; n];
        let mut radius = params.trust_radius.unwrap_or(0.0);
        let mut x_norm = 0.0f64;
        let mut iteration = 0;
        'outer: loop {
            if let Some(t) = self.converged(cost, iteration, params) {
                report.termination = t;
                break;
            }
            iteration += 1;
            // The Cauchy point, from H g over the block storage.
            self.h_times(&self.gradient, &mut hg);
            let gg: f64 = self.gradient.iter().map(|g| g * g).sum();
            let ghg: f64 = self.gradient.iter().zip(&hg).map(|(g, h)| g * h).sum();
            let alpha = if ghg > 0.0 { gg / ghg } else { 0.0 };
            for (s, g) in steepest.iter_mut().zip(&self.gradient) {
                *s = -alpha * g;
            }
            // The Gauss-Newton step, damped only if H is singular.
            let max_diag = self.diag.iter().fold(0.0f64, |m, &d| m.max(d.abs())).max(1e-12);
            let mut lambda = 0.0;
            loop {
                for (s, g) in gauss_newton.iter_mut().zip(&self.gradient) {
                    *s = -g;
                }
                if self.backend.solve(&self.diag, lambda, &mut gauss_newton) {
                    break;
                }
                report.failed_factorizations += 1;
                lambda = if lambda == 0.0 { 1e-9 * max_diag } else { lambda * 10.0 };
                if lambda > 1e12 * max_diag {
                    report.termination = Termination::NoImprovement;
                    break 'outer;
                }
            }
            let gn_norm = norm(&gauss_newton);
            let sd_norm = norm(&steepest);
            if radius <= 0.0 {
                radius = gn_norm;
            }
            let mut rejections = 0;
            let mut accepted = false;
            let mut stop = None;
            while rejections < params.max_rejections {
                // The dogleg point inside the region.
                if gn_norm <= radius {
                    self.step.copy_from_slice(&gauss_newton);
                } else if sd_norm >= radius {
                    let scale = radius / sd_norm.max(f64::MIN_POSITIVE);
                    for (d, s) in self.step.iter_mut().zip(&steepest) {
                        *d = scale * s;
                    }
                } else {
                    // |sd + beta (gn - sd)| = radius, beta in [0, 1].
                    let (mut a, mut b) = (0.0, 0.0);
                    for (s, g) in steepest.iter().zip(&gauss_newton) {
                        let d = g - s;
                        a += d * d;
                        b += s * d;
                    }
                    let c = sd_norm * sd_norm - radius * radius;
                    let beta =
                        if a > 0.0 { (-b + (b * b - a * c).max(0.0).sqrt()) / a } else { 0.0 };
                    for ((d, s), g) in self.step.iter_mut().zip(&steepest).zip(&gauss_newton) {
                        *d = s + beta * (g - s);
                    }
                }
                let step_norm = norm(&self.step);
                if step_norm <= params.step_tol * (x_norm + params.step_tol) {
                    stop = Some(Termination::StepSize);
                    break;
                }
                // The model's decrease, -2 g^T h - h^T H h (cost = sum e^T Omega e).
                self.h_times(&self.step, &mut hg);
                let predicted: f64 = self
                    .step
                    .iter()
                    .zip(&self.gradient)
                    .zip(&hg)
                    .map(|((h, g), hh)| -2.0 * g * h - h * hh)
                    .sum();
                self.save_and_apply(graph);
                self.swap_system();
                let trial = self.linearize(graph, iteration);
                if let Ok((new_chi2, new_cost)) = trial {
                    let rho = (cost - new_cost) / predicted;
                    if new_cost.is_finite() && rho > 0.0 && predicted > 0.0 {
                        if rho > 0.75 {
                            radius = radius.max(3.0 * step_norm);
                        } else if rho < 0.25 {
                            radius = 0.5 * step_norm;
                        }
                        let gain = (cost - new_cost) / cost.max(f64::MIN_POSITIVE);
                        x_norm += step_norm;
                        accepted = true;
                        (chi2, cost) = (new_chi2, new_cost);
                        if gain < params.rel_cost_tol {
                            stop = Some(Termination::RelativeCost);
                        }
                        break;
                    }
                }
                // Rejected: back to the previous state and its system (kept
                // from before the trial); the two candidate steps still hold,
                // so only the region shrinks and nothing is refactored.
                self.restore(graph);
                self.swap_system();
                self.backend.load(&self.blocks);
                report.rejected_steps += 1;
                rejections += 1;
                radius = 0.25 * step_norm;
            }
            if accepted {
                report.iterations = iteration;
            }
            if let Some(t) = stop {
                report.termination = t;
                break;
            }
            if !accepted {
                report.termination = Termination::NoImprovement;
                break;
            }
        }
        report.final_chi2 = chi2;
        report.final_cost = cost;
        Ok(report)
    }

    /// The checks before an LM or dogleg iteration: cost, gradient, iteration limit.
    fn converged(&self, cost: f64, iteration: usize, params: &Params) -> Option<Termination> {
        if cost <= params.abs_cost_tol {
            Some(Termination::AbsoluteCost)
        } else if self.gradient.iter().fold(0.0f64, |m, g| m.max(g.abs())) <= params.gradient_tol {
            Some(Termination::Gradient)
        } else if iteration >= params.max_iterations {
            Some(Termination::MaxIterations)
        } else {
            None
        }
    }

    /// `out = H x` over the upper block storage (diagonal blocks are full).
    fn h_times(&self, x: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        let offsets = &self.pattern.offsets;
        for b in &self.pattern.blocks {
            let (r, c) = (b.row as usize, b.col as usize);
            let (dr, dc) = self.pattern.block_dims(b);
            let h = &self.blocks[b.start..b.start + dr * dc];
            let (or, oc) = (offsets[r], offsets[c]);
            for j in 0..dc {
                let col = &h[j * dr..(j + 1) * dr];
                let xj = x[oc + j];
                let mut acc = 0.0;
                for (i, &v) in col.iter().enumerate() {
                    out[or + i] += v * xj;
                    acc += v * x[or + i];
                }
                if r != c {
                    out[oc + j] += acc;
                }
            }
        }
    }

    /// Saves every free vertex and moves it by its part of `step`.
    fn save_and_apply(&mut self, graph: &mut Graph) {
        for (f, &v) in self.free_vertices.iter().enumerate() {
            let value = &mut graph.values[v as usize];
            self.backups[f].copy_from(&**value);
            let (a, b) = (self.pattern.offsets[f], self.pattern.offsets[f + 1]);
            value.oplus_dyn(&self.step[a..b]);
        }
    }

    /// The `(chi2, cost)` at the graph's state, summed as [`Workspace::linearize`] sums
    /// it (both through [`weighted_residual`], so the two agree to the bit),
    /// without the Jacobians; `None` if a residual is not finite, or once the
    /// cost so far reaches `bound`.
    ///
    /// Every kernel's `rho` is non-negative for a non-negative squared error,
    /// and adding a non-negative number never lowers a floating-point sum, so
    /// a partial sum at `bound` means the whole one is too. A negative term
    /// (an information that is not positive semi-definite) turns the early
    /// stop off for the rest of the pass.
    pub(crate) fn cost(&mut self, graph: &Graph, bound: f64) -> Option<(f64, f64)> {
        let (mut chi2, mut cost) = (0.0, 0.0);
        let mut monotone = true;
        for &e in &self.active_edges {
            let e = e as usize;
            let edge = &*graph.edges[e];
            let dim = edge.dim();
            let (r, wr) = (&mut self.residual[..dim], &mut self.weighted[..dim]);
            let s = weighted_residual(edge, &Vertices::new(&graph.values), r, wr)?;
            let term = robust_cost(graph.kernels[e].as_ref(), s);
            chi2 += s;
            cost += term;
            monotone &= term >= 0.0;
            if monotone && cost >= bound {
                return None;
            }
        }
        Some((chi2, cost))
    }

    /// Swaps the linear system (`blocks`, `diag`, `gradient`) with the saved
    /// one; the backend is not reloaded.
    fn swap_system(&mut self) {
        std::mem::swap(&mut self.blocks, &mut self.saved[0]);
        std::mem::swap(&mut self.diag, &mut self.saved[1]);
        std::mem::swap(&mut self.gradient, &mut self.saved[2]);
    }

    fn restore(&mut self, graph: &mut Graph) {
        for (f, &v) in self.free_vertices.iter().enumerate() {
            graph.values[v as usize].copy_from(&*self.backups[f]);
        }
    }

    /// Builds `H` (block storage, loaded into the backend), `g` and the diagonal;
    /// returns `(chi2, cost)` over all edges that touch a free vertex.
    pub(crate) fn linearize(
        &mut self,
        graph: &Graph,
        iteration: usize,
    ) -> Result<(f64, f64), Error> {
        self.linearize_at(graph, iteration, None)
    }

    /// [`Workspace::linearize`] at a state whose `(chi2, cost)` a trial has
    /// just summed over the same edges in the same order ([`Workspace::cost`]),
    /// when `known`: the kernels' `rho` is not evaluated again, only their
    /// weights, and `known` is returned as it is (the same numbers to the bit).
    pub(crate) fn linearize_at(
        &mut self,
        graph: &Graph,
        iteration: usize,
        known: Option<(f64, f64)>,
    ) -> Result<(f64, f64), Error> {
        self.blocks.fill(0.0);
        self.gradient.fill(0.0);
        let mut chi2 = 0.0;
        let mut cost = 0.0;
        for &e in &self.active_edges {
            let e = e as usize;
            let edge = &*graph.edges[e];
            let dim = edge.dim();
            let ids = edge.vertices();
            let offs = &self.jac_offsets[self.edge_jac[e]..self.edge_jac[e + 1]];
            let dims = &self.vertex_dims[self.edge_jac[e]..self.edge_jac[e + 1]];
            let jac_len = offs[ids.len()];
            let vertices = Vertices::new(&graph.values);

            let (r, wr) = (&mut self.residual[..dim], &mut self.weighted[..dim]);
            let jac = &mut self.jacobian[..jac_len];
            jac.fill(0.0);
            let mut jacobians = Jacobians { data: jac, offsets: offs, dims, rows: dim };
            let derivs = edge.residual_and_jacobians(&vertices, r, &mut jacobians);
            let Some(s) = weight_residual(edge, r, wr) else {
                return Err(Error::NonFinite { edge: e, iteration, what: NonFiniteKind::Residual });
            };
            let jac = &mut self.jacobian[..jac_len];
            if derivs == Derivatives::Numeric {
                numeric_jacobians(
                    edge,
                    &graph.values,
                    &mut self.probes,
                    &self.free_index,
                    offs,
                    jac,
                    &mut self.probe_residual,
                );
            }
            if jac.iter().any(|x| !x.is_finite()) {
                return Err(Error::NonFinite { edge: e, iteration, what: NonFiniteKind::Jacobian });
            }

            let info = edge.information();
            let kernel = graph.kernels[e].as_ref();
            let weight = if known.is_some() {
                robust_weight(kernel, s)
            } else {
                let (rho, weight) = robustify(kernel, s);
                chi2 += s;
                cost += rho;
                weight
            };

            // weight * Omega * J for every free vertex of the edge. The diagonal
            // kinds of information scale rows; a full one multiplies.
            let wj = &mut self.weighted_jacobian[..jac_len];
            for (k, id) in ids.iter().enumerate() {
                if self.free_index[id.index()] == u32::MAX {
                    continue;
                }
                let d = dims[k];
                let block = &jac[offs[k]..offs[k + 1]];
                let wblock = &mut wj[offs[k]..offs[k + 1]];
                weight_jacobian(&info, block, wblock, dim, d, weight);
                // g_k += weight J_k^T Omega r.
                let f = self.free_index[id.index()] as usize;
                let g = &mut self.gradient[self.pattern.offsets[f]..self.pattern.offsets[f + 1]];
                for (row, wr) in wr.iter().enumerate() {
                    let jr = &block[row * d..(row + 1) * d];
                    for (gc, jc) in g.iter_mut().zip(jr) {
                        *gc += weight * jc * wr;
                    }
                }
            }
            // H_(row, col) += J_row^T (weight Omega J_col).
            let second_order = self.second_order_edges[e];
            for p in &self.pairs[self.edge_pairs[e]..self.edge_pairs[e + 1]] {
                let (kr, kc) = (p.row as usize, p.col as usize);
                let (dr, dc) = (dims[kr], dims[kc]);
                let jr = &jac[offs[kr]..offs[kr + 1]];
                let wc = &wj[offs[kc]..offs[kc + 1]];
                let start = self.pattern.blocks[p.block as usize].start;
                let h = &mut self.blocks[start..start + dr * dc];
                match (dr, dc) {
                    (3, 3) => accumulate_fixed::<3, 3>(dim, jr, wc, h),
                    (6, 6) => accumulate_fixed::<6, 6>(dim, jr, wc, h),
                    (2, 2) => accumulate_fixed::<2, 2>(dim, jr, wc, h),
                    _ => accumulate(dim, dr, dc, jr, wc, h),
                }
                let second = &mut self.second_order[..dr * dc];
                if second_order && edge.second_order(&vertices, wr, kr, kc, second) {
                    if second.iter().any(|x| !x.is_finite()) {
                        return Err(Error::NonFinite {
                            edge: e,
                            iteration,
                            what: NonFiniteKind::Jacobian,
                        });
                    }
                    for (hv, s) in h.iter_mut().zip(second.iter()) {
                        *hv += weight * s;
                    }
                }
                // A diagonal pair is accumulated in full (it is symmetric).
            }
        }
        for (d, &p) in self.diag.iter_mut().zip(&self.diag_pos) {
            *d = self.blocks[p];
        }
        self.backend.load(&self.blocks);
        Ok(known.unwrap_or((chi2, cost)))
    }
}

/// `h += jr^T wc` for row-major `dim x dr` and `dim x dc` blocks, `h`
/// column-major `dr x dc`.
fn accumulate(dim: usize, dr: usize, dc: usize, jr: &[f64], wc: &[f64], h: &mut [f64]) {
    for row in 0..dim {
        let jrow = &jr[row * dr..(row + 1) * dr];
        let wrow = &wc[row * dc..(row + 1) * dc];
        for (j, &w) in wrow.iter().enumerate() {
            let hcol = &mut h[j * dr..(j + 1) * dr];
            for (hv, &jv) in hcol.iter_mut().zip(jrow) {
                *hv += jv * w;
            }
        }
    }
}

/// [`accumulate`] for block sizes known at compile time, which the compiler
/// unrolls: the per-edge work of small problems is a few dozen multiply-adds, so
/// loop overhead would otherwise dominate.
#[inline]
fn accumulate_fixed<const R: usize, const C: usize>(
    dim: usize,
    jr: &[f64],
    wc: &[f64],
    h: &mut [f64],
) {
    let mut acc = [[0.0f64; R]; C];
    for (jrow, wrow) in jr.chunks_exact(R).zip(wc.chunks_exact(C)).take(dim) {
        for j in 0..C {
            for i in 0..R {
                acc[j][i] += jrow[i] * wrow[j];
            }
        }
    }
    for (hcol, acol) in h.chunks_exact_mut(R).zip(&acc) {
        for (hv, av) in hcol.iter_mut().zip(acol) {
            *hv += av;
        }
    }
}

/// `wblock = weight * Omega * block` for a row-major `dim x d` block.
#[inline]
fn weight_jacobian(
    info: &crate::edge::Information<'_>,
    block: &[f64],
    wblock: &mut [f64],
    dim: usize,
    d: usize,
    weight: f64,
) {
    use crate::edge::Information;
    match *info {
        Information::Identity | Information::Scalar(_) => {
            let w = if let Information::Scalar(s) = *info { s * weight } else { weight };
            for (o, j) in wblock.iter_mut().zip(block) {
                *o = w * j;
            }
        }
        Information::Diagonal(diag) => {
            for row in 0..dim {
                let w = diag[row] * weight;
                for c in 0..d {
                    wblock[row * d + c] = w * block[row * d + c];
                }
            }
        }
        Information::Full(m) => {
            for row in 0..dim {
                let mrow = &m[row * dim..(row + 1) * dim];
                let out = &mut wblock[row * d..(row + 1) * d];
                out.fill(0.0);
                for (s, &ms) in mrow.iter().enumerate() {
                    if ms == 0.0 {
                        continue;
                    }
                    let w = ms * weight;
                    for (o, &j) in out.iter_mut().zip(&block[s * d..(s + 1) * d]) {
                        *o += w * j;
                    }
                }
            }
        }
    }
}

/// The relative step of central differences: about the cube root of epsilon.
pub(crate) const NUMERIC_STEP: f64 = 6e-6;

/// Central differences `(e(x oplus h) - e(x oplus -h)) / 2h` for each free vertex
/// of `edge`, written into `jac` (fixed vertices' blocks are left at zero unless
/// `free_index` is empty, which means every vertex).
/// Writes `edge`'s residual at `vertices` into `r` and `Omega r` into `wr`, and
/// returns `r^T Omega r`; `None` if a residual is not finite.
fn weighted_residual<E: crate::edge::Edge + ?Sized>(
    edge: &E,
    vertices: &Vertices<'_>,
    r: &mut [f64],
    wr: &mut [f64],
) -> Option<f64> {
    edge.residual(vertices, r);
    weight_residual(edge, r, wr)
}

/// Writes `Omega r` into `wr` for `edge`'s residual `r`, and returns
/// `r^T Omega r`; `None` if a residual is not finite.
fn weight_residual<E: crate::edge::Edge + ?Sized>(
    edge: &E,
    r: &[f64],
    wr: &mut [f64],
) -> Option<f64> {
    if r.iter().any(|x| !x.is_finite()) {
        return None;
    }
    edge.information().apply(r, wr);
    Some(r.iter().zip(wr.iter()).map(|(a, b)| a * b).sum())
}

pub(crate) fn numeric_jacobians<E: crate::edge::Edge + ?Sized>(
    edge: &E,
    values: &[Box<dyn DynVertex>],
    probes: &mut [Box<dyn DynVertex>],
    free_index: &[u32],
    offs: &[usize],
    jac: &mut [f64],
    scratch: &mut [f64],
) {
    let dim = edge.dim();
    let (plus, minus) = scratch[..2 * dim].split_at_mut(dim);
    let mut delta = [0.0f64; 64];
    for (k, id) in edge.vertices().iter().enumerate() {
        let v = id.index();
        if !free_index.is_empty() && free_index[v] == u32::MAX {
            continue;
        }
        let d = values[v].dim();
        for c in 0..d {
            for (sign, out) in [(1.0, &mut *plus), (-1.0, &mut *minus)] {
                probes[v].copy_from(&*values[v]);
                let mut big;
                let delta: &mut [f64] = if d <= 64 {
                    &mut delta[..d]
                } else {
                    big = vec![0.0; d];
                    &mut big
                };
                delta.fill(0.0);
                delta[c] = sign * NUMERIC_STEP;
                probes[v].oplus_dyn(delta);
                let view = Vertices { values, replaced: Some((v, &*probes[v])) };
                edge.residual(&view, out);
            }
            let block = &mut jac[offs[k]..offs[k + 1]];
            for row in 0..dim {
                block[row * d + c] = (plus[row] - minus[row]) / (2.0 * NUMERIC_STEP);
            }
        }
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
