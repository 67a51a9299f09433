//! The symmetric Bartels–Stewart kernel: `Tᵀ Y + Y T = C` for symmetric `C` and upper
//! quasi-triangular `T` (1x1 and 2x2 diagonal blocks), only the blocks `(I, J)`, `J ≥ I`, solved
//! and mirrored. Entry `(r, c)` of block `(I, J)` satisfies
//! `(Tᵀ_II Y_IJ + Y_IJ T_JJ)(r, c) = C(r, c) − Σ_{k<I} T(k, r) Y(k, c) − Σ_{l<J} Y(r, l) T(l, c)`.
//! From n = [`LYAP_BLOCKED_MIN`] the matrix is cut into tiles of about [`NB`] rows and columns
//! (on diagonal-block boundaries): the sums over earlier rows and columns of a tile `(I, J)` are
//! two products, `C_IJ −= T_{<I,I}ᵀ Y_{<I,J} + Y_{I,<J} T_{<J,J}`, and only the sums inside the
//! tile are left to the recurrence (LAPACK `dtrsyl3`'s idea; the recurrence's dot products read
//! a column of `T` and of `Y` each, scalar, while the products run at matrix-product speed).
use super::small::{block_kron_fixed, block_size, solve_fixed};
use crate::RiccatiError;
use ballast_linalg::{gemm, gemm_tn};

/// Smallest n of the tiled kernel (below it, the one-tile recurrence; every caller with
/// n < 128 gets the results of before bit for bit).
pub(super) const LYAP_BLOCKED_MIN: usize = 128;
/// Tile size of the tiled kernel (a tile may be one row/column longer, not to split a 2x2
/// block).
pub(super) const NB: usize = 64;

/// Scratch length of [`quasi_lyap_sym`] (one tile).
pub(super) const fn lyap_sym_scratch(n: usize) -> usize {
    if n >= LYAP_BLOCKED_MIN {
        (NB + 1) * (NB + 1)
    } else {
        0
    }
}

/// Solve in place `Tᵀ Y + Y T = C` for symmetric `C` and upper quasi-triangular `T`; `c` is
/// overwritten with `Y`. From n = [`LYAP_BLOCKED_MIN`] by tiles (`w`: [`lyap_sym_scratch`]).
pub(super) fn quasi_lyap_sym(
    n: usize,
    t: &[f64],
    c: &mut [f64],
    tol: f64,
    w: &mut [f64],
) -> Result<(), RiccatiError> {
    if n < LYAP_BLOCKED_MIN {
        return ballast_linalg::small_n!(n, lyap_sym_tile, (n, t, c, tol, (0, n), (0, n)));
    }
    let mut i0 = 0;
    while i0 < n {
        let i1 = tile_end(n, t, i0);
        let mut j0 = i0;
        while j0 < n {
            let j1 = tile_end(n, t, j0);
            let (p, q) = (i1 - i0, j1 - j0);
            // w = C_IJ − T_{<I,I}ᵀ Y_{<I,J} − Y_{I,<J} T_{<J,J} (rows < i0 of Y: earlier tile
            // rows; columns < j0 of row block I: earlier tiles of this row, or mirrored)
            let w = &mut w[..p * q];
            for cc in 0..q {
                let col = (j0 + cc) * n;
                w[cc * p..(cc + 1) * p].copy_from_slice(&c[col + i0..col + i1]);
            }
            if i0 > 0 {
                gemm_tn(p, q, i0, -1.0, &t[i0 * n..], n, &c[j0 * n..], n, 1.0, w, p);
            }
            if j0 > 0 {
                gemm(p, q, j0, -1.0, &c[i0..], n, &t[j0 * n..], n, 1.0, w, p);
            }
            for cc in 0..q {
                let col = (j0 + cc) * n;
                c[col + i0..col + i1].copy_from_slice(&w[cc * p..(cc + 1) * p]);
            }
            lyap_sym_tile::<0>(n, t, c, tol, (i0, i1), (j0, j1))?;
            j0 = j1;
        }
        i0 = i1;
    }
    Ok(())
}

/// End of the tile starting at `start`: [`NB`] rows on, or one more not to split a 2x2 block.
fn tile_end(n: usize, t: &[f64], start: usize) -> usize {
    let mut e = start;
    while e < n && e < start + NB {
        e += block_size(n, t, e);
    }
    e
}

/// The recurrence of [`quasi_lyap_sym`] on the tile of rows `ib.0..ib.1` and columns
/// `jb.0..jb.1` (`jb.0 ≥ ib.0`, both ranges on diagonal-block boundaries): the blocks `(I, J)`,
/// `J ≥ I`, row by row, each mirrored at once, so every entry `Y(k, l)` the recurrence reads is
/// available in both triangles (column access only). The sums run over the tile only
/// (`ib.0 ≤ k < i0`, `jb.0 ≤ l < j0`): the rest of them is already subtracted from `C` (the
/// whole matrix as one tile: the plain recurrence). `N` > 0 is `n` known at compile time, `N`
/// = 0 any `n` (the same operations).
fn lyap_sym_tile<const N: usize>(
    n: usize,
    t: &[f64],
    c: &mut [f64],
    tol: f64,
    ib: (usize, usize),
    jb: (usize, usize),
) -> Result<(), RiccatiError> {
    let n = if N > 0 { N } else { n };
    let (t, c) = (&t[..n * n], &mut c[..n * n]);
    let mut i0 = ib.0;
    while i0 < ib.1 {
        let p = block_size(n, t, i0);
        let mut j0 = i0.max(jb.0);
        while j0 < jb.1 {
            let q = block_size(n, t, j0);
            let blocks = (ib.0, jb.0, i0, j0);
            match (p, q) {
                (1, 1) => block_pair::<1, 1>(n, t, c, tol, blocks)?,
                (1, _) => block_pair::<1, 2>(n, t, c, tol, blocks)?,
                (_, 1) => block_pair::<2, 1>(n, t, c, tol, blocks)?,
                _ => block_pair::<2, 2>(n, t, c, tol, blocks)?,
            }
            j0 += q;
        }
        i0 += p;
    }
    Ok(())
}

/// One block pair `(I, J)` of [`lyap_sym_tile`] (sizes `P`, `Q`; `blocks` = (tile row start,
/// tile column start, `i0`, `j0`)): the right-hand side, the small solve, `Y_IJ` and its
/// mirror written into `c`. The sums of all `P·Q` entries run in one loop over `k` (each
/// entry's own sum in the order of before, from `−0.0` as `Iterator::sum`: bit for bit the
/// per-entry dot products), so the columns of `T` and `Y` are read once per pair.
#[inline(always)]
fn block_pair<const P: usize, const Q: usize>(
    n: usize,
    t: &[f64],
    c: &mut [f64],
    tol: f64,
    blocks: (usize, usize, usize, usize),
) -> Result<(), RiccatiError> {
    let (ib0, jb0, i0, j0) = blocks;
    // s1(rr, cc) = Σ_{ib0 ≤ k < i0} T(k, i0+rr) Y(k, j0+cc)
    let l1 = i0 - ib0;
    let s1 = column_dots::<P, Q>(
        std::array::from_fn(|rr| &t[(i0 + rr) * n + ib0..][..l1]),
        std::array::from_fn(|cc| &c[(j0 + cc) * n + ib0..][..l1]),
    );
    // s2(rr, cc) = Σ_{jb0 ≤ l < j0} Y(l, i0+rr) T(l, j0+cc)  (Y symmetric)
    let l2 = j0 - jb0;
    let s2 = column_dots::<P, Q>(
        std::array::from_fn(|rr| &c[(i0 + rr) * n + jb0..][..l2]),
        std::array::from_fn(|cc| &t[(j0 + cc) * n + jb0..][..l2]),
    );
    let mut rhs = [0.0f64; 4];
    for cc in 0..Q {
        for rr in 0..P {
            let k = rr + cc * P;
            rhs[k] = c[i0 + rr + (j0 + cc) * n] - (s1[k] + s2[k]);
        }
    }
    let singular = || RiccatiError::SingularOperator {
        operator: "lyapunov",
        reason: format!(
            "eigenvalues at blocks {i0} and {j0} give a (numerically) singular operator \
             (λi + λj ≈ 0)"
        ),
    };
    if P == 1 && Q == 1 {
        // 1x1 block: (T(i,i) + T(j,j)) y = rhs (as `small_solve` with dim 1)
        let d = t[i0 + i0 * n] + t[j0 + j0 * n];
        if !(d.abs() > tol) {
            return Err(singular());
        }
        let v = rhs[0] / d;
        c[i0 + j0 * n] = v;
        c[j0 + i0 * n] = v;
        return Ok(());
    }
    let direct = if P == 2 && Q == 2 {
        // two 2x2 blocks: T_IIᵀ Y + Y T_JJ = rhs directly (well-conditioned case)
        let at = |r: usize, c: usize| t[i0 + c + (i0 + r) * n];
        let bt = |r: usize, c: usize| t[j0 + r + (j0 + c) * n];
        sylvester_2x2(
            [[at(0, 0), at(0, 1)], [at(1, 0), at(1, 1)]],
            [[bt(0, 0), bt(0, 1)], [bt(1, 0), bt(1, 1)]],
            [[rhs[0], rhs[2]], [rhs[1], rhs[3]]],
        )
        .map(|y| [y[0][0], y[1][0], y[0][1], y[1][1]])
    } else {
        None
    };
    let sol = match direct {
        Some(y) => y,
        None => {
            let mut kmat = block_kron_fixed::<P, Q>(n, t, i0, j0, false);
            // `small_solve` of dimension P·Q, inlined
            let sol = if P * Q == 2 {
                solve_fixed::<2>(&mut kmat, &mut rhs, tol)
            } else {
                solve_fixed::<4>(&mut kmat, &mut rhs, tol)
            };
            sol.ok_or_else(singular)?
        }
    };
    for cc in 0..Q {
        for rr in 0..P {
            let v = sol[rr + cc * P];
            c[i0 + rr + (j0 + cc) * n] = v;
            c[j0 + cc + (i0 + rr) * n] = v;
        }
    }
    Ok(())
}

/// `s(rr, cc) = Σ_k u_rr(k) v_cc(k)` for `P` columns `u` and `Q` columns `v` of one length, in
/// one loop over `k`; each sum from `−0.0` in the order of `k` (as `Iterator::sum`).
#[inline(always)]
fn column_dots<const P: usize, const Q: usize>(u: [&[f64]; P], v: [&[f64]; Q]) -> [f64; 4] {
    let mut s = [-0.0f64; 4];
    let len = u[0].len();
    for k in 0..len {
        for cc in 0..Q {
            for rr in 0..P {
                s[rr + cc * P] += u[rr][k] * v[cc][k];
            }
        }
    }
    s
}

/// `A Y + Y B = R` for 2x2 `A`, `B`, `R` (`[row][col]`) without the 4x4 Kronecker system:
/// with Cayley–Hamilton for `B` (`B² = tr(B) B − det(B) I`),
/// `(A² + tr(B) A + det(B) I) Y = A R + R adj(B)`, `adj(B) = tr(B) I − B`, a 2x2 system
/// `M Y = C` solved by the adjugate. `M = (A + μ₁I)(A + μ₂I)` (`μ` the eigenvalues of `B`)
/// is singular exactly when the Kronecker operator is, but its condition number can be up to
/// the square of it: `None` (use the pivoted Kronecker solve) unless `M` is well conditioned,
/// `‖M‖_F² ≤ 1e3 |det M|` (then the solve loses at most about three digits more than
/// rounding, and the Bartels–Stewart callers refine or iterate on residuals).
fn sylvester_2x2(a: [[f64; 2]; 2], b: [[f64; 2]; 2], r: [[f64; 2]; 2]) -> Option<[[f64; 2]; 2]> {
    let trb = b[0][0] + b[1][1];
    let detb = b[0][0] * b[1][1] - b[0][1] * b[1][0];
    let adjb = [[b[1][1], -b[0][1]], [-b[1][0], b[0][0]]];
    let mut m = [[0.0f64; 2]; 2];
    let mut c = [[0.0f64; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            m[i][j] = a[i][0] * a[0][j] + a[i][1] * a[1][j] + trb * a[i][j];
            c[i][j] =
                a[i][0] * r[0][j] + a[i][1] * r[1][j] + r[i][0] * adjb[0][j] + r[i][1] * adjb[1][j];
        }
        m[i][i] += detb;
    }
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let nm2 = m[0][0] * m[0][0] + m[0][1] * m[0][1] + m[1][0] * m[1][0] + m[1][1] * m[1][1];
    if !(nm2 <= 1e3 * det.abs()) || !nm2.is_finite() || !(nm2 > 0.0) {
        return None;
    }
    let inv = 1.0 / det;
    let mut y = [[0.0f64; 2]; 2];
    for j in 0..2 {
        y[0][j] = (m[1][1] * c[0][j] - m[0][1] * c[1][j]) * inv;
        y[1][j] = (m[0][0] * c[1][j] - m[1][0] * c[0][j]) * inv;
    }
    Some(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `A Y + Y B − R` for 2x2 matrices.
    fn sylvester_residual(
        a: [[f64; 2]; 2],
        b: [[f64; 2]; 2],
        r: [[f64; 2]; 2],
        y: [[f64; 2]; 2],
    ) -> f64 {
        let mut worst = 0.0f64;
        for i in 0..2 {
            for j in 0..2 {
                let v =
                    a[i][0] * y[0][j] + a[i][1] * y[1][j] + y[i][0] * b[0][j] + y[i][1] * b[1][j]
                        - r[i][j];
                worst = worst.max(v.abs());
            }
        }
        worst
    }

    #[test]
    fn direct_2x2_sylvester_matches_its_equation_or_declines() {
        // complex-pair blocks of very different scales (a multi-scale closed loop), similar
        // scales, and a nearly singular pair (λ + μ ≈ 0), where it must decline
        let cases = [
            (
                [[-1.0, 2.0], [-0.5, -1.0]],
                [[-3000.0, 5000.0], [-4000.0, -3000.0]],
            ),
            ([[-2.0, 1.5], [-3.0, -2.0]], [[-1.5, 0.7], [-2.0, -1.5]]),
        ];
        let r = [[0.3, -1.2], [0.8, 2.5]];
        for (a, b) in cases {
            let y = sylvester_2x2(a, b, r).expect("well conditioned");
            let scale = (a[0][0].abs() + b[0][0].abs())
                * y.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(sylvester_residual(a, b, r, y) <= 1e-12 * scale);
        }
        // B = −Aᵀ-like spectrum: λ + μ = 0 for a pair, the Kronecker operator is singular
        let a = [[-1.0, 2.0], [-0.5, -1.0]];
        let b = [[1.0, 2.0], [-0.5, 1.0]];
        assert!(sylvester_2x2(a, b, r).is_none());
    }

    /// The size-specialized recurrence (n = 3..=16 through `quasi_lyap_sym`) computes bit for
    /// bit what the any-size one does (complex-pair blocks at every third position).
    #[test]
    fn size_specialized_recurrence_is_bit_for_bit() {
        for n in [3usize, 4, 6, 7, 11, 16] {
            let t = quasi_triangular(n);
            let c: Vec<f64> = (0..n * n)
                .map(|k| ((k / n + k % n) as f64 * 0.3).cos() + ((k / n) * (k % n)) as f64 * 1e-3)
                .collect();
            let (mut y1, mut y2) = (c.clone(), c.clone());
            quasi_lyap_sym(n, t.as_slice(), &mut y1, 1e-300, &mut []).unwrap();
            lyap_sym_tile::<0>(n, t.as_slice(), &mut y2, 1e-300, (0, n), (0, n)).unwrap();
            assert!(
                y1.iter().zip(&y2).all(|(a, b)| a.to_bits() == b.to_bits()),
                "n={n}"
            );
        }
    }

    /// An upper quasi-triangular n x n test matrix: a 2x2 block (complex pair) at every third
    /// position and a dense, non-normal upper part.
    fn quasi_triangular(n: usize) -> nalgebra::DMatrix<f64> {
        let mut t = nalgebra::DMatrix::from_fn(n, n, |i, j| {
            if i < j {
                ((3 * i + 5 * j) as f64 * 0.71).sin() / (n as f64).sqrt()
            } else {
                0.0
            }
        });
        let mut i = 0;
        while i < n {
            let d = -1.0 - 0.5 * ((i as f64) * 0.37).cos();
            t[(i, i)] = d;
            if i % 3 == 0 && i + 1 < n {
                t[(i + 1, i + 1)] = d;
                t[(i, i + 1)] = 0.7;
                t[(i + 1, i)] = -0.4;
                i += 2;
            } else {
                i += 1;
            }
        }
        t
    }

    /// The tiled kernel (n ≥ 128; a quasi-triangular `T` with a 2x2 block (complex pair) at
    /// every third position, so blocks straddle the tile boundaries 64, 128, …, and a dense,
    /// non-normal upper part) agrees with the one-tile recurrence to rounding and solves its
    /// equation.
    #[test]
    fn tiled_kernel_matches_the_recurrence() {
        use nalgebra::DMatrix;
        for n in [128usize, 150, 203] {
            let t = quasi_triangular(n);
            assert_eq!(tile_end(n, t.as_slice(), 0), 65, "a 2x2 block straddles 64");
            let c = DMatrix::from_fn(n, n, |i, j| {
                ((i + j) as f64 * 0.3).cos() + (i * j) as f64 * 1e-3
            });
            let mut y1 = c.clone();
            let mut y2 = c.clone();
            let mut w = vec![0.0; lyap_sym_scratch(n)];
            quasi_lyap_sym(n, t.as_slice(), y1.as_mut_slice(), 1e-300, &mut w).unwrap();
            lyap_sym_tile::<0>(n, t.as_slice(), y2.as_mut_slice(), 1e-300, (0, n), (0, n)).unwrap();
            let d = (&y1 - &y2).norm() / y2.norm();
            assert!(d < 1e-13, "n={n}: {d:e}");
            let r = t.transpose() * &y1 + &y1 * &t - &c;
            let scale = 2.0 * t.norm() * y1.norm() + c.norm();
            assert!(r.norm() < 1e-14 * scale, "n={n}: {:e}", r.norm() / scale);
        }
    }
}
