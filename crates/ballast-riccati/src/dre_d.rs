//! Discrete-time finite-horizon Riccati recursion (paper eqs. 32–33)
//!
//! `K_N = F`, and for k = N−1, …, 0 with `K = K_{k+1}`:
//! `L_k = (BᵀKB + R)⁻¹ (BᵀKA + Sᵀ)` (eq. 32, `u_k = −L_k x_k`),
//! `K_k = AᵀKA + Q − (AᵀKB + S) L_k` (eq. 33), with constant or per-step `(A_k, B_k)`.
//! `BᵀK_{k+1}B + R` must be nonsingular at every step (else [`RiccatiError::InvalidR`]).
//!
//! Per step (K symmetric: `K_N` and every `K_k` are symmetric by construction), with `G =
//! AᵀKB + S` (whose transpose is `BᵀKA + Sᵀ`) and `W = BᵀKB + R`, four products:
//! `K [A B]`, `[A B]ᵀ (KB)` plus `[S; R]` (`G` and `W` at once), `Lᵀ = G W⁻¹` and
//! `K_k = Q + [Aᵀ G] [KA; −L]` (depth n + m), whose lower triangle only is formed (by column
//! blocks) and mirrored. `Lᵀ = G W⁻¹` by the Cholesky factor `W = CCᵀ` (two triangular solves
//! from the right, `Y Cᵀ = G`, `Lᵀ C = Y`; [`ballast_linalg::spd_right_solve`]) when every
//! pivot exceeds `1e-12` of the largest diagonal entry (`R ≻ 0`, `K ⪰ 0`: the rule); otherwise
//! `W⁻¹` from the LU of `W` with partial pivoting, which judges singularity (smallest `|u_jj|`
//! at most `1e-15` of the largest). At n = 12, m = 6: 5616 multiply-adds in the products plus
//! 35 in the Cholesky and 360 in the solves (6011) per step, against 7344 for the textbook
//! order (`BᵀKA` formed, `L` by an n-column LU solve); the rounding differs from it (see the
//! reference tests for the agreement).
use crate::validate::{check_finite, check_shape, check_symmetric};
use crate::RiccatiError;
use ballast_linalg::{
    gemm, lu_factor, lu_solve, set_identity, spd_right_solve, symmetrize, transpose,
};
use nalgebra::DMatrix;

/// Up to this n the new `K_k` is formed by [`LOWER_BLOCK`]-column blocks of its lower triangle
/// (beyond it each block would be a large product of its own; the full product is taken).
const LOWER_BLOCKED_MAX_N: usize = 32;
/// Width of those column blocks (that of the product kernel's register tile).
const LOWER_BLOCK: usize = 4;
/// `W = BᵀKB + R` is solved with by its Cholesky factor when every pivot exceeds this fraction
/// of its largest diagonal entry (condition below about 1e12); otherwise by its LU.
const CHOLESKY_TOL: f64 = 1e-12;

/// Preallocated backward sweep (no allocation per sweep).
pub struct DiscreteRiccatiSweep {
    k: Vec<DMatrix<f64>>,
    l: Vec<DMatrix<f64>>,
    ws: StepWork,
    /// recursion steps performed by the last sweep
    last_steps: usize,
    /// whether `Q`, `[S; R]` and `K_N = F` are set ([`Self::set_weights`])
    weights: bool,
}

/// The workspace of one recursion step ([`StepWork::step`]); `p = n + m`, all column-major.
struct StepWork {
    n: usize,
    m: usize,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    /// `Q`, n x n (kept)
    q: DMatrix<f64>,
    /// `[A B]`, n x p
    ab: Vec<f64>,
    /// p x p, ld p: `[Aᵀ G; Bᵀ W]` (the first n columns `[A B]ᵀ`)
    y: Vec<f64>,
    /// p x p, ld p: `[KA KB; −L ·]`
    z: Vec<f64>,
    /// `[S; R]`, p x m (`S = 0` when absent), set with the weights
    sr: Vec<f64>,
    /// `W`, then its Cholesky factor (or its LU), m x m
    w: Vec<f64>,
    /// `W⁻¹` (LU path only), m x m
    winv: Vec<f64>,
    /// `Lᵀ = G W⁻¹`, n x m
    lt: Vec<f64>,
    piv: Vec<usize>,
}

impl DiscreteRiccatiSweep {
    /// Workspace for n states, m inputs, N steps.
    pub fn new(n: usize, m: usize, steps: usize) -> Self {
        DiscreteRiccatiSweep {
            k: (0..=steps).map(|_| DMatrix::zeros(n, n)).collect(),
            l: (0..steps).map(|_| DMatrix::zeros(m, n)).collect(),
            ws: StepWork {
                n,
                m,
                a: DMatrix::zeros(n, n),
                b: DMatrix::zeros(n, m),
                q: DMatrix::zeros(n, n),
                ab: vec![0.0; n * (n + m)],
                y: vec![0.0; (n + m) * (n + m)],
                z: vec![0.0; (n + m) * (n + m)],
                sr: vec![0.0; (n + m) * m],
                w: vec![0.0; m * m],
                winv: vec![0.0; m * m],
                lt: vec![0.0; n * m],
                piv: vec![0; m],
            },
            last_steps: 0,
            weights: false,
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

    /// Validate `Q`, `R`, `S`, `F` and keep them for [`Self::sweep_constant_remaining_kept`]:
    /// `K_N = F` (symmetrized), `[S; R]` and `Q` are set here once (every sweep also sets them
    /// from its own weights, which the kept ones then are). On an error no weights are kept.
    pub fn set_weights(
        &mut self,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
    ) -> Result<(), RiccatiError> {
        self.weights = false;
        let (n, m) = (self.ws.n, self.ws.m);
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
        self.k[steps].copy_from(f);
        symmetrize(n, self.k[steps].as_mut_slice());
        let p = n + m;
        for j in 0..m {
            let col = &mut self.ws.sr[j * p..(j + 1) * p];
            match s {
                Some(s) => col[..n].copy_from_slice(&s.as_slice()[j * n..(j + 1) * n]),
                None => col[..n].fill(0.0),
            }
            col[n..].copy_from_slice(&r.as_slice()[j * m..(j + 1) * m]);
        }
        self.ws.q.copy_from(q);
        self.weights = true;
        Ok(())
    }

    /// [`Self::sweep_constant_remaining`] with the weights kept by [`Self::set_weights`] (or
    /// the last sweep): only `A`, `B` are checked, nothing else is redone (the discrete SDRE's
    /// per-sample call: its weights do not change). The same values, bit for bit.
    /// [`RiccatiError::InvalidInput`] if no weights are kept.
    pub fn sweep_constant_remaining_kept(
        &mut self,
        first: usize,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
    ) -> Result<(), RiccatiError> {
        if !self.weights {
            return Err(RiccatiError::InvalidInput {
                matrix: "Q",
                reason: "no weights kept (set_weights failed or was not called)".into(),
            });
        }
        check_shape("A", a, self.ws.n, self.ws.n)?;
        check_shape("B", b, self.ws.n, self.ws.m)?;
        check_finite("A", a)?;
        check_finite("B", b)?;
        self.run(first, true, |_, ak, bk| {
            ak.copy_from(a);
            bk.copy_from(b);
        })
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
        ab: impl FnMut(usize, &mut DMatrix<f64>, &mut DMatrix<f64>),
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        s: Option<&DMatrix<f64>>,
        f: &DMatrix<f64>,
    ) -> Result<(), RiccatiError> {
        self.set_weights(q, r, s, f)?;
        self.run(first, constant, ab)
    }

    /// The recursion of [`Self::sweep_from`] with the kept weights.
    fn run(
        &mut self,
        first: usize,
        constant: bool,
        mut ab: impl FnMut(usize, &mut DMatrix<f64>, &mut DMatrix<f64>),
    ) -> Result<(), RiccatiError> {
        let (n, m) = (self.ws.n, self.ws.m);
        let steps = self.l.len();
        if first > steps {
            return Err(RiccatiError::InvalidInput {
                matrix: "first",
                reason: format!("first step {first} is past the horizon of {steps} steps"),
            });
        }
        self.last_steps = 0;
        for k in (first..steps).rev() {
            self.last_steps += 1;
            if !constant || k + 1 == steps {
                let ws = &mut self.ws;
                ab(k, &mut ws.a, &mut ws.b);
                if !(ws.a.iter().all(|v| v.is_finite()) && ws.b.iter().all(|v| v.is_finite())) {
                    return Err(RiccatiError::NonFinite {
                        matrix: "A_k or B_k",
                    });
                }
                ws.ab[..n * n].copy_from_slice(ws.a.as_slice());
                ws.ab[n * n..].copy_from_slice(ws.b.as_slice());
                transpose(n, n + m, &ws.ab, &mut ws.y[..(n + m) * n]);
            }
            let (lo, hi) = self.k.split_at_mut(k + 1);
            let l = self.l[k].as_mut_slice();
            self.ws.step(k, hi[0].as_slice(), lo[k].as_mut_slice(), l)?;
            if !all_finite(lo[k].as_slice()) {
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
        check_shape("A", a, self.ws.n, self.ws.n)?;
        check_shape("B", b, self.ws.n, self.ws.m)?;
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

/// Whether every entry is finite: `Σ 0·v` is 0 exactly when no `v` is infinite or NaN (`0·∞`
/// and `0·NaN` are NaN; a sum of zeros cannot overflow), in four independent sums (vectorised).
fn all_finite(v: &[f64]) -> bool {
    let mut acc = [0.0f64; 4];
    let mut chunks = v.chunks_exact(4);
    for c in &mut chunks {
        for (a, &x) in acc.iter_mut().zip(c) {
            *a += 0.0 * x;
        }
    }
    for (t, &x) in chunks.remainder().iter().enumerate() {
        acc[t] += 0.0 * x;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) == 0.0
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

impl StepWork {
    /// One step of eqs. 32–33 (the products of the module doc) from `kn = K_{k+1}` (symmetric)
    /// into `kk = K_k` and `l = L_k`, with `[A B]` in `ab` and `[A B]ᵀ` in the first n columns
    /// of `y`.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        k: usize,
        kn: &[f64],
        kk: &mut [f64],
        l: &mut [f64],
    ) -> Result<(), RiccatiError> {
        let (n, m) = (self.n, self.m);
        let p = n + m;
        // z[0..n, :] = K [A B]
        gemm(n, p, n, 1.0, kn, n, &self.ab, n, 0.0, &mut self.z, p);
        // y[:, n..p] = [S; R] + [A B]ᵀ (K B) = [G; W]
        let (abt, gw) = self.y.split_at_mut(p * n);
        gw.copy_from_slice(&self.sr);
        gemm(p, m, n, 1.0, abt, p, &self.z[n * p..], p, 1.0, gw, p);
        // Lᵀ = G W⁻¹: by the Cholesky factor of W (lower triangle) when W is safely positive
        // definite (R ≻ 0, K ⪰ 0: the rule), else from the LU of W (which judges singularity)
        self.copy_w();
        for (j, ltj) in self.lt.chunks_exact_mut(n.max(1)).enumerate().take(m) {
            ltj.copy_from_slice(&self.y[p * n + j * p..p * n + j * p + n]);
        }
        if !spd_right_solve(n, m, &mut self.w, &mut self.lt, n, CHOLESKY_TOL) {
            self.copy_w();
            symmetrize(m, &mut self.w);
            self.inverse_w(k)?;
            let gw = &self.y[p * n..];
            gemm(n, m, m, 1.0, gw, p, &self.winv, m, 0.0, &mut self.lt, n);
        }
        let z = &mut self.z;
        // L_k = (Lᵀ)ᵀ and z[n..p, 0..n] = −L
        for (i, lti) in self.lt.chunks_exact(n.max(1)).enumerate().take(m) {
            for (j, &v) in lti.iter().enumerate() {
                l[i + j * m] = v;
                z[n + i + j * p] = -v;
            }
        }
        // K_k = Q + [Aᵀ G] [KA; −L] (depth p, ld p both): lower triangle by column blocks,
        // then mirrored
        kk.copy_from_slice(self.q.as_slice());
        let y = &self.y;
        if n <= LOWER_BLOCKED_MAX_N {
            let mut j0 = 0;
            while j0 < n {
                let w = LOWER_BLOCK.min(n - j0);
                gemm(
                    n - j0,
                    w,
                    p,
                    1.0,
                    &y[j0..],
                    p,
                    &z[j0 * p..],
                    p,
                    1.0,
                    &mut kk[j0 + j0 * n..],
                    n,
                );
                j0 += w;
            }
            for j in 0..n {
                for i in (j + 1)..n {
                    kk[j + i * n] = kk[i + j * n];
                }
            }
        } else {
            gemm(n, n, p, 1.0, y, p, z, p, 1.0, kk, n);
            symmetrize(n, kk);
        }
        Ok(())
    }

    /// `w = W` (m x m) from the last m rows of the `[G; W]` columns of `y`.
    fn copy_w(&mut self) {
        let (n, m) = (self.n, self.m);
        let p = n + m;
        for (j, wj) in self.w.chunks_exact_mut(m.max(1)).enumerate().take(m) {
            wj.copy_from_slice(&self.y[p * n + j * p + n..p * n + (j + 1) * p]);
        }
    }

    /// `winv = W⁻¹` from the LU with partial pivoting of `W` in `w` (overwritten);
    /// [`RiccatiError::InvalidR`] if its smallest `|u_jj|` is at most `1e-15` of its largest.
    fn inverse_w(&mut self, k: usize) -> Result<(), RiccatiError> {
        let m = self.m;
        if !(lu_factor(m, &mut self.w, &mut self.piv) > 1e-15) {
            return Err(RiccatiError::InvalidR {
                reason: format!("BᵀK_{{k+1}}B + R is singular at step k = {k}"),
            });
        }
        set_identity(m, &mut self.winv);
        lu_solve(m, &self.w, &self.piv, &mut self.winv, m);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::DiscreteRiccatiSweep;
    use nalgebra::DMatrix;

    /// The kept-weights sweep equals the checking one bit for bit; without weights it refuses.
    #[test]
    fn kept_weights_sweep_equals_the_full_call() {
        let (n, m, steps) = (5, 2, 9);
        let a = DMatrix::from_fn(n, n, |i, j| 0.3 * ((i * 7 + j * 3) % 5) as f64 - 0.4);
        let b = DMatrix::from_fn(n, m, |i, j| ((i + 2 * j) % 3) as f64 - 0.5);
        let q = DMatrix::identity(n, n);
        let r = DMatrix::from_fn(m, m, |i, j| if i == j { 2.0 } else { 0.3 });
        let s = DMatrix::from_fn(n, m, |i, j| 0.01 * (i + j) as f64);
        let f = &q * 3.0;
        let mut kept = DiscreteRiccatiSweep::new(n, m, steps);
        assert!(kept.sweep_constant_remaining_kept(0, &a, &b).is_err());
        kept.set_weights(&q, &r, Some(&s), &f).unwrap();
        let mut full = DiscreteRiccatiSweep::new(n, m, steps);
        for first in [4, 0] {
            kept.sweep_constant_remaining_kept(first, &a, &b).unwrap();
            full.sweep_constant_remaining(first, &a, &b, &q, &r, Some(&s), &f)
                .unwrap();
            for k in first..=steps {
                assert_eq!(kept.k(k).as_slice(), full.k(k).as_slice());
            }
            for k in first..steps {
                assert_eq!(kept.l(k).as_slice(), full.l(k).as_slice());
            }
        }
        let bad = DMatrix::from_fn(n, n, |i, j| (i + 2 * j) as f64);
        assert!(kept.set_weights(&bad, &r, None, &f).is_err());
        assert!(kept.sweep_constant_remaining_kept(0, &a, &b).is_err());
    }

    #[test]
    fn all_finite_finds_every_infinity_and_nan() {
        let mut v = vec![-1.5e308, 2.0, -0.0, 1e-310, 7.0, 1.5e308, 3.0];
        assert!(super::all_finite(&v));
        for i in 0..v.len() {
            for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                let keep = v[i];
                v[i] = bad;
                assert!(!super::all_finite(&v), "{i} {bad}");
                v[i] = keep;
            }
        }
    }
}
