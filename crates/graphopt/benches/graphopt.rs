//! Criterion benchmarks of graphopt: one full solve of each standard pose graph
//! (from ../shared/data/g2o, skipped with a message when absent) and of a problem
//! the size of one frame of pose lifting (15 R^3 vertices, 31 edges).
//!
//! `cargo bench -p graphopt`; results and machine in docs/benchmarks.md.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use graphopt::math::Vector3;
use graphopt::testing::point_tree;
use graphopt::{LinearSolver, Params, VertexId, Workspace, g2o};

fn shared_g2o(name: &str) -> Option<PathBuf> {
    let shared = std::env::var_os("G2OPOSE_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
    let path = shared.join("data/g2o").join(name);
    if path.exists() {
        Some(path)
    } else {
        eprintln!("skipped: {} is absent", path.display());
        None
    }
}

/// A full solve from the file's initial guess, structure analysis included
/// (as the `g2o` example's `solve_seconds`).
fn pose_graphs(c: &mut Criterion) {
    let mut group = c.benchmark_group("pose_graph");
    group.sample_size(10);
    for name in ["input_M3500_g2o.g2o", "sphere2500.g2o"] {
        let Some(path) = shared_g2o(name) else { continue };
        let text = std::fs::read_to_string(&path).unwrap();
        group.bench_function(name.trim_end_matches(".g2o"), |b| {
            b.iter_batched(
                || {
                    let mut file = g2o::parse(&text).unwrap();
                    file.graph.set_fixed(VertexId::from_index(0), true);
                    file
                },
                |mut file| {
                    let params = Params::default();
                    let mut ws = Workspace::new(&file.graph, params.linear_solver).unwrap();
                    black_box(ws.optimize(&mut file.graph, &params).unwrap())
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

/// One frame of pose lifting: a warm workspace, values reset each run.
///
/// `first_iteration_*` is a run capped at one iteration: the initial
/// linearization, one factorization and solve, and the linearization at the
/// accepted point. `full_solve_*` runs to convergence (9 iterations from this
/// start), so one steady-state iteration costs `full_solve / 9`.
fn frame_sized(c: &mut Criterion) {
    let mut group = c.benchmark_group("frame_15_vertices");
    for (label, solver) in [("dense", LinearSolver::Dense), ("sparse", LinearSolver::Sparse)] {
        let mut s = point_tree(15, 0.05, 1);
        let initial: Vec<Vector3<f64>> =
            s.ids.iter().map(|&i| *s.graph.vertex::<Vector3<f64>>(i).unwrap()).collect();
        let mut ws = Workspace::new(&s.graph, solver).unwrap();
        let reset = |graph: &mut graphopt::Graph| {
            for (&i, p) in s.ids.iter().zip(&initial) {
                *graph.vertex_mut::<Vector3<f64>>(i).unwrap() = *p;
            }
        };
        let one = Params { max_iterations: 1, ..Params::default() };
        group.bench_function(format!("first_iteration_{label}"), |b| {
            b.iter(|| {
                reset(&mut s.graph);
                black_box(ws.optimize(&mut s.graph, &one).unwrap())
            })
        });
        let full = Params::default();
        group.bench_function(format!("full_solve_{label}"), |b| {
            b.iter(|| {
                reset(&mut s.graph);
                black_box(ws.optimize(&mut s.graph, &full).unwrap())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, frame_sized, pose_graphs);
criterion_main!(benches);
