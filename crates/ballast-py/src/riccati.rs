//! Matrix equations with python-control's conventions (every number from `ballast-riccati`;
//! closed-loop eigenvalues from `ballast_linalg::Eigenvalues`).
//!
//! - `care(A, B, Q, R, S)`: AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q = 0 → (X, L, G),
//!   G = R⁻¹(BᵀX + Sᵀ), L = eig(A − BG);
//! - `dare(A, B, Q, R, S)`: AᵀXA − X − (AᵀXB + S)(BᵀXB + R)⁻¹(BᵀXA + Sᵀ) + Q = 0 → (X, L, G),
//!   G = (BᵀXB + R)⁻¹(BᵀXA + Sᵀ), L = eig(A − BG);
//! - `lqr`/`dlqr(A, B, Q, R, N)` → (K, S, E) (the same, renamed);
//! - `lyap(A, Q)`: AX + XAᵀ + Q = 0; `dlyap(A, Q)`: AXAᵀ − X + Q = 0;
//! - `expm(A)`, `c2d(A, B, Ts)` (zero-order hold) → (Ad, Bd);
//! - `dre_c`, `dre_d`: finite-horizon Riccati gains.
use std::cell::RefCell;

use ballast_linalg::Eigenvalues;
use ballast_riccati::{self as riccati, Care, Dare, DreRoute};
use nalgebra::DMatrix;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{eig_out, mat_out, matrix, square, stack_out};
use crate::errors::{invalid, PyResultExt};

/// Problems of at least this order are solved without the GIL (smaller ones take less time
/// than the release and re-acquisition is worth).
const DETACH_ORDER: usize = 12;

thread_local! {
    static CARE: RefCell<Option<Care>> = const { RefCell::new(None) };
    static DARE: RefCell<Option<(usize, usize, Dare)>> = const { RefCell::new(None) };
    static EIG: RefCell<Option<Eigenvalues>> = const { RefCell::new(None) };
}

fn maybe_detach<T: Send>(py: Python<'_>, n: usize, f: impl FnOnce() -> T + Send) -> T {
    if n >= DETACH_ORDER {
        py.detach(f)
    } else {
        f()
    }
}

/// Eigenvalues of `a` (real, imaginary parts).
fn eigenvalues(a: &DMatrix<f64>) -> (Vec<f64>, Vec<f64>) {
    EIG.with(|c| {
        let mut c = c.borrow_mut();
        let n = a.nrows();
        if c.as_ref().is_none_or(|e| e.real().len() != n) {
            *c = Some(Eigenvalues::new(n));
        }
        let e = c.as_mut().expect("set above");
        if e.compute(a) {
            (e.real().to_vec(), e.imag().to_vec())
        } else {
            (vec![f64::NAN; n], vec![f64::NAN; n])
        }
    })
}

struct Problem {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    s: Option<DMatrix<f64>>,
}

fn problem(
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    r: Option<&Bound<'_, PyAny>>,
    s: Option<&Bound<'_, PyAny>>,
    s_name: &str,
) -> PyResult<Problem> {
    let a = square(a, "A")?;
    let n = a.nrows();
    let b = matrix(b, "B", None)?;
    if b.nrows() != n {
        return Err(invalid(
            "DimensionMismatch",
            format!(
                "DimensionMismatch: B has {} rows, expected {n} (the order of A)",
                b.nrows()
            ),
        ));
    }
    let m = b.ncols();
    let q = matrix(q, "Q", Some((n, n)))?;
    let r = match r {
        Some(r) if !r.is_none() => matrix(r, "R", Some((m, m)))?,
        _ => DMatrix::identity(m, m),
    };
    let s = match s {
        Some(s) if !s.is_none() => Some(matrix(s, s_name, Some((n, m)))?),
        _ => None,
    };
    Ok(Problem { a, b, q, r, s })
}

struct Solved {
    x: DMatrix<f64>,
    gain: DMatrix<f64>,
    re: Vec<f64>,
    im: Vec<f64>,
    rel_residual: f64,
    iterations: usize,
    margin: f64,
}

fn closed_loop(p: &Problem, gain: &DMatrix<f64>) -> (Vec<f64>, Vec<f64>) {
    let acl = &p.a - &p.b * gain;
    eigenvalues(&acl)
}

fn solve_care(p: &Problem) -> Result<Solved, riccati::RiccatiError> {
    let (n, m) = (p.a.nrows(), p.b.ncols());
    CARE.with(|c| {
        let mut c = c.borrow_mut();
        if c.as_ref().is_none_or(|s| s.n() != n || s.m() != m) {
            *c = Some(Care::new(n, m));
        }
        let sol = c
            .as_mut()
            .expect("set above")
            .solve(&p.a, &p.b, &p.q, &p.r, p.s.as_ref())?;
        let (re, im) = closed_loop(p, &sol.gain);
        Ok(Solved {
            x: sol.x.clone(),
            gain: sol.gain.clone(),
            re,
            im,
            rel_residual: sol.rel_residual,
            iterations: sol.iterations,
            margin: sol.closed_loop_max_real_part,
        })
    })
}

fn solve_dare(p: &Problem) -> Result<Solved, riccati::RiccatiError> {
    let (n, m) = (p.a.nrows(), p.b.ncols());
    DARE.with(|c| {
        let mut c = c.borrow_mut();
        if c.as_ref().is_none_or(|s| s.0 != n || s.1 != m) {
            *c = Some((n, m, Dare::new(n, m)));
        }
        let sol = c
            .as_mut()
            .expect("set above")
            .2
            .solve(&p.a, &p.b, &p.q, &p.r, p.s.as_ref())?;
        let (re, im) = closed_loop(p, &sol.gain);
        Ok(Solved {
            x: sol.x.clone(),
            gain: sol.gain.clone(),
            re,
            im,
            rel_residual: sol.rel_residual,
            iterations: sol.iterations,
            margin: sol.closed_loop_spectral_radius,
        })
    })
}

fn info<'py>(py: Python<'py>, s: &Solved, discrete: bool) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("rel_residual", s.rel_residual)?;
    d.set_item("iterations", s.iterations)?;
    if discrete {
        d.set_item("closed_loop_spectral_radius", s.margin)?;
    } else {
        d.set_item("closed_loop_max_real_part", s.margin)?;
    }
    Ok(d)
}

/// (first, second, third[, info]) with `order` choosing X/G placement.
fn pack<'py>(
    py: Python<'py>,
    s: &Solved,
    lqr: bool,
    discrete: bool,
    return_info: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let x = mat_out(py, &s.x).into_any();
    let g = mat_out(py, &s.gain).into_any();
    let l = eig_out(py, &s.re, &s.im).into_any();
    let mut items = if lqr { vec![g, x, l] } else { vec![x, l, g] };
    if return_info {
        items.push(info(py, s, discrete)?.into_any());
    }
    PyTuple::new(py, items)
}

/// Continuous algebraic Riccati equation (python-control's ``care``):
/// AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q = 0. A (n, n), B (n, m), Q (n, n), R (m, m)
/// (default I), S (n, m). Returns (X (n, n), L (n,) complex closed-loop eigenvalues,
/// G (m, n) = R⁻¹(BᵀX + Sᵀ)); with ``return_info=True`` a 4th item, a dict with
/// ``rel_residual``, ``iterations`` and ``closed_loop_max_real_part``.
#[pyfunction]
#[pyo3(signature = (A, B, Q, R=None, S=None, *, return_info=false))]
#[allow(non_snake_case)]
pub fn care<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: Option<&Bound<'py, PyAny>>,
    S: Option<&Bound<'py, PyAny>>,
    return_info: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let p = problem(A, B, Q, R, S, "S")?;
    let s = maybe_detach(py, p.a.nrows(), || solve_care(&p)).py()?;
    pack(py, &s, false, false, return_info)
}

/// Discrete algebraic Riccati equation (python-control's ``dare``):
/// AᵀXA − X − (AᵀXB + S)(BᵀXB + R)⁻¹(BᵀXA + Sᵀ) + Q = 0. Returns (X, L, G) with
/// G = (BᵀXB + R)⁻¹(BᵀXA + Sᵀ) and L = eig(A − BG); ``return_info`` adds
/// ``closed_loop_spectral_radius`` instead of the real part.
#[pyfunction]
#[pyo3(signature = (A, B, Q, R=None, S=None, *, return_info=false))]
#[allow(non_snake_case)]
pub fn dare<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: Option<&Bound<'py, PyAny>>,
    S: Option<&Bound<'py, PyAny>>,
    return_info: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let p = problem(A, B, Q, R, S, "S")?;
    let s = maybe_detach(py, p.a.nrows(), || solve_dare(&p)).py()?;
    pack(py, &s, false, true, return_info)
}

/// Continuous LQR (python-control's ``lqr``): u = −K x minimizing ∫ xᵀQx + uᵀRu + 2xᵀNu.
/// Returns (K (m, n), S (n, n) the CARE solution, E (n,) closed-loop eigenvalues).
#[pyfunction]
#[pyo3(signature = (A, B, Q, R=None, N=None, *, return_info=false))]
#[allow(non_snake_case)]
pub fn lqr<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: Option<&Bound<'py, PyAny>>,
    N: Option<&Bound<'py, PyAny>>,
    return_info: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let p = problem(A, B, Q, R, N, "N")?;
    let s = maybe_detach(py, p.a.nrows(), || solve_care(&p)).py()?;
    pack(py, &s, true, false, return_info)
}

/// Discrete LQR (python-control's ``dlqr``): u[k] = −K x[k]. Returns (K, S, E).
#[pyfunction]
#[pyo3(signature = (A, B, Q, R=None, N=None, *, return_info=false))]
#[allow(non_snake_case)]
pub fn dlqr<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: Option<&Bound<'py, PyAny>>,
    N: Option<&Bound<'py, PyAny>>,
    return_info: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let p = problem(A, B, Q, R, N, "N")?;
    let s = maybe_detach(py, p.a.nrows(), || solve_dare(&p)).py()?;
    pack(py, &s, true, true, return_info)
}

fn lyap_common<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    discrete: bool,
    return_info: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let a = square(a, "A")?;
    let n = a.nrows();
    let q = matrix(q, "Q", Some((n, n)))?;
    let sol = maybe_detach(py, n, || {
        if discrete {
            riccati::dlyap(&a, &q)
        } else {
            riccati::lyap(&a, &q)
        }
    })
    .py()?;
    let x = mat_out(py, &sol.x).into_any();
    if return_info {
        let d = PyDict::new(py);
        d.set_item("rel_residual", sol.rel_residual)?;
        Ok(PyTuple::new(py, [x, d.into_any()])?.into_any())
    } else {
        Ok(x)
    }
}

/// Continuous Lyapunov equation A X + X Aᵀ + Q = 0 (python-control's ``lyap(A, Q)``) → X (n, n).
#[pyfunction]
#[pyo3(signature = (A, Q, *, return_info=false))]
#[allow(non_snake_case)]
pub fn lyap<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    return_info: bool,
) -> PyResult<Bound<'py, PyAny>> {
    lyap_common(py, A, Q, false, return_info)
}

/// Discrete Lyapunov (Stein) equation A X Aᵀ − X + Q = 0 (python-control's ``dlyap(A, Q)``).
#[pyfunction]
#[pyo3(signature = (A, Q, *, return_info=false))]
#[allow(non_snake_case)]
pub fn dlyap<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    return_info: bool,
) -> PyResult<Bound<'py, PyAny>> {
    lyap_common(py, A, Q, true, return_info)
}

/// Matrix exponential e^A of a square A (n, n).
#[pyfunction]
#[allow(non_snake_case)]
pub fn expm<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let a = square(A, "A")?;
    let e = maybe_detach(py, a.nrows(), || riccati::expm(&a)).py()?;
    Ok(mat_out(py, &e))
}

/// Zero-order-hold discretization of ẋ = Ax + Bu with sample time Ts (s) → (Ad, Bd).
#[pyfunction]
#[allow(non_snake_case)]
pub fn c2d<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Ts: f64,
) -> PyResult<Bound<'py, PyTuple>> {
    let a = square(A, "A")?;
    let b = matrix(B, "B", None)?;
    if b.nrows() != a.nrows() {
        return Err(invalid(
            "DimensionMismatch",
            format!(
                "DimensionMismatch: B has {} rows, expected {} (the order of A)",
                b.nrows(),
                a.nrows()
            ),
        ));
    }
    let (ad, bd) = maybe_detach(py, a.nrows(), || riccati::zoh(&a, &b, Ts)).py()?;
    PyTuple::new(py, [mat_out(py, &ad), mat_out(py, &bd)])
}

/// Finite-horizon continuous Riccati gains K(t) (n, n) at each of ``times`` (ascending, in
/// [0, tf]) for −K̇ = AᵀK + KA − (KB + S)R⁻¹(BᵀK + Sᵀ) + Q, K(tf) = F. ``route``:
/// ``"closed_form"`` (default) or ``"integration"``. Returns (len(times), n, n).
#[pyfunction]
#[pyo3(signature = (A, B, Q, R, F, tf, times, S=None, *, route="closed_form"))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn dre_c<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: &Bound<'py, PyAny>,
    F: &Bound<'py, PyAny>,
    tf: f64,
    times: &Bound<'py, PyAny>,
    S: Option<&Bound<'py, PyAny>>,
    route: &str,
) -> PyResult<Bound<'py, numpy::PyArray3<f64>>> {
    let p = problem(A, B, Q, Some(R), S, "S")?;
    let n = p.a.nrows();
    let f = matrix(F, "F", Some((n, n)))?;
    let times = crate::convert::vector(times, "times", None)?;
    let route = match route {
        "closed_form" => DreRoute::ClosedForm,
        "integration" => DreRoute::Integration,
        other => {
            return Err(invalid(
                "InvalidOption",
                format!(
                    "InvalidOption: route: {other:?}, expected \"closed_form\" or \"integration\""
                ),
            ))
        }
    };
    let ks = py
        .detach(|| {
            riccati::dre_c(
                &p.a,
                &p.b,
                &p.q,
                &p.r,
                p.s.as_ref(),
                &f,
                tf,
                times.as_slice(),
                route,
            )
        })
        .py()?;
    Ok(stack_out(py, &ks, n, n))
}

/// Finite-horizon discrete Riccati sweep over N steps with K_N = F:
/// returns (K (N + 1, n, n) = K_0..K_N, L (N, m, n) the gains u_k = −L_k x_k).
#[pyfunction]
#[pyo3(signature = (A, B, Q, R, F, N, S=None))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn dre_d<'py>(
    py: Python<'py>,
    A: &Bound<'py, PyAny>,
    B: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyAny>,
    R: &Bound<'py, PyAny>,
    F: &Bound<'py, PyAny>,
    N: usize,
    S: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let p = problem(A, B, Q, Some(R), S, "S")?;
    let (n, m) = (p.a.nrows(), p.b.ncols());
    let f = matrix(F, "F", Some((n, n)))?;
    let (k, l) = py
        .detach(|| riccati::dre_d(&p.a, &p.b, &p.q, &p.r, p.s.as_ref(), &f, N))
        .py()?;
    PyTuple::new(py, [stack_out(py, &k, n, n), stack_out(py, &l, m, n)])
}

/// Benchmark helper (for `docs/performance/python_bench.py`): seconds per `care` solve (with the
/// closed-loop eigenvalues) over `reps` solves inside Rust, without Python in the loop.
#[pyfunction]
#[allow(non_snake_case)]
pub fn _bench_care(
    A: &Bound<'_, PyAny>,
    B: &Bound<'_, PyAny>,
    Q: &Bound<'_, PyAny>,
    R: &Bound<'_, PyAny>,
    reps: usize,
) -> PyResult<f64> {
    let p = problem(A, B, Q, Some(R), None, "S")?;
    let reps = reps.max(1);
    let t = std::time::Instant::now();
    for _ in 0..reps {
        std::hint::black_box(solve_care(std::hint::black_box(&p)).py()?);
    }
    Ok(t.elapsed().as_secs_f64() / reps as f64)
}
