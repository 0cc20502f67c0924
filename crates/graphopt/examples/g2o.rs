//! Optimizes a g2o pose-graph file and prints one JSON line with the result.
//!
//! ```text
//! cargo run --release -p graphopt --example g2o -- FILE.g2o [--max-iterations N]
//!     [--output OUT.g2o] [--solver auto|dense|sparse] [--algorithm lm|gn|dogleg]
//!     [--init given|tree|chordal]
//! ```
//!
//! `--init` picks the start (graphopt::init): `given` (default) keeps the file's
//! vertices and composes the ones it lacks along a spanning tree, `tree`
//! recomputes all from the fixed vertex, `chordal` runs the chordal relaxation.
//!
//! `--rotation-noise SIGMA [--seed N]` first makes the graph harder, as Carlone
//! et al. made M3500a-c: Gaussian noise of SIGMA radians on every rotation
//! measurement and the odometry guess re-composed
//! (graphopt::testing::noisy_rotations); with `--max-iterations 0 --output` it
//! writes the noisy graph for other solvers.
//!
//! Keys: `file`, `vertices`, `edges`, `given_vertices`, `init`, `file_chi2` (at the
//! file's own guess), `initial_chi2` (after `--init`), `final_chi2`, `iterations`,
//! `termination`, `parse_seconds`, `init_seconds`, `solve_seconds` (the
//! optimization alone),
//! plus `gauge_fixed`, `skipped_lines`, `clamped_information`, `linear_solver`.
//! chi2 is g2o's: the sum over edges of `e^T Omega e`. If the file fixes no
//! vertex, the first vertex is fixed (as g2o does) and named in `gauge_fixed`.

use std::process::ExitCode;

use graphopt::init::Init;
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
    let mut init = Init::AsGiven;
    let mut noise: Option<f64> = None;
    let mut seed = 1u64;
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
                    "dogleg" => Algorithm::Dogleg,
                    other => return Err(format!("--algorithm: unknown algorithm {other:?}")),
                }
            }
            "--init" => {
                init = match value("--init")?.as_str() {
                    "given" => Init::AsGiven,
                    "tree" => Init::SpanningTree,
                    "chordal" => Init::Chordal,
                    other => return Err(format!("--init: unknown start {other:?}")),
                }
            }
            "--rotation-noise" => {
                let v = value("--rotation-noise")?;
                noise = Some(
                    v.parse().map_err(|_| format!("--rotation-noise: {v:?} is not a number"))?,
                );
            }
            "--seed" => {
                let v = value("--seed")?;
                seed = v.parse().map_err(|_| format!("--seed: {v:?} is not a count"))?;
            }
            "-h" | "--help" => {
                println!(
                    "usage: g2o FILE.g2o [--max-iterations N] [--output OUT.g2o] \
                     [--solver auto|dense|sparse] [--algorithm lm|gn|dogleg] [--init given|tree|chordal] [--rotation-noise SIGMA [--seed N]]"
                );
                return Ok(());
            }
            _ if file.is_none() && !arg.starts_with("--") => file = Some(arg),
            _ => return Err(format!("unexpected argument {arg:?}")),
        }
    }
    let file = file.ok_or("usage: g2o FILE.g2o [--max-iterations N] [--output OUT.g2o]")?;
    let start = std::time::Instant::now();
    let mut loaded = g2o::read(file.as_ref()).map_err(|e| format!("{file}: {e}"))?;
    let parse_seconds = start.elapsed().as_secs_f64();
    if let Some(sigma) = noise {
        graphopt::testing::noisy_rotations(&mut loaded.graph, sigma, seed);
    }
    let mut gauge_fixed = None;
    if !loaded.has_fixed_vertex() && loaded.graph.vertex_count() > 0 {
        let first = graphopt::VertexId::from_index(0);
        loaded.graph.set_fixed(first, true);
        gauge_fixed = Some(loaded.ids[0]);
    }
    let file_chi2 = loaded.graph.chi2().map_err(|e| format!("{file}: {e}"))?;
    let start = std::time::Instant::now();
    if init != Init::AsGiven {
        loaded.initialize(init).map_err(|e| format!("{file}: {e}"))?;
    }
    let init_seconds = start.elapsed().as_secs_f64();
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
        "given_vertices": loaded.given.iter().filter(|&&g| g).count(),
        "init": format!("{init:?}"),
        "file_chi2": file_chi2,
        "initial_chi2": report.initial_chi2,
        "final_chi2": report.final_chi2,
        "iterations": report.iterations,
        "termination": format!("{:?}", report.termination),
        "parse_seconds": parse_seconds,
        "init_seconds": init_seconds,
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
