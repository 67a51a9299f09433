//! Symmetric Stein kernel in Schur coordinates: `Tᵀ Y T − Y = C` for upper quasi-triangular `T`
//! (1x1 and 2x2 diagonal blocks) and symmetric `C`, right-looking by diagonal blocks.
//!
//! With `T = [[T₁₁, T₁₂], [0, T₂₂]]` (`T₁₁` the leading 1x1 or 2x2 block) and `Y`, `C`
//! partitioned alike, the equation splits into
//! 1. `T₁₁ᵀ Y₁₁ T₁₁ − Y₁₁ = C₁₁` (a Kronecker system of size ≤ 4);
//! 2. `T₁₁ᵀ Y₁₂ T₂₂ − Y₁₂ = C₁₂ − T₁₁ᵀ U`, `U = Y₁₁ T₁₂`, solved block column by block column of
//!    `T₂₂`, accumulating `Z = Y₁₂ T₂₂`;
//! 3. `T₂₂ᵀ Y₂₂ T₂₂ − Y₂₂ = C₂₂ − T₁₂ᵀ(U + Z) − Zᵀ T₁₂` (a symmetric rank-2p update of the
//!    trailing block), the same problem one block smaller.
//!
//! Only the lower triangle of `C` is read and updated (the row block `C₁₂` is read as the column
//! block `C₂₁`), all inner loops run over contiguous memory, and each of the `n²/2` small
//! systems of size 1 (two real eigenvalues) is a division: about `n³/2` multiply-adds in total,
//! against `1.5 n³` strided ones for the general recurrence (`quasi_sylvester` in `schur.rs`),
//! which it replaces for the DARE's Newton steps, its Stein certificates and `Dlyap`.
use super::small::{block_kron_fixed, block_size, small_solve};
use crate::RiccatiError;

/// Scratch length of [`quasi_stein_sym`] for order `n`.
pub(super) const fn stein_scratch(n: usize) -> usize {
    8 * n
}

/// Solve `Tᵀ Y T − Y = C` in place for symmetric `C` (lower triangle read): on return `c` holds
/// the symmetric `Y` (both triangles). `tol` is the pivot threshold of the small systems (a
/// smaller pivot means `λᵢ λⱼ ≈ 1`: a singular operator). `scratch` has
/// [`stein_scratch`]`(n)` entries.
pub(super) fn quasi_stein_sym(
    n: usize,
    t: &[f64],
    c: &mut [f64],
    tol: f64,
    scratch: &mut [f64],
) -> Result<(), RiccatiError> {
    let tt = |i: usize, j: usize| t[i + j * n];
    let (t12, rest) = scratch[..8 * n].split_at_mut(2 * n);
    let (uz, rest) = rest.split_at_mut(2 * n);
    let (z, y12) = rest.split_at_mut(2 * n);
    let mut i0 = 0;
    while i0 < n {
        let p = block_size(n, t, i0);
        let i1 = i0 + p;
        let len = n - i1;
        // 1. Y₁₁
        let mut rhs = [0.0f64; 4];
        for cc in 0..p {
            for rr in 0..p {
                let (r, col) = (i0 + rr.max(cc), i0 + rr.min(cc));
                rhs[rr + cc * p] = c[r + col * n];
            }
        }
        let y11 = small_stein(t, n, i0, p, i0, p, &rhs, tol)?;
        let y11 = if p == 2 {
            let off = 0.5 * (y11[1] + y11[2]);
            [y11[0], off, off, y11[3]]
        } else {
            y11
        };
        for cc in 0..p {
            for rr in 0..p {
                c[i0 + rr + (i0 + cc) * n] = y11[rr + cc * p];
            }
        }
        if len == 0 {
            break;
        }
        // T₁₂ rows (contiguous copies) and U = Y₁₁ T₁₂
        for r in 0..p {
            for (jj, v) in t12[r * len..(r + 1) * len].iter_mut().enumerate() {
                *v = tt(i0 + r, i1 + jj);
            }
        }
        for r in 0..p {
            for jj in 0..len {
                let mut s = 0.0;
                for k in 0..p {
                    s += y11[r + k * p] * t12[k * len + jj];
                }
                uz[r * len + jj] = s;
            }
        }
        // 2. row block Y₁₂ by block columns J of T₂₂; rhs = C₁₂ − T₁₁ᵀ (U + Zpart)
        let mut j0 = i1;
        while j0 < n {
            let q = block_size(n, t, j0);
            let mut rhs = [0.0f64; 4];
            let mut acc = [0.0f64; 4]; // (U + Zpart)(r, J)
            for cc in 0..q {
                let col = j0 + cc;
                let tcol = &t[i1 + col * n..j0 + col * n];
                for r in 0..p {
                    let yr = &y12[r * len..r * len + (j0 - i1)];
                    let zp: f64 = yr.iter().zip(tcol).map(|(a, b)| a * b).sum();
                    acc[r + cc * p] = uz[r * len + (col - i1)] + zp;
                }
            }
            for cc in 0..q {
                for rr in 0..p {
                    let mut s = c[j0 + cc + (i0 + rr) * n];
                    for k in 0..p {
                        s -= tt(i0 + k, i0 + rr) * acc[k + cc * p];
                    }
                    rhs[rr + cc * p] = s;
                }
            }
            let y = small_stein(t, n, i0, p, j0, q, &rhs, tol)?;
            for cc in 0..q {
                for rr in 0..p {
                    let v = y[rr + cc * p];
                    y12[rr * len + (j0 + cc - i1)] = v;
                    c[j0 + cc + (i0 + rr) * n] = v;
                }
            }
            // Z(:, J) = Zpart(:, J) + Y₁₂(:, J) T_JJ  (stored as U + Z in uz)
            for cc in 0..q {
                for r in 0..p {
                    let mut s = acc[r + cc * p];
                    for c2 in 0..q {
                        s += y[r + c2 * p] * tt(j0 + c2, j0 + cc);
                    }
                    let jj = j0 + cc - i1;
                    z[r * len + jj] = s - uz[r * len + jj];
                    uz[r * len + jj] = s;
                }
            }
            j0 += q;
        }
        // 3. C₂₂ −= T₁₂ᵀ (U + Z) + Zᵀ T₁₂ (lower triangle)
        for jj in 0..len {
            let col = &mut c[i1 + (i1 + jj) * n..n + (i1 + jj) * n];
            for r in 0..p {
                let a = uz[r * len + jj];
                let b = t12[r * len + jj];
                let tr = &t12[r * len + jj..(r + 1) * len];
                let zr = &z[r * len + jj..(r + 1) * len];
                for ((ci, ti), zi) in col[jj..].iter_mut().zip(tr).zip(zr) {
                    *ci -= ti * a + zi * b;
                }
            }
        }
        i0 = i1;
    }
    // mirror the lower triangle
    for j in 0..n {
        for i in j + 1..n {
            c[j + i * n] = c[i + j * n];
        }
    }
    Ok(())
}

/// `T_IIᵀ Y T_JJ − Y = rhs` for the diagonal blocks at `i0` (size p) and `j0` (size q);
/// `rhs`/result column-major p x q. Two 1x1 blocks: a division; otherwise the Kronecker system
/// by Gaussian elimination with complete pivoting.
#[allow(clippy::too_many_arguments)]
#[inline]
fn small_stein(
    t: &[f64],
    n: usize,
    i0: usize,
    p: usize,
    j0: usize,
    q: usize,
    rhs: &[f64; 4],
    tol: f64,
) -> Result<[f64; 4], RiccatiError> {
    let tt = |i: usize, j: usize| t[i + j * n];
    if p == 1 && q == 1 {
        let d = tt(i0, i0) * tt(j0, j0) - 1.0;
        if !(d.abs() > tol) {
            return Err(singular(i0, j0));
        }
        return Ok([rhs[0] / d, 0.0, 0.0, 0.0]);
    }
    match (p, q) {
        (1, _) => kronecker::<1, 2>(t, n, i0, j0, rhs, tol),
        (_, 1) => kronecker::<2, 1>(t, n, i0, j0, rhs, tol),
        _ => kronecker::<2, 2>(t, n, i0, j0, rhs, tol),
    }
}

/// [`small_stein`] for block sizes `P`, `Q` (not both 1): the Kronecker matrix
/// `T_JJᵀ ⊗ T_IIᵀ − I` ([`block_kron_fixed`]), solved by [`small_solve`].
#[inline(always)]
fn kronecker<const P: usize, const Q: usize>(
    t: &[f64],
    n: usize,
    i0: usize,
    j0: usize,
    rhs: &[f64; 4],
    tol: f64,
) -> Result<[f64; 4], RiccatiError> {
    let mut k = block_kron_fixed::<P, Q>(n, t, i0, j0, true);
    let mut b = *rhs;
    small_solve(P * Q, &mut k, &mut b, tol).ok_or_else(|| singular(i0, j0))
}

fn singular(i0: usize, j0: usize) -> RiccatiError {
    RiccatiError::SingularOperator {
        operator: "stein",
        reason: format!(
            "eigenvalues at blocks {i0} and {j0} give a (numerically) singular operator \
             (λi λj ≈ 1)"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// Upper quasi-triangular T with 2x2 blocks (complex pairs) at the given starts, entries
    /// from a fixed pattern, eigenvalues inside the unit disc.
    fn quasi_t(n: usize, pairs: &[usize]) -> DMatrix<f64> {
        DMatrix::from_fn(n, n, |i, j| {
            if j > i {
                0.3 * ((3 * i + 5 * j) as f64 * 0.71).sin()
            } else if i == j {
                0.8 * ((i as f64) * 1.3).cos()
            } else if i == j + 1 && pairs.contains(&j) {
                -0.4
            } else {
                0.0
            }
        })
    }

    /// The kernel solves its equation to rounding (residual ≤ 1e-14 relative to
    /// ‖Tᵀ Y T‖ + ‖Y‖ + ‖C‖, these T have ‖T‖ ≈ 2 and well separated eigenvalue products) and
    /// returns a symmetric Y, on mixed 1x1/2x2 block structures (pairs first, last, adjacent)
    /// and sizes around the scratch layout.
    #[test]
    fn symmetric_stein_kernel_solves_its_equation() {
        for (n, pairs) in [
            (1usize, vec![]),
            (2, vec![0]),
            (3, vec![1]),
            (5, vec![0, 3]),
            (8, vec![2, 4, 6]),
            (13, vec![0, 5, 11]),
            (30, vec![3, 10, 12, 27]),
        ] {
            let t = quasi_t(n, &pairs);
            let c = DMatrix::from_fn(n, n, |i, j| 1.0 / (1.0 + i as f64 + j as f64) + 0.1);
            let mut y = c.clone();
            let mut scratch = vec![0.0; stein_scratch(n)];
            quasi_stein_sym(n, t.as_slice(), y.as_mut_slice(), 1e-14, &mut scratch).unwrap();
            let res = t.transpose() * &y * &t - &y - &c;
            let den = (t.transpose() * &y * &t).norm() + y.norm() + c.norm();
            assert!(res.norm() <= 1e-14 * den, "n={n}: {:e}", res.norm() / den);
            assert_eq!(y, y.transpose(), "n={n}");
        }
    }

    /// A product of eigenvalues equal to one (1x1 blocks 2 and 0.5) is a singular operator.
    #[test]
    fn singular_stein_detected() {
        let t = DMatrix::from_row_slice(2, 2, &[2.0, 0.3, 0.0, 0.5]);
        let mut y = DMatrix::<f64>::identity(2, 2);
        let mut scratch = vec![0.0; stein_scratch(2)];
        let e = quasi_stein_sym(2, t.as_slice(), y.as_mut_slice(), 1e-14, &mut scratch);
        assert_eq!(e.unwrap_err().category(), "singular_operator");
    }
}
