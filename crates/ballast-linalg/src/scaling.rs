//! Power-of-two diagonal scalings (exact in floating point) for badly scaled Riccati-type
//! problems: from an approximate solution, from a symplectic balancing of the data, and the
//! maps of the data and the solution. These allocate (`Vec`, `DMatrix`): retry paths only.

/// State scaling `dᵢ` = the power of two nearest to `|Xᵢᵢ|^(−½)` (1 where `Xᵢᵢ = 0`) from an
/// approximate Riccati solution X, so that `DXD` has a diagonal near one; `None` if X is not
/// finite or already balanced (spread of `d` below 16). Powers of two keep the scaling exact.
pub fn solution_scaling(x: &nalgebra::DMatrix<f64>) -> Option<Vec<f64>> {
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    let d: Vec<f64> = (0..x.nrows())
        .map(|i| {
            let xi = x[(i, i)].abs();
            if xi > 0.0 {
                (-0.5 * xi.log2()).round().clamp(-500.0, 500.0).exp2()
            } else {
                1.0
            }
        })
        .collect();
    let hi = d.iter().copied().fold(0.0, f64::max);
    let lo = d.iter().copied().fold(f64::INFINITY, f64::min);
    (hi / lo >= 16.0).then_some(d)
}

/// Data of the Riccati equation for the scaled state `D⁻¹x`, `D = diag(d)`:
/// `(D⁻¹AD, D⁻¹B, DQD, DS)`; its solution is `DXD` (CARE and DARE alike, R unchanged).
#[allow(clippy::type_complexity)]
pub fn scale_problem(
    d: &[f64],
    a: &nalgebra::DMatrix<f64>,
    b: &nalgebra::DMatrix<f64>,
    q: &nalgebra::DMatrix<f64>,
    s: Option<&nalgebra::DMatrix<f64>>,
) -> (
    nalgebra::DMatrix<f64>,
    nalgebra::DMatrix<f64>,
    nalgebra::DMatrix<f64>,
    Option<nalgebra::DMatrix<f64>>,
) {
    let n = d.len();
    (
        nalgebra::DMatrix::from_fn(n, n, |i, j| a[(i, j)] * d[j] / d[i]),
        nalgebra::DMatrix::from_fn(n, b.ncols(), |i, j| b[(i, j)] / d[i]),
        nalgebra::DMatrix::from_fn(n, n, |i, j| q[(i, j)] * d[i] * d[j]),
        s.map(|s| nalgebra::DMatrix::from_fn(n, s.ncols(), |i, j| s[(i, j)] * d[i])),
    )
}

/// `X = D⁻¹ Xs D⁻¹`: the solution of the original problem from that of [`scale_problem`]'s.
pub fn unscale_solution(d: &[f64], xs: &nalgebra::DMatrix<f64>, x: &mut nalgebra::DMatrix<f64>) {
    let n = d.len();
    for j in 0..n {
        for i in 0..n {
            x[(i, j)] = xs[(i, j)] / (d[i] * d[j]);
        }
    }
}

/// Diagonal state scaling that balances the Hamiltonian-like matrix `[[A, −G], [−Q, −Aᵀ]]`
/// under the symplectic similarity `diag(D, D⁻¹)` (Benner 2001; as LAPACK's `gebal` with radix
/// 2 on the pairs `(i, n + i)`): `dᵢ` is multiplied by the power of two `f` nearest
/// `√(rᵢ/cᵢ)`, `cᵢ` = `Σₖ≠ᵢ |A'ₖᵢ| + Σₖ |Q'ₖᵢ|` and `rᵢ` = `Σₖ≠ᵢ |A'ᵢₖ| + Σₖ |G'ᵢₖ|` of the
/// scaled data, while that lowers `cᵢ + rᵢ` by 5 % (at most 20 sweeps). `a`, `g`, `q` are
/// column-major n x n. `None` when the data are already balanced (spread of `d` below 16).
pub fn balance_scaling(n: usize, a: &[f64], g: &[f64], q: &[f64]) -> Option<Vec<f64>> {
    let mut d = vec![1.0f64; n];
    for _ in 0..20 {
        let mut changed = false;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for k in 0..n {
                if k != i {
                    c += a[k + i * n].abs() * d[i] / d[k];
                    r += a[i + k * n].abs() * d[k] / d[i];
                }
                c += q[k + i * n].abs() * d[k] * d[i];
                r += g[i + k * n].abs() / (d[i] * d[k]);
            }
            if !(c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite()) {
                continue;
            }
            let f = (0.5 * (r / c).log2()).round().clamp(-60.0, 60.0).exp2();
            if f != 1.0 && c * f + r / f < 0.95 * (c + r) {
                d[i] *= f;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let hi = d.iter().copied().fold(0.0, f64::max);
    let lo = d.iter().copied().fold(f64::INFINITY, f64::min);
    (hi / lo >= 16.0 && hi.is_finite() && lo > 0.0).then_some(d)
}
