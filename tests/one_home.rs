//! House rule (issues 13 and 14): every dense factorization and product kernel — LU, Cholesky,
//! Hessenberg, real Schur (Francis QR), GEMM — and the Dormand–Prince 5(4) tableau have one
//! home, `crates/ballast-linalg`. This test scans `crates/*/src` outside it and fails with the
//! file and line of
//! - a `fn`, `struct`, `enum` or `trait` whose name says it is such a kernel (name split into
//!   words at `_` and case changes: a word `lu`/`getrf`, a word starting with `chol` or
//!   `llt`/`ldlt`/`potrf`, `hessenberg`/`gehrd`, `hqr`/`francis`, `schur` next to
//!   `hqr`/`decomp*`/`form`/`factor*`/`reduce`, `real schur`, or `gemm`/`gemv`/`matmul`, or
//!   the whole name `mm`/`mat mul`);
//! - two or more coefficients of the Dormand–Prince tableau in one file (`35/384`,
//!   `5179/57600`, … as fractions with or without `.0`, or their leading decimal digits).
//!
//! Calls of nalgebra's decompositions (setup and diagnostics paths) are uses, not
//! definitions, and are not flagged. To fix a hit, call the `ballast_linalg` kernel instead.
/// Words of an identifier: split at `_` and before an upper-case letter following a
/// lower-case letter or digit; lower-cased.
fn words(ident: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut prev_lower = false;
    for ch in ident.chars() {
        if ch == '_' {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            prev_lower = false;
            continue;
        }
        if ch.is_uppercase() && prev_lower && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        prev_lower = ch.is_lowercase() || ch.is_ascii_digit();
        cur.extend(ch.to_lowercase());
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Which kernel a definition's name claims to be, if any.
fn kernel_name(ident: &str) -> Option<&'static str> {
    let w = words(ident);
    let has = |p: &dyn Fn(&str) -> bool| w.iter().any(|x| p(x));
    if has(&|x| x == "lu" || x == "getrf" || x == "getrs") {
        return Some("LU");
    }
    if has(&|x| x.starts_with("chol") || x == "llt" || x == "ldlt" || x == "potrf") {
        return Some("Cholesky");
    }
    if has(&|x| x == "hessenberg" || x == "gehrd") {
        return Some("Hessenberg");
    }
    let schur_op = |x: &str| {
        x == "hqr"
            || x.starts_with("decomp")
            || x == "form"
            || x.starts_with("factor")
            || x == "reduce"
            || x == "real"
    };
    if has(&|x| x == "hqr" || x == "francis") || (has(&|x| x == "schur") && has(&schur_op)) {
        return Some("real Schur");
    }
    let joined = w.join(" ");
    if has(&|x| x == "gemm" || x == "gemv" || x == "dgemm" || x == "matmul")
        || joined == "mm"
        || joined == "mat mul"
    {
        return Some("GEMM");
    }
    None
}

/// The identifier defined on this line by `fn`, `struct`, `enum` or `trait`, if any.
fn defined_ident(line: &str) -> Option<&str> {
    let code = line.split("//").next().unwrap_or("");
    for kw in ["fn ", "struct ", "enum ", "trait "] {
        let mut rest = code;
        while let Some(i) = rest.find(kw) {
            let before = &rest[..i];
            let ok_before = before
                .chars()
                .last()
                .is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
            let after = &rest[i + kw.len()..];
            let ident: &str = after
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .next()
                .unwrap_or("");
            if ok_before && !ident.is_empty() {
                return Some(ident);
            }
            rest = after;
        }
    }
    None
}

/// Coefficients of the Dormand–Prince 5(4) tableau (numerator, denominator), and the leading
/// decimal digits of the most distinctive ones.
const DOPRI_FRACTIONS: &[(&str, &str)] = &[
    ("35", "384"),
    ("500", "1113"),
    ("125", "192"),
    ("2187", "6784"),
    ("11", "84"),
    ("19372", "6561"),
    ("25360", "2187"),
    ("64448", "6561"),
    ("212", "729"),
    ("9017", "3168"),
    ("355", "33"),
    ("46732", "5247"),
    ("5103", "18656"),
    ("5179", "57600"),
    ("7571", "16695"),
    ("393", "640"),
    ("92097", "339200"),
    ("187", "2100"),
    ("71", "57600"),
    ("71", "16695"),
    ("17253", "339200"),
    ("22", "525"),
];
const DOPRI_DECIMALS: &[&str] = &[
    "0.0911458", // 35/384
    "0.4492362", // 500/1113
    "0.6510416", // 125/192
    "0.3223761", // 2187/6784
    "2.9525986", // 19372/6561
    "2.8463383", // 9017/3168
    "0.0899131", // 5179/57600
];

/// The code without whitespace and with `35.0`, `35.`, `35.00` written as `35`.
fn integers_as_written(code: &str) -> String {
    let c: Vec<char> = code.chars().filter(|c| !c.is_whitespace()).collect();
    let mut out = String::new();
    let mut i = 0;
    while i < c.len() {
        if c[i] == '.' && i > 0 && c[i - 1].is_ascii_digit() {
            let mut j = i + 1;
            while j < c.len() && c[j] == '0' {
                j += 1;
            }
            if j >= c.len() || !c[j].is_ascii_digit() {
                i = j;
                continue;
            }
        }
        out.push(c[i]);
        i += 1;
    }
    out
}

/// Tableau coefficients written on this line.
fn dopri_hits(line: &str) -> Vec<String> {
    let code = line.split("//").next().unwrap_or("");
    let squeezed = integers_as_written(code);
    let mut hits = Vec::new();
    for (num, den) in DOPRI_FRACTIONS {
        let pat = format!("{num}/{den}");
        let mut from = 0;
        while let Some(i) = squeezed[from..].find(&pat) {
            let at = from + i;
            let end = at + pat.len();
            let before_ok = squeezed[..at]
                .chars()
                .last()
                .is_none_or(|c| !c.is_ascii_digit());
            let after_ok = squeezed[end..]
                .chars()
                .next()
                .is_none_or(|c| !c.is_ascii_digit());
            if before_ok && after_ok {
                hits.push(pat.clone());
                break;
            }
            from = end;
        }
    }
    for d in DOPRI_DECIMALS {
        if code.contains(d) {
            hits.push((*d).to_string());
        }
    }
    hits
}

/// Every violation in the file's text, as `path:line: what`.
fn scan(rel: &str, text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut dopri = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if let Some(id) = defined_ident(line) {
            if let Some(kind) = kernel_name(id) {
                out.push(format!(
                    "{rel}:{}: `{id}` defines a {kind} kernel (use ballast_linalg)",
                    i + 1
                ));
            }
        }
        for h in dopri_hits(line) {
            dopri.push(format!("{rel}:{}: {h}", i + 1));
        }
    }
    if dopri.len() >= 2 {
        out.push(format!(
            "{rel}: Dormand–Prince tableau coefficients (use ballast_linalg::ode::Dopri):\n  {}",
            dopri.join("\n  ")
        ));
    }
    out
}

#[test]
fn kernels_and_the_dopri_tableau_live_only_in_ballast_linalg() {
    let files = ballast_integration_tests::crate_sources(&["ballast-linalg"]);
    assert!(files.len() > 50, "found only {} source files", files.len());
    let mut problems = Vec::new();
    for (rel, f) in &files {
        problems.extend(scan(rel, &std::fs::read_to_string(f).unwrap()));
    }
    assert!(
        problems.is_empty(),
        "dense kernels or the DOPRI tableau outside crates/ballast-linalg:\n{}",
        problems.join("\n")
    );
}

#[test]
fn the_scan_finds_what_it_looks_for() {
    // The rule must be able to fail: each kind of copy, as it was or could be written.
    let flagged = [
        "fn lu_in_place(a: &mut DMatrix<f64>, piv: &mut [usize]) -> Result<(), usize> {",
        "    pub(crate) fn factor_lu(&mut self) {",
        "fn cholesky_solve(a: &mut DMatrix<f64>, b: &mut DVector<f64>, k: usize) -> bool {",
        "pub struct CholeskyFactor {",
        "fn solve_llt(l: &[f64]) {",
        "fn hessenberg_reduce(n: usize, a: &mut [f64]) {",
        "fn schur_hqr(n: usize) -> bool {",
        "fn real_schur(a: &mut [f64]) {",
        "fn francis_step() {",
        "fn gemm_fma(m: usize) {",
        "pub fn matmul(a: &[f64], b: &[f64]) {",
        "fn mm(n: usize) {",
        "    fn MatMul() {}",
    ];
    for line in flagged {
        assert_eq!(scan("x.rs", line).len(), 1, "not flagged: {line}");
    }
    let clean = [
        "fn flush(&mut self) -> anyhow::Result<()> {",
        "fn column_by_name(&self, name: &str) -> Vec<f64> {",
        "fn load_schur_coords(&mut self, cin: &[f64]) {",
        "pub(crate) struct SchurLyap {",
        "// a comment: fn lu_factor",
        "let lu = lu_factor(n, &mut a, &mut piv); // a call, not a definition",
        "fn solve_ab(&mut self) {",
        "fn summary(&self) {",
    ];
    for line in clean {
        let hits = scan("x.rs", line);
        assert!(hits.is_empty(), "{line}: {hits:?}");
    }
    assert_eq!(scan("x.rs", "fn value_lu() {}").len(), 1);
    // Tableau rows in the ways they were written: one coefficient alone is not a tableau.
    let row =
        "        35.0 / 384.0,\n        0.0,\n        500.0 / 1113.0,\n        125.0 / 192.0,";
    assert_eq!(scan("x.rs", row).len(), 1);
    assert_eq!(
        scan(
            "x.rs",
            "const E0: f64 = 71.0/57600.0; const E6 = 22. / 525.;"
        )
        .len(),
        1
    );
    assert_eq!(
        scan(
            "x.rs",
            "let b1 = 0.09114583333333333;\nlet b3 = 0.4492362982929021;"
        )
        .len(),
        1
    );
    assert!(scan("x.rs", "let x = 35.0 / 384.0;").is_empty());
    assert!(scan("x.rs", "let x = 135.0 / 3840.0 + 11.0 / 840.0;").is_empty());
}
