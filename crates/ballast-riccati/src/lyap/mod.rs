//! Lyapunov `A X + X Aᵀ + Q = 0` and Stein `A X Aᵀ − X + Q = 0` equations.
//!
//! Method: Bartels–Stewart (Bartels & Stewart 1972; Kitagawa 1977 / Barraud 1977 for the Stein
//! form): a real Schur form `M = U T Uᵀ` (own Householder–Hessenberg + Francis QR), the
//! quasi-triangular equation solved block by block (1x1 and 2x2 diagonal blocks), and the
//! back transformation `X = U Y Uᵀ` (the Stein equation, always with a symmetric right-hand
//! side here, by a symmetric right-looking kernel, module `stein`). A solution is unique iff
//! `λi + λj ≠ 0` (continuous) or `λi λj ≠ 1` (discrete) for all eigenvalues of `A`; otherwise the operator is singular and
//! [`RiccatiError::SingularOperator`] is returned.
mod schur;
mod small;
mod stein;
mod sym;

use crate::validate::{check_finite, check_shape, check_symmetric};
use crate::RiccatiError;
use ballast_linalg::{fro, gemm, mm, transpose};
use nalgebra::DMatrix;
pub(crate) use schur::SchurLyap;
pub(crate) use small::small_solve;

/// Result of a Lyapunov/Stein solve.
#[derive(Debug, Clone)]
pub struct LyapSolution {
    /// The solution `X` (symmetric when `Q` is).
    pub x: DMatrix<f64>,
    /// Relative residual `‖AX + XAᵀ + Q‖_F / (‖AX‖_F + ‖XAᵀ‖_F + ‖Q‖_F)` (continuous) or
    /// `‖AXAᵀ − X + Q‖_F / (‖AXAᵀ‖_F + ‖X‖_F + ‖Q‖_F)` (discrete).
    pub rel_residual: f64,
}

struct LyapCore {
    n: usize,
    ws: SchurLyap,
    mt: Vec<f64>,
    negq: Vec<f64>,
    t1: Vec<f64>,
    t2: Vec<f64>,
    /// X before the refinement step (restored when the step does not reduce the residual;
    /// `t2` cannot serve, the residual evaluation overwrites it)
    x0: Vec<f64>,
    sol: LyapSolution,
}

impl LyapCore {
    fn new(n: usize) -> Self {
        LyapCore {
            n,
            ws: SchurLyap::new(n),
            mt: vec![0.0; n * n],
            negq: vec![0.0; n * n],
            t1: vec![0.0; n * n],
            t2: vec![0.0; n * n],
            x0: vec![0.0; n * n],
            sol: LyapSolution {
                x: DMatrix::zeros(n, n),
                rel_residual: 0.0,
            },
        }
    }

    fn solve(
        &mut self,
        a: &DMatrix<f64>,
        q: &DMatrix<f64>,
        discrete: bool,
    ) -> Result<&LyapSolution, RiccatiError> {
        let n = self.n;
        check_shape("A", a, n, n)?;
        check_shape("Q", q, n, n)?;
        check_finite("A", a)?;
        check_finite("Q", q)?;
        // Q must be symmetric (as in every equation of the crate): a non-symmetric Q is an
        // input error, not a request for a non-symmetric X
        check_symmetric("Q", q)?;
        // M = Aᵀ so that Mᵀ X + X M = A X + X Aᵀ
        transpose(n, n, a.as_slice(), &mut self.mt);
        for (d, s) in self.negq.iter_mut().zip(q.as_slice()) {
            *d = -s;
        }
        self.ws.factor(&self.mt)?;
        let x = self.sol.x.as_mut_slice();
        if discrete {
            self.ws.solve_discrete(&self.negq, x)?;
        } else {
            self.ws.solve_continuous(&self.negq, x)?;
        }
        // one step of iterative refinement with the residual
        let res = self.residual(a.as_slice(), q.as_slice(), discrete).0;
        for v in self.t1.iter_mut() {
            *v = -*v;
        }
        if res > 0.0 {
            let (t1, t2) = (&self.t1, &mut self.t2);
            if discrete {
                self.ws.solve_discrete(t1, t2)?;
            } else {
                self.ws.solve_continuous(t1, t2)?;
            }
            let x = self.sol.x.as_mut_slice();
            self.x0.copy_from_slice(x);
            for (xi, d) in x.iter_mut().zip(self.t2.iter()) {
                *xi += d;
            }
            let res2 = self.residual(a.as_slice(), q.as_slice(), discrete).0;
            if !(res2 <= res) {
                // undo (restore the saved X: the residual evaluation overwrote t2)
                self.sol.x.as_mut_slice().copy_from_slice(&self.x0);
                self.sol.rel_residual = res;
            } else {
                self.sol.rel_residual = res2;
            }
        } else {
            self.sol.rel_residual = res;
        }
        if !self.sol.x.iter().all(|v| v.is_finite()) {
            return Err(RiccatiError::SingularOperator {
                operator: if discrete { "stein" } else { "lyapunov" },
                reason: "solution overflowed".into(),
            });
        }
        Ok(&self.sol)
    }

    /// Residual into `t1` (R = AXAᵀ − X + Q or AX + XAᵀ + Q); returns (relative residual).
    fn residual(&mut self, a: &[f64], q: &[f64], discrete: bool) -> (f64,) {
        let n = self.n;
        let x = self.sol.x.as_slice();
        if discrete {
            // t2 = A X ; t1 = t2 Aᵀ  (use mt = Aᵀ)
            mm(n, 1.0, a, x, 0.0, &mut self.t2);
            gemm(n, n, n, 1.0, &self.t2, n, &self.mt, n, 0.0, &mut self.t1, n);
            let naxa = fro(&self.t1);
            let nx = fro(x);
            let nq = fro(q);
            for i in 0..n * n {
                self.t1[i] += q[i] - x[i];
            }
            let den = naxa + nx + nq;
            (if den > 0.0 { fro(&self.t1) / den } else { 0.0 },)
        } else {
            mm(n, 1.0, a, x, 0.0, &mut self.t2);
            // X Aᵀ
            mm(n, 1.0, x, &self.mt, 0.0, &mut self.t1);
            let nax = fro(&self.t2);
            let nxa = fro(&self.t1);
            let nq = fro(q);
            for i in 0..n * n {
                self.t1[i] += self.t2[i] + q[i];
            }
            let den = nax + nxa + nq;
            (if den > 0.0 { fro(&self.t1) / den } else { 0.0 },)
        }
    }
}

/// Solver of `A X + X Aᵀ + Q = 0` for a fixed size (no allocation per solve).
pub struct Lyap {
    core: LyapCore,
}

impl Lyap {
    /// Solver for n x n.
    pub fn new(n: usize) -> Lyap {
        Lyap {
            core: LyapCore::new(n),
        }
    }
    /// Solve `A X + X Aᵀ + Q = 0`.
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        q: &DMatrix<f64>,
    ) -> Result<&LyapSolution, RiccatiError> {
        self.core.solve(a, q, false)
    }
}

/// Solver of `A X Aᵀ − X + Q = 0` for a fixed size (no allocation per solve).
pub struct Dlyap {
    core: LyapCore,
}

impl Dlyap {
    /// Solver for n x n.
    pub fn new(n: usize) -> Dlyap {
        Dlyap {
            core: LyapCore::new(n),
        }
    }
    /// Solve `A X Aᵀ − X + Q = 0`.
    pub fn solve(
        &mut self,
        a: &DMatrix<f64>,
        q: &DMatrix<f64>,
    ) -> Result<&LyapSolution, RiccatiError> {
        self.core.solve(a, q, true)
    }
}

/// Allocating `A X + X Aᵀ + Q = 0`.
pub fn lyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapSolution, RiccatiError> {
    Lyap::new(a.nrows()).solve(a, q).cloned()
}

/// Allocating `A X Aᵀ − X + Q = 0`.
pub fn dlyap(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<LyapSolution, RiccatiError> {
    Dlyap::new(a.nrows()).solve(a, q).cloned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_lyap_and_stein() {
        let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.5, -3.0, -1.0, 0.2, 0.0, 0.3, -2.0]);
        let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.1, 0.0, 0.1, 1.0, 0.3, 0.0, 0.3, 1.5]);
        let s = lyap(&a, &q).unwrap();
        let r = &a * &s.x + &s.x * a.transpose() + &q;
        assert!(r.norm() < 1e-14, "{}", r.norm());
        let ad = &a * 0.3;
        let s = dlyap(&ad, &q).unwrap();
        let r = &ad * &s.x * ad.transpose() - &s.x + &q;
        assert!(r.norm() < 1e-14, "{}", r.norm());
    }

    #[test]
    fn symmetric_solver_matches_general() {
        // T with a 2x2 block and real eigenvalues; symmetric C. Both solvers solve the same
        // equation by the same recurrence, so they agree to rounding (1e-13 relative).
        let n = 5;
        let m = DMatrix::from_fn(n, n, |i, j| {
            ((3 * i + 5 * j) as f64 * 0.71).sin() - if i == j { 2.5 } else { 0.0 }
        });
        let c0 = DMatrix::from_fn(n, n, |i, j| 1.0 / (1.0 + i as f64 + j as f64));
        let mut ws = SchurLyap::new(n);
        ws.factor(m.as_slice()).unwrap();
        assert!(ws.wi.iter().any(|v| *v != 0.0), "test needs a complex pair");
        let mut x1 = DMatrix::zeros(n, n);
        let mut x2 = DMatrix::zeros(n, n);
        ws.solve_continuous(c0.as_slice(), x1.as_mut_slice())
            .unwrap();
        ws.solve_continuous_sym(c0.as_slice(), x2.as_mut_slice())
            .unwrap();
        assert!(
            (&x1 - &x2).norm() < 1e-13 * x1.norm(),
            "{}",
            (&x1 - &x2).norm()
        );
        let r = m.transpose() * &x2 + &x2 * &m - &c0;
        assert!(r.norm() < 1e-13 * c0.norm(), "{}", r.norm());
    }

    #[test]
    fn singular_detected() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
        let q = DMatrix::identity(2, 2);
        assert_eq!(lyap(&a, &q).unwrap_err().category(), "singular_operator");
        let a = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 0.5]);
        assert_eq!(dlyap(&a, &q).unwrap_err().category(), "singular_operator");
    }
}
