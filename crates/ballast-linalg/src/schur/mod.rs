//! Householder reduction to upper Hessenberg form and the Francis double-shift QR iteration to
//! a real Schur form `A = Z T Zᵀ` (quasi upper triangular `T`, 1×1 and 2×2 diagonal blocks),
//! plus [`Eigenvalues`], a workspace for the eigenvalues of a real matrix (balancing +
//! Hessenberg + QR). Scratch: [`hessenberg_scratch`]; no allocation.

use nalgebra::DMatrix;

/// `small_n!(n, f, (args))`: `f::<n>(args)` for `n` in 3..=16 (compiled for that size), else
/// `f::<0>(args)` (any size). Used by the small-n Schur form here and by the crates above for
/// their own per-size kernels (e.g. ballast-riccati's symmetric Lyapunov tile).
#[macro_export]
macro_rules! small_n {
    ($n:expr, $f:ident, $args:tt) => {
        $crate::small_n!(@ $n, $f, $args, 3 4 5 6 7 8 9 10 11 12 13 14 15 16)
    };
    (@ $n:expr, $f:ident, $args:tt, $($k:literal)*) => {
        match $n {
            $($k => $f::<$k> $args,)*
            _ => $f::<0> $args,
        }
    };
}

mod hessenberg;
mod qr;
mod small;
mod sweep;

pub use hessenberg::{hessenberg, hessenberg_scratch, HESS_BLOCKED_MIN, HESS_NB, HESS_NX};
pub use qr::schur_hqr;

/// Eigenvalues of a real square matrix without allocation after [`Eigenvalues::new`].
///
/// Method: diagonal balancing by powers of two (Parlett–Reinsch, exact), Householder reduction
/// to upper Hessenberg form ([`hessenberg`]), then the Francis double-shift QR iteration with
/// exceptional shifts ([`schur_hqr`], no Schur vectors). Cost ≈ 10 n³ flops.
#[derive(Clone, Debug)]
pub struct Eigenvalues {
    n: usize,
    h: Vec<f64>,
    /// `a u` of [`Eigenvalues::compute_similar`]
    au: Vec<f64>,
    /// `uᵀ` of [`Eigenvalues::compute_similar`]
    ut: Vec<f64>,
    v: Vec<f64>,
    w: Vec<f64>,
    wr: Vec<f64>,
    wi: Vec<f64>,
}

impl Eigenvalues {
    /// Workspace for n × n matrices.
    pub fn new(n: usize) -> Self {
        Eigenvalues {
            n,
            h: vec![0.0; n * n],
            au: vec![0.0; n * n],
            ut: vec![0.0; n * n],
            v: vec![0.0; hessenberg_scratch(n)],
            w: vec![0.0; hessenberg_scratch(n)],
            wr: vec![0.0; n],
            wi: vec![0.0; n],
        }
    }

    /// Size this workspace was made for.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Real parts of the last computed eigenvalues.
    pub fn real(&self) -> &[f64] {
        &self.wr
    }

    /// Imaginary parts of the last computed eigenvalues.
    pub fn imag(&self) -> &[f64] {
        &self.wi
    }

    /// Compute the eigenvalues of `a` (n × n). Returns false if `a` has the wrong shape, is not
    /// finite, or the QR iteration did not converge (the outputs are then unspecified).
    pub fn compute(&mut self, a: &DMatrix<f64>) -> bool {
        if a.nrows() != self.n || a.ncols() != self.n {
            return false;
        }
        self.compute_slice(a.as_slice())
    }

    /// [`Eigenvalues::compute`] on a column-major n × n slice.
    pub fn compute_slice(&mut self, a: &[f64]) -> bool {
        let n = self.n;
        if a.len() != n * n {
            return false;
        }
        if n == 0 {
            return true;
        }
        // copy and test: no early exit, so that it vectorizes
        let mut finite = true;
        for (h, &v) in self.h.iter_mut().zip(a) {
            *h = v;
            finite &= v.is_finite();
        }
        if !finite {
            return false;
        }
        balance(n, &mut self.h);
        hessenberg(n, &mut self.h, None, &mut self.v, &mut self.w);
        schur_hqr(n, &mut self.h, None, &mut self.wr, &mut self.wi)
    }

    /// The eigenvalues of `a` (column-major n × n) from the similar `uᵀ a u`, for an orthogonal
    /// `u` (column-major n × n). When `u` is a real Schur basis of a nearby matrix (e.g. of the
    /// CARE closed loop next to the closed loop of a finite-horizon gain), `uᵀ a u` is nearly
    /// quasi-triangular and the QR iteration starts next to its fixed point: fewer sweeps than
    /// [`Eigenvalues::compute_slice`]. Any orthogonal `u` gives the same eigenvalues, to the
    /// backward error of the two products (`O(eps ‖a‖)`, the order of the QR's own); a `u` far
    /// from orthogonal does not. No balancing: `uᵀ a u` has the norm of `a`, and balancing a
    /// nearly triangular matrix would scale its small lower part up. False as
    /// [`Eigenvalues::compute_slice`], or when `u` has the wrong length or is not finite.
    pub fn compute_similar(&mut self, a: &[f64], u: &[f64]) -> bool {
        let n = self.n;
        if a.len() != n * n || u.len() != n * n {
            return false;
        }
        if n == 0 {
            return true;
        }
        let mut finite = true;
        for (&x, &y) in a.iter().zip(u) {
            finite &= x.is_finite() & y.is_finite();
        }
        if !finite {
            return false;
        }
        crate::mm(n, 1.0, a, u, 0.0, &mut self.au);
        crate::transpose(n, n, u, &mut self.ut);
        crate::mm(n, 1.0, &self.ut, &self.au, 0.0, &mut self.h);
        hessenberg(n, &mut self.h, None, &mut self.v, &mut self.w);
        schur_hqr(n, &mut self.h, None, &mut self.wr, &mut self.wi)
    }

    /// Take eigenvalues computed elsewhere (e.g. from a real Schur form a solver already has),
    /// so that [`Eigenvalues::real`] / [`Eigenvalues::imag`] report them without recomputing.
    /// Returns false (and changes nothing) if the lengths are not n.
    pub fn set(&mut self, wr: &[f64], wi: &[f64]) -> bool {
        if wr.len() != self.n || wi.len() != self.n {
            return false;
        }
        self.wr.copy_from_slice(wr);
        self.wi.copy_from_slice(wi);
        true
    }
}

// Column-major, 1-based access into the n × n buffer.
macro_rules! at {
    ($h:ident, $n:expr, $i:expr, $j:expr) => {
        $h[($i - 1) + ($j - 1) * $n]
    };
}

/// Parlett–Reinsch balancing by powers of two, in place (a similarity, exact).
fn balance(n: usize, h: &mut [f64]) {
    small_n!(n, balance_impl, (n, h))
}

/// [`balance`]; `N` > 0 is `n` known at compile time, `N` = 0 any `n`.
fn balance_impl<const N: usize>(n: usize, h: &mut [f64]) {
    let n = if N > 0 { N } else { n };
    let h = &mut h[..n * n];
    const RADIX: f64 = 2.0;
    let sqrdx = RADIX * RADIX;
    for _sweep in 0..100 {
        let mut done = true;
        for i in 1..=n {
            let mut r = 0.0;
            let mut c = 0.0;
            for j in 1..=n {
                if j != i {
                    c += at!(h, n, j, i).abs();
                    r += at!(h, n, i, j).abs();
                }
            }
            if c != 0.0 && r != 0.0 {
                let mut g = r / RADIX;
                let mut f = 1.0;
                let s = c + r;
                while c < g {
                    f *= RADIX;
                    c *= sqrdx;
                }
                g = r * RADIX;
                while c > g {
                    f /= RADIX;
                    c /= sqrdx;
                }
                if (c + r) / f < 0.95 * s {
                    done = false;
                    let gi = 1.0 / f;
                    for j in 1..=n {
                        at!(h, n, i, j) *= gi;
                    }
                    for j in 1..=n {
                        at!(h, n, j, i) *= f;
                    }
                }
            }
        }
        if done {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random(n: usize, seed: &mut u64) -> Vec<f64> {
        ballast_testkit::uniform(n * n, seed)
    }

    /// Real Schur vectors of `a`.
    fn schur_vectors(n: usize, a: &[f64]) -> Vec<f64> {
        let (mut h, mut z) = (a.to_vec(), vec![0.0; n * n]);
        let (mut v, mut w) = (
            vec![0.0; hessenberg_scratch(n)],
            vec![0.0; hessenberg_scratch(n)],
        );
        hessenberg(n, &mut h, Some(&mut z), &mut v, &mut w);
        let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
        assert!(schur_hqr(n, &mut h, Some(&mut z), &mut wr, &mut wi));
        z
    }

    fn sorted(e: &Eigenvalues) -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = e
            .real()
            .iter()
            .copied()
            .zip(e.imag().iter().copied())
            .collect();
        v.sort_by(|x, y| x.partial_cmp(y).unwrap());
        v
    }

    /// The eigenvalues in a nearby Schur basis (the use: the closed loop of a finite-horizon
    /// gain in the basis of the steady-state one) and in an unrelated orthogonal basis equal the
    /// direct ones. Tolerance 1e-11 ‖A‖_max: both are backward stable (O(n eps ‖A‖)) and the
    /// eigenvalue condition numbers of these random matrices stay below ~1e3.
    #[test]
    fn similar_basis_gives_the_same_eigenvalues() {
        let mut seed = 7u64;
        for &n in &[2usize, 3, 6, 7, 12, 20] {
            let a = random(n, &mut seed);
            let e = random(n, &mut seed);
            let near: Vec<f64> = a.iter().zip(&e).map(|(x, y)| x + 1e-6 * y).collect();
            let far = schur_vectors(n, &random(n, &mut seed));
            let mut direct = Eigenvalues::new(n);
            assert!(direct.compute_slice(&a));
            let want = sorted(&direct);
            let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for u in [schur_vectors(n, &near), far] {
                let mut sim = Eigenvalues::new(n);
                assert!(sim.compute_similar(&a, &u), "n = {n}");
                for (g, w) in sorted(&sim).iter().zip(&want) {
                    assert!(
                        (g.0 - w.0).abs() <= 1e-11 * scale
                            && (g.1.abs() - w.1.abs()).abs() <= 1e-11 * scale,
                        "n = {n}: {g:?} vs {w:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn similar_refuses_bad_input() {
        let n = 4;
        let mut e = Eigenvalues::new(n);
        let a = vec![1.0; n * n];
        let mut u = vec![0.0; n * n];
        for i in 0..n {
            u[i + i * n] = 1.0;
        }
        assert!(e.compute_similar(&a, &u));
        assert!(!e.compute_similar(&a[..n * n - 1], &u));
        assert!(!e.compute_similar(&a, &u[..n]));
        let mut bad = u.clone();
        bad[3] = f64::NAN;
        assert!(!e.compute_similar(&a, &bad));
        let mut bad = a.clone();
        bad[5] = f64::INFINITY;
        assert!(!e.compute_similar(&bad, &u));
    }
}
