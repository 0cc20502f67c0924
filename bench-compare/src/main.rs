//! Times graphopt and factrs on the same g2o files, in one process.
//!
//! For each file, each solver optimizes from the file's initial guess five times;
//! the median solve time is printed (file loading excluded, structure analysis
//! included). The factrs solution is scored with g2o's chi2 by graphopt, so the
//! two are compared on one objective: for SE2 files factrs minimizes the same
//! objective; for SE3 files it minimizes the log-map error, a different one
//! (docs/graphopt.md).

use std::time::Instant;

use factrs::core::{GaussNewton, LevenMarquardt, SE2, SE3};
use factrs::optimizers::{BaseOptParams, LevenParams};
use factrs::symbols::X;
use factrs::traits::Optimizer;
use graphopt::math::{UnitQuaternion, Vector3};
use graphopt::{Params, Se2, Se3, VertexId, Workspace, g2o};

const RUNS: usize = 5;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        eprintln!("usage: bench-compare FILE.g2o...");
        std::process::exit(2);
    }
    println!("| file | solver | median solve ms | iterations | final chi2 (g2o's) |");
    println!("|---|---|---|---|---|");
    for file in &files {
        let name = std::path::Path::new(file).file_name().unwrap().to_string_lossy().to_string();
        // graphopt.
        let mut times = Vec::new();
        let (mut chi2, mut iterations) = (0.0, 0);
        for _ in 0..RUNS {
            let mut g = g2o::read(file.as_ref()).unwrap();
            g.graph.set_fixed(VertexId::from_index(0), true);
            let start = Instant::now();
            let params = Params::default();
            let mut ws = Workspace::new(&g.graph, params.linear_solver).unwrap();
            let report = ws.optimize(&mut g.graph, &params).unwrap();
            times.push(start.elapsed().as_secs_f64() * 1e3);
            chi2 = report.final_chi2;
            iterations = report.iterations;
        }
        println!("| {name} | graphopt LM | {:.1} | {iterations} | {chi2:.3} |", median(times));

        // factrs, as its own g2o example runs it (GN) and with LM.
        for method in ["factrs GN", "factrs LM"] {
            let mut times = Vec::new();
            let mut solution = None;
            for _ in 0..RUNS {
                let (graph, init) = factrs::utils::load_g20(file);
                let base = BaseOptParams {
                    max_iterations: 200,
                    error_tol_relative: 1e-4,
                    ..Default::default()
                };
                let start = Instant::now();
                let result = if method == "factrs GN" {
                    GaussNewton::new(base, graph).optimize(init)
                } else {
                    let mut p = LevenParams::default();
                    p.base = base;
                    LevenMarquardt::new(p, graph).optimize(init)
                };
                times.push(start.elapsed().as_secs_f64() * 1e3);
                solution = result.ok();
            }
            let chi2 = solution.map(|v| score(file, &v)).unwrap_or(f64::NAN);
            println!("| {name} | {method} | {:.1} | - | {chi2:.3} |", median(times));
        }
    }
}

/// g2o's chi2 of a factrs solution, evaluated by graphopt.
fn score(file: &str, values: &factrs::containers::Values) -> f64 {
    let mut g = g2o::read(file.as_ref()).unwrap();
    for (k, &id) in g.ids.clone().iter().enumerate() {
        let v = VertexId::from_index(k);
        if let Some(p) = values.get_unchecked::<_, SE2>(X(id as u32)) {
            if let Some(q) = g.graph.vertex_mut::<Se2>(v) {
                *q = Se2::new(p.x(), p.y(), p.theta());
            }
        } else if let Some(p) = values.get_unchecked::<_, SE3>(X(id as u32)) {
            if let Some(q) = g.graph.vertex_mut::<Se3>(v) {
                let (r, t) = (p.rot(), p.xyz());
                let rotation = UnitQuaternion::from_quaternion(graphopt::math::Quaternion::new(
                    r.w(),
                    r.x(),
                    r.y(),
                    r.z(),
                ));
                *q = Se3::from_parts(rotation, Vector3::new(t[0], t[1], t[2]));
            }
        }
    }
    g.graph.chi2().unwrap_or(f64::NAN)
}
