//! The dependency layering of ARCHITECTURE.md, checked with `cargo tree`.

use std::path::Path;

/// `(crate, crates it must never depend on, directly or not)`.
///
/// Normal and build dependencies count; dev-dependencies do not.
const RULES: &[(&str, &[&str])] = &[
    ("graphopt", &["skeleton", "camera", "constraints", "eval", "pipeline", "g2opose", "formats"]),
    ("skeleton", &["graphopt", "camera", "constraints", "eval", "pipeline", "g2opose", "formats"]),
    ("camera", &["graphopt", "skeleton", "constraints", "eval", "pipeline", "g2opose", "formats"]),
    ("constraints", &["eval", "pipeline", "g2opose", "formats"]),
    ("eval", &["graphopt", "constraints", "pipeline", "g2opose", "formats"]),
    ("pipeline", &["eval", "g2opose", "formats"]),
    ("formats", &["graphopt", "constraints", "pipeline", "g2opose"]),
];

/// Fails if any crate of the workspace depends on one it must not.
pub(crate) fn check(root: &Path) -> Result<(), String> {
    let mut violations = Vec::new();
    for (krate, forbidden) in RULES {
        if !root.join("crates").join(krate).join("Cargo.toml").exists() {
            continue;
        }
        let out = crate::cargo()
            .args([
                "tree",
                "-p",
                krate,
                "-e",
                "normal,build",
                "--prefix",
                "none",
                "--format",
                "{p}",
            ])
            .output()
            .map_err(|e| format!("cargo tree: {e}"))?;
        if !out.status.success() {
            return Err(format!(
                "cargo tree -p {krate} failed: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            ));
        }
        let text = String::from_utf8_lossy(&out.stdout);
        for line in text.lines() {
            let name = line.split_whitespace().next().unwrap_or("");
            if forbidden.contains(&name) {
                violations.push(format!("{krate} depends on {name}"));
            }
        }
    }
    violations.sort();
    violations.dedup();
    if violations.is_empty() {
        Ok(())
    } else {
        Err(format!("layering violated (see ARCHITECTURE.md): {}", violations.join(", ")))
    }
}
