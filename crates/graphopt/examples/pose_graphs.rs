//! Optimizes two generated pose graphs (a noisy 2D grid and a noisy 3D grid with
//! known ground truth) and prints what the optimizer did.
//!
//! ```text
//! cargo run --release -p graphopt --example pose_graphs
//! ```

use graphopt::testing::{Synthetic, se2_grid, se3_grid};
use graphopt::{Graph, Params, Se2, Se3, optimize};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut planar = se2_grid(40, 40, 0.05, 0.01, 1);
    let error = |s: &Synthetic<Se2>| {
        rms(s.ids.iter().zip(&s.truth).map(|(&i, t)| {
            s.graph.vertex::<Se2>(i).map_or(f64::NAN, |p| (p.translation - t.translation).norm())
        }))
    };
    let before = error(&planar);
    let report = optimize(&mut planar.graph, &Params::default())?;
    print("2D grid 40x40", &planar.graph, &report, before, error(&planar));

    let mut spatial = se3_grid(30, 30, 0.05, 0.01, 1);
    let error = |s: &Synthetic<Se3>| {
        rms(s.ids.iter().zip(&s.truth).map(|(&i, t)| {
            s.graph.vertex::<Se3>(i).map_or(f64::NAN, |p| (p.translation - t.translation).norm())
        }))
    };
    let before = error(&spatial);
    let report = optimize(&mut spatial.graph, &Params::default())?;
    print("3D grid 30x30", &spatial.graph, &report, before, error(&spatial));
    Ok(())
}

fn rms(errors: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = errors.fold((0.0, 0usize), |(s, n), e| (s + e * e, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

fn print(name: &str, graph: &Graph, r: &graphopt::Report, before: f64, after: f64) {
    let (vertices, edges) = (graph.vertex_count(), graph.edge_count());
    println!(
        "{name}: {vertices} vertices, {edges} edges; chi2 {:.1} -> {:.1} in {} iterations ({:?}, {:?} solver, {:.1} ms); \
         position error vs truth {before:.3} m -> {after:.3} m",
        r.initial_chi2,
        r.final_chi2,
        r.iterations,
        r.termination,
        r.linear_solver,
        r.elapsed.as_secs_f64() * 1e3,
    );
}
