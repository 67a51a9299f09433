//! `ballast riccati CASE.json`: solve one Riccati / Lyapunov / expm / finite-horizon case.
//!
//! Reads only `kind`, `A`, `B`, `Q`, `R`, `S`, `F`, `tf`, `times`, `N` of a case in the format of
//! `tests/data/riccati/` (row-major nested lists; `"NaN"`, `"Infinity"`, `"-Infinity"` parse
//! as numbers and are then refused as non-finite input). Prints one JSON object: `X` (care,
//! dare, lyap_c, lyap_d), `expA` (expm), `K` aligned with `times` and `route` (dre_c), `K` =
//! K_0..K_N and `L` = L_0..L_{N−1} (dre_d), plus `rel_residual` / `iterations` where defined.
//! care and dare also print `gain` (m × n), the optimal state feedback u = −gain·x as
//! python-control's `lqr` / `dlqr` return it: CARE R⁻¹(BᵀX + Sᵀ), DARE (R + BᵀXB)⁻¹(BᵀXA + Sᵀ).
//! On failure stdout stays empty and the error line is `error: <category>: <Variant>: <msg>`.
//!
//! Bounds: the case is read through the bounded reader (`--limit input_bytes`, at most
//! input_bytes/16 JSON values); the other keys of the reference format ([`CASE_KEYS`]) are
//! accepted and ignored, any other key is refused by name; every matrix dimension is at most
//! `--limit matrix_size`, `N` at most `--limit horizon`, and the entries of the printed gain
//! sequence ((N+1)·n² + N·m·n for dre_d, len(times)·n² for dre_c) at most `--limit rows`.
//! Exit 2 for a refused case (categories `invalid_input`, `invalid_R`, `non_finite`,
//! `dimension_mismatch`, `limit`), 1 when the solver fails on a valid case.
use super::{failed, limits};
use ballast_riccati as ric;
use nalgebra::DMatrix;
use serde_json::{json, Map, Value};
use std::process::ExitCode;

/// Keys of a case: the inputs, and the reference-format keys (`tests/data/riccati/README.md`)
/// that are accepted and ignored.
pub const CASE_KEYS: &[&str] = &[
    "kind",
    "A",
    "B",
    "Q",
    "R",
    "S",
    "F",
    "tf",
    "times",
    "N",
    // reference format, ignored
    "name",
    "group",
    "expect",
    "hard",
    "n",
    "m",
    "notes",
    "generator",
    "source",
    "parameters",
    "seed",
    "equation",
    "X",
    "X_published",
    "expA",
    "K",
    "L",
    "reference_method",
    "reference_rel_residual",
    "reference_est_rel_error",
    "reference_peer_spread",
    "exact_formula",
    "conditioning",
    "closed_loop_eigenvalues",
    "peers",
    "ode_check",
    "double_recursion_max_rel_error",
    "tolerance",
    "stretch",
    "why",
    "error_category",
    "norm_A_1",
    "gain",
];

/// A JSON value's type and a short rendering, for messages (`got -1`, `got a string "x"`).
fn got(v: &Value) -> String {
    match v {
        Value::Number(n) => format!("{n}"),
        Value::String(s) if s.chars().count() <= 40 => format!("the string {s:?}"),
        Value::String(_) => "a string".into(),
        Value::Bool(b) => format!("{b}"),
        Value::Null => "null".into(),
        Value::Array(a) => format!("a list of {} items", a.len()),
        Value::Object(_) => "an object".into(),
    }
}

/// Arguments of `ballast riccati`.
#[derive(clap::Args)]
pub struct Args {
    /// Case file (JSON, reference format); `-` reads stdin.
    pub case: String,
}

fn fail(category: &str, variant: &str, msg: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("error: {category}: {variant}: {msg}")
}

fn input_err(msg: impl std::fmt::Display) -> anyhow::Error {
    fail("invalid_input", "InvalidInput", msg)
}

fn ric_err(e: ric::RiccatiError) -> anyhow::Error {
    // Display of RiccatiError is already "<Variant>: <message>"
    let msg = format!("error: {}: {}", e.category(), e);
    match e.category() {
        "invalid_input" | "invalid_R" | "non_finite" | "dimension_mismatch" => {
            anyhow::anyhow!(msg)
        }
        _ => failed(msg),
    }
}

fn limit_err(e: ballast_sim::SimError) -> anyhow::Error {
    match e {
        ballast_sim::SimError::Input { path, reason } => input_err(format!("{path}: {reason}")),
        ballast_sim::SimError::Io { path, source } => {
            input_err(format!("{}: {source}", path.display()))
        }
        other => anyhow::anyhow!("error: limit: {}", other.to_string().replace('\n', " ")),
    }
}

fn number(v: &Value, name: &str) -> anyhow::Result<f64> {
    match v {
        Value::Number(x) => x
            .as_f64()
            .ok_or_else(|| input_err(format!("{name}: bad number"))),
        Value::String(s) => match s.as_str() {
            "NaN" => Ok(f64::NAN),
            "Infinity" => Ok(f64::INFINITY),
            "-Infinity" => Ok(f64::NEG_INFINITY),
            other => Err(input_err(format!(
                "{name}: unexpected string {other:?} in a matrix"
            ))),
        },
        other => Err(input_err(format!(
            "{name}: expected a number, got {}",
            got(other)
        ))),
    }
}

fn matrix(case: &Value, name: &str) -> anyhow::Result<Option<DMatrix<f64>>> {
    let Some(v) = case.get(name) else {
        return Ok(None);
    };
    if v.is_null() {
        return Ok(None);
    }
    let rows = v.as_array().ok_or_else(|| {
        input_err(format!(
            "{name}: expected a matrix (a list of rows), got {}",
            got(v)
        ))
    })?;
    let nr = rows.len();
    let size = limits().matrix_size;
    let check = |dim: usize, what: &str| {
        limits()
            .check(
                "matrix_size",
                name,
                &format!("matrix {name} ({what})"),
                dim as u128,
            )
            .map_err(limit_err)
    };
    check(nr, "rows")?;
    let mut data = Vec::new();
    let mut nc = None;
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| input_err(format!("{name}: row {i} is not a list, got {}", got(row))))?;
        if row.len() as u64 > size {
            check(row.len(), "columns")?;
        }
        if *nc.get_or_insert(row.len()) != row.len() {
            return Err(input_err(format!(
                "matrix {name}: rows of different lengths"
            )));
        }
        for x in row {
            data.push(number(x, name)?);
        }
    }
    let nc = nc.unwrap_or(0);
    Ok(Some(DMatrix::from_row_slice(nr, nc, &data)))
}

fn need(case: &Value, name: &str) -> anyhow::Result<DMatrix<f64>> {
    matrix(case, name)?.ok_or_else(|| input_err(format!("missing matrix {name}")))
}

fn rows(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::Array((0..m.ncols()).map(|j| json!(m[(i, j)])).collect()))
            .collect(),
    )
}

/// `w⁻¹ (p + Sᵀ)`: the optimal gain for the weight `w` (CARE: R, DARE: R + BᵀXB) and
/// `p` (CARE: BᵀX, DARE: BᵀXA). `w` is symmetric positive definite for a solved case (the
/// solvers refuse an indefinite R); LU with partial pivoting keeps this robust to rounding.
fn feedback_gain(
    w: &DMatrix<f64>,
    p: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> anyhow::Result<DMatrix<f64>> {
    let mut rhs = match s {
        Some(s) => p + s.transpose(),
        None => p.clone(),
    };
    let m = w.nrows();
    let mut lu = w.as_slice().to_vec();
    let mut piv = vec![0; ballast_linalg::lu_scratch(m)];
    // the smallest |u_kk| over the largest is 0 exactly when a pivot is 0 (as nalgebra's LU
    // refused it before)
    let rcond = ballast_linalg::lu_factor(m, &mut lu, &mut piv);
    if rcond.is_nan() || rcond <= 0.0 {
        return Err(fail(
            "singular_operator",
            "SingularOperator",
            "the gain's weight (R or R + B'XB) is singular",
        ));
    }
    let ncols = rhs.ncols();
    ballast_linalg::lu_solve(m, &lu, &piv, rhs.as_mut_slice(), ncols);
    Ok(rhs)
}

fn solve(case: &Value) -> anyhow::Result<Value> {
    let Some(obj) = case.as_object() else {
        return Err(input_err(format!(
            "the case must be a JSON object, got {}",
            got(case)
        )));
    };
    if let Some(k) = obj.keys().find(|k| !CASE_KEYS.contains(&k.as_str())) {
        return Err(input_err(format!(
            "unknown key {k:?} (the case keys are kind, A, B, Q, R, S, F, tf, times, N and the \
             reference-format keys of tests/data/riccati/README.md)"
        )));
    }
    let kind = match case.get("kind") {
        None => {
            return Err(input_err(
                "kind: missing (care, dare, lyap_c, lyap_d, expm, dre_c, dre_d)",
            ))
        }
        Some(Value::String(s)) => s.as_str(),
        Some(v) => {
            return Err(input_err(format!(
                "kind: expected a string, got {}",
                got(v)
            )))
        }
    };
    let mut out = Map::new();
    out.insert("kind".into(), json!(kind));
    match kind {
        "care" | "dare" => {
            let (a, b, q, r) = (
                need(case, "A")?,
                need(case, "B")?,
                need(case, "Q")?,
                need(case, "R")?,
            );
            let s = matrix(case, "S")?;
            if kind == "care" {
                let sol = ric::care(&a, &b, &q, &r, s.as_ref()).map_err(ric_err)?;
                out.insert("X".into(), rows(&sol.x));
                let gain = feedback_gain(&r, &(b.transpose() * &sol.x), s.as_ref())?;
                out.insert("gain".into(), rows(&gain));
                out.insert("rel_residual".into(), json!(sol.rel_residual));
                out.insert("iterations".into(), json!(sol.iterations));
                out.insert(
                    "closed_loop_max_real_part".into(),
                    json!(sol.closed_loop_max_real_part),
                );
            } else {
                let sol = ric::dare(&a, &b, &q, &r, s.as_ref()).map_err(ric_err)?;
                out.insert("X".into(), rows(&sol.x));
                let btx = b.transpose() * &sol.x;
                let gain = feedback_gain(&(&r + &btx * &b), &(&btx * &a), s.as_ref())?;
                out.insert("gain".into(), rows(&gain));
                out.insert("rel_residual".into(), json!(sol.rel_residual));
                out.insert("iterations".into(), json!(sol.iterations));
                out.insert(
                    "closed_loop_spectral_radius".into(),
                    json!(sol.closed_loop_spectral_radius),
                );
            }
        }
        "lyap_c" | "lyap_d" => {
            let (a, q) = (need(case, "A")?, need(case, "Q")?);
            let sol = if kind == "lyap_c" {
                ric::lyap(&a, &q)
            } else {
                ric::dlyap(&a, &q)
            }
            .map_err(ric_err)?;
            out.insert("X".into(), rows(&sol.x));
            out.insert("rel_residual".into(), json!(sol.rel_residual));
        }
        "expm" => {
            let a = need(case, "A")?;
            let e = ric::expm(&a).map_err(ric_err)?;
            out.insert("expA".into(), rows(&e));
        }
        "dre_c" => {
            let (a, b, q, r, f) = (
                need(case, "A")?,
                need(case, "B")?,
                need(case, "Q")?,
                need(case, "R")?,
                need(case, "F")?,
            );
            let s = matrix(case, "S")?;
            let tf = number(
                case.get("tf")
                    .ok_or_else(|| input_err("tf: missing (the horizon, s)"))?,
                "tf",
            )?;
            let times: Vec<f64> = match case.get("times") {
                None => return Err(input_err("times: missing (a list of instants in [0, tf])")),
                Some(Value::Array(a)) => a
                    .iter()
                    .enumerate()
                    .map(|(i, v)| number(v, &format!("times[{i}]")))
                    .collect::<anyhow::Result<_>>()?,
                Some(v) => {
                    return Err(input_err(format!(
                        "times: expected a list of numbers, got {}",
                        got(v)
                    )))
                }
            };
            let n = a.nrows() as u128;
            limits()
                .check(
                    "rows",
                    "times",
                    "the printed gains (len(times) x n^2 entries)",
                    (times.len() as u128).saturating_mul(n * n),
                )
                .map_err(limit_err)?;
            // closed form when the stabilizing CARE solution exists, else integration
            let (k, route) = match ric::dre_c(
                &a,
                &b,
                &q,
                &r,
                s.as_ref(),
                &f,
                tf,
                &times,
                ric::DreRoute::ClosedForm,
            ) {
                Ok(k) => (k, "closed_form"),
                Err(e)
                    if e.category() == "no_stabilizing_solution"
                        || e.category() == "singular_operator" =>
                {
                    let k = ric::dre_c(
                        &a,
                        &b,
                        &q,
                        &r,
                        s.as_ref(),
                        &f,
                        tf,
                        &times,
                        ric::DreRoute::Integration,
                    )
                    .map_err(ric_err)?;
                    (k, "integration")
                }
                Err(e) => return Err(ric_err(e)),
            };
            out.insert("K".into(), Value::Array(k.iter().map(rows).collect()));
            out.insert("route".into(), json!(route));
            out.insert("times".into(), json!(times));
        }
        "dre_d" => {
            let (a, b, q, r, f) = (
                need(case, "A")?,
                need(case, "B")?,
                need(case, "Q")?,
                need(case, "R")?,
                need(case, "F")?,
            );
            let s = matrix(case, "S")?;
            let n_steps = match case.get("N") {
                None => return Err(input_err("N: missing (a non-negative integer)")),
                Some(v) => v.as_u64().ok_or_else(|| {
                    input_err(format!(
                        "N: expected a non-negative integer, got {}",
                        got(v)
                    ))
                })?,
            };
            let lim = limits();
            lim.check("horizon", "N", "the discrete horizon", n_steps as u128)
                .map_err(limit_err)?;
            let (n, m) = (a.nrows() as u128, b.ncols() as u128);
            lim.check(
                "rows",
                "N",
                "the printed gains ((N+1) n^2 + N m n entries)",
                (n_steps as u128 + 1) * n * n + n_steps as u128 * m * n,
            )
            .map_err(limit_err)?;
            let n_steps = n_steps as usize;
            let (k, l) = ric::dre_d(&a, &b, &q, &r, s.as_ref(), &f, n_steps).map_err(ric_err)?;
            out.insert("K".into(), Value::Array(k.iter().map(rows).collect()));
            out.insert("L".into(), Value::Array(l.iter().map(rows).collect()));
        }
        other => return Err(input_err(format!("unknown kind {other:?}"))),
    }
    Ok(Value::Object(out))
}

/// Run `ballast riccati`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let lim = limits();
    let name = if args.case == "-" {
        ballast_sim::input::STDIN_NAME
    } else {
        args.case.as_str()
    };
    let text = ballast_sim::input::read_text(&args.case, lim.input_bytes).map_err(limit_err)?;
    let case =
        ballast_sim::input::parse_json(&text, name, lim.input_bytes / 16).map_err(limit_err)?;
    drop(text);
    let out = solve(&case)?;
    println!("{}", serde_json::to_string(&out)?);
    Ok(ExitCode::SUCCESS)
}
