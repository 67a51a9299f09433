//! House rule (issue 14): no file under `crates/*/src` is longer than 600 lines, its
//! `#[cfg(test)]` module included. Files still over the limit, owned by other work this
//! session, are listed in `OVER_LIMIT` with their line count when the rule was introduced:
//! they may shrink (then lower or remove the entry) but never grow. **The list must shrink to
//! empty**; do not add to it.

/// The limit, lines per file.
const MAX_LINES: usize = 600;

/// `(path from the repository root, line count when listed)`: files to split, not to grow.
const OVER_LIMIT: &[(&str, usize)] = &[("crates/ballast-multirotor/src/aerial.rs", 851)];

#[test]
fn no_source_file_over_600_lines() {
    let root = ballast_integration_tests::repo_root();
    let files = ballast_integration_tests::crate_sources(&[]);
    assert!(files.len() > 50, "found only {} source files", files.len());
    let mut problems = Vec::new();
    for (rel, f) in &files {
        let lines = std::fs::read_to_string(f).unwrap().lines().count();
        let limit = OVER_LIMIT
            .iter()
            .find(|(p, _)| p == rel)
            .map_or(MAX_LINES, |&(_, n)| n);
        if lines > limit {
            problems.push(format!("{rel}: {lines} lines (limit {limit})"));
        }
    }
    for (p, _) in OVER_LIMIT {
        assert!(
            root.join(p).is_file(),
            "{p} is listed in OVER_LIMIT but does not exist: remove the entry"
        );
    }
    assert!(
        problems.is_empty(),
        "files over the limit (split them by concept; see docs/architecture.md):\n{}",
        problems.join("\n")
    );
}
