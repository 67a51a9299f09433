//! Shared helpers for the workspace integration tests in `tests/`.
//!
//! `data_dir()` points at `tests/data`, the repo's own copy of the reference data
//! (see `tests/data/README.md`).

use std::path::PathBuf;

/// Absolute path of `tests/data` in this repository.
pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("data")
}

/// Absolute path of the repository root (for `models/`, `scenarios/`).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}
