//! Times graphopt, factrs and GTSAM on the same g2o files, in one run.
//!
//! ```text
//! cargo run --release --manifest-path bench-compare/Cargo.toml -- \
//!     [--rotation-noise 0.1,0.2,0.3] [--runs N] FILE.g2o...
//! ```
//!
//! For each file, each solver optimizes five times (`--runs`) and the median solve
//! time is printed: file reading (parse) and initialization are timed apart,
//! structure analysis is part of the solve. Every solution is scored with g2o's
//! chi2 by graphopt, so all are compared on one objective: for SE2 files factrs
//! and GTSAM minimize that objective; for SE3 files they minimize the log-map
//! error, a different one (docs/graphopt.md).
//!
//! GTSAM runs through `bench-compare/gtsam_solve.py` (Python, `pip install
//! gtsam`), from the file's guess and from its own initialization; without
//! Python or the package its rows say `skipped`.
//!
//! `--rotation-noise S1,S2,...` adds, for each file and each sigma, the harder
//! graph of `graphopt::testing::noisy_rotations` (Carlone's M3500a-c
//! construction, seed 1), written to a temporary file that every solver reads.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use factrs::core::{GaussNewton, LevenMarquardt, SE2, SE3};
use factrs::optimizers::{BaseOptParams, LevenParams};
use factrs::symbols::X;
use factrs::traits::Optimizer;
use graphopt::init::Init;
use graphopt::math::{UnitQuaternion, Vector3};
use graphopt::{Algorithm, Params, Se2, Se3, VertexId, Workspace, g2o};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

struct Row {
    solver: &'static str,
    start: &'static str,
    parse_ms: f64,
    init_ms: f64,
    solve_ms: f64,
    iterations: String,
    chi2: f64,
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut files: Vec<(String, PathBuf)> = Vec::new();
    let mut noise: Vec<f64> = Vec::new();
    let mut runs = 5;
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--rotation-noise" => {
                let v = args.next().expect("--rotation-noise needs sigmas");
                noise = v.split(',').map(|s| s.parse().expect("a sigma in radians")).collect();
            }
            "--runs" => {
                runs = args.next().and_then(|v| v.parse().ok()).expect("--runs needs a count")
            }
            _ => {
                let name = Path::new(&arg).file_stem().unwrap().to_string_lossy().to_string();
                files.push((name, PathBuf::from(arg)));
            }
        }
    }
    if files.is_empty() {
        eprintln!("usage: bench-compare [--rotation-noise S1,S2] [--runs N] FILE.g2o...");
        std::process::exit(2);
    }
    let scratch = std::env::temp_dir().join(format!("bench-compare-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).unwrap();
    let mut all = Vec::new();
    for (name, path) in &files {
        all.push((name.clone(), path.clone()));
        for &sigma in &noise {
            let mut g = g2o::read(path).unwrap();
            graphopt::testing::noisy_rotations(&mut g.graph, sigma, 1);
            let out = scratch.join(format!("{name}_rot{sigma}.g2o"));
            let mut f = std::fs::File::create(&out).unwrap();
            g2o::write(&g, &mut f).unwrap();
            all.push((format!("{name} + {sigma} rad"), out));
        }
    }
    println!(
        "| graph | solver | start | parse ms | init ms | median solve ms | iterations | final chi2 (g2o's) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (name, path) in &all {
        let mut rows = Vec::new();
        for (solver, algorithm) in
            [("graphopt LM", Algorithm::LevenbergMarquardt), ("graphopt dogleg", Algorithm::Dogleg)]
        {
            for (start, init) in [("file", Init::AsGiven), ("chordal", Init::Chordal)] {
                rows.push(graphopt_row(path, solver, start, init, algorithm, runs));
            }
        }
        rows.extend(factrs_rows(path, runs));
        for start in ["file", "chordal"] {
            rows.push(gtsam_row(path, start, runs, &scratch));
        }
        for r in rows {
            println!(
                "| {name} | {} | {} | {:.1} | {:.1} | {:.1} | {} | {:.3} |",
                r.solver, r.start, r.parse_ms, r.init_ms, r.solve_ms, r.iterations, r.chi2
            );
        }
    }
    let _ = std::fs::remove_dir_all(&scratch);
}

fn graphopt_row(
    path: &Path,
    solver: &'static str,
    start: &'static str,
    init: Init,
    algorithm: Algorithm,
    runs: usize,
) -> Row {
    let (mut parse, mut inits, mut solves) = (Vec::new(), Vec::new(), Vec::new());
    let (mut chi2, mut iterations) = (0.0, 0);
    for _ in 0..runs {
        let t = Instant::now();
        let mut g = g2o::read(path).unwrap();
        parse.push(t.elapsed().as_secs_f64() * 1e3);
        if !g.has_fixed_vertex() {
            g.graph.set_fixed(VertexId::from_index(0), true);
        }
        let t = Instant::now();
        if init != Init::AsGiven {
            g.initialize(init).unwrap();
        }
        inits.push(t.elapsed().as_secs_f64() * 1e3);
        let t = Instant::now();
        let params = Params { algorithm, max_iterations: 200, ..Params::default() };
        let mut ws = Workspace::new(&g.graph, params.linear_solver).unwrap();
        let report = ws.optimize(&mut g.graph, &params).unwrap();
        solves.push(t.elapsed().as_secs_f64() * 1e3);
        chi2 = report.final_chi2;
        iterations = report.iterations;
    }
    Row {
        solver,
        start,
        parse_ms: median(parse),
        init_ms: median(inits),
        solve_ms: median(solves),
        iterations: iterations.to_string(),
        chi2,
    }
}

/// factrs, as its own g2o example runs it (GN) and with LM, from the file's guess.
fn factrs_rows(path: &Path, runs: usize) -> Vec<Row> {
    let file = path.to_str().unwrap();
    let mut rows = Vec::new();
    for method in ["factrs GN", "factrs LM"] {
        let (mut parse, mut solves) = (Vec::new(), Vec::new());
        let mut solution = None;
        for _ in 0..runs {
            let t = Instant::now();
            let (graph, init) = factrs::utils::load_g20(file);
            parse.push(t.elapsed().as_secs_f64() * 1e3);
            let base = BaseOptParams {
                max_iterations: 200,
                error_tol_relative: 1e-4,
                ..Default::default()
            };
            let t = Instant::now();
            let result = if method == "factrs GN" {
                GaussNewton::new(base, graph).optimize(init)
            } else {
                let mut p = LevenParams::default();
                p.base = base;
                LevenMarquardt::new(p, graph).optimize(init)
            };
            solves.push(t.elapsed().as_secs_f64() * 1e3);
            solution = result.ok();
        }
        let chi2 = solution.map(|v| score_factrs(path, &v)).unwrap_or(f64::NAN);
        rows.push(Row {
            solver: method,
            start: "file",
            parse_ms: median(parse),
            init_ms: 0.0,
            solve_ms: median(solves),
            iterations: "-".into(),
            chi2,
        });
    }
    rows
}

/// GTSAM's LM through `gtsam_solve.py`, scored from the vertices it writes.
fn gtsam_row(path: &Path, start: &'static str, runs: usize, scratch: &Path) -> Row {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("gtsam_solve.py");
    let out = scratch.join("gtsam_solution.g2o");
    let skipped = |why: String| {
        eprintln!("skipped GTSAM on {}: {why}", path.display());
        Row {
            solver: "GTSAM LM",
            start,
            parse_ms: f64::NAN,
            init_ms: f64::NAN,
            solve_ms: f64::NAN,
            iterations: "skipped".into(),
            chi2: f64::NAN,
        }
    };
    let init = if start == "chordal" { "chordal" } else { "file" };
    let output = match Command::new("python3")
        .arg(&script)
        .arg(path)
        .arg(&out)
        .args(["--runs", &runs.to_string(), "--init", init])
        .output()
    {
        Ok(o) if o.status.success() => o,
        Ok(o) => {
            return skipped(String::from_utf8_lossy(&o.stderr).lines().last().unwrap_or("").into());
        }
        Err(e) => return skipped(e.to_string()),
    };
    let text = String::from_utf8_lossy(&output.stdout);
    let number = |key: &str| -> f64 {
        let k = format!("\"{key}\": ");
        text.split(&k)
            .nth(1)
            .and_then(|rest| rest.split([',', '}']).next())
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or(f64::NAN)
    };
    let solution = g2o::read(&out).unwrap();
    let mut g = g2o::read(path).unwrap();
    for (k, &id) in g.ids.clone().iter().enumerate() {
        let v = VertexId::from_index(k);
        let Some(s) = solution.vertex_id(id) else { continue };
        if let (Some(p), Some(q)) = (solution.graph.vertex::<Se2>(s), g.graph.vertex_mut::<Se2>(v))
        {
            *q = *p;
        }
        if let (Some(p), Some(q)) = (solution.graph.vertex::<Se3>(s), g.graph.vertex_mut::<Se3>(v))
        {
            *q = *p;
        }
    }
    Row {
        solver: "GTSAM LM",
        start: if start == "chordal" { "GTSAM's (LAGO / InitializePose3)" } else { "file" },
        parse_ms: number("parse_ms"),
        init_ms: number("init_ms"),
        solve_ms: number("solve_ms"),
        iterations: format!("{}", number("iterations")),
        chi2: g.graph.chi2().unwrap_or(f64::NAN),
    }
}

/// g2o's chi2 of a factrs solution, evaluated by graphopt.
fn score_factrs(path: &Path, values: &factrs::containers::Values) -> f64 {
    let mut g = g2o::read(path).unwrap();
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
