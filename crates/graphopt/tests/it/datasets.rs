//! The real benchmark pose graphs of ../shared/data/g2o reach the published optima.

use std::path::PathBuf;

use graphopt::{Params, VertexId, Workspace, g2o};

/// `../shared/data/g2o` beside the workspace, or `$G2OPOSE_SHARED/data/g2o`.
fn dataset(name: &str) -> Option<PathBuf> {
    let shared = std::env::var_os("G2OPOSE_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
    let path = shared.join("data/g2o").join(name);
    if path.exists() {
        Some(path)
    } else {
        eprintln!(
            "skipped: {} is absent (set G2OPOSE_SHARED to the shared folder)",
            path.display()
        );
        None
    }
}

#[track_caller]
fn check(name: &str, initial: f64, optimum: f64) {
    let Some(path) = dataset(name) else { return };
    let mut file = g2o::read(&path).unwrap();
    assert!(file.skipped.is_empty() && file.clamped_information == 0);
    // The references fix the first vertex (g2o's gauge).
    file.graph.set_fixed(VertexId::from_index(0), true);
    let chi2 = file.graph.chi2().unwrap();
    assert!(
        (chi2 - initial).abs() < 1e-6 * initial,
        "{name}: initial chi2 {chi2}, reference {initial}"
    );
    let mut ws = Workspace::new(&file.graph, Params::default().linear_solver).unwrap();
    let report = ws.optimize(&mut file.graph, &Params::default()).unwrap();
    assert!(
        (report.final_chi2 - optimum).abs() < 0.005 * optimum,
        "{name}: final chi2 {}, reference {optimum}; {report:?}",
        report.final_chi2
    );
    // Writing the optimized graph and reading it back keeps its chi2.
    let mut out = Vec::new();
    g2o::write(&file, &mut out).unwrap();
    let back = g2o::parse(std::str::from_utf8(&out).unwrap()).unwrap();
    let again = back.graph.chi2().unwrap();
    assert!((again - report.final_chi2).abs() < 1e-6 * optimum);
}

#[test]
fn m3500_reaches_the_g2o_optimum() {
    check("input_M3500_g2o.g2o", 2.566668e6, 137.913);
}

#[test]
fn sphere2500_reaches_the_g2o_optimum() {
    check("sphere2500.g2o", 2.547811e6, 727.150);
}
