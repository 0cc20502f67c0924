//! The real benchmark pose graphs of ../shared/data/g2o reach the published optima.

use std::path::PathBuf;

use graphopt::init::Init;
use graphopt::{Algorithm, Params, VertexId, Workspace, g2o};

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
    // The same optimum from the chordal start and from a spanning tree, by LM and
    // by dogleg.
    for init in [Init::Chordal, Init::SpanningTree] {
        for algorithm in [Algorithm::LevenbergMarquardt, Algorithm::Dogleg] {
            let mut again = g2o::read(&path).unwrap();
            again.graph.set_fixed(VertexId::from_index(0), true);
            again.initialize(init).unwrap();
            let params = Params { algorithm, ..Params::default() };
            let r = graphopt::optimize(&mut again.graph, &params).unwrap();
            assert!(
                (r.final_chi2 - optimum).abs() < 0.005 * optimum,
                "{name} from {init:?} by {algorithm:?}: {}, reference {optimum}",
                r.final_chi2
            );
        }
    }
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

/// Carlone's construction of M3500a (0.1 rad of extra rotation noise, odometry
/// re-composed): from the file's start every solver tried stops in a local
/// minimum near 4e4 (docs/graphopt.md); from the chordal start LM reaches 1406.
#[test]
fn m3500_with_noisy_rotations_needs_the_chordal_start() {
    let Some(path) = dataset("input_M3500_g2o.g2o") else { return };
    let load = || {
        let mut g = g2o::read(&path).unwrap();
        graphopt::testing::noisy_rotations(&mut g.graph, 0.1, 1);
        g.graph.set_fixed(VertexId::from_index(0), true);
        g
    };
    let params = Params { max_iterations: 200, ..Params::default() };
    let mut file = load();
    let from_file = graphopt::optimize(&mut file.graph, &params).unwrap();
    let mut chordal = load();
    chordal.initialize(Init::Chordal).unwrap();
    let from_chordal = graphopt::optimize(&mut chordal.graph, &params).unwrap();
    assert!(
        from_chordal.final_chi2 < 0.05 * from_file.final_chi2,
        "chordal {from_chordal:?}, file {from_file:?}"
    );
    assert!((from_chordal.final_chi2 - 1406.37).abs() < 1.0, "{from_chordal:?}");
}
