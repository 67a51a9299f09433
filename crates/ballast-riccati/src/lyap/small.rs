//! Small dense pieces shared by the Schur-form kernels of `schur.rs` (Sylvester/Lyapunov) and
//! `stein.rs` (symmetric Stein): the size of a diagonal block of a quasi-triangular matrix, and
//! the Kronecker system of one pair of 1x1/2x2 blocks (dimension ≤ 4) solved by Gaussian
//! elimination with complete pivoting. Below both kernels.

/// Size (1 or 2) of the diagonal block of the quasi-triangular `t` (n x n, column-major)
/// starting at `i`.
#[inline]
pub(super) fn block_size(n: usize, t: &[f64], i: usize) -> usize {
    if i + 1 < n && t[i + 1 + i * n] != 0.0 {
        2
    } else {
        1
    }
}

/// The Kronecker matrix of the block pair `(I, J)` (`I` = rows `i.0..i.0 + i.1` of the
/// quasi-triangular `t`, `J` likewise, sizes ≤ 2): of `T_IIᵀ Y + Y T_JJ` (continuous) or
/// `T_IIᵀ Y T_JJ − Y` (`discrete`), unknowns `Y(rr, cc)` at index `rr + cc·p`.
pub(super) fn block_kron(
    n: usize,
    t: &[f64],
    i: (usize, usize),
    j: (usize, usize),
    discrete: bool,
) -> [[f64; 4]; 4] {
    let ((i0, p), (j0, q)) = (i, j);
    match (p, q) {
        (1, 1) => block_kron_fixed::<1, 1>(n, t, i0, j0, discrete),
        (1, _) => block_kron_fixed::<1, 2>(n, t, i0, j0, discrete),
        (_, 1) => block_kron_fixed::<2, 1>(n, t, i0, j0, discrete),
        _ => block_kron_fixed::<2, 2>(n, t, i0, j0, discrete),
    }
}

/// [`block_kron`] for block sizes `P`, `Q` (the loops unroll; the Stein kernel calls it
/// directly).
#[inline(always)]
pub(super) fn block_kron_fixed<const P: usize, const Q: usize>(
    n: usize,
    t: &[f64],
    i0: usize,
    j0: usize,
    discrete: bool,
) -> [[f64; 4]; 4] {
    let mut kmat = [[0.0f64; 4]; 4];
    for cc in 0..Q {
        for rr in 0..P {
            let row = rr + cc * P;
            for c2 in 0..Q {
                for r2 in 0..P {
                    let colk = r2 + c2 * P;
                    // T_II(r2, rr), T_JJ(c2, cc)
                    let tii = t[i0 + r2 + (i0 + rr) * n];
                    let tjj = t[j0 + c2 + (j0 + cc) * n];
                    kmat[row][colk] = if discrete {
                        tii * tjj - if row == colk { 1.0 } else { 0.0 }
                    } else {
                        (if cc == c2 { tii } else { 0.0 }) + if rr == r2 { tjj } else { 0.0 }
                    };
                }
            }
        }
    }
    kmat
}

/// Gaussian elimination with complete pivoting on a `dim x dim` system (dim ≤ 4).
#[inline]
pub(crate) fn small_solve(
    dim: usize,
    k: &mut [[f64; 4]; 4],
    b: &mut [f64; 4],
    tol: f64,
) -> Option<[f64; 4]> {
    // one instance per dimension: the loops unroll (the pivot searches are a third of a
    // Stein solve's instructions at n = 6 otherwise); the same operations in the same order
    match dim {
        1 => solve_fixed::<1>(k, b, tol),
        2 => solve_fixed::<2>(k, b, tol),
        3 => solve_fixed::<3>(k, b, tol),
        _ => solve_fixed::<4>(k, b, tol),
    }
}

/// [`small_solve`] for `dim = D` (callers with a compile-time size call it directly: inlined,
/// no dispatch).
#[inline(always)]
pub(super) fn solve_fixed<const D: usize>(
    k: &mut [[f64; 4]; 4],
    b: &mut [f64; 4],
    tol: f64,
) -> Option<[f64; 4]> {
    if D == 2 {
        return solve_2(k, b, tol);
    }
    let mut colperm = [0usize, 1, 2, 3];
    for s in 0..D {
        let (mut pi, mut pj, mut best) = (s, s, -1.0);
        for (i, row) in k.iter().enumerate().take(D).skip(s) {
            for (j, v) in row.iter().enumerate().take(D).skip(s) {
                if v.abs() > best {
                    best = v.abs();
                    pi = i;
                    pj = j;
                }
            }
        }
        if !(best > tol) {
            return None;
        }
        k.swap(s, pi);
        b.swap(s, pi);
        if pj != s {
            for row in k.iter_mut().take(D) {
                row.swap(s, pj);
            }
            colperm.swap(s, pj);
        }
        for i in (s + 1)..D {
            let f = k[i][s] / k[s][s];
            if f != 0.0 {
                for j in s..D {
                    k[i][j] -= f * k[s][j];
                }
                b[i] -= f * b[s];
            }
        }
    }
    let mut y = [0.0f64; 4];
    for s in (0..D).rev() {
        let mut v = b[s];
        for j in (s + 1)..D {
            v -= k[s][j] * y[j];
        }
        y[s] = v / k[s][s];
    }
    let mut x = [0.0f64; 4];
    for s in 0..D {
        x[colperm[s]] = y[s];
    }
    Some(x)
}

/// [`solve_fixed`] for `D = 2` on scalars: the same pivot (the first entry of largest
/// magnitude in row-major order), the same elimination and back substitution, without the
/// row and column swaps in memory (bit for bit the general elimination).
#[inline(always)]
fn solve_2(k: &[[f64; 4]; 4], b: &[f64; 4], tol: f64) -> Option<[f64; 4]> {
    let a = [[k[0][0], k[0][1]], [k[1][0], k[1][1]]];
    // the first entry of largest magnitude, row-major (a NaN never wins)
    let (mut at, mut best) = (0usize, -1.0);
    for (idx, v) in [a[0][0], a[0][1], a[1][0], a[1][1]].iter().enumerate() {
        if v.abs() > best {
            best = v.abs();
            at = idx;
        }
    }
    let (pi, pj) = (at >> 1, at & 1);
    if !(best > tol) {
        return None;
    }
    // the system after the swaps: m(r, c) = a(r ^ pi, c ^ pj), right-hand side likewise
    let (p00, p01) = (a[pi][pj], a[pi][pj ^ 1]);
    let (p10, p11) = (a[pi ^ 1][pj], a[pi ^ 1][pj ^ 1]);
    let (b0, mut b1) = (b[pi], b[pi ^ 1]);
    let mut q11 = p11;
    let f = p10 / p00;
    if f != 0.0 {
        q11 -= f * p01;
        b1 -= f * b0;
    }
    if !(q11.abs() > tol) {
        return None;
    }
    let y1 = b1 / q11;
    let y0 = (b0 - p01 * y1) / p00;
    let mut x = [0.0f64; 4];
    x[pj] = y0;
    x[pj ^ 1] = y1;
    Some(x)
}
