//! What the optimizer does: recovers truth on noisy graphs, handles kernels,
//! faults, gauges and limits, and agrees across algorithms and linear solvers.

use graphopt::math::{Vector1, Vector3};
use graphopt::testing::{Synthetic, se2_grid, se3_grid};
use graphopt::{
    Algorithm, Derivatives, Edge, Error, Graph, Information, Jacobians, Kernel, LinearSolver,
    LinearSolverKind, NonFiniteKind, Params, Se2, Se3, Termination, VertexId, Vertices, Workspace,
    edges::EdgeSe2, optimize,
};
use proptest::prelude::*;

fn rms_se2(s: &Synthetic<Se2>) -> f64 {
    let sum: f64 = s
        .ids
        .iter()
        .zip(&s.truth)
        .map(|(id, t)| {
            (s.graph.vertex::<Se2>(*id).unwrap().translation - t.translation).norm_squared()
        })
        .sum();
    (sum / s.ids.len() as f64).sqrt()
}

fn rms_se3(s: &Synthetic<Se3>) -> f64 {
    let sum: f64 = s
        .ids
        .iter()
        .zip(&s.truth)
        .map(|(id, t)| {
            (s.graph.vertex::<Se3>(*id).unwrap().translation - t.translation).norm_squared()
        })
        .sum();
    (sum / s.ids.len() as f64).sqrt()
}

/// Checks that the optimum is statistically where the truth says it should be.
///
/// For Gaussian noise, `chi2(truth)` is chi-square with `m` (residual entries)
/// degrees of freedom and `chi2(truth) - chi2(optimum)` is, to first order,
/// chi-square with `n` (free unknowns) degrees of freedom. So the optimum lies
/// below the truth and the gap is `n +- 5 sqrt(2 n)`; and `chi2(optimum) / (m - n)`
/// is near one.
#[track_caller]
fn check_statistics<P: graphopt::Vertex + Copy>(
    s: &mut Synthetic<P>,
    residual: usize,
    tangent: usize,
    final_chi2: f64,
) {
    let optimum: Vec<P> = s.ids.iter().map(|&i| *s.graph.vertex::<P>(i).unwrap()).collect();
    for (&i, t) in s.ids.iter().zip(&s.truth) {
        *s.graph.vertex_mut::<P>(i).unwrap() = *t;
    }
    let at_truth = s.graph.chi2().unwrap();
    for (&i, p) in s.ids.iter().zip(&optimum) {
        *s.graph.vertex_mut::<P>(i).unwrap() = *p;
    }
    let free =
        (0..s.graph.vertex_count()).filter(|&i| !s.graph.is_fixed(VertexId::from_index(i))).count();
    let n = (free * tangent) as f64;
    let m = (s.graph.edge_count() * residual) as f64;
    let gap = at_truth - final_chi2;
    assert!(gap > 0.0, "the optimum {final_chi2} is worse than the truth {at_truth}");
    assert!(
        (gap - n).abs() < 5.0 * (2.0 * n).sqrt(),
        "chi2(truth) - chi2(opt) = {gap}, expected {n}"
    );
    let ratio = final_chi2 / (m - n);
    assert!((0.8..1.2).contains(&ratio), "chi2 / dof = {ratio}");
}

#[test]
fn lm_recovers_a_noisy_se2_grid() {
    let mut s = se2_grid(12, 12, 0.05, 0.01, 7);
    let before = rms_se2(&s);
    let report = optimize(&mut s.graph, &Params::default()).unwrap();
    let after = rms_se2(&s);
    // Odometry drifts; the loop closures pull the grid back.
    assert!(after < 0.3 * before, "rms error {before} before, {after} after");
    check_statistics(&mut s, 3, 3, report.final_chi2);
    assert!(matches!(
        report.termination,
        Termination::RelativeCost | Termination::StepSize | Termination::Gradient
    ));
}

#[test]
fn lm_recovers_a_noisy_se3_grid() {
    let mut s = se3_grid(10, 10, 0.05, 0.01, 11);
    let before = rms_se3(&s);
    let report = optimize(&mut s.graph, &Params::default()).unwrap();
    let after = rms_se3(&s);
    assert!(after < 0.6 * before, "rms error {before} before, {after} after");
    check_statistics(&mut s, 6, 6, report.final_chi2);
}

#[test]
fn gauss_newton_reaches_the_same_optimum() {
    let mut lm = se2_grid(8, 8, 0.05, 0.01, 3);
    let mut gn = se2_grid(8, 8, 0.05, 0.01, 3);
    let a = optimize(&mut lm.graph, &Params::default()).unwrap();
    let params = Params { algorithm: Algorithm::GaussNewton, ..Params::default() };
    let b = optimize(&mut gn.graph, &params).unwrap();
    assert!((a.final_chi2 - b.final_chi2).abs() < 1e-6 * a.final_chi2, "{a:?} vs {b:?}");
}

/// Dogleg reaches LM's optimum on 2D and 3D grids, from the odometry start and
/// from GTSAM's initial radius of 1; on a start that far off, the small region
/// costs iterations, not the optimum.
#[test]
fn dogleg_reaches_the_same_optimum() {
    for seed in 0..3 {
        for radius in [None, Some(1.0)] {
            let params =
                Params { algorithm: Algorithm::Dogleg, trust_radius: radius, ..Params::default() };
            let mut lm = se2_grid(8, 8, 0.05, 0.02, seed);
            let mut dl = se2_grid(8, 8, 0.05, 0.02, seed);
            let a = optimize(&mut lm.graph, &Params::default()).unwrap();
            let b = optimize(&mut dl.graph, &params).unwrap();
            assert!((a.final_chi2 - b.final_chi2).abs() < 1e-6 * a.final_chi2, "{a:?} vs {b:?}");
            let mut lm = se3_grid(6, 6, 0.05, 0.05, seed);
            let mut dl = se3_grid(6, 6, 0.05, 0.05, seed);
            let a = optimize(&mut lm.graph, &Params::default()).unwrap();
            let b = optimize(&mut dl.graph, &params).unwrap();
            assert!((a.final_chi2 - b.final_chi2).abs() < 1e-6 * a.final_chi2, "{a:?} vs {b:?}");
        }
    }
}

/// On the pose-lifting-sized problem started far off (perspective edges and a
/// weak depth prior: an ill-conditioned, curved valley), dogleg rejects steps and
/// shrinks its region, and makes steady progress, but its path (the gradient and
/// the Gauss-Newton direction only) crawls along the valley where LM's damped
/// steps turn with it: docs/graphopt.md has the numbers. LM stays the default.
#[test]
fn dogleg_shrinks_its_region_from_a_far_start() {
    let (mut rejected, mut exact) = (0, 0);
    for seed in 0..8 {
        let mut s = graphopt::testing::point_tree(15, 0.5, seed);
        let params =
            Params { algorithm: Algorithm::Dogleg, max_iterations: 200, ..Params::default() };
        let r = optimize(&mut s.graph, &params).unwrap();
        assert!(r.final_chi2 < 1e-4 * r.initial_chi2, "seed {seed}: {r:?}");
        rejected += r.rejected_steps;
        exact += usize::from(r.final_chi2 < 1e-12);
    }
    // Measured: 155 rejected steps; 3 of 8 starts reach zero cost (LM: 3 of 8,
    // not the same ones).
    assert!(rejected > 0 && exact >= 3, "{rejected} rejected, {exact} exact");
}

/// A rejected LM step goes back to the system kept from before the trial
/// (not linearized again): from far starts, where many trials are rejected,
/// LM still reaches the optimum, one that Gauss-Newton cannot improve on.
/// Solving after a rejection from the trial's system instead fails this.
#[test]
fn lm_after_rejected_steps_solves_from_the_system_it_kept() {
    let mut rejected = 0;
    for seed in 0..8 {
        let mut s = graphopt::testing::point_tree(15, 0.5, seed);
        let params = Params { max_iterations: 200, ..Params::default() };
        let r = optimize(&mut s.graph, &params).unwrap();
        assert!(r.final_chi2 < 1e-4 * r.initial_chi2, "seed {seed}: {r:?}");
        rejected += r.rejected_steps;
        // Polishing the LM answer with Gauss-Newton moves it nowhere: it is a
        // stationary point of the true cost, not of a stale system.
        let polished = optimize(
            &mut s.graph,
            &Params { algorithm: Algorithm::GaussNewton, max_iterations: 5, ..Params::default() },
        )
        .unwrap();
        assert!(
            polished.final_chi2 >= r.final_chi2 * (1.0 - 1e-3) - 1e-12,
            "seed {seed}: {r:?} then {polished:?}"
        );
    }
    assert!(rejected > 10, "only {rejected} rejected steps: the test needs rejections");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    #[test]
    fn dense_and_sparse_solvers_agree(seed in 0u64..1000, rows in 2usize..6, cols in 2usize..6) {
        let mut d = se2_grid(rows, cols, 0.1, 0.05, seed);
        let mut s = se2_grid(rows, cols, 0.1, 0.05, seed);
        let dense = optimize(&mut d.graph, &Params { linear_solver: LinearSolver::Dense, ..Params::default() }).unwrap();
        let sparse = optimize(&mut s.graph, &Params { linear_solver: LinearSolver::Sparse, ..Params::default() }).unwrap();
        prop_assert_eq!(dense.linear_solver, LinearSolverKind::Dense);
        prop_assert_eq!(sparse.linear_solver, LinearSolverKind::Sparse);
        prop_assert!((dense.final_chi2 - sparse.final_chi2).abs() <= 1e-6 * (1.0 + dense.final_chi2));
        for id in &d.ids {
            let (a, b) = (d.graph.vertex::<Se2>(*id).unwrap(), s.graph.vertex::<Se2>(*id).unwrap());
            prop_assert!((a.translation - b.translation).norm() < 1e-5);
        }
    }

    #[test]
    fn kernels_are_monotone_and_their_weight_is_the_derivative(s in 0.0..100.0f64, delta in 0.1..10.0f64) {
        for k in [Kernel::Huber { delta }, Kernel::Cauchy { delta }, Kernel::GemanMcClure { delta }] {
            let (rho, w) = k.evaluate(s);
            prop_assert!(rho >= 0.0 && rho <= s + 1e-12, "{k:?}: rho({s}) = {rho}");
            prop_assert!(w > 0.0 && w <= 1.0 + 1e-12);
            let h = 1e-6 * (1.0 + s);
            let (lo, hi) = (k.evaluate((s - h).max(0.0)).0, k.evaluate(s + h).0);
            let numeric = (hi - lo) / (s + h - (s - h).max(0.0));
            prop_assert!((numeric - w).abs() < 1e-4, "{k:?}: rho'({s}) = {w}, numeric {numeric}");
            prop_assert!(hi >= rho - 1e-12);
        }
    }
}

#[test]
fn kernels_are_quadratic_at_zero() {
    for k in [
        Kernel::Huber { delta: 1.0 },
        Kernel::Cauchy { delta: 1.0 },
        Kernel::GemanMcClure { delta: 1.0 },
    ] {
        assert_eq!(k.evaluate(0.0), (0.0, 1.0));
    }
}

#[test]
fn a_robust_kernel_rejects_a_false_loop_closure() {
    let build = |kernel: Option<Kernel>| {
        let mut s = se2_grid(6, 6, 0.02, 0.005, 5);
        let info = graphopt::math::Matrix3::from_diagonal(&Vector3::new(2500.0, 2500.0, 40000.0));
        // Claim that vertex 35 sits on top of vertex 0: wrong by about 5 m.
        let e = s.graph.add_edge(EdgeSe2::new(s.ids[0], s.ids[35], Se2::identity(), info)).unwrap();
        s.graph.set_kernel(e, kernel);
        for e in 0..s.graph.edge_count() {
            if kernel.is_some() {
                s.graph.set_kernel(graphopt::EdgeId::from_index(e), kernel);
            }
        }
        optimize(&mut s.graph, &Params::default()).unwrap();
        rms_se2(&s)
    };
    let plain = build(None);
    let robust = build(Some(Kernel::Cauchy { delta: 1.0 }));
    assert!(plain > 0.5, "the outlier should distort a plain fit, rms {plain}");
    assert!(robust < 0.1, "the kernel should ignore the outlier, rms {robust}");
}

/// A 1-D toy edge, `e = a x + b - y`, for line fitting with central differences.
#[derive(Debug)]
struct LinePoint {
    v: [VertexId; 2],
    x: f64,
    y: f64,
}

impl Edge for LinePoint {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.v
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out[0] = v.get::<Vector1<f64>>(self.v[0]).x * self.x + v.get::<Vector1<f64>>(self.v[1]).x
            - self.y;
    }
    fn jacobians(&self, _: &Vertices<'_>, _: &mut Jacobians<'_>) -> Derivatives {
        Derivatives::Numeric
    }
}

#[test]
fn numeric_jacobians_fit_a_line_exactly() {
    let points = [(0.0, 1.1), (1.0, 2.9), (2.0, 5.2), (3.0, 6.8), (4.0, 9.1)];
    let mut g = Graph::new();
    let (a, b) = (g.add_vertex(Vector1::new(0.0)), g.add_vertex(Vector1::new(0.0)));
    for &(x, y) in &points {
        g.add_edge(LinePoint { v: [a, b], x, y }).unwrap();
    }
    optimize(&mut g, &Params::default()).unwrap();
    // Closed-form least squares.
    let n = points.len() as f64;
    let (sx, sy) = points.iter().fold((0.0, 0.0), |(p, q), &(x, y)| (p + x, q + y));
    let sxx: f64 = points.iter().map(|&(x, _)| x * x).sum();
    let sxy: f64 = points.iter().map(|&(x, y)| x * y).sum();
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let intercept = (sy - slope * sx) / n;
    assert!((g.vertex::<Vector1<f64>>(a).unwrap().x - slope).abs() < 1e-7);
    assert!((g.vertex::<Vector1<f64>>(b).unwrap().x - intercept).abs() < 1e-7);
}

/// An N-ary edge: three scalars must sum to a target.
#[derive(Debug)]
struct Sum {
    v: Vec<VertexId>,
    target: f64,
}

impl Edge for Sum {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.v
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out[0] = self.v.iter().map(|&i| v.get::<Vector1<f64>>(i).x).sum::<f64>() - self.target;
    }
    fn jacobians(&self, _: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        for k in 0..self.v.len() {
            jac.vertex_mut(k)[0] = 1.0;
        }
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(100.0)
    }
}

/// `e = x - target`.
#[derive(Debug)]
struct Pull {
    v: [VertexId; 1],
    target: f64,
}

impl Edge for Pull {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.v
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out[0] = v.get::<Vector1<f64>>(self.v[0]).x - self.target;
    }
    fn jacobians(&self, _: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        jac.vertex_mut(0)[0] = 1.0;
        Derivatives::Analytic
    }
}

#[test]
fn n_ary_edges_and_fixed_vertices() {
    let mut g = Graph::new();
    let ids: Vec<_> = (0..3).map(|_| g.add_vertex(Vector1::new(0.0))).collect();
    g.add_edge(Sum { v: ids.clone(), target: 6.0 }).unwrap();
    g.add_edge(Pull { v: [ids[0]], target: 1.0 }).unwrap();
    g.add_edge(Pull { v: [ids[1]], target: 1.0 }).unwrap();
    g.set_fixed(ids[0], true);
    optimize(&mut g, &Params::default()).unwrap();
    let x: Vec<f64> = ids.iter().map(|&i| g.vertex::<Vector1<f64>>(i).unwrap().x).collect();
    // x0 is fixed at 0; with the sum weighted 100 and the pull on x1 weighted 1,
    // the optimum is x1 = 1 + 100 (6 - x1 - x2)... solved exactly below.
    assert_eq!(x[0], 0.0);
    // Normal equations: 101 x1 + 100 x2 = 601, 100 x1 + 100 x2 = 600.
    assert!((x[1] - 1.0).abs() < 1e-8 && (x[2] - 5.0).abs() < 1e-8, "{x:?}");
}

/// `e = sqrt(x) - 2`: NaN for negative `x`.
#[derive(Debug)]
struct Root {
    v: [VertexId; 1],
    nan_jacobian: bool,
}

impl Edge for Root {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.v
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out[0] = v.get::<Vector1<f64>>(self.v[0]).x.sqrt() - 2.0;
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let x = v.get::<Vector1<f64>>(self.v[0]).x;
        jac.vertex_mut(0)[0] = if self.nan_jacobian { f64::NAN } else { 0.5 / x.sqrt() };
        Derivatives::Analytic
    }
}

#[test]
fn non_finite_residuals_and_jacobians_are_reported_with_edge_and_iteration() {
    let mut g = Graph::new();
    let x = g.add_vertex(Vector1::new(1.0));
    g.add_edge(Pull { v: [x], target: 1.0 }).unwrap();
    let bad = g.add_vertex(Vector1::new(-1.0));
    g.add_edge(Root { v: [bad], nan_jacobian: false }).unwrap();
    match optimize(&mut g, &Params::default()) {
        Err(Error::NonFinite { edge: 1, iteration: 0, what: NonFiniteKind::Residual }) => {}
        other => panic!("expected a non-finite residual at edge 1, got {other:?}"),
    }

    let mut g = Graph::new();
    let x = g.add_vertex(Vector1::new(1.0));
    g.add_edge(Root { v: [x], nan_jacobian: true }).unwrap();
    match optimize(&mut g, &Params::default()) {
        Err(Error::NonFinite { edge: 0, iteration: 0, what: NonFiniteKind::Jacobian }) => {}
        other => panic!("expected a non-finite jacobian at edge 0, got {other:?}"),
    }
}

#[test]
fn a_step_into_nan_is_rejected_not_propagated() {
    // From x = 0.01, the Gauss-Newton step of sqrt(x) - 2 lands at negative x,
    // where the cost is NaN: LM must reject it and damp.
    let mut g = Graph::new();
    let x = g.add_vertex(Vector1::new(0.01));
    g.add_edge(Root { v: [x], nan_jacobian: false }).unwrap();
    let report = optimize(&mut g, &Params::default()).unwrap();
    let value = g.vertex::<Vector1<f64>>(x).unwrap().x;
    assert!((value - 4.0).abs() < 1e-6, "x = {value}, {report:?}");
    assert!(report.final_cost.is_finite());
}

#[test]
fn bad_graphs_are_errors() {
    assert!(matches!(optimize(&mut Graph::new(), &Params::default()), Err(Error::EmptyGraph)));
    let mut g = Graph::new();
    let a = g.add_vertex(Vector1::new(0.0));
    let mut other = Graph::new();
    let _ = other.add_vertex(Vector1::new(0.0));
    let ghost = other.add_vertex(Vector1::new(0.0));
    assert!(matches!(
        g.add_edge(Pull { v: [ghost], target: 0.0 }),
        Err(Error::MissingVertex { edge: 0, vertex: 1 })
    ));
    assert!(matches!(
        g.add_edge(Sum { v: vec![], target: 0.0 }),
        Err(Error::EdgeWithoutVertices { edge: 0 })
    ));
    let _ = a;
}

#[test]
fn an_unconstrained_gauge_is_damped_not_a_panic() {
    // No vertex fixed: H is singular (the whole grid can move).
    let mut lm = se2_grid(5, 5, 0.05, 0.01, 2);
    lm.graph.set_fixed(lm.ids[0], false);
    let report = optimize(&mut lm.graph, &Params::default()).unwrap();
    let mut fixed = se2_grid(5, 5, 0.05, 0.01, 2);
    let reference = optimize(&mut fixed.graph, &Params::default()).unwrap();
    assert!((report.final_chi2 - reference.final_chi2).abs() < 1e-6 * reference.final_chi2);

    let mut gn = se2_grid(5, 5, 0.05, 0.01, 2);
    gn.graph.set_fixed(gn.ids[0], false);
    let params = Params { algorithm: Algorithm::GaussNewton, ..Params::default() };
    let report = optimize(&mut gn.graph, &params).unwrap();
    assert!(report.failed_factorizations > 0, "{report:?}");
    assert!((report.final_chi2 - reference.final_chi2).abs() < 1e-4 * reference.final_chi2);
}

#[test]
fn the_iteration_limit_is_a_report() {
    let mut s = se2_grid(8, 8, 0.05, 0.01, 9);
    let report =
        optimize(&mut s.graph, &Params { max_iterations: 1, ..Params::default() }).unwrap();
    assert_eq!(report.termination, Termination::MaxIterations);
    assert_eq!(report.iterations, 1);
    assert!(report.final_chi2 < report.initial_chi2);
}

#[test]
fn all_fixed_is_nothing_to_optimize() {
    let mut s = se2_grid(2, 2, 0.05, 0.01, 9);
    for id in s.ids.clone() {
        s.graph.set_fixed(id, true);
    }
    let report = optimize(&mut s.graph, &Params::default()).unwrap();
    assert_eq!(report.termination, Termination::NothingToOptimize);
    assert_eq!(report.initial_chi2, report.final_chi2);
}

#[test]
fn a_workspace_is_reused_and_rebuilt_when_the_structure_changes() {
    let mut s = se2_grid(4, 4, 0.05, 0.01, 4);
    let initial: Vec<Se2> = s.ids.iter().map(|&i| *s.graph.vertex::<Se2>(i).unwrap()).collect();
    let mut ws = Workspace::new(&s.graph, LinearSolver::Auto).unwrap();
    let first = ws.optimize(&mut s.graph, &Params::default()).unwrap();
    // Reset the values and optimize again with the same workspace: same result.
    for (&i, p) in s.ids.iter().zip(&initial) {
        *s.graph.vertex_mut::<Se2>(i).unwrap() = *p;
    }
    let second = ws.optimize(&mut s.graph, &Params::default()).unwrap();
    assert_eq!(first.final_chi2, second.final_chi2);
    assert_eq!(ws.dim(), 15 * 3);
    // Adding a vertex changes the structure: the workspace follows.
    let extra = s.graph.add_vertex(Se2::new(5.0, 5.0, 0.0));
    s.graph
        .add_edge(EdgeSe2::new(
            s.ids[15],
            extra,
            Se2::new(1.0, 0.0, 0.0),
            graphopt::math::Matrix3::identity(),
        ))
        .unwrap();
    ws.optimize(&mut s.graph, &Params::default()).unwrap();
    assert_eq!(ws.dim(), 16 * 3);
}

/// `e = atan(x) - atan(target)`: far from the target its slope is tiny, so the
/// Gauss-Newton step overshoots far and LM rejects steps until `lambda` has
/// grown to about the slope squared.
#[derive(Debug)]
struct Atan {
    vertex: [VertexId; 1],
    target: f64,
}

impl Edge for Atan {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.vertex
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        out[0] = v.get::<Vector1<f64>>(self.vertex[0]).x.atan() - self.target.atan();
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let x = v.get::<Vector1<f64>>(self.vertex[0]).x;
        jac.vertex_mut(0)[0] = 1.0 / (1.0 + x * x);
        Derivatives::Analytic
    }
}

fn solve_atan(start: f64, target: f64, params: &Params) -> (f64, graphopt::Report) {
    let mut graph = Graph::new();
    let v = graph.add_vertex(Vector1::new(start));
    graph.add_edge(Atan { vertex: [v], target }).unwrap();
    let report = optimize(&mut graph, params).unwrap();
    (graph.vertex::<Vector1<f64>>(v).unwrap().x, report)
}

proptest! {
    /// `rejection_lambda` at the damping a like solve accepted spares the
    /// climb of rejected steps and ends at the same optimum; the first trial
    /// is still the nearly undamped step, so a solve whose first step is good
    /// is unchanged.
    #[test]
    fn rejection_lambda_spares_the_climb(start in 5.0..20.0f64, target in 0.2..0.5f64) {
        let params = Params { max_rejections: 30, ..Params::default() };
        let (x, cold) = solve_atan(start, target, &params);
        prop_assert!(cold.rejected_steps >= 5, "{cold:?}");
        let accepted = cold.accepted_lambda.unwrap();
        let warm_params = Params { rejection_lambda: Some(accepted), ..params.clone() };
        let (y, warm) = solve_atan(start, target, &warm_params);
        prop_assert!((x - target).abs() < 1e-3 && (y - target).abs() < 1e-3, "{x} {y}");
        prop_assert!(warm.rejected_steps + 3 <= cold.rejected_steps, "{warm:?} {cold:?}");
        // Near the target the undamped step is accepted at once, with or without it.
        let (a, near) = solve_atan(target + 0.01, target, &params);
        let (b, near_warm) = solve_atan(target + 0.01, target, &warm_params);
        prop_assert_eq!(near.rejected_steps, 0);
        prop_assert_eq!(a, b);
        prop_assert_eq!(near.iterations, near_warm.iterations);
    }

    /// `initial_lambda` at the damping a like solve accepted skips the
    /// rejected tries before it: the first step is that solve's first
    /// accepted one, taken at once, and the optimum is the same. A start
    /// below `tau`'s changes nothing.
    #[test]
    fn initial_lambda_skips_the_undamped_tries(start in 5.0..20.0f64, target in 0.2..0.5f64) {
        let params = Params { max_rejections: 30, ..Params::default() };
        let (x, cold) = solve_atan(start, target, &params);
        prop_assert!(cold.rejected_steps >= 5, "{cold:?}");
        let accepted = cold.accepted_lambda.unwrap();
        let started = Params { initial_lambda: Some(accepted), ..params.clone() };
        let (y, warm) = solve_atan(start, target, &started);
        prop_assert!((x - target).abs() < 1e-3 && (y - target).abs() < 1e-3, "{x} {y}");
        prop_assert_eq!(warm.accepted_lambda, Some(accepted));
        prop_assert!(warm.rejected_steps + 5 <= cold.rejected_steps, "{warm:?} {cold:?}");
        let low = Params { initial_lambda: Some(1e-300), ..params.clone() };
        let (z, low_report) = solve_atan(start, target, &low);
        prop_assert_eq!(z, x);
        prop_assert_eq!(low_report.rejected_steps, cold.rejected_steps);
    }
}

/// `e = |a - b| - length`, with its curvature (`Edge::second_order`) when
/// stretched, if `curved`.
#[derive(Debug)]
struct Distance {
    v: [VertexId; 2],
    length: f64,
    curved: bool,
}

impl Edge for Distance {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        &self.v
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let d = v.get::<Vector3<f64>>(self.v[0]) - v.get::<Vector3<f64>>(self.v[1]);
        out[0] = d.norm() - self.length;
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        let d = v.get::<Vector3<f64>>(self.v[0]) - v.get::<Vector3<f64>>(self.v[1]);
        let u = d / d.norm();
        jac.vertex_mut(0).copy_from_slice(u.as_slice());
        jac.vertex_mut(1).copy_from_slice((-u).as_slice());
        Derivatives::Analytic
    }
    fn information(&self) -> Information<'_> {
        Information::Scalar(1e4)
    }
    fn provides_second_order(&self) -> bool {
        self.curved
    }
    fn second_order(
        &self,
        v: &Vertices<'_>,
        weighted_residual: &[f64],
        k: usize,
        l: usize,
        out: &mut [f64],
    ) -> bool {
        if !self.curved || weighted_residual[0] <= 0.0 {
            return false;
        }
        let d = v.get::<Vector3<f64>>(self.v[0]) - v.get::<Vector3<f64>>(self.v[1]);
        let n = d.norm();
        let u = d / n;
        let c = weighted_residual[0] / n * if k == l { 1.0 } else { -1.0 };
        for j in 0..3 {
            for i in 0..3 {
                out[i + 3 * j] = c * (f64::from(u8::from(i == j)) - u[i] * u[j]);
            }
        }
        true
    }
}

/// `e = (x, y) - target`: a point seen along the z axis.
#[derive(Debug)]
struct Seen {
    v: [VertexId; 1],
    target: [f64; 2],
}

impl Edge for Seen {
    fn dim(&self) -> usize {
        2
    }
    fn vertices(&self) -> &[VertexId] {
        &self.v
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        let p = v.get::<Vector3<f64>>(self.v[0]);
        out[0] = p.x - self.target[0];
        out[1] = p.y - self.target[1];
    }
    fn jacobians(&self, _: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        jac.vertex_mut(0).copy_from_slice(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
        Derivatives::Analytic
    }
}

/// A point on a stiff rod from a fixed anchor, seen beyond the rod's reach,
/// from starts all over the upper half of the rod's sphere: with the rod's
/// curvature LM reaches the same optimum (the rod across the line of sight,
/// stretched a little). From these far starts it does not take fewer steps
/// (2 618 against 1 541 over the 24): sliding along a stiff curved
/// constraint is slow either way, and the term pays near the solution, where
/// a tracker's warm starts are (pipeline's `bone_curvature` test).
#[test]
fn an_edges_second_order_changes_the_steps_not_the_optimum() {
    let solve = |start: Vector3<f64>, curved: bool| {
        let mut g = Graph::new();
        let anchor = g.add_vertex(Vector3::new(0.0, 0.0, 0.0));
        g.set_fixed(anchor, true);
        let p = g.add_vertex(start);
        g.add_edge(Distance { v: [p, anchor], length: 1.0, curved }).unwrap();
        g.add_edge(Seen { v: [p], target: [0.96, 0.6] }).unwrap();
        let params = Params { rel_cost_tol: 1e-12, ..Params::default() };
        optimize(&mut g, &params).unwrap();
        *g.vertex::<Vector3<f64>>(p).unwrap()
    };
    for i in 0..8 {
        for j in 1..4 {
            let (azimuth, elevation) = (f64::from(i) * 0.785, f64::from(j) * 0.4);
            let start = Vector3::new(
                elevation.cos() * azimuth.cos(),
                elevation.cos() * azimuth.sin(),
                elevation.sin(),
            );
            let (a, b) = (solve(start, false), solve(start, true));
            assert!((a - b).norm() < 1e-6, "{start:?}: {a:?} against {b:?}");
            assert!(a.z.abs() < 1e-3 && a.norm() > 1.0, "{start:?}: {a:?}");
        }
    }
}

/// [`Atan`], counting its Jacobian evaluations (one per linearization).
#[derive(Debug)]
struct CountedAtan {
    atan: Atan,
    jacobians: std::sync::Arc<std::sync::atomic::AtomicUsize>,
}

impl Edge for CountedAtan {
    fn dim(&self) -> usize {
        1
    }
    fn vertices(&self) -> &[VertexId] {
        self.atan.vertices()
    }
    fn residual(&self, v: &Vertices<'_>, out: &mut [f64]) {
        self.atan.residual(v, out);
    }
    fn jacobians(&self, v: &Vertices<'_>, jac: &mut Jacobians<'_>) -> Derivatives {
        self.jacobians.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.atan.jacobians(v, jac)
    }
}

proptest! {
    /// Without `check_final_jacobians`, LM takes the same steps to the same
    /// state, cost and report, and linearizes once less: the step it stops
    /// after is accepted on its cost alone.
    #[test]
    fn unchecked_final_step_is_the_same_solve_linearized_once_less(
        n in 2usize..6,
        seed in 0u64..1000,
        noise in 0.01f64..0.1,
        rel_cost_tol in prop_oneof![Just(1e-3), Just(1e-6)],
    ) {
        let checked = Params { rel_cost_tol, ..Params::default() };
        let unchecked = Params { check_final_jacobians: false, ..checked.clone() };
        let mut a = se2_grid(n, n + 1, noise, noise / 5.0, seed);
        let mut b = se2_grid(n, n + 1, noise, noise / 5.0, seed);
        let ra = optimize(&mut a.graph, &checked).unwrap();
        let rb = optimize(&mut b.graph, &unchecked).unwrap();
        prop_assert_eq!(ra.termination, Termination::RelativeCost);
        prop_assert_eq!(ra.termination, rb.termination);
        prop_assert_eq!(ra.iterations, rb.iterations);
        prop_assert_eq!(ra.rejected_steps, rb.rejected_steps);
        prop_assert_eq!(ra.final_chi2, rb.final_chi2);
        prop_assert_eq!(ra.final_cost, rb.final_cost);
        for (&x, &y) in a.ids.iter().zip(&b.ids) {
            prop_assert_eq!(a.graph.vertex::<Se2>(x), b.graph.vertex::<Se2>(y));
        }

        for (start, target) in [(3.0 + noise * 10.0, 0.3), (0.5 + noise, 0.3)] {
            let mut linearizations = [0, 0];
            for (count, params) in linearizations.iter_mut().zip([&checked, &unchecked]) {
                let jacobians = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
                let mut graph = Graph::new();
                let v = graph.add_vertex(Vector1::new(start));
                // Two targets, so that the optimum keeps a residual and the
                // solve stops on its relative cost.
                let atan = Atan { vertex: [v], target };
                graph.add_edge(CountedAtan { atan, jacobians: jacobians.clone() }).unwrap();
                graph.add_edge(Atan { vertex: [v], target: 2.0 * target }).unwrap();
                let report = optimize(&mut graph, params).unwrap();
                prop_assert_eq!(report.termination, Termination::RelativeCost);
                *count = jacobians.load(std::sync::atomic::Ordering::Relaxed);
                // The first linearization, then one per accepted step but the last.
                prop_assert_eq!(*count, report.iterations + usize::from(params.check_final_jacobians));
            }
            prop_assert_eq!(linearizations[0], linearizations[1] + 1);
        }
    }
}
