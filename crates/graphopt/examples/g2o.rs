//! Optimizes a g2o pose-graph file and prints one JSON line with the result.
//!
//! ```text
//! cargo run --release -p graphopt --example g2o -- FILE.g2o [--max-iterations N]
//!     [--output OUT.g2o] [--solver auto|dense|sparse] [--algorithm lm|gn]
//! ```
//!
//! Keys: `file`, `vertices`, `edges`, `initial_chi2`, `final_chi2`, `iterations`,
//! `termination`, `solve_seconds` (the optimization alone, not reading the file),
//! plus `gauge_fixed`, `skipped_lines`, `clamped_information`, `linear_solver`.
//! chi2 is g2o's: the sum over edges of `e^T Omega e`. If the file fixes no
//! vertex, the first vertex is fixed (as g2o does) and named in `gauge_fixed`.

use std::process::ExitCode;

use graphopt::{Algorithm, LinearSolver, Params, Workspace, g2o};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("g2o: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let mut file = None;
    let mut output = None;
    let mut params = Params::default();
    while let Some(arg) = args.next() {
        let mut value = |name: &str| args.next().ok_or(format!("{name} needs a value"));
        match arg.as_str() {
            "--max-iterations" => {
                let v = value("--max-iterations")?;
                params.max_iterations =
                    v.parse().map_err(|_| format!("--max-iterations: {v:?} is not a count"))?;
            }
            "--output" => output = Some(value("--output")?),
            "--solver" => {
                params.linear_solver = match value("--solver")?.as_str() {
                    "auto" => LinearSolver::Auto,
                    "dense" => LinearSolver::Dense,
                    "sparse" => LinearSolver::Sparse,
                    other => return Err(format!("--solver: unknown solver {other:?}")),
                }
            }
            "--algorithm" => {
                params.algorithm = match value("--algorithm")?.as_str() {
                    "lm" => Algorithm::LevenbergMarquardt,
                    "gn" => Algorithm::GaussNewton,
                    other => return Err(format!("--algorithm: unknown algorithm {other:?}")),
                }
            }
            "-h" | "--help" => {
                println!(
                    "usage: g2o FILE.g2o [--max-iterations N] [--output OUT.g2o] \
                     [--solver auto|dense|sparse] [--algorithm lm|gn]"
                );
                return Ok(());
            }
            _ if file.is_none() && !arg.starts_with("--") => file = Some(arg),
            _ => return Err(format!("unexpected argument {arg:?}")),
        }
    }
    let file = file.ok_or("usage: g2o FILE.g2o [--max-iterations N] [--output OUT.g2o]")?;
    let mut loaded = g2o::read(file.as_ref()).map_err(|e| format!("{file}: {e}"))?;
    let mut gauge_fixed = None;
    if !loaded.has_fixed_vertex() && loaded.graph.vertex_count() > 0 {
        let first = graphopt::VertexId::from_index(0);
        loaded.graph.set_fixed(first, true);
        gauge_fixed = Some(loaded.ids[0]);
    }
    let start = std::time::Instant::now();
    let mut ws =
        Workspace::new(&loaded.graph, params.linear_solver).map_err(|e| format!("{file}: {e}"))?;
    let report = ws.optimize(&mut loaded.graph, &params).map_err(|e| format!("{file}: {e}"))?;
    let solve_seconds = start.elapsed().as_secs_f64();
    if let Some(out) = &output {
        let tmp = format!("{out}.tmp");
        let mut f = std::fs::File::create(&tmp).map_err(|e| format!("{tmp}: {e}"))?;
        g2o::write(&loaded, &mut f).map_err(|e| format!("{tmp}: {e}"))?;
        f.sync_all().map_err(|e| format!("{tmp}: {e}"))?;
        std::fs::rename(&tmp, out).map_err(|e| format!("{out}: {e}"))?;
    }
    let line = serde_json::json!({
        "file": file,
        "vertices": loaded.graph.vertex_count(),
        "edges": loaded.graph.edge_count(),
        "initial_chi2": report.initial_chi2,
        "final_chi2": report.final_chi2,
        "iterations": report.iterations,
        "termination": format!("{:?}", report.termination),
        "solve_seconds": solve_seconds,
        "gauge_fixed": gauge_fixed,
        "skipped_lines": loaded.skipped,
        "clamped_information": loaded.clamped_information,
        "linear_solver": format!("{:?}", report.linear_solver),
        "rejected_steps": report.rejected_steps,
    });
    println!("{line}");
    Ok(())
}
