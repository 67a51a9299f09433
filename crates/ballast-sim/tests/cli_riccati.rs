//! `ballast riccati` on reference cases (repo copies of the shared set and of the extra set
//! `tests/data/riccati-extra`): solutions match the reference within each case's tolerance,
//! error cases print one `error: <category>: ...` line with empty stdout and a non-zero exit.
use serde_json::Value;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

fn case(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/riccati")
        .join(name)
}

fn mat(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

fn rel_err(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let (mut d, mut n) = (0.0, 0.0);
    for (ra, rb) in a.iter().zip(b) {
        assert_eq!(ra.len(), rb.len());
        for (x, y) in ra.iter().zip(rb) {
            d += (x - y) * (x - y);
            n += y * y;
        }
    }
    if n == 0.0 {
        d.sqrt()
    } else {
        (d / n).sqrt()
    }
}

fn run(arg: &str, stdin: Option<&str>) -> (i32, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ballast"));
    cmd.arg("riccati")
        .arg(arg)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if stdin.is_some() {
        cmd.stdin(Stdio::piped());
    }
    let mut child = cmd.spawn().unwrap();
    if let Some(s) = stdin {
        // A command that fails before it reads its input (e.g. on the model) closes the pipe
        // first; the exit status and stderr are what the test checks.
        if let Err(e) = child.stdin.take().unwrap().write_all(s.as_bytes()) {
            assert_eq!(
                e.kind(),
                std::io::ErrorKind::BrokenPipe,
                "writing stdin: {e}"
            );
        }
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn care_case_matches_reference() {
    let p = case("carex_1_1.json");
    let (code, out, err) = run(p.to_str().unwrap(), None);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    // tolerance of the case (1e-11 relative error)
    assert!(rel_err(&mat(&v["X"]), &mat(&r["X"])) < 1e-11);
    assert!(v["rel_residual"].as_f64().unwrap() < 1e-12);
}

#[test]
fn dare_case_from_stdin() {
    let text = std::fs::read_to_string(case("darex_1_1.json")).unwrap();
    let (code, out, err) = run("-", Some(&text));
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let r: Value = serde_json::from_str(&text).unwrap();
    assert!(rel_err(&mat(&v["X"]), &mat(&r["X"])) < 1e-11);
}

#[test]
fn dre_cases_have_k_aligned_with_times() {
    let p = case("dre_c_double_integrator.json");
    let (code, out, err) = run(p.to_str().unwrap(), None);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    let k = v["K"].as_array().unwrap();
    let kr = r["K"].as_array().unwrap();
    assert_eq!(k.len(), kr.len());
    for (a, b) in k.iter().zip(kr) {
        assert!(rel_err(&mat(a), &mat(b)) < 1e-8);
    }
    assert!(v["route"].is_string());
    let p = case("dre_d_random_n4_S.json");
    let (code, out, _) = run(p.to_str().unwrap(), None);
    assert_eq!(code, 0);
    let v: Value = serde_json::from_str(&out).unwrap();
    let rd: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    let nn = rd["N"].as_u64().unwrap() as usize;
    assert_eq!(v["K"].as_array().unwrap().len(), nn + 1);
    assert_eq!(v["L"].as_array().unwrap().len(), nn);
}

#[test]
fn error_cases_print_one_line_and_fail() {
    for (file, cat) in [
        ("edge_care_nan_in_A.json", "non_finite"),
        ("edge_care_unstabilizable.json", "no_stabilizing_solution"),
        ("edge_dare_dim_mismatch_R.json", "dimension_mismatch"),
        ("edge_lyap_c_singular.json", "singular_operator"),
    ] {
        let (code, out, err) = run(case(file).to_str().unwrap(), None);
        assert_ne!(code, 0, "{file}");
        assert!(out.is_empty(), "{file}: stdout not empty");
        assert_eq!(err.lines().count(), 1, "{file}: {err}");
        assert!(err.starts_with(&format!("error: {cat}: ")), "{file}: {err}");
    }
}

fn extra_case(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/riccati-extra")
        .join(name)
}

/// Checks one case file run through the binary against its reference: solution cases meet the
/// case's own error tolerance (`rel_error_X`, `rel_error_F`, `rel_error_K`, `rel_error_L`; the
/// relative residual where the binary reports it), error cases fail with their category.
fn check_case_through_cli(p: &std::path::Path) -> Result<(), String> {
    let r: Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    let (code, out, err) = run(p.to_str().unwrap(), None);
    let name = p.file_name().unwrap().to_string_lossy().to_string();
    if r["expect"] == "error" {
        let cat = r["error_category"].as_str().unwrap();
        if code == 0 || !out.is_empty() || err.lines().count() != 1 {
            return Err(format!(
                "{name}: expected one error line, got code {code}: {err}"
            ));
        }
        if !err.starts_with(&format!("error: {cat}: ")) {
            return Err(format!("{name}: want {cat}, got {err}"));
        }
        return Ok(());
    }
    if code != 0 {
        return Err(format!("{name}: failed: {err}"));
    }
    let v: Value = serde_json::from_str(&out).unwrap();
    let tol = &r["tolerance"];
    let worst = |key: &str| -> f64 {
        match (&v[key], &r[key]) {
            (Value::Array(a), Value::Array(b)) if a.first().is_some_and(|x| x[0].is_array()) => {
                assert_eq!(a.len(), b.len(), "{name}: {key} count");
                a.iter()
                    .zip(b)
                    .map(|(x, y)| rel_err(&mat(x), &mat(y)))
                    .fold(0.0, f64::max)
            }
            (x, y) => rel_err(&mat(x), &mat(y)),
        }
    };
    let checks: Vec<(&str, &str)> = match r["kind"].as_str().unwrap() {
        "care" | "dare" | "lyap_c" | "lyap_d" => vec![("X", "rel_error_X")],
        "expm" => vec![("expA", "rel_error_F")],
        "dre_c" => vec![("K", "rel_error_K")],
        "dre_d" => vec![("K", "rel_error_K"), ("L", "rel_error_L")],
        k => return Err(format!("{name}: unknown kind {k}")),
    };
    for (key, tkey) in checks {
        let e = worst(key);
        let t = tol[tkey].as_f64().unwrap();
        if !(e <= t) {
            return Err(format!("{name}: {key} error {e:e} above {t:e}"));
        }
    }
    if let (Some(res), Some(t)) = (v["rel_residual"].as_f64(), tol["rel_residual"].as_f64()) {
        if !(res <= t) {
            return Err(format!("{name}: residual {res:e} above {t:e}"));
        }
    }
    Ok(())
}

#[test]
fn extra_cases_solution_and_error_through_the_binary() {
    // a handful of the unseen-input cases: badly scaled CAREX 2.6, DAREX 1.4 (singular R),
    // a non-normal Stein equation, a stiff DRE, and one error case of each category
    for file in [
        "carex_2_6_eps1e+06.json",
        "carex_4_1_n21.json",
        "darex_1_4.json",
        "lyap_d_nonnormal_n6_s98015.json",
        "expm_rotation_large_n2.json",
        "dre_c_very_stiff_n4.json",
        "dre_d_singularR_n4_N20.json",
        "edge_care_inf_in_B.json",
        "edge_care_R_nonsymmetric.json",
        "edge_care_R_zero.json",
        "edge_care_A_not_square.json",
        "edge_dare_uncontrollable_rotation.json",
        "edge_lyap_d_singular_reciprocal.json",
    ] {
        check_case_through_cli(&extra_case(file)).unwrap();
    }
}

#[test]
fn every_reference_case_through_the_binary() {
    // both sets: the shared copy (94 cases) and the extra one
    let mut failures = Vec::new();
    for dir in [case(""), extra_case("")] {
        let manifest: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap())
                .unwrap();
        for c in manifest["cases"].as_array().unwrap() {
            if let Err(e) = check_case_through_cli(&dir.join(c["file"].as_str().unwrap())) {
                failures.push(e);
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `gain` against python-control's `lqr` / `dlqr` (tests/data/riccati-gain/generate.py) on CARE
/// and DARE cases with and without a cross term S. Tolerance: relative Frobenius error 1e-8 —
/// both sides solve the same well-conditioned equations (the cases' X references agree to
/// ≤ 1e-10); the gain inherits X's error times ‖W⁻¹Bᵀ‖‖X‖/‖gain‖, which stays below 1e2 here.
#[test]
fn gain_matches_python_control() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/riccati-gain");
    let refs: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("gains.json")).unwrap()).unwrap();
    let cases = refs["cases"].as_array().unwrap();
    assert!(cases.len() >= 10);
    for c in cases {
        let name = c["case"].as_str().unwrap();
        let p = case(name);
        let (code, out, err) = run(p.to_str().unwrap(), None);
        assert_eq!(code, 0, "{name}: {err}");
        let v: Value = serde_json::from_str(&out).unwrap();
        let e = rel_err(&mat(&v["gain"]), &mat(&c["gain"]));
        assert!(e < 1e-8, "{name}: gain relative error {e:e}");
    }
}
