//! Tidy checks over the source tree, run by `cargo test`.

use std::fs;
use std::path::{Path, PathBuf};

use crate::project_root;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if path.is_dir() {
            if name != "target" && !name.starts_with('.') {
                rust_files(&path, out);
            }
        } else if name.ends_with(".rs") {
            out.push(path);
        }
    }
}

fn all_rust_files() -> Vec<PathBuf> {
    let root = project_root();
    let mut files = Vec::new();
    for dir in ["crates", "xtask", "bench-compare"] {
        rust_files(&root.join(dir), &mut files);
    }
    files.sort();
    files
}

#[test]
fn every_rust_file_opens_with_a_module_doc() {
    let bad: Vec<_> = all_rust_files()
        .into_iter()
        .filter(|p| !fs::read_to_string(p).unwrap_or_default().starts_with("//!"))
        .collect();
    assert!(bad.is_empty(), "these files do not start with a `//!` doc comment: {bad:?}");
}

#[test]
fn no_todo_or_dbg_macros() {
    let markers = [concat!("todo", "!("), concat!("dbg", "!("), concat!("unimplemented", "!(")];
    let mut bad = Vec::new();
    for path in all_rust_files() {
        let text = fs::read_to_string(&path).unwrap_or_default();
        for m in markers {
            if text.contains(m) {
                bad.push(format!("{}: {m}", path.display()));
            }
        }
    }
    assert!(bad.is_empty(), "unfinished code markers: {bad:?}");
}

#[test]
fn every_crate_uses_workspace_lints() {
    let root = project_root();
    let mut manifests = vec![root.join("xtask/Cargo.toml")];
    for entry in fs::read_dir(root.join("crates")).unwrap().flatten() {
        manifests.push(entry.path().join("Cargo.toml"));
    }
    for m in manifests {
        let text = fs::read_to_string(&m).unwrap();
        assert!(
            text.contains("[lints]\nworkspace = true"),
            "{} lacks `[lints] workspace = true`",
            m.display()
        );
        assert!(text.contains("publish = false"), "{} lacks `publish = false`", m.display());
    }
}

#[test]
fn layering_rules_name_real_crates() {
    // A rule about a crate that was renamed would silently check nothing.
    let root = project_root();
    let arch = fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    for krate in ["graphopt", "skeleton", "camera", "constraints", "eval", "pipeline", "g2opose"] {
        assert!(
            arch.contains(&format!("crates/{krate}")),
            "ARCHITECTURE.md does not map crates/{krate}"
        );
    }
}
