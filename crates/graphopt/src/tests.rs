//! Unit tests of crate internals: the fill-reducing ordering.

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
