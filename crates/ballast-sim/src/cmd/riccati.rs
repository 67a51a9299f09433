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
use ballast_riccati as ric;
use nalgebra::DMatrix;
use serde_json::{json, Map, Value};
use std::io::Read;
use std::process::ExitCode;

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
    anyhow::anyhow!("error: {}: {}", e.category(), e)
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
        _ => Err(input_err(format!("{name}: expected a number"))),
    }
}

fn matrix(case: &Value, name: &str) -> anyhow::Result<Option<DMatrix<f64>>> {
    let Some(v) = case.get(name) else {
        return Ok(None);
    };
    if v.is_null() {
        return Ok(None);
    }
    let rows = v
        .as_array()
        .ok_or_else(|| input_err(format!("matrix {name} must be a list of rows")))?;
    let nr = rows.len();
    let mut data = Vec::new();
    let mut nc = None;
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .ok_or_else(|| input_err(format!("matrix {name}: row {i} is not a list")))?;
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
    let rhs = match s {
        Some(s) => p + s.transpose(),
        None => p.clone(),
    };
    w.clone().lu().solve(&rhs).ok_or_else(|| {
        fail(
            "singular_operator",
            "SingularOperator",
            "the gain's weight (R or R + B'XB) is singular",
        )
    })
}

fn solve(case: &Value) -> anyhow::Result<Value> {
    let kind = case
        .get("kind")
        .and_then(Value::as_str)
        .ok_or_else(|| input_err("missing string field kind"))?;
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
            let tf = number(case.get("tf").ok_or_else(|| input_err("missing tf"))?, "tf")?;
            let times: Vec<f64> = case
                .get("times")
                .and_then(Value::as_array)
                .ok_or_else(|| input_err("missing list times"))?
                .iter()
                .map(|v| number(v, "times"))
                .collect::<anyhow::Result<_>>()?;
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
            let n_steps = case
                .get("N")
                .and_then(Value::as_u64)
                .ok_or_else(|| input_err("missing non-negative integer N"))?
                as usize;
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
    let text = if args.case == "-" {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .map_err(|e| input_err(format!("reading stdin: {e}")))?;
        s
    } else {
        std::fs::read_to_string(&args.case)
            .map_err(|e| input_err(format!("reading {}: {e}", args.case)))?
    };
    let case: Value = serde_json::from_str(&text)
        .map_err(|e| input_err(format!("case is not valid JSON: {e}")))?;
    let out = solve(&case)?;
    println!("{}", serde_json::to_string(&out)?);
    Ok(ExitCode::SUCCESS)
}
