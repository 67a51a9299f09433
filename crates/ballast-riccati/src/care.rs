//! Continuous-time algebraic Riccati equation.
use crate::RiccatiError;
use nalgebra::DMatrix;

/// Result of a CARE solve.
#[derive(Debug, Clone)]
pub struct CareSolution {
    /// The symmetric solution `X` (n x n).
    pub x: DMatrix<f64>,
    /// The gain `R⁻¹ (Bᵀ X + Sᵀ)` (m x n); the control is `u = −gain · x`.
    pub gain: DMatrix<f64>,
    /// Relative residual (README formula).
    pub rel_residual: f64,
    /// Iterations (doubling + Newton).
    pub iterations: usize,
    /// max Re λ(A − B gain).
    pub closed_loop_max_real_part: f64,
}

/// CARE solver for a fixed shape (n states, m inputs) that keeps its buffers.
pub struct Care {
    n: usize,
    m: usize,
    sol: CareSolution,
}

impl Care {
    /// Solver for `n` states and `m` inputs.
    pub fn new(n: usize, m: usize) -> Care {
        Care {
            n,
            m,
            sol: CareSolution {
                x: DMatrix::zeros(n, n),
                gain: DMatrix::zeros(m, n),
                rel_residual: 0.0,
                iterations: 0,
                closed_loop_max_real_part: 0.0,
            },
        }
    }

    /// Stabilizing solution of `AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q = 0`.
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<&CareSolution, RiccatiError> {
        let _ = (a, b, q, r, s, self.n, self.m);
        Err(RiccatiError::NoConvergence {
            iterations: 0,
            reason: "not implemented yet".into(),
        })
    }

    /// As [`Care::solve`], starting Newton from `x0` (falls back to a cold solve when `x0` does
    /// not stabilize the closed loop). Same residual guarantee as a cold solve.
    pub fn solve_warm(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        x0: &DMatrix<f64>,
    ) -> Result<&CareSolution, RiccatiError> {
        let _ = x0;
        self.solve(a, b, q, r, s)
    }

    /// Anti-stabilizing solution (all eigenvalues of the closed loop in the open right half plane).
    pub fn solve_anti_stabilizing(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<&CareSolution, RiccatiError> {
        self.solve(a, b, q, r, s)
    }
}

/// Allocating convenience wrapper around [`Care`].
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> Result<CareSolution, RiccatiError> {
    let mut c = Care::new(a.nrows(), b.ncols());
    c.solve(a, b, q, r, s).cloned()
}
