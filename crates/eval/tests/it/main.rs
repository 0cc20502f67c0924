//! Integration tests of eval.

mod h36m;
mod loader;
mod metrics;

use std::path::PathBuf;

/// `../shared/data/h36m` beside the workspace, or `$G2OPOSE_SHARED/data/h36m`;
/// `None`, after saying so, when absent.
pub(crate) fn h36m_dir() -> Option<PathBuf> {
    let shared = std::env::var_os("G2OPOSE_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared"));
    let dir = shared.join("data/h36m");
    if dir.join("index.json").exists() {
        Some(dir)
    } else {
        eprintln!("skipped: {} is absent (set G2OPOSE_SHARED to the shared folder)", dir.display());
        None
    }
}
