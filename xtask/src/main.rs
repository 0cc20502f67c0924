//! Project automation in the matklad form: `cargo xtask ci` runs what CI runs.
//!
//! See <https://github.com/matklad/cargo-xtask/>. Tasks:
//! - `ci`: `cargo fmt --check`, `cargo clippy --workspace --all-targets -D warnings`,
//!   `cargo test --workspace`, `cargo doc` with `-D warnings`, and the layering check
//!   of ARCHITECTURE.md.
//! - `layers`: only the layering check.
//!
//! The tidy checks (every `.rs` file opens with `//!`, no `todo!`/`dbg!`, every
//! crate uses the workspace lints) are `#[test]`s in `tidy.rs`, so `cargo test`
//! runs them.

use std::env;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

mod eval;
mod fixtures;
mod layers;
mod paper;
mod plot;
mod report;
#[cfg(test)]
mod tidy;

fn main() -> ExitCode {
    let args: Vec<String> = env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("ci") => ci(),
        Some("layers") => layers::check(&project_root()),
        Some("eval") => eval::run(&args[1..]),
        Some("fixtures") => fixtures::run(&project_root(), &args[1..]),
        Some("check-report") => eval::check_report(&args[1..]),
        Some("help" | "-h" | "--help") | None => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(format!("unknown task {other:?}\n{USAGE}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

const USAGE: &str = "usage: cargo xtask <task>

tasks:
  ci       fmt check, clippy -D warnings, all tests, docs -D warnings, layering check
  layers   check the crate dependency layering of ARCHITECTURE.md
  fixtures [--check]
           write fixtures/ from the project's code (or check they are current)
  check-report REPORT.json
           fail if an eval report misses a key or holds a non-finite number
  eval     --data DIR [--subjects S1,S5] [--actions A,B] [--input gt|gt-pinhole|sh|noise:SIGMA]
           [--mode clip|streaming|paper | --params P.ron] [--per-clip] [--lag SECONDS]
           [--prior others|off] [--quick] [--report OUT.json]
           [--ablation] [--depth-range] [--initial-depth] [--all-figures]
           [--gt-lengths] [--gt-init] [--oracle-branches] [--oracle-only JOINTS]
           [--oracle-depth] [--oracle-floor DEGREES] [--print-lengths]
           lift Human3.6M and print the paper's tables beside ours (Markdown);
           --mode or --params (not both) sets every parameter; --per-clip runs
           Step 1 on each sequence-camera alone, as `g2opose lift` does;
           --lag smooths with a fixed lag instead of over the whole clip;
           --report writes OUT.json, OUT.md and OUT-*.svg plots;
           --ablation (Figure 16), --depth-range (Figure 17), --initial-depth
           (Figure 18) add the paper's figures; --oracle-branches scores every
           joint on whichever depth branch is closer to the truth (diagnostic);
           --oracle-only Neck,LeftElbow,... does so for those joints only;
           --oracle-depth holds each frame's Waist at its true depth (diagnostic);
           --gt-lengths and --gt-init use the true bone lengths or first pose
           (diagnostics), --print-lengths prints recovered / true bone lengths";

/// The workspace root (the parent of this crate's manifest directory).
pub(crate) fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}

/// A `cargo` command, using the cargo that runs this task.
pub(crate) fn cargo() -> Command {
    let mut cmd = Command::new(env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.current_dir(project_root());
    cmd
}

fn run(step: &str, cmd: &mut Command) -> Result<(), String> {
    eprintln!("xtask ci: {step}");
    let start = std::time::Instant::now();
    let status = cmd.status().map_err(|e| format!("{step}: cannot start: {e}"))?;
    // The step's wall time, so that CI's budget (20 minutes) can be watched.
    eprintln!("xtask ci: {step} took {:.0} s", start.elapsed().as_secs_f64());
    if status.success() { Ok(()) } else { Err(format!("{step} failed ({status})")) }
}

fn ci() -> Result<(), String> {
    run("fmt", cargo().args(["fmt", "--all", "--check"]))?;
    run(
        "clippy",
        cargo().args(["clippy", "--workspace", "--all-targets", "--", "-D", "warnings"]),
    )?;
    run("test", cargo().args(["test", "--workspace"]))?;
    run(
        "doc",
        cargo().args(["doc", "--workspace", "--no-deps"]).env("RUSTDOCFLAGS", "-D warnings"),
    )?;
    eprintln!("xtask ci: layers");
    layers::check(&project_root())?;
    eprintln!("xtask ci: all checks passed");
    Ok(())
}
