//! `F = e^{S}`, `S = T τ`, of a real Schur form `T` (quasi upper triangular, column-major; its
//! 2 × 2 diagonal blocks hold a complex conjugate pair or, unsplit, two real eigenvalues) by the
//! block Parlett recurrence
//! (Parlett 1976; the block form of Davies & Higham 2003, without reordering). `F` is quasi
//! upper triangular with the block structure of `S` and commutes with it:
//!
//! * `F_ii = e^{S_ii}`: `e^{s}` for a 1 × 1 block; for a 2 × 2 block with eigenvalues `μ ± iω`,
//!   `e^{μ} (cos ω I + (sin ω / ω)(S_ii − μ I))` (a real pair: [`exp_2x2`]);
//! * for blocks `i < j`, bottom up in each block column:
//!   `S_ii F_ij − F_ij S_jj = F_ii S_ij − S_ij F_jj + Σ_{i<k<j} (F_ik S_kj − S_ik F_kj)`,
//!   a Sylvester equation of at most 2 × 2 unknowns (Kronecker system of dimension ≤ 4,
//!   complete pivoting).
//!
//! The recurrence divides by the differences of the blocks' eigenvalues, so its error grows
//! like `eps ‖S‖ / sep`: [`expm_schur`] refuses (returns false, the caller takes scaling and
//! squaring) unless the eigenvalues of every pair of blocks are at least [`PARLETT_SEP`] `max |λ|`
//! apart and the result is finite.
use crate::lyap::small_solve;

/// Smallest eigenvalue separation of two diagonal blocks, relative to the largest eigenvalue
/// magnitude, for which [`expm_schur`] runs the recurrence (error ≲ n eps / `PARLETT_SEP`
/// relative, ≈ 1e-12 at n = 6; measured against scaling and squaring on whole SDDRE runs:
/// see the tests of `dre_c`).
pub(super) const PARLETT_SEP: f64 = 1e-3;

/// One diagonal block: first row, size, and its eigenvalues `(re, im)` (`ev[1]` unused for a
/// 1 × 1 block).
#[derive(Clone, Copy, Debug)]
pub(super) struct Block {
    i0: usize,
    p: usize,
    ev: [(f64, f64); 2],
}

/// `e^{B}` of a 2 × 2 block `B = [[a, b], [c, d]]` with eigenvalues `μ ± δ` (`δ² = h² + bc`,
/// `h = (a − d)/2`): `e^{B} = φ₀ I + φ₁ (B − μ I)` with, for a complex pair (`δ = iω`),
/// `φ₀ = e^{μ} cos ω`, `φ₁ = e^{μ} sin ω / ω`; for a real pair, `φ₀ = (e^{λ₁} + e^{λ₂})/2`,
/// `φ₁ = (e^{λ₁} − e^{λ₂})/(λ₁ − λ₂)` when `δ ≥ 1/2` (no cancellation: the exponentials differ
/// by a factor ≥ e), else `φ₀ = e^{μ} cosh δ`, `φ₁ = e^{μ} sinh δ / δ` (`sinh δ/δ → 1`).
/// Returns `(e^{B}, eigenvalues)`.
fn exp_2x2(a: f64, b: f64, c: f64, d: f64) -> ([f64; 4], [(f64, f64); 2]) {
    let mu = 0.5 * (a + d);
    let h = 0.5 * (a - d);
    let disc = h * h + b * c;
    let (phi0, phi1, ev) = if disc < 0.0 {
        let w = (-disc).sqrt();
        let em = mu.exp();
        let (sn, cs) = w.sin_cos();
        (em * cs, em * (sn / w), [(mu, w), (mu, -w)])
    } else {
        let dl = disc.sqrt();
        let (l1, l2) = (mu + dl, mu - dl);
        let (phi0, phi1) = if dl >= 0.5 {
            let (e1, e2) = (l1.exp(), l2.exp());
            (0.5 * (e1 + e2), (e1 - e2) / (l1 - l2))
        } else if dl > 0.0 {
            let em = mu.exp();
            (em * dl.cosh(), em * (dl.sinh() / dl))
        } else {
            let em = mu.exp();
            (em, em)
        };
        (phi0, phi1, [(l1, 0.0), (l2, 0.0)])
    };
    ([phi0 + phi1 * h, phi1 * c, phi1 * b, phi0 - phi1 * h], ev)
}

/// `f ← e^{t τ}` for the real Schur form `t` (n × n, column-major); false (and `f`
/// unspecified) where the recurrence is refused (see the module docs). `blocks` is scratch
/// (capacity n: no allocation).
pub(super) fn expm_schur(
    n: usize,
    t: &[f64],
    tau: f64,
    f: &mut [f64],
    st: &mut [f64],
    blocks: &mut Vec<Block>,
) -> bool {
    if tau == 0.0 {
        f[..n * n].fill(0.0);
        for i in 0..n {
            f[i + i * n] = 1.0;
        }
        return true;
    }
    // S = T τ (scratch `st`, n × n)
    for (d, &v) in st[..n * n].iter_mut().zip(&t[..n * n]) {
        *d = v * tau;
    }
    let st = &st[..n * n];
    let s = |i: usize, j: usize| st[i + j * n];
    // the blocks, their eigenvalues and the diagonal blocks of F
    blocks.clear();
    let mut lmax: f64 = 0.0;
    f[..n * n].fill(0.0);
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[i + 1 + i * n] != 0.0 {
            let (e, ev) = exp_2x2(s(i, i), s(i, i + 1), s(i + 1, i), s(i + 1, i + 1));
            f[i + i * n] = e[0];
            f[i + 1 + i * n] = e[1];
            f[i + (i + 1) * n] = e[2];
            f[i + 1 + (i + 1) * n] = e[3];
            for (re, im) in ev {
                lmax = lmax.max(re * re + im * im);
            }
            blocks.push(Block { i0: i, p: 2, ev });
            i += 2;
        } else {
            let a = s(i, i);
            f[i + i * n] = a.exp();
            lmax = lmax.max(a * a);
            blocks.push(Block {
                i0: i,
                p: 1,
                ev: [(a, 0.0); 2],
            });
            i += 1;
        }
    }
    let blk = |k: usize| blocks[k];
    let nb = blocks.len();
    // squared distances against (PARLETT_SEP max |λ|)² (`lmax` holds max |λ|²)
    let sep2 = PARLETT_SEP * PARLETT_SEP * lmax;
    for jb in 0..nb {
        let y = blk(jb);
        for ib in 0..jb {
            let x = blk(ib);
            for &(xr, xi) in &x.ev[..x.p] {
                for &(yr, yi) in &y.ev[..y.p] {
                    let (dr, di) = (xr - yr, xi - yi);
                    let d2 = dr * dr + di * di;
                    if !(d2 >= sep2 && d2 > 0.0) {
                        return false;
                    }
                }
            }
        }
    }
    // the off-diagonal blocks, column of blocks by column, bottom up
    for jb in 1..nb {
        let y = blk(jb);
        for ib in (0..jb).rev() {
            let x = blk(ib);
            let ok = match (x.p, y.p) {
                (1, 1) => pair::<1, 1>(n, st, f, x.i0, y.i0),
                (1, _) => pair::<1, 2>(n, st, f, x.i0, y.i0),
                (_, 1) => pair::<2, 1>(n, st, f, x.i0, y.i0),
                _ => pair::<2, 2>(n, st, f, x.i0, y.i0),
            };
            if !ok {
                return false;
            }
        }
    }
    f[..n * n].iter().all(|v| v.is_finite())
}

/// The block `F_ij` (rows `i0..i0 + P`, columns `j0..j0 + Q`) of the recurrence, from the
/// blocks of `F` already computed: `C = F_ii S_ij − S_ij F_jj + Σ_{i<k<j} (F_ik S_kj − S_ik F_kj)`,
/// then `S_ii X − X S_jj = C` (unknowns `X(rr, cc)` at `rr + cc·P`; Kronecker row `(rr, cc)`,
/// column `(r2, c2)`: `[cc = c2] S_ii(rr, r2) − [rr = r2] S_jj(c2, cc)`). False if that system
/// is singular to working precision.
#[inline(always)]
fn pair<const P: usize, const Q: usize>(
    n: usize,
    st: &[f64],
    f: &mut [f64],
    i0: usize,
    j0: usize,
) -> bool {
    let s = |i: usize, j: usize| st[i + j * n];
    let mut cm = [[0.0f64; 2]; 2];
    for (rr, crow) in cm.iter_mut().enumerate().take(P) {
        for (cc, cv) in crow.iter_mut().enumerate().take(Q) {
            let (r, c) = (i0 + rr, j0 + cc);
            let mut acc = 0.0;
            for l in i0..i0 + P {
                acc += f[r + l * n] * s(l, c);
            }
            for l in j0..j0 + Q {
                acc -= s(r, l) * f[l + c * n];
            }
            for l in i0 + P..j0 {
                acc += f[r + l * n] * s(l, c) - s(r, l) * f[l + c * n];
            }
            *cv = acc;
        }
    }
    if P == 1 && Q == 1 {
        // s_ii x − x s_jj = c (s_ii ≠ s_jj: the separation test)
        f[i0 + j0 * n] = cm[0][0] / (s(i0, i0) - s(j0, j0));
        return true;
    }
    let mut k = [[0.0f64; 4]; 4];
    let mut rhs = [0.0f64; 4];
    let mut scale: f64 = 0.0;
    for cc in 0..Q {
        for rr in 0..P {
            let row = rr + cc * P;
            rhs[row] = cm[rr][cc];
            for c2 in 0..Q {
                for r2 in 0..P {
                    let mut v = 0.0;
                    if cc == c2 {
                        v += s(i0 + rr, i0 + r2);
                    }
                    if rr == r2 {
                        v -= s(j0 + c2, j0 + cc);
                    }
                    k[row][r2 + c2 * P] = v;
                    scale = scale.max(v.abs());
                }
            }
        }
    }
    let Some(sol) = small_solve(P * Q, &mut k, &mut rhs, f64::EPSILON * scale) else {
        return false;
    };
    for cc in 0..Q {
        for rr in 0..P {
            f[i0 + rr + (j0 + cc) * n] = sol[rr + cc * P];
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use ballast_linalg::{hessenberg, hessenberg_scratch, schur_hqr};
    use nalgebra::DMatrix;

    fn random(n: usize, seed: &mut u64) -> Vec<f64> {
        ballast_testkit::uniform(n * n, seed)
    }

    /// Real Schur form `(T, U)` of `a`.
    fn schur(n: usize, a: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let (mut h, mut z) = (a.to_vec(), vec![0.0; n * n]);
        let mut v = vec![0.0; hessenberg_scratch(n)];
        let mut w = vec![0.0; hessenberg_scratch(n)];
        hessenberg(n, &mut h, Some(&mut z), &mut v, &mut w);
        let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
        assert!(schur_hqr(n, &mut h, Some(&mut z), &mut wr, &mut wi));
        (h, z)
    }

    /// `(U e^{Tτ} Uᵀ by the recurrence, nalgebra's e^{Mτ} (scaling and squaring, Higham 2005),
    /// whether the recurrence ran)`.
    fn both(
        n: usize,
        m: &[f64],
        t: &[f64],
        u: &[f64],
        tau: f64,
    ) -> (DMatrix<f64>, DMatrix<f64>, bool) {
        let mut f = vec![0.0; n * n];
        let ran = super::expm_schur(n, t, tau, &mut f, &mut vec![0.0; n * n], &mut Vec::new());
        let (u, f) = (
            DMatrix::from_column_slice(n, n, u),
            DMatrix::from_column_slice(n, n, &f),
        );
        let got = &u * f * u.transpose();
        let want = (DMatrix::from_column_slice(n, n, m) * tau).exp();
        (got, want, ran)
    }

    /// Against nalgebra's scaling and squaring (Padé 13, Higham 2005) on random stable and unstable
    /// matrices, τ from 0 to 10 (‖e^{Mτ}‖ from 1 down to 1e-30 and up to 1e9). Tolerance
    /// 1e-11 relative (Frobenius): both are accurate to about `cond(exp) · n eps`, and these
    /// random spectra are well apart (the recurrence ran on every case, asserted).
    #[test]
    fn matches_scaling_and_squaring() {
        let mut seed = 11u64;
        for &n in &[1usize, 2, 3, 5, 6, 8, 12] {
            for shift in [0.0, -3.0] {
                let mut m = random(n, &mut seed);
                for i in 0..n {
                    m[i + i * n] += shift;
                }
                let (t, u) = schur(n, &m);
                for tau in [0.0, 1e-3, 0.1, 1.0, 10.0] {
                    let (got, want, ran) = both(n, &m, &t, &u, tau);
                    assert!(ran, "n = {n}, τ = {tau}: refused");
                    let err = (&got - &want).norm() / want.norm();
                    assert!(err < 1e-11, "n = {n}, shift {shift}, τ = {tau}: {err:e}");
                }
            }
        }
    }

    /// 2 × 2 blocks with a real pair (the QR leaves such blocks unsplit): apart (δ ≥ 1/2, the
    /// difference quotient), close (δ < 1/2, `sinh δ / δ`), equal (`δ = 0`, a Jordan block), and
    /// two equal 1 × 1 blocks (refused).
    #[test]
    fn real_pairs_in_2x2_blocks() {
        let n = 3;
        let eye: Vec<f64> = (0..9).map(|k| if k % 4 == 0 { 1.0 } else { 0.0 }).collect();
        for (a, b, c, d) in [
            (-2.0, 3.0, 0.5, -4.0),
            (-2.0, 0.01, 0.02, -2.1),
            (-1.0, 1.0, -1.0, -3.0),
            (-1.0, 1.0, 0.0, -1.0),
        ] {
            // [[a, b, 0.3], [c, d, −0.2], [0, 0, −7]]
            let t = vec![a, c, 0.0, b, d, 0.0, 0.3, -0.2, -7.0];
            for tau in [0.01, 1.0, 5.0] {
                let (got, want, ran) = both(n, &t, &t, &eye, tau);
                // c = 0 makes the "block" two 1 × 1 blocks with equal eigenvalues: refused
                assert_eq!(ran, c != 0.0, "({a}, {b}, {c}, {d})");
                if ran {
                    let err = (&got - &want).norm() / want.norm();
                    assert!(err < 1e-12, "({a}, {b}, {c}, {d}), τ = {tau}: {err:e}");
                }
            }
        }
    }
}
