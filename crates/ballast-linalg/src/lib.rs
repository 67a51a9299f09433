//! Dense linear-algebra kernels for Ballast, on column-major `f64` slices (`a[i + j * ld]`),
//! written to make **no heap allocation** after setup: every kernel either needs no workspace or
//! takes it from the caller, sized by a `*_scratch(n)` function, or owns it in a workspace type
//! made once per shape ([`Eigenvalues`], [`ControllabilityTest`], [`Dopri`]). The only allocating items are
//! the scaling helpers of [`scaling`] (retry paths) and [`is_controllable`] (a convenience).
//!
//! | module | kernels |
//! |---|---|
//! | [`product`] | `C = βC + αAB` ([`gemm`]) and `C = βC + αAᵀB` ([`gemm_tn`]): register blocked, cache blocked with `op(A)` packed on the stack, AVX2/FMA at run time; [`mm`], [`mul`] (`DMatrix`, `op(A) = A, Aᵀ`), transpose, symmetrize, Frobenius norm |
//! | [`lu`] | `PA = LU` with partial pivoting (blocked, panels of [`lu::NB`] columns), solves with `A` and `Aᵀ` for many right-hand sides (blocked triangular solves, updates by [`gemm`]) |
//! | [`lu_small`] | the same factors and solutions bit for bit in fixed-size code for n ≤ 8 ([`lu_factor_small`], [`lu_solve_small`]) |
//! | [`cholesky`](mod@cholesky) | `A = LLᵀ` (lower), triangular solves |
//! | [`right_solve`] | `X ← X W⁻¹` for a small SPD `W = LLᵀ` ([`spd_right_solve`] factors first; [`chol_right_solve`]), rows in SIMD lanes |
//! | [`schur`] | Householder Hessenberg `H = QᵀAQ`, Francis double-shift QR to the real Schur form `T = ZᵀAZ`, [`Eigenvalues`] (balancing + both) |
//! | [`controllability`] | staircase rank of `[B, AB, …]` ([`ControllabilityTest`]) |
//! | [`dd`] | double-double: TwoSum, FMA products, compensated products and gain refinement |
//! | [`scaling`] | power-of-two diagonal scalings of Riccati-type data and solutions |
//! | [`ode`] | Dormand–Prince 5(4) with adaptive steps on a slice state ([`Dopri`], the workspace's one tableau) |
//!
//! Kernels check slice lengths with assertions: a panic here is a caller's programming error,
//! never the result of user data (callers validate shapes and finiteness first).
//!
//! ```
//! use ballast_linalg::{gemm, lu_factor, lu_solve};
//! let a = [4.0, 1.0, 2.0, 3.0]; // [[4, 2], [1, 3]] column-major
//! let mut lu = a;
//! let mut piv = [0usize; 2];
//! assert!(lu_factor(2, &mut lu, &mut piv) > 0.0);
//! let mut x = [2.0, 1.0];
//! lu_solve(2, &lu, &piv, &mut x, 1);
//! let mut back = [0.0; 2];
//! gemm(2, 1, 2, 1.0, &a, 2, &x, 2, 0.0, &mut back, 2);
//! assert!((back[0] - 2.0).abs() < 1e-15 && (back[1] - 1.0).abs() < 1e-15);
//! ```
// `!(x < y)` is deliberate throughout: a NaN must fail every acceptance test.

pub mod cholesky;
pub mod controllability;
mod cpu;
pub mod dd;
pub mod lu;
pub mod lu_small;
pub mod ode;
pub mod product;
pub mod right_solve;
pub mod scaling;
pub mod schur;

pub use cholesky::{
    chol_lsolve, chol_ltsolve, chol_solve, cholesky, cholesky_checked, NotPositiveDefinite,
};
pub use controllability::{is_controllable, ControllabilityTest};
#[cfg(target_arch = "x86_64")]
pub use cpu::has_avx2_fma;
pub use dd::{dd_fma, dd_product, dd_refined_gain, two_sum};
pub use lu::{lu_factor, lu_scratch, lu_solve, lu_solve_t};
pub use lu_small::{lu_factor_small, lu_solve_small};
pub use ode::{Dopri, DopriError, DopriOptions};
pub use product::{
    add_symmetric, fro, fro_fast, gemm, gemm_tn, mm, mul, set_identity, symmetrize, transpose,
};
pub use right_solve::{chol_right_solve, spd_right_solve};
pub use scaling::{balance_scaling, scale_problem, solution_scaling, unscale_solution};
pub use schur::{hessenberg, hessenberg_scratch, schur_hqr, Eigenvalues};

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn rnd(n: usize, m: usize, seed: &mut u64) -> DMatrix<f64> {
        DMatrix::from_fn(n, m, |_, _| {
            *seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
    }

    #[test]
    fn gemm_matches_nalgebra() {
        let mut seed = 7;
        for &(m, n, k) in &[(1, 1, 1), (6, 6, 6), (9, 5, 13), (17, 23, 4), (30, 30, 30)] {
            let a = rnd(m, k, &mut seed);
            let b = rnd(k, n, &mut seed);
            let mut c = rnd(m, n, &mut seed);
            let expect = &a * &b * 2.0 + &c * 0.5;
            gemm(
                m,
                n,
                k,
                2.0,
                a.as_slice(),
                m,
                b.as_slice(),
                k,
                0.5,
                c.as_mut_slice(),
                m,
            );
            assert!((c - expect).norm() < 1e-12 * (m * n * k) as f64);
        }
    }

    #[test]
    fn blocked_lu_and_products_match_nalgebra() {
        // sizes around the panel width and the packing limits (MC = 64, KC = 256)
        let mut seed = 19;
        for &(n, nrhs) in &[
            (1usize, 1usize),
            (5, 10),
            (31, 3),
            (32, 64),
            (33, 7),
            (65, 130),
            (97, 5),
            (130, 260),
        ] {
            let mut a = rnd(n, n, &mut seed);
            for i in 0..n {
                a[(i, i)] += 2.0; // keep the condition number modest
            }
            let b = rnd(n, nrhs, &mut seed);
            let mut lu = a.clone();
            let mut piv = vec![0; n];
            assert!(lu_factor(n, lu.as_mut_slice(), &mut piv) > 0.0);
            let mut x = b.clone();
            lu_solve(n, lu.as_slice(), &piv, x.as_mut_slice(), nrhs);
            // backward-stable solve: residual at rounding level of ‖A‖‖X‖
            let tol = 1e-13 * (n as f64) * a.norm() * x.norm().max(1.0);
            assert!((&a * &x - &b).norm() < tol, "n={n} nrhs={nrhs}");
            let mut y = b.clone();
            lu_solve_t(n, lu.as_slice(), &piv, y.as_mut_slice(), nrhs);
            assert!(
                (a.transpose() * &y - &b).norm() < tol,
                "t: n={n} nrhs={nrhs}"
            );
        }
        for &(m, n, k) in &[
            (65, 9, 300),
            (130, 70, 40),
            (7, 5, 513),
            (64, 4, 256),
            (3, 200, 2),
        ] {
            let a = rnd(m, k, &mut seed);
            let at = a.transpose();
            let b = rnd(k, n, &mut seed);
            let c0 = rnd(m, n, &mut seed);
            let expect = &a * &b * -1.5 + &c0 * 0.25;
            let tol = 1e-13 * (m * n * k) as f64;
            let mut c = c0.clone();
            gemm(
                m,
                n,
                k,
                -1.5,
                a.as_slice(),
                m,
                b.as_slice(),
                k,
                0.25,
                c.as_mut_slice(),
                m,
            );
            assert!((&c - &expect).norm() < tol, "gemm {m}x{n}x{k}");
            let mut c = c0.clone();
            gemm_tn(
                m,
                n,
                k,
                -1.5,
                at.as_slice(),
                k,
                b.as_slice(),
                k,
                0.25,
                c.as_mut_slice(),
                m,
            );
            assert!((&c - &expect).norm() < tol, "gemm_tn {m}x{n}x{k}");
        }
    }

    #[test]
    fn lu_solves() {
        let mut seed = 3;
        let n = 11;
        let a = rnd(n, n, &mut seed);
        let b = rnd(n, 3, &mut seed);
        let mut lu = a.clone();
        let mut piv = vec![0; n];
        assert!(lu_factor(n, lu.as_mut_slice(), &mut piv) > 0.0);
        let mut x = b.clone();
        lu_solve(n, lu.as_slice(), &piv, x.as_mut_slice(), 3);
        assert!((&a * &x - &b).norm() < 1e-12);
    }

    #[test]
    fn fro_fast_path_and_extreme_scales() {
        // the fast sum of squares and the scaled fallback agree to rounding; entries near the
        // overflow and underflow thresholds (where the squares leave the range) are exact
        let mut seed = 5;
        for &len in &[1usize, 3, 4, 7, 196] {
            let a = rnd(len, 1, &mut seed);
            let f = fro_fast(a.as_slice());
            assert!((f - a.norm()).abs() <= 4.0 * f64::EPSILON * f, "len={len}");
            assert!(
                (f - fro(a.as_slice())).abs() <= 4.0 * f64::EPSILON * f,
                "len={len}"
            );
            for &scale in &[1e-300, 1e-160, 1e160, 1e300] {
                let b = &a * scale;
                let fb = fro_fast(b.as_slice());
                assert!(
                    (fb / scale - f).abs() <= 8.0 * f64::EPSILON * f,
                    "len={len} {scale:e}"
                );
            }
        }
        assert_eq!(fro_fast(&[0.0; 5]), 0.0);
        assert_eq!(fro_fast(&[3.0, 4.0]), 5.0);
        assert!(fro_fast(&[1.0, f64::NAN]).is_nan());
        assert_eq!(fro_fast(&[1.0, f64::INFINITY]), f64::INFINITY);
    }

    #[test]
    fn schur_decomposes() {
        let mut seed = 11;
        for &n in &[1usize, 2, 3, 6, 14, 40] {
            let a = rnd(n, n, &mut seed);
            let mut t = a.clone();
            let mut q = DMatrix::zeros(n, n);
            let (mut v, mut w) = (vec![0.0; n], vec![0.0; n]);
            hessenberg(n, t.as_mut_slice(), Some(q.as_mut_slice()), &mut v, &mut w);
            let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
            assert!(schur_hqr(
                n,
                t.as_mut_slice(),
                Some(q.as_mut_slice()),
                &mut wr,
                &mut wi
            ));
            let back = &q * &t * q.transpose();
            assert!((back - &a).norm() < 1e-13 * n as f64, "n={n}");
            assert!((q.transpose() * &q - DMatrix::identity(n, n)).norm() < 1e-13 * n as f64);
            for i in 1..n {
                if t[(i, i - 1)] != 0.0 {
                    assert!(i < 2 || t[(i - 1, i - 2)] == 0.0);
                }
            }
            // eigenvalue sum = trace
            let tr: f64 = wr.iter().sum();
            assert!((tr - a.trace()).abs() < 1e-12 * n as f64);
        }
    }

    /// Seeded xorshift, deterministic.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    fn sorted(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
        v.sort_by(|a, b| {
            a.0.partial_cmp(&b.0)
                .unwrap()
                .then(a.1.partial_cmp(&b.1).unwrap())
        });
        v
    }

    #[test]
    fn eigenvalues_match_nalgebra_on_random_matrices() {
        // Reference: nalgebra's real Schur decomposition (independent implementation).
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for n in [1usize, 2, 3, 5, 6, 12, 14] {
            for _ in 0..20 {
                let a = DMatrix::from_fn(n, n, |_, _| rng.next() * 3.0);
                let mut e = Eigenvalues::new(n);
                assert!(e.compute(&a));
                let ours = sorted(
                    e.real()
                        .iter()
                        .copied()
                        .zip(e.imag().iter().copied())
                        .collect(),
                );
                let theirs = sorted(
                    a.clone()
                        .complex_eigenvalues()
                        .iter()
                        .map(|c| (c.re, c.im))
                        .collect(),
                );
                // Tolerance: well-separated random spectra of matrices with entries O(1); both
                // backward stable, so agreement to ~1e-8 (allowing for a mildly ill-conditioned pair).
                for (o, t) in ours.iter().zip(theirs.iter()) {
                    assert!(
                        (o.0 - t.0).abs() < 1e-8 && (o.1 - t.1).abs() < 1e-8,
                        "{o:?} vs {t:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn eigenvalues_of_badly_scaled_closed_loop() {
        // Companion-like block [[0, 1], [-1e8, -2e4]]: poles at -1e4 (double). Balancing needed.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1e8, -2e4]);
        let mut e = Eigenvalues::new(2);
        assert!(e.compute(&a));
        for (r, i) in e.real().iter().zip(e.imag()) {
            // A double root is perturbed by sqrt(eps)·|λ| ≈ 1.5e-4 in exact arithmetic terms.
            assert!((r + 1e4).abs() < 1.0 && i.abs() < 1.0, "{r} {i}");
        }
    }

    #[test]
    fn rank_test_detects_uncontrollable_pairs() {
        // Double integrator: controllable.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let mut c = ControllabilityTest::new(2);
        assert_eq!(c.rank(&a, &b), 2);
        // Input on the position only with A = 0 except a velocity decoupled: rank 1.
        let a2 = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 0.0, -1.0]);
        let b2 = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
        assert_eq!(c.rank(&a2, &b2), 1);
        // Zero input matrix.
        assert_eq!(c.rank(&a, &DMatrix::zeros(2, 1)), 0);
        // Two identical decoupled integrators driven by one input: rank 1 (PBH fails at 0).
        let a3 = DMatrix::zeros(2, 2);
        let b3 = DMatrix::from_row_slice(2, 1, &[1.0, 1.0]);
        assert_eq!(c.rank(&a3, &b3), 1);
    }

    #[test]
    fn mul_matches_nalgebra_products() {
        let mut rng = Rng(42);
        for (r, k, c) in [(1, 1, 1), (6, 6, 6), (14, 7, 14), (3, 8, 5)] {
            let a = DMatrix::from_fn(r, k, |_, _| rng.next());
            let at = a.transpose();
            let b = DMatrix::from_fn(k, c, |_, _| rng.next());
            let c0 = DMatrix::from_fn(r, c, |_, _| rng.next());
            let mut out = c0.clone();
            mul(&mut out, -0.5, &a, false, &b, 2.0);
            assert!((&out - (&a * &b * -0.5 + &c0 * 2.0)).amax() < 1e-13);
            let mut out = c0.clone();
            mul(&mut out, 1.5, &at, true, &b, 0.0);
            assert!((&out - &a * &b * 1.5).amax() < 1e-13);
        }
    }

    #[test]
    fn small_cholesky_solves() {
        let a = DMatrix::from_row_slice(2, 2, &[4.0, 2.0, 2.0, 3.0]);
        let mut l = a.clone();
        assert!(cholesky(2, l.as_mut_slice(), 0.0));
        let mut b = DMatrix::from_row_slice(2, 1, &[1.0, 2.0]);
        chol_solve(2, l.as_slice(), b.as_mut_slice(), 1);
        let r = &a * &b - DMatrix::from_row_slice(2, 1, &[1.0, 2.0]);
        assert!(r.norm() < 1e-14);
        let mut bad = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky(2, bad.as_mut_slice(), 0.0));
    }
}
