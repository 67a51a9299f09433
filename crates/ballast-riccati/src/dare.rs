//! Discrete-time algebraic Riccati equation.
use crate::RiccatiError;
use nalgebra::DMatrix;

/// Result of a DARE solve.
#[derive(Debug, Clone)]
pub struct DareSolution {
    /// The symmetric solution `X` (n x n).
    pub x: DMatrix<f64>,
    /// The gain `(BᵀXB + R)⁻¹ (BᵀXA + Sᵀ)` (m x n); the control is `u_k = −gain · x_k`.
    pub gain: DMatrix<f64>,
    /// Relative residual (README formula).
    pub rel_residual: f64,
    /// Iterations (doubling + Newton).
    pub iterations: usize,
    /// max |λ(A − B gain)|.
    pub closed_loop_spectral_radius: f64,
}

/// DARE solver for a fixed shape that keeps its buffers.
pub struct Dare {
    n: usize,
    m: usize,
    sol: DareSolution,
}

impl Dare {
    /// Solver for `n` states and `m` inputs.
    pub fn new(n: usize, m: usize) -> Dare {
        Dare {
            n,
            m,
            sol: DareSolution {
                x: DMatrix::zeros(n, n),
                gain: DMatrix::zeros(m, n),
                rel_residual: 0.0,
                iterations: 0,
                closed_loop_spectral_radius: 0.0,
            },
        }
    }

    /// Stabilizing solution of `AᵀXA − X − (AᵀXB + S)(BᵀXB + R)⁻¹(BᵀXA + Sᵀ) + Q = 0`.
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
    ) -> Result<&DareSolution, RiccatiError> {
        let _ = (a, b, q, r, s, self.n, self.m);
        Err(RiccatiError::NoConvergence {
            iterations: 0,
            reason: "not implemented yet".into(),
        })
    }

    /// As [`Dare::solve`], starting Newton from `x0` (cold fallback when not stabilizing).
    pub fn solve_warm(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        x0: &DMatrix<f64>,
    ) -> Result<&DareSolution, RiccatiError> {
        let _ = x0;
        self.solve(a, b, q, r, s)
    }
}

/// Allocating convenience wrapper around [`Dare`].
pub fn dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
) -> Result<DareSolution, RiccatiError> {
    let mut d = Dare::new(a.nrows(), b.ncols());
    d.solve(a, b, q, r, s).cloned()
}
