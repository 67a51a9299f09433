//! Matrix exponential and zero-order hold.
//!
//! `expm`: scaling and squaring with diagonal Padé approximants (Higham 2005, "The scaling and
//! squaring method for the matrix exponential revisited", SIAM J. Matrix Anal. Appl. 26(4)):
//! degree m ∈ {3, 5, 7, 9} when `‖A‖₁ ≤ θ_m`, else degree 13 on `A / 2^s` with
//! `s = ⌈log₂(‖A‖₁/θ₁₃)⌉`, followed by `s` squarings. The Padé coefficients are generated from
//! their closed form `c_j = (2m − j)! m! / ((2m)! j! (m − j)!)`.
//!
//! `zoh`: `[[Ad, Bd], [0, I]] = exp([[A, B], [0, 0]] Ts)`, i.e. `Ad = e^{A Ts}` and
//! `Bd = ∫₀^Ts e^{A s} ds B` (Van Loan 1978).
mod parlett;

use crate::validate::{check_finite, check_shape};
use crate::RiccatiError;
use ballast_linalg::{lu_factor_small, lu_solve_small, mm};
use nalgebra::DMatrix;

const THETA: [(usize, f64); 4] = [
    (3, 1.495585217958292e-2),
    (5, 2.539_398_330_063_23e-1),
    (7, 9.504178996162932e-1),
    (9, 2.097847961257068e0),
];
const THETA13: f64 = 5.371920351148152e0;

fn pade_coefficients(m: usize) -> [f64; 14] {
    let mut c = [0.0; 14];
    c[0] = 1.0;
    for j in 0..m {
        c[j + 1] = c[j] * (m - j) as f64 / (((2 * m - j) * (j + 1)) as f64);
    }
    c
}

/// Matrix exponential workspace for a fixed size (no allocation per call).
pub struct Expm {
    n: usize,
    a: Vec<f64>,
    a2: Vec<f64>,
    a4: Vec<f64>,
    a6: Vec<f64>,
    a8: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    t: Vec<f64>,
    piv: Vec<usize>,
    d: Vec<f64>,
    out: DMatrix<f64>,
    /// [`pade_coefficients`] of the degrees 3, 5, 7, 9, 13 (computed once, not per call)
    pade: [[f64; 14]; 5],
    /// the diagonal blocks of [`Expm::compute_schur`]
    blocks: Vec<parlett::Block>,
}

impl Expm {
    /// Workspace for n x n.
    pub fn new(n: usize) -> Expm {
        let z = || vec![0.0; n * n];
        Expm {
            n,
            a: z(),
            a2: z(),
            a4: z(),
            a6: z(),
            a8: z(),
            u: z(),
            v: z(),
            t: z(),
            piv: vec![0; n],
            d: vec![1.0; n],
            out: DMatrix::zeros(n, n),
            pade: [3, 5, 7, 9, 13].map(pade_coefficients),
            blocks: Vec::with_capacity(n),
        }
    }

    /// The last result.
    pub(crate) fn output(&self) -> &DMatrix<f64> {
        &self.out
    }

    /// `exp(A)`.
    pub fn compute(&mut self, a: &DMatrix<f64>) -> Result<&DMatrix<f64>, RiccatiError> {
        check_shape("A", a, self.n, self.n)?;
        check_finite("A", a)?;
        self.a.copy_from_slice(a.as_slice());
        self.run()?;
        Ok(&self.out)
    }

    /// `exp(M τ)` for `M = U T Uᵀ` given by its real Schur form (`t` quasi upper triangular
    /// with complex pairs in its 2 × 2 blocks, `u` orthogonal; column-major n × n; `m` the
    /// matrix itself): `U e^{Tτ} Uᵀ` by the block Parlett recurrence when the eigenvalues are
    /// apart (module `parlett`), else scaling and squaring on `M τ`. No allocation.
    pub(crate) fn compute_schur(
        &mut self,
        m: &[f64],
        t: &[f64],
        u: &[f64],
        tau: f64,
    ) -> Result<&DMatrix<f64>, RiccatiError> {
        let n = self.n;
        // τ = 0 by scaling and squaring: exactly I (U I Uᵀ would round)
        if tau != 0.0 && parlett::expm_schur(n, t, tau, &mut self.v, &mut self.a2, &mut self.blocks)
        {
            // out = U F Uᵀ
            mm(n, 1.0, u, &self.v, 0.0, &mut self.u);
            ballast_linalg::transpose(n, n, u, &mut self.t);
            mm(n, 1.0, &self.u, &self.t, 0.0, self.out.as_mut_slice());
            return Ok(&self.out);
        }
        for (d, &v) in self.a.iter_mut().zip(m) {
            *d = v * tau;
        }
        if !self.a.iter().all(|v| v.is_finite()) {
            return Err(RiccatiError::NonFinite { matrix: "A" });
        }
        self.run()?;
        Ok(&self.out)
    }

    /// `exp(A)` of the column-major data in `self.a` into `self.out`.
    fn run(&mut self) -> Result<(), RiccatiError> {
        let n = self.n;
        let balanced = self.balance();
        let norm1 = (0..n)
            .map(|j| {
                self.a[j * n..j * n + n]
                    .iter()
                    .map(|v| v.abs())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max);
        let mut degree = 13;
        let mut s = 0i32;
        for &(m, th) in &THETA {
            if norm1 <= th {
                degree = m;
                break;
            }
        }
        if degree == 13 && norm1 > THETA13 {
            s = (norm1 / THETA13).log2().ceil() as i32;
            let f = 0.5f64.powi(s);
            self.a.iter_mut().for_each(|v| *v *= f);
        }
        let c = self.pade[match degree {
            3 => 0,
            5 => 1,
            7 => 2,
            9 => 3,
            _ => 4,
        }];
        mm(n, 1.0, &self.a, &self.a, 0.0, &mut self.a2);
        // U = A * uu, V = vv
        let (u, v, t) = (&mut self.u, &mut self.v, &mut self.t);
        let eye = |m: &mut [f64], x: f64| {
            for i in 0..n {
                m[i + i * n] += x;
            }
        };
        if degree == 13 {
            mm(n, 1.0, &self.a2, &self.a2, 0.0, &mut self.a4);
            mm(n, 1.0, &self.a2, &self.a4, 0.0, &mut self.a6);
            let (a6, a4, a2) = (&self.a6[..], &self.a4[..], &self.a2[..]);
            // t = A6 (c13 A6 + c11 A4 + c9 A2) + c7 A6 + c5 A4 + c3 A2 + c1 I
            combine(v, [c[13], c[11], c[9]], a6, a4, a2);
            combine(t, [c[7], c[5], c[3]], a6, a4, a2);
            eye(t, c[1]);
            mm(n, 1.0, &self.a6, v, 1.0, t);
            mm(n, 1.0, &self.a, t, 0.0, u);
            // V = A6 (c12 A6 + c10 A4 + c8 A2) + c6 A6 + c4 A4 + c2 A2 + c0 I
            combine(t, [c[12], c[10], c[8]], a6, a4, a2);
            combine(v, [c[6], c[4], c[2]], a6, a4, a2);
            eye(v, c[0]);
            mm(n, 1.0, &self.a6, t, 1.0, v);
        } else {
            let pw = degree / 2; // highest even power index / 2
            if pw >= 2 {
                mm(n, 1.0, &self.a2, &self.a2, 0.0, &mut self.a4);
            }
            if pw >= 3 {
                mm(n, 1.0, &self.a2, &self.a4, 0.0, &mut self.a6);
            }
            if pw >= 4 {
                mm(n, 1.0, &self.a4, &self.a4, 0.0, &mut self.a8);
            }
            let powers: [&[f64]; 4] = [&self.a2, &self.a4, &self.a6, &self.a8];
            t.fill(0.0);
            v.fill(0.0);
            eye(t, c[1]);
            eye(v, c[0]);
            for k in 1..=pw {
                let p = powers[k - 1];
                for i in 0..n * n {
                    t[i] += c[2 * k + 1] * p[i];
                    v[i] += c[2 * k] * p[i];
                }
            }
            mm(n, 1.0, &self.a, t, 0.0, u);
        }
        // (V − U) X = (V + U)
        for i in 0..n * n {
            let (uu, vv) = (u[i], v[i]);
            t[i] = vv - uu;
            v[i] = vv + uu;
        }
        if !(lu_factor_small(n, t, &mut self.piv) > 0.0) {
            return Err(RiccatiError::SingularOperator {
                operator: "pade",
                reason: "Padé denominator is singular".into(),
            });
        }
        lu_solve_small(n, t, &self.piv, v, n);
        // squaring
        for _ in 0..s {
            mm(n, 1.0, v, v, 0.0, u);
            std::mem::swap(u, v);
        }
        if !v.iter().all(|x| x.is_finite()) {
            return Err(RiccatiError::NonFinite {
                matrix: "exp(A) (overflow)",
            });
        }
        let out = self.out.as_mut_slice();
        out.copy_from_slice(v);
        if balanced {
            // exp(A) = D exp(D⁻¹ A D) D⁻¹ (D holds powers of two: d_i / d_j = d_i · (1 / d_j)
            // exactly)
            for (col, dj) in out.chunks_exact_mut(n).zip(&self.d) {
                let inv = 1.0 / dj;
                for (o, di) in col.iter_mut().zip(&self.d) {
                    *o *= di * inv;
                }
            }
        }
        Ok(())
    }

    /// Diagonal balancing `A ← D⁻¹ A D` with powers of two (Parlett & Reinsch 1969, without
    /// permutations); kept only if it reduces `‖A‖₁`. Exact in floating point.
    fn balance(&mut self) -> bool {
        let n = self.n;
        let a = &mut self.a;
        let norm1 = |a: &[f64]| {
            (0..n)
                .map(|j| a[j * n..j * n + n].iter().map(|v| v.abs()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let before = norm1(a);
        self.d.fill(1.0);
        let mut changed = true;
        let mut sweeps = 0;
        while changed && sweeps < 100 {
            changed = false;
            sweeps += 1;
            for i in 0..n {
                // off-diagonal absolute sums of column i and row i (each in ascending order)
                let mut c = 0.0;
                for (j, v) in a[i * n..i * n + n].iter().enumerate() {
                    if j != i {
                        c += v.abs();
                    }
                }
                let mut r = 0.0;
                for (j, v) in a[i..].iter().step_by(n).enumerate() {
                    if j != i {
                        r += v.abs();
                    }
                }
                if c == 0.0 || r == 0.0 {
                    continue;
                }
                let s = c + r;
                let mut f = 1.0;
                let (mut cc, mut rr) = (c, r);
                while cc < rr / 2.0 {
                    cc *= 2.0;
                    rr /= 2.0;
                    f *= 2.0;
                }
                while cc >= rr * 2.0 {
                    cc /= 2.0;
                    rr *= 2.0;
                    f /= 2.0;
                }
                if (cc + rr) < 0.95 * s {
                    changed = true;
                    self.d[i] *= f;
                    // column i *= f, row i /= f
                    for j in 0..n {
                        a[j + i * n] *= f;
                        a[i + j * n] /= f;
                    }
                }
            }
        }
        if self.d.iter().all(|&v| v == 1.0) {
            return false;
        }
        if norm1(a) < before {
            true
        } else {
            // undo
            for i in 0..n {
                let f = self.d[i];
                for j in 0..n {
                    a[j + i * n] /= f;
                    a[i + j * n] *= f;
                }
            }
            self.d.fill(1.0);
            false
        }
    }
}

/// `out = k[0] x + k[1] y + k[2] z`, entrywise (the Padé polynomials' linear combinations of
/// the even powers).
fn combine(out: &mut [f64], k: [f64; 3], x: &[f64], y: &[f64], z: &[f64]) {
    for (((o, x), y), z) in out.iter_mut().zip(x).zip(y).zip(z) {
        *o = k[0] * x + k[1] * y + k[2] * z;
    }
}

/// Allocating `exp(A)`.
pub fn expm(a: &DMatrix<f64>) -> Result<DMatrix<f64>, RiccatiError> {
    Expm::new(a.nrows()).compute(a).cloned()
}

/// Zero-order-hold discretization for a fixed shape (no allocation per call).
pub struct Zoh {
    n: usize,
    m: usize,
    ex: Expm,
    ad: DMatrix<f64>,
    bd: DMatrix<f64>,
}

impl Zoh {
    /// Workspace for n states, m inputs.
    pub fn new(n: usize, m: usize) -> Zoh {
        Zoh {
            n,
            m,
            ex: Expm::new(n + m),
            ad: DMatrix::zeros(n, n),
            bd: DMatrix::zeros(n, m),
        }
    }

    /// `(Ad, Bd) = (e^{A Ts}, ∫₀^Ts e^{A s} ds B)`, `Ts ≥ 0` in the time unit of `A`.
    pub fn discretize(
        &mut self,
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        ts: f64,
    ) -> Result<(&DMatrix<f64>, &DMatrix<f64>), RiccatiError> {
        let (n, m) = (self.n, self.m);
        check_shape("A", a, n, n)?;
        check_shape("B", b, n, m)?;
        check_finite("A", a)?;
        check_finite("B", b)?;
        if !ts.is_finite() || ts < 0.0 {
            return Err(RiccatiError::InvalidInput {
                matrix: "ts",
                reason: format!("sample time must be finite and ≥ 0, got {ts}"),
            });
        }
        let k = n + m;
        let big = &mut self.ex.a;
        big.fill(0.0);
        for j in 0..n {
            for i in 0..n {
                big[i + j * k] = a[(i, j)] * ts;
            }
        }
        for j in 0..m {
            for i in 0..n {
                big[i + (n + j) * k] = b[(i, j)] * ts;
            }
        }
        self.ex.run()?;
        let e = &self.ex.out;
        for j in 0..n {
            for i in 0..n {
                self.ad[(i, j)] = e[(i, j)];
            }
        }
        for j in 0..m {
            for i in 0..n {
                self.bd[(i, j)] = e[(i, n + j)];
            }
        }
        Ok((&self.ad, &self.bd))
    }
}

/// Allocating zero-order-hold discretization.
pub fn zoh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    ts: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), RiccatiError> {
    let mut z = Zoh::new(a.nrows(), b.ncols());
    let (ad, bd) = z.discretize(a, b, ts)?;
    Ok((ad.clone(), bd.clone()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Close eigenvalues: the Schur entry point refuses the recurrence and its result is
    /// scaling and squaring's, bit for bit.
    #[test]
    fn schur_entry_falls_back_on_close_eigenvalues() {
        let n = 3;
        let eye: Vec<f64> = (0..9).map(|k| if k % 4 == 0 { 1.0 } else { 0.0 }).collect();
        let t = vec![-1.0, 0.0, 0.0, 2.0, -1.0 - 1e-6, 0.0, 0.5, 1.0, -30.0];
        let mut ex = Expm::new(n);
        let got = ex.compute_schur(&t, &t, &eye, 2.0).unwrap().clone();
        let want = ex
            .compute(&(DMatrix::from_column_slice(n, n, &t) * 2.0))
            .unwrap()
            .clone();
        assert_eq!(got, want);
    }

    #[test]
    fn pade13_coefficients_match_higham() {
        // Higham (2005) Table 2.3 integers, normalized by b0
        let b = [
            64764752532480000.0f64,
            32382376266240000.0,
            7771770303897600.0,
            1187353796428800.0,
            129060195264000.0,
            10559470521600.0,
            670442572800.0,
            33522128640.0,
            1323241920.0,
            40840800.0,
            960960.0,
            16380.0,
            182.0,
            1.0,
        ];
        let c = pade_coefficients(13);
        for j in 0..14 {
            assert!((c[j] - b[j] / b[0]).abs() <= 1e-15 * c[j].abs());
        }
    }

    #[test]
    fn rotation_and_zoh() {
        let w = 0.7;
        let a = DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]);
        let e = expm(&a).unwrap();
        let want = DMatrix::from_row_slice(2, 2, &[w.cos(), w.sin(), -w.sin(), w.cos()]);
        assert!((e - want).norm() < 1e-15);
        // double integrator: Ad = [[1, T], [0, 1]], Bd = [T²/2, T]
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let (ad, bd) = zoh(&a, &b, 0.1).unwrap();
        assert!((ad[(0, 1)] - 0.1).abs() < 1e-16 && (bd[(0, 0)] - 0.005).abs() < 1e-17);
        assert!((bd[(1, 0)] - 0.1).abs() < 1e-16);
    }
}
