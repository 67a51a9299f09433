//! Issue 14: no source file of this crate over 600 lines (its `#[cfg(test)]` module included),
//! so each file keeps to one concept.
use std::path::Path;

fn walk(dir: &Path, out: &mut Vec<(String, usize)>) {
    for entry in std::fs::read_dir(dir).expect("src dir readable") {
        let p = entry.expect("dir entry").path();
        if p.is_dir() {
            walk(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            let lines = std::fs::read_to_string(&p)
                .expect("source readable")
                .lines()
                .count();
            out.push((p.display().to_string(), lines));
        }
    }
}

#[test]
fn no_source_file_over_600_lines() {
    let mut files = Vec::new();
    walk(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        &mut files,
    );
    assert!(files.len() > 10, "{files:?}");
    let long: Vec<_> = files.iter().filter(|(_, n)| *n > 600).collect();
    assert!(long.is_empty(), "files over 600 lines: {long:?}");
}
