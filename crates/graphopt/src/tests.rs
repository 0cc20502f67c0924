//! Unit tests of crate internals: the fill-reducing ordering, the bounded trial
//! cost and the damping after a rejected step.

use crate::edges::EdgeSe2;
use crate::linear::Backend;
use crate::math::Matrix3;
use crate::{Graph, LinearSolver, Se2, Workspace};

fn factor_len(graph: &Graph, solver: LinearSolver) -> usize {
    let ws = Workspace::new(graph, solver).unwrap();
    match &ws.backend {
        Backend::Sparse(s) => s.factor_len(),
        Backend::Dense(d) => d.factor_len(),
    }
}

fn sparse_factor_len(graph: &Graph) -> usize {
    factor_len(graph, LinearSolver::Sparse)
}

#[test]
fn a_chain_factors_without_fill() {
    // A path graph is a tree: with a good ordering its Cholesky factor has
    // exactly the pattern of H (per 3x3 block: the lower diagonal block and one
    // off-diagonal block per edge). The chain is inserted in scrambled order so
    // that the natural order would not do.
    let n = 200;
    let mut graph = Graph::new();
    let ids: Vec<_> = (0..n).map(|_| graph.add_vertex(Se2::identity())).collect();
    let order: Vec<usize> = (0..n).map(|k| (k * 73) % n).collect();
    for w in order.windows(2) {
        graph
            .add_edge(EdgeSe2::new(
                ids[w[0]],
                ids[w[1]],
                Se2::new(1.0, 0.0, 0.0),
                Matrix3::identity(),
            ))
            .unwrap();
    }
    graph.set_fixed(ids[order[0]], true);
    let free = n - 1;
    let expected = free * 6 + (free - 1) * 9;
    assert_eq!(sparse_factor_len(&graph), expected);
    // The dense path stores the diagonal separately and the strictly lower part
    // by column: the same count.
    assert_eq!(factor_len(&graph, LinearSolver::Dense), expected);
}

#[test]
fn a_grid_factor_is_much_sparser_than_dense() {
    let s = crate::testing::se2_grid(30, 30, 0.1, 0.01, 1);
    let n = (30 * 30 - 1) * 3;
    let dense = n * (n + 1) / 2;
    let len = sparse_factor_len(&s.graph);
    // Nested-dissection-like orderings give O(n log n) fill on a grid; a poor
    // ordering of a 30x30 grid approaches the band, about n * 90.
    assert!(len * 20 < dense, "factor has {len} entries, dense {dense}");
    assert!(len < n * 60, "factor has {len} entries for {n} unknowns");
}

/// No kernel, then Huber, Cauchy and Geman–McClure at 0.01, by index 0 to 3.
fn kernel_at(i: usize) -> Option<crate::kernel::Kernel> {
    use crate::kernel::Kernel;
    [
        None,
        Some(Kernel::Huber { delta: 0.01 }),
        Some(Kernel::Cauchy { delta: 0.01 }),
        Some(Kernel::GemanMcClure { delta: 0.01 }),
    ][i]
}

proptest::proptest! {
    /// LM sums a trial step's cost only while the step can still be accepted
    /// (`Workspace::cost` with a bound): on robustified problems far from and
    /// near their optimum, the bounded sum stops exactly when the whole sum
    /// reaches the bound, and otherwise agrees with the linearization's sum to
    /// the bit.
    #[test]
    fn a_bounded_cost_stops_only_at_its_bound(
        seed in 0u64..1000,
        noise in 0.0f64..0.5,
        kernel in 0usize..4,
        fraction in 0.0f64..2.0,
    ) {
        let mut s = crate::testing::point_tree(15, noise, seed);
        let kernel = kernel_at(kernel);
        for e in 0..s.graph.edge_count() {
            s.graph.set_kernel(crate::EdgeId::from_index(e), kernel);
        }
        let mut ws = Workspace::new(&s.graph, LinearSolver::Auto).unwrap();
        let (chi2, cost) = ws.linearize(&s.graph, 0).unwrap();
        proptest::prop_assert_eq!(ws.cost(&s.graph, f64::INFINITY), Some((chi2, cost)));
        for bound in [cost * fraction, cost, f64::from_bits(cost.to_bits() + 1)] {
            let bounded = ws.cost(&s.graph, bound);
            if cost >= bound {
                proptest::prop_assert_eq!(bounded, None);
            } else {
                proptest::prop_assert_eq!(bounded, Some((chi2, cost)));
            }
        }
    }
}

proptest::proptest! {
    /// A linearization at a state whose cost a trial has just summed
    /// (`Workspace::linearize_at` with it known) evaluates only the kernels'
    /// weights, and builds the same system, to the bit, as one that sums the
    /// cost again; each kernel's weight alone is its `rho'` to the bit.
    #[test]
    fn a_linearization_at_a_known_cost_builds_the_same_system(
        seed in 0u64..1000,
        noise in 0.0f64..0.5,
        kernel in 0usize..4,
        s in 0.0f64..1.0,
    ) {
        use crate::kernel::{robust_weight, robustify};
        let kernel = kernel_at(kernel);
        let s = s * s * 1e-2;
        proptest::prop_assert_eq!(
            robust_weight(kernel.as_ref(), s).to_bits(),
            robustify(kernel.as_ref(), s).1.to_bits()
        );
        let mut p = crate::testing::point_tree(15, noise, seed);
        for e in 0..p.graph.edge_count() {
            p.graph.set_kernel(crate::EdgeId::from_index(e), kernel);
        }
        let mut a = Workspace::new(&p.graph, LinearSolver::Auto).unwrap();
        let mut b = Workspace::new(&p.graph, LinearSolver::Auto).unwrap();
        let summed = a.linearize(&p.graph, 0).unwrap();
        let known = b.linearize_at(&p.graph, 0, Some(summed)).unwrap();
        proptest::prop_assert_eq!(known, summed);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        proptest::prop_assert_eq!(bits(&a.blocks), bits(&b.blocks));
        proptest::prop_assert_eq!(bits(&a.gradient), bits(&b.gradient));
        proptest::prop_assert_eq!(bits(&a.diag), bits(&b.diag));
    }

    /// `curvature_floor` is `k` times `step^T H step / |step|^2` for the step
    /// solved at `lambda`: checked on diagonal systems, where that is known
    /// in closed form.
    #[test]
    fn the_curvature_floor_is_the_curvature_along_the_step(
        h in proptest::collection::vec(1e-3f64..1e3, 1..8),
        seed in 0u64..1000,
        lambda_exp in -10.0f64..3.0,
        k in 0.0f64..3.0,
    ) {
        let mut rng = crate::testing::Rng::new(seed);
        let gradient: Vec<f64> = h.iter().map(|_| rng.normal() + 0.1).collect();
        let lambda = 10f64.powf(lambda_exp);
        let step: Vec<f64> = h.iter().zip(&gradient).map(|(h, g)| -g / (h + lambda)).collect();
        let params = crate::Params { rejection_curvature: k, ..crate::Params::default() };
        let floor = crate::optimize::curvature_floor(&step, &gradient, lambda, &params);
        let (dhd, dd) = step.iter().zip(&h).fold((0.0, 0.0), |(a, b), (d, h)| (a + d * h * d, b + d * d));
        let expected = k * dhd / dd;
        proptest::prop_assert!((floor - expected).abs() <= 1e-9 * expected.max(1.0), "{floor} against {expected}");
    }
}

/// On frame-sized problems (`testing::point_tree`, with and without a Cauchy
/// kernel), a rejected step's next try shortened by its curvature spares
/// most rejected steps, costs no more iterations, and ends at a lower cost
/// about as often as at a higher one (the problems have mirror minima along
/// the rays, so the two rules need not end at the same one).
#[test]
fn a_rejected_step_shortened_by_its_curvature_spares_rejections() {
    use crate::kernel::Kernel;
    for kernel in [None, Some(Kernel::Cauchy { delta: 0.01 })] {
        let (mut rejected, mut iterations, mut higher, mut lower) = ([0; 2], [0; 2], 0, 0);
        for seed in 0..64 {
            let mut cost = [0.0; 2];
            for (i, k) in [0.0, 0.3].into_iter().enumerate() {
                let mut s = crate::testing::point_tree(15, 0.2, seed);
                for e in 0..s.graph.edge_count() {
                    s.graph.set_kernel(crate::EdgeId::from_index(e), kernel);
                }
                let p = crate::Params { rejection_curvature: k, ..crate::Params::default() };
                let r = crate::optimize(&mut s.graph, &p).unwrap();
                cost[i] = r.final_cost;
                rejected[i] += r.rejected_steps;
                iterations[i] += r.iterations;
            }
            higher += usize::from(cost[1] > cost[0] * (1.0 + 1e-3));
            lower += usize::from(cost[1] < cost[0] * (1.0 - 1e-3));
        }
        assert!(rejected[1] * 10 < rejected[0] * 6, "{kernel:?}: rejected steps {rejected:?}");
        assert!(iterations[1] * 10 <= iterations[0] * 11, "{kernel:?}: iterations {iterations:?}");
        assert!(higher <= lower + 8, "{kernel:?}: higher cost in {higher}, lower in {lower}");
    }
}
