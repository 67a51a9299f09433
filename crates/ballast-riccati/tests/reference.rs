//! Every case of `tests/data/riccati/` (the repo copy): solution cases meet their own
//! `tolerance` (relative residual by the README formulas, relative error against the
//! reference); error cases fail with their `error_category`. The solvers see the inputs only.
//! The count of `stretch` targets met on `hard` cases is printed (run with `--nocapture`).
use ballast_riccati::*;
use nalgebra::DMatrix;
use serde_json::Value;
use std::path::PathBuf;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/riccati")
}

fn num(v: &Value) -> f64 {
    match v {
        Value::Number(x) => x.as_f64().unwrap(),
        Value::String(s) => match s.as_str() {
            "NaN" => f64::NAN,
            "Infinity" => f64::INFINITY,
            "-Infinity" => f64::NEG_INFINITY,
            _ => panic!("bad number {s}"),
        },
        _ => panic!("bad number {v}"),
    }
}

fn mat(v: &Value) -> DMatrix<f64> {
    let rows = v.as_array().unwrap();
    let nr = rows.len();
    let nc = if nr == 0 {
        0
    } else {
        rows[0].as_array().unwrap().len()
    };
    DMatrix::from_fn(nr, nc, |i, j| num(&rows[i][j]))
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let d = b.norm();
    if d == 0.0 {
        a.norm()
    } else {
        (a - b).norm() / d
    }
}

fn lyap_res(a: &DMatrix<f64>, q: &DMatrix<f64>, x: &DMatrix<f64>, discrete: bool) -> f64 {
    if discrete {
        let axa = a * x * a.transpose();
        (&axa - x + q).norm() / (axa.norm() + x.norm() + q.norm())
    } else {
        let ax = a * x;
        let xa = x * a.transpose();
        (&ax + &xa + q).norm() / (ax.norm() + xa.norm() + q.norm())
    }
}

struct Outcome {
    pass: bool,
    stretch: Option<bool>,
    msg: String,
}

fn run_case(d: &Value) -> Outcome {
    let kind = d["kind"].as_str().unwrap();
    let expect_err = d["expect"].as_str().unwrap() == "error";
    let g = |k: &str| mat(&d[k]);
    let tol = &d["tolerance"];
    let stretch = &d["stretch"];
    let check = |res: f64, err: f64, ekey: &str| -> Outcome {
        let tr = tol["rel_residual"].as_f64().unwrap_or(f64::INFINITY);
        let te = tol[ekey].as_f64().unwrap_or(f64::INFINITY);
        let pass = res <= tr && err <= te;
        let st = if stretch.is_object() {
            let sr = stretch["rel_residual"].as_f64().unwrap_or(f64::INFINITY);
            let se = stretch[ekey].as_f64().unwrap_or(f64::INFINITY);
            Some(res <= sr && err <= se)
        } else {
            None
        };
        Outcome {
            pass,
            stretch: st,
            msg: format!("res {res:.2e} (tol {tr:.0e}) err {err:.2e} (tol {te:.0e})"),
        }
    };
    let err_out = |e: RiccatiError| -> Outcome {
        if expect_err {
            let want = d["error_category"].as_str().unwrap();
            Outcome {
                pass: e.category() == want,
                stretch: None,
                msg: format!("{e} (want {want})"),
            }
        } else {
            Outcome {
                pass: false,
                stretch: None,
                msg: format!("unexpected error {e}"),
            }
        }
    };
    if expect_err {
        let r: Result<(), RiccatiError> = match kind {
            "care" => care(&g("A"), &g("B"), &g("Q"), &g("R"), Some(&g("S"))).map(|_| ()),
            "dare" => dare(&g("A"), &g("B"), &g("Q"), &g("R"), Some(&g("S"))).map(|_| ()),
            "lyap_c" => lyap(&g("A"), &g("Q")).map(|_| ()),
            "lyap_d" => dlyap(&g("A"), &g("Q")).map(|_| ()),
            k => panic!("unknown error kind {k}"),
        };
        return match r {
            Ok(()) => Outcome {
                pass: false,
                stretch: None,
                msg: "returned Ok for an error case".into(),
            },
            Err(e) => err_out(e),
        };
    }
    match kind {
        "care" | "dare" => {
            let (a, b, q, r, s) = (g("A"), g("B"), g("Q"), g("R"), g("S"));
            let x = if kind == "care" {
                care(&a, &b, &q, &r, Some(&s)).map(|s| s.x)
            } else {
                dare(&a, &b, &q, &r, Some(&s)).map(|s| s.x)
            };
            match x {
                Err(e) => err_out(e),
                Ok(x) => {
                    let res = if kind == "care" {
                        care_rel_residual(&a, &b, &q, &r, Some(&s), &x)
                    } else {
                        dare_rel_residual(&a, &b, &q, &r, Some(&s), &x)
                    };
                    check(res, rel(&x, &g("X")), "rel_error_X")
                }
            }
        }
        "lyap_c" | "lyap_d" => {
            let (a, q) = (g("A"), g("Q"));
            let disc = kind == "lyap_d";
            let x = if disc { dlyap(&a, &q) } else { lyap(&a, &q) };
            match x {
                Err(e) => err_out(e),
                Ok(x) => check(
                    lyap_res(&a, &q, &x.x, disc),
                    rel(&x.x, &g("X")),
                    "rel_error_X",
                ),
            }
        }
        "expm" => match expm(&g("A")) {
            Err(e) => err_out(e),
            Ok(e) => check(0.0, rel(&e, &g("expA")), "rel_error_F"),
        },
        "dre_c" => {
            let (a, b, q, r, s, f) = (g("A"), g("B"), g("Q"), g("R"), g("S"), g("F"));
            let tf = d["tf"].as_f64().unwrap();
            let times: Vec<f64> = d["times"].as_array().unwrap().iter().map(num).collect();
            let kref: Vec<DMatrix<f64>> = d["K"].as_array().unwrap().iter().map(mat).collect();
            let mut worst: f64 = 0.0;
            for route in [DreRoute::ClosedForm, DreRoute::Integration] {
                match dre_c(&a, &b, &q, &r, Some(&s), &f, tf, &times, route) {
                    Err(e) => return err_out(e),
                    Ok(k) => {
                        for (k, kr) in k.iter().zip(&kref) {
                            worst = worst.max(rel(k, kr));
                        }
                    }
                }
            }
            check(0.0, worst, "rel_error_K")
        }
        "dre_d" => {
            let (a, b, q, r, s, f) = (g("A"), g("B"), g("Q"), g("R"), g("S"), g("F"));
            let n_steps = d["N"].as_u64().unwrap() as usize;
            let kref: Vec<DMatrix<f64>> = d["K"].as_array().unwrap().iter().map(mat).collect();
            let lref: Vec<DMatrix<f64>> = d["L"].as_array().unwrap().iter().map(mat).collect();
            match dre_d(&a, &b, &q, &r, Some(&s), &f, n_steps) {
                Err(e) => err_out(e),
                Ok((k, l)) => {
                    let ek = k
                        .iter()
                        .zip(&kref)
                        .map(|(a, b)| rel(a, b))
                        .fold(0.0, f64::max);
                    let el = l
                        .iter()
                        .zip(&lref)
                        .map(|(a, b)| rel(a, b))
                        .fold(0.0, f64::max);
                    let tk = tol["rel_error_K"].as_f64().unwrap();
                    let tl = tol["rel_error_L"].as_f64().unwrap();
                    Outcome {
                        pass: ek <= tk
                            && el <= tl
                            && k.len() == kref.len()
                            && l.len() == lref.len(),
                        stretch: None,
                        msg: format!("errK {ek:.2e} errL {el:.2e}"),
                    }
                }
            }
        }
        k => panic!("unknown kind {k}"),
    }
}

#[test]
fn all_reference_cases() {
    let dir = data_dir();
    let manifest: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("manifest.json")).unwrap()).unwrap();
    let only = std::env::var("RIC_CASE").ok();
    let (mut total, mut passed, mut hard, mut hard_stretch) = (0, 0, 0, 0);
    let mut failures = Vec::new();
    for c in manifest["cases"].as_array().unwrap() {
        let file = c["file"].as_str().unwrap();
        if let Some(o) = &only {
            if !file.contains(o.as_str()) {
                continue;
            }
        }
        let d: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(file)).unwrap()).unwrap();
        let out = run_case(&d);
        total += 1;
        if out.pass {
            passed += 1;
        } else {
            failures.push(format!("{file}: {}", out.msg));
        }
        let is_hard = d["hard"].as_bool().unwrap_or(false);
        if is_hard && d["expect"] == "solution" {
            hard += 1;
            if out.stretch == Some(true) {
                hard_stretch += 1;
            }
        }
        println!(
            "{:5} {}{:45} {}{}",
            if out.pass { "ok" } else { "FAIL" },
            if is_hard { "*" } else { " " },
            file,
            out.msg,
            match out.stretch {
                Some(true) => "  [stretch met]",
                Some(false) => "  [stretch missed]",
                None => "",
            }
        );
    }
    println!("reference cases passed: {passed}/{total}; stretch met on hard solution cases: {hard_stretch}/{hard}");
    assert!(failures.is_empty(), "failures:\n{}", failures.join("\n"));
}
