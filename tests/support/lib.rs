//! Shared helpers for the workspace integration tests in `tests/`.
//!
//! The paths come from `ballast-testkit` (the one home of the tests' data paths):
//! `data_dir()` points at `tests/data`, the repo's own copy of the reference data
//! (see `tests/data/README.md`); `repo_root()` at the repository (for `models/`,
//! `scenarios/`).

pub use ballast_testkit::{data_dir, models_dir, repo_root, scenarios_dir};
