//! Shared helpers for the workspace integration tests in `tests/`.
//!
//! The paths come from `ballast-testkit` (the one home of the tests' data paths):
//! `data_dir()` points at `tests/data`, the repo's own copy of the reference data
//! (see `tests/data/README.md`); `repo_root()` at the repository (for `models/`,
//! `scenarios/`).

pub use ballast_testkit::{data_dir, models_dir, repo_root, scenarios_dir};

use std::path::{Path, PathBuf};

/// Every `.rs` file under `crates/<crate>/src` (crates named in `skip` left out), as
/// `(path from the repository root with '/' separators, absolute path)`, sorted.
pub fn crate_sources(skip: &[&str]) -> Vec<(String, PathBuf)> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let root = repo_root();
    let mut files = Vec::new();
    for krate in std::fs::read_dir(root.join("crates")).unwrap().flatten() {
        if skip.iter().any(|s| krate.file_name() == *s) {
            continue;
        }
        walk(&krate.path().join("src"), &mut files);
    }
    let mut out: Vec<(String, PathBuf)> = files
        .into_iter()
        .map(|f| {
            let rel = f
                .strip_prefix(&root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            (rel, f)
        })
        .collect();
    out.sort();
    out
}
