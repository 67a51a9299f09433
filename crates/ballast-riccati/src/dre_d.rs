//! Discrete-time finite-horizon Riccati recursion (paper eqs. 32–33)
//!
//! `K_N = F`, and for k = N−1, …, 0 with `K = K_{k+1}`:
//! `L_k = (BᵀKB + R)⁻¹ (BᵀKA + Sᵀ)` (eq. 32, `u_k = −L_k x_k`),
//! `K_k = AᵀKA + Q − (AᵀKB + S) L_k` (eq. 33), with constant or per-step `(A_k, B_k)`.
//! `BᵀK_{k+1}B + R` must be nonsingular at every step (LU with partial pivoting; else
//! [`RiccatiError::InvalidR`]).
use crate::validate::{check_finite, check_shape, check_symmetric};
use crate::RiccatiError;
use ballast_linalg::{gemm, lu_factor, lu_solve, symmetrize, transpose};
use nalgebra::DMatrix;

/// Preallocated backward sweep (no allocation per sweep).
pub struct DiscreteRiccatiSweep {
    n: usize,
    m: usize,
    k: Vec<DMatrix<f64>>,
    l: Vec<DMatrix<f64>>,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    kb: Vec<f64>,
    ka: Vec<f64>,
    w: Vec<f64>,
    bt: Vec<f64>,
    at: Vec<f64>,
    akb: Vec<f64>,
    piv: Vec<usize>,
    /// recursion steps performed by the last sweep
    last_steps: usize,
}

impl DiscreteRiccatiSweep {
    /// Workspace for n states, m inputs, N steps.
    pub fn new(n: usize, m: usize, steps: usize) -> Self {
        DiscreteRiccatiSweep {
            n,
            m,
            k: (0..=steps).map(|_| DMatrix::zeros(n, n)).collect(),
            l: (0..steps).map(|_| DMatrix::zeros(m, n)).collect(),
            a: DMatrix::zeros(n, n),
            b: DMatrix::zeros(n, m),
            kb: vec![0.0; n * m],
            ka: vec![0.0; n * n],
            w: vec![0.0; m * m],
            bt: vec![0.0; m * n],
            at: vec![0.0; n * n],
            akb: vec![0.0; n * m],
            piv: vec![0; m],
            last_steps: 0,
        }
    }

    /// Number of steps N.
    pub fn steps(&self) -> usize {
        self.l.len()
    }

    /// Recursion steps (eq. 33 evaluations) performed by the last sweep: `N − first` for a
    /// completed sweep from `first`, fewer if it stopped on an error (the cost the discrete SDRE
    /// pays per sample).
    pub fn last_sweep_steps(&self) -> usize {
        self.last_steps
    }

    /// Sweep with per-step `(A_k, B_k)` written by `ab(k, A_k, B_k)` (k = N−1 down to 0).
    pub fn sweep(
        &mut self,
        ab: impl FnMut(usize, &mut DMatrix<f64>, &mut DMatrix<f64>),
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
    ) -> Result<(), RiccatiError> {
        self.sweep_from(0, false, ab, q, r, s, f)
    }

    /// The sweep for k = N−1 down to `first` only (`first ≤ N`): `K_first..K_N` and
    /// `L_first..L_{N−1}` are written (the same values, bit for bit, as a full sweep's: the
    /// recursion runs backward from `K_N = F`), the entries below `first` are left as they were.
    /// Cost `N − first` steps: the discrete SDRE at sample `first` needs only these. With
    /// `constant`, `ab` is called once (the same `(A, B)` at every step): its copy, finiteness
    /// check and transposes are not repeated per step (same values, bit for bit).
    #[allow(clippy::too_many_arguments)]
    fn sweep_from(
        &mut self,
        first: usize,
        constant: bool,
        mut ab: impl FnMut(usize, &mut DMatrix<f64>, &mut DMatrix<f64>),
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
    ) -> Result<(), RiccatiError> {
        let (n, m) = (self.n, self.m);
        check_shape("Q", q, n, n)?;
        check_shape("R", r, m, m)?;
        check_shape("F", f, n, n)?;
        if let Some(s) = s {
            check_shape("S", s, n, m)?;
            check_finite("S", s)?;
        }
        check_finite("Q", q)?;
        check_finite("R", r)?;
        check_finite("F", f)?;
        check_symmetric("Q", q)?;
        check_symmetric("R", r)?;
        check_symmetric("F", f)?;
        let steps = self.l.len();
        if first > steps {
            return Err(RiccatiError::InvalidInput {
                matrix: "first",
                reason: format!("first step {first} is past the horizon of {steps} steps"),
            });
        }
        self.k[steps].copy_from(f);
        symmetrize(n, self.k[steps].as_mut_slice());
        self.last_steps = 0;
        for k in (first..steps).rev() {
            self.last_steps += 1;
            if !constant || k + 1 == steps {
                ab(k, &mut self.a, &mut self.b);
                if !(self.a.iter().all(|v| v.is_finite()) && self.b.iter().all(|v| v.is_finite())) {
                    return Err(RiccatiError::NonFinite {
                        matrix: "A_k or B_k",
                    });
                }
                transpose(n, m, self.b.as_slice(), &mut self.bt);
                transpose(n, n, self.a.as_slice(), &mut self.at);
            }
            let (lo, hi) = self.k.split_at_mut(k + 1);
            let kn = hi[0].as_slice();
            let kk = lo[k].as_mut_slice();
            let a = self.a.as_slice();
            let b = self.b.as_slice();
            // kb = K B, ka = K A
            gemm(n, m, n, 1.0, kn, n, b, n, 0.0, &mut self.kb, n);
            gemm(n, n, n, 1.0, kn, n, a, n, 0.0, &mut self.ka, n);
            // w = Bᵀ K B + R
            self.w.copy_from_slice(r.as_slice());
            gemm(m, m, n, 1.0, &self.bt, m, &self.kb, n, 1.0, &mut self.w, m);
            symmetrize(m, &mut self.w);
            // L = w⁻¹ (Bᵀ K A + Sᵀ)
            let l = self.l[k].as_mut_slice();
            match s {
                Some(s) => transpose(n, m, s.as_slice(), l),
                None => l.fill(0.0),
            }
            gemm(m, n, n, 1.0, &self.bt, m, &self.ka, n, 1.0, l, m);
            if !(lu_factor(m, &mut self.w, &mut self.piv) > 1e-15) {
                return Err(RiccatiError::InvalidR {
                    reason: format!("BᵀK_{{k+1}}B + R is singular at step k = {k}"),
                });
            }
            lu_solve(m, &self.w, &self.piv, l, n);
            // K_k = Aᵀ K A + Q − (Aᵀ K B + S) L
            kk.copy_from_slice(q.as_slice());
            gemm(n, n, n, 1.0, &self.at, n, &self.ka, n, 1.0, kk, n);
            match s {
                Some(s) => self.akb.copy_from_slice(s.as_slice()),
                None => self.akb.fill(0.0),
            }
            gemm(
                n,
                m,
                n,
                1.0,
                &self.at,
                n,
                &self.kb,
                n,
                1.0,
                &mut self.akb,
                n,
            );
            gemm(n, n, m, -1.0, &self.akb, n, l, m, 1.0, kk, n);
            symmetrize(n, kk);
            if !kk.iter().all(|v| v.is_finite()) {
                return Err(RiccatiError::NoConvergence {
                    iterations: steps - k,
                    reason: "Riccati recursion overflowed".into(),
                });
            }
        }
        Ok(())
    }

    /// Sweep with constant `(A, B)`.
    pub fn sweep_constant(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
    ) -> Result<(), RiccatiError> {
        self.sweep_constant_remaining(0, a, b, q, r, s, f)
    }

    /// Sweep with constant `(A, B)` over the remaining steps k = N−1 down to `first` only
    /// (`first ≤ N`, else [`RiccatiError::InvalidInput`]): `K_first..K_N`, `L_first..L_{N−1}`
    /// equal a full sweep's bit for bit; entries below `first` are not touched. Cost `N − first`
    /// steps.
    #[allow(clippy::too_many_arguments)]
    pub fn sweep_constant_remaining(
        &mut self,
        first: usize,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
    ) -> Result<(), RiccatiError> {
        check_shape("A", a, self.n, self.n)?;
        check_shape("B", b, self.n, self.m)?;
        check_finite("A", a)?;
        check_finite("B", b)?;
        self.sweep_from(
            first,
            true,
            |_, ak, bk| {
                ak.copy_from(a);
                bk.copy_from(b);
            },
            q,
            r,
            s,
            f,
        )
    }

    /// `K_k`, k = 0..=N.
    pub fn k(&self, k: usize) -> &DMatrix<f64> {
        &self.k[k]
    }

    /// `L_k`, k = 0..N.
    pub fn l(&self, k: usize) -> &DMatrix<f64> {
        &self.l[k]
    }
}

/// `(K_0..K_N, L_0..L_{N−1})` of [`dre_d`].
pub type DiscreteSweepResult = (Vec<DMatrix<f64>>, Vec<DMatrix<f64>>);

/// Allocating discrete sweep: `(K_0..K_N, L_0..L_{N−1})`.
pub fn dre_d(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    s: Option<&DMatrix<f64>>,
    f: &DMatrix<f64>,
    steps: usize,
) -> Result<DiscreteSweepResult, RiccatiError> {
    let mut sw = DiscreteRiccatiSweep::new(a.nrows(), b.ncols(), steps);
    sw.sweep_constant(a, b, q, r, s, f)?;
    Ok((sw.k, sw.l))
}
