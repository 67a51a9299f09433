//! `ballast riccati` on reference cases (repo copy): solutions match the reference, error cases
//! print one `error: <category>: ...` line with empty stdout and a non-zero exit.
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
        child.stdin.take().unwrap().write_all(s.as_bytes()).unwrap();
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
