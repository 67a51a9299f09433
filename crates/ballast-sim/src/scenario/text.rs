//! Scenario text to a TOML table, bounded before the parser runs, and `KEY=VALUE` overrides.
//!
//! Contract: [`parse_toml`] cuts the whitespace around the document, refuses more than
//! `crate::input::MAX_TOML_LINES` lines before parsing (the parser's memory grows with
//! the lines), and names a syntax error by its line (`line 7`) with the caret diagram.
//! [`apply_override`] edits the table before the schema reads it (`ballast run --set`,
//! `sweep --param` / `--sample` / `--replay`), so an override is checked exactly like the file.
//! [`check_name`] keeps a scenario name a plain file name.

use crate::SimError;
use toml::{Table, Value};

/// A scenario name is a file name: not empty, no path separator, not `.`/`..`, no NUL, at most
/// 200 bytes (`--out` is the way to choose a directory).
pub(super) fn check_name(file: &str, key: &str, name: &str) -> Result<(), SimError> {
    let bad = |reason: &str| SimError::Scenario {
        file: file.to_string(),
        key: key.split(' ').next().unwrap_or(key).to_string(),
        reason: format!(
            "{name:?} {reason}; the name is a file name, choose a directory with --out"
        ),
    };
    if name.contains('/') || name.contains('\\') {
        return Err(bad("contains a path separator"));
    }
    if name == "." || name == ".." || name.starts_with(".partial-") {
        return Err(bad("is not a file name"));
    }
    if name.chars().any(|c| c.is_control()) {
        return Err(bad("contains a control character"));
    }
    if name.trim().is_empty() {
        return Err(bad("is blank"));
    }
    if name.len() > 200 {
        return Err(bad("is longer than 200 bytes"));
    }
    Ok(())
}

/// Parses TOML text; a syntax error names the line and carries the caret diagram below.
pub(super) fn parse_toml(text: &str, file: &str) -> Result<Table, SimError> {
    // Whitespace around the document is cut before parsing (the TOML parser takes ~50 bytes of
    // memory per byte of whitespace); whole leading lines only, so columns stay right, and the
    // error's line counts them.
    let ws = text.len() - text.trim_start().len();
    let start = text[..ws].rfind('\n').map_or(0, |i| i + 1);
    let lead_lines = text[..start].matches('\n').count();
    let body = text[start..].trim_end();
    // The parser's memory grows with the number of lines (~50 bytes each), so blank lines inside
    // the document are bounded here, before it runs.
    let lines = body.matches('\n').count() + 1;
    if lines > crate::input::MAX_TOML_LINES {
        return Err(SimError::Scenario {
            file: file.to_string(),
            key: "lines".into(),
            reason: format!(
                "{lines} lines after the surrounding whitespace is cut; a TOML file may have at \
                 most {} (the parser needs about 50 bytes per line)",
                crate::input::MAX_TOML_LINES
            ),
        });
    }
    toml::from_str(body).map_err(|e| {
        let (line, msg) = crate::input::toml_error(body, &e);
        let (line, msg) = if lead_lines == 0 || line == 0 {
            (line, msg)
        } else {
            // renumber the diagram's line too
            let real = line + lead_lines;
            let msg = msg
                .replacen(&format!("\n{line} | "), &format!("\n{real} | "), 1)
                .replace(
                    &format!("{:w$} |", "", w = line.to_string().len()),
                    &format!("{:w$} |", "", w = real.to_string().len()),
                );
            (real, msg)
        };
        SimError::Scenario {
            file: file.to_string(),
            key: format!("line {line}"),
            reason: format!("TOML syntax: {msg}"),
        }
    })
}

/// Applies `KEY=VALUE` overrides (dotted keys; VALUE is a TOML value, bare words become strings).
pub fn apply_override(table: &mut Table, assignment: &str) -> Result<(), SimError> {
    let bad = |reason: String| SimError::Scenario {
        file: "<override>".into(),
        key: assignment.to_string(),
        reason,
    };
    let (key, val) = assignment
        .split_once('=')
        .ok_or_else(|| bad("expected KEY=VALUE".to_string()))?;
    let key = key.trim();
    let val = val.trim();
    let parsed: Value = match toml::from_str::<Table>(&format!("v = {val}")) {
        Ok(mut t) => t.remove("v").unwrap_or(Value::String(val.to_string())),
        Err(_) => Value::String(val.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    let mut cur = table;
    for (i, p) in parts.iter().enumerate() {
        if p.is_empty() {
            return Err(bad("empty key component".into()));
        }
        if i + 1 == parts.len() {
            cur.insert(p.to_string(), parsed);
            return Ok(());
        }
        let entry = cur
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        cur = match entry {
            Value::Table(t) => t,
            _ => return Err(bad(format!("`{p}` is not a table"))),
        };
    }
    Ok(())
}
