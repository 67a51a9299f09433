//! House rule (issue 14): no file under `crates/*/src` is longer than 600 lines, its
//! `#[cfg(test)]` module included. Split a file that would grow past it by concept (one concept
//! per file, each opening with the equation or contract it implements; see
//! `docs/architecture.md`). There are no exceptions.

/// The limit, lines per file.
const MAX_LINES: usize = 600;

#[test]
fn no_source_file_over_600_lines() {
    let files = ballast_integration_tests::crate_sources(&[]);
    assert!(files.len() > 50, "found only {} source files", files.len());
    let mut problems = Vec::new();
    for (rel, f) in &files {
        let lines = std::fs::read_to_string(f).unwrap().lines().count();
        if lines > MAX_LINES {
            problems.push(format!("{rel}: {lines} lines (limit {MAX_LINES})"));
        }
    }
    assert!(
        problems.is_empty(),
        "files over the limit (split them by concept; see docs/architecture.md):\n{}",
        problems.join("\n")
    );
}
