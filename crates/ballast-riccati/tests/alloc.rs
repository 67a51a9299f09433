//! Repeated solves of a fixed shape make no heap allocation (counting global allocator).
use ballast_riccati::*;
use ballast_testkit::{allocations as allocs, CountingAllocator};
use nalgebra::DMatrix;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn count<F: FnMut()>(mut f: F) -> usize {
    let before = allocs();
    f();
    allocs() - before
}

#[allow(clippy::type_complexity)]
/// Deterministic test system: a lightly damped chain (n states, m inputs), stabilizable.
fn system(
    n: usize,
    m: usize,
) -> (
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
) {
    let a = DMatrix::from_fn(n, n, |i, j| {
        if j == i + 1 {
            1.0
        } else if i == j {
            0.1 * (i as f64) - 0.3
        } else if i == n - 1 {
            -0.2 * (j as f64 + 1.0) / n as f64
        } else {
            0.0
        }
    });
    let b = DMatrix::from_fn(n, m, |i, j| {
        if i == n - 1 - j {
            1.0
        } else {
            0.05 * (i + j) as f64
        }
    });
    let q = DMatrix::identity(n, n);
    let r = DMatrix::identity(m, m) * 0.5;
    let s = DMatrix::from_fn(n, m, |i, j| 0.01 * ((i + 2 * j) % 3) as f64);
    (a, b, q, r, s)
}

#[test]
fn fixed_shape_solves_do_not_allocate() {
    // (40, 20): the doubling's 80 x 80 products and LU take the blocked kernels and faer's
    // matmul (m·n·k ≥ FAER_MIN_FLOPS), which must not allocate either
    for &(n, m) in &[(6usize, 3usize), (12, 6), (14, 2), (40, 20)] {
        let (a, b, q, r, s) = system(n, m);
        let ad = &a * 0.2;
        let f = DMatrix::identity(n, n) * 2.0;

        let mut c = Care::new(n, m);
        c.solve(&a, &b, &q, &r, Some(&s)).unwrap();
        let x0 = c.solve(&a, &b, &q, &r, Some(&s)).unwrap().x.clone();
        let a2 = &a * 1.01;
        assert_eq!(
            count(|| {
                c.solve(&a, &b, &q, &r, Some(&s)).unwrap();
            }),
            0,
            "care n={n}"
        );
        assert_eq!(
            count(|| {
                c.solve_warm(&a2, &b, &q, &r, Some(&s), &x0).unwrap();
            }),
            0,
            "care warm n={n}"
        );
        c.set_weights(&q, &r, Some(&s)).unwrap();
        assert_eq!(
            count(|| {
                c.solve_ab(&a, &b).unwrap();
                c.solve_warm_ab(&a2, &b, &x0).unwrap();
            }),
            0,
            "care with fixed weights n={n}"
        );

        let mut d = Dare::new(n, m);
        d.solve(&ad, &b, &q, &r, Some(&s)).unwrap();
        assert_eq!(
            count(|| {
                d.solve(&ad, &b, &q, &r, Some(&s)).unwrap();
            }),
            0,
            "dare n={n}"
        );
        // warm DARE: from the previous solution at perturbed data, with the anchor refactored
        // per solve (default) and kept across solves
        let xd = d.solve(&ad, &b, &q, &r, Some(&s)).unwrap().x.clone();
        let ad2 = &ad * 1.001;
        d.solve_warm(&ad2, &b, &q, &r, Some(&s), &xd).unwrap();
        assert_eq!(
            count(|| {
                d.solve_warm(&ad2, &b, &q, &r, Some(&s), &xd).unwrap();
                d.set_closed_loop_eigenvalues(false);
                d.solve_warm(&ad, &b, &q, &r, Some(&s), &xd).unwrap();
                d.solve_warm(&ad2, &b, &q, &r, Some(&s), &xd).unwrap();
                d.set_closed_loop_eigenvalues(true);
            }),
            0,
            "dare warm n={n}"
        );
        assert!(d.last_solve_warm(), "dare warm n={n}: warm path not taken");

        let mut l = Lyap::new(n);
        let stable = &a - DMatrix::identity(n, n) * 3.0;
        l.solve(&stable, &q).unwrap();
        assert_eq!(
            count(|| {
                l.solve(&stable, &q).unwrap();
            }),
            0,
            "lyap n={n}"
        );
        let mut dl = Dlyap::new(n);
        dl.solve(&ad, &q).unwrap();
        assert_eq!(
            count(|| {
                dl.solve(&ad, &q).unwrap();
            }),
            0,
            "dlyap n={n}"
        );

        let mut e = Expm::new(n);
        e.compute(&a).unwrap();
        assert_eq!(
            count(|| {
                e.compute(&a).unwrap();
            }),
            0,
            "expm n={n}"
        );
        let mut z = Zoh::new(n, m);
        z.discretize(&a, &b, 0.01).unwrap();
        assert_eq!(
            count(|| {
                z.discretize(&a, &b, 0.01).unwrap();
            }),
            0,
            "zoh n={n}"
        );

        let mut fh = FiniteHorizonCare::new(n, m);
        fh.closed_form(&a, &b, &q, &r, Some(&s), &f, 1.5).unwrap();
        assert_eq!(
            count(|| {
                fh.closed_form(&a, &b, &q, &r, Some(&s), &f, 2.5).unwrap();
            }),
            0,
            "closed form n={n}"
        );
        fh.set_weights(&q, &r, Some(&s)).unwrap();
        fh.closed_form_warm(&a, &b, &f, 1.5).unwrap();
        let a2 = &a * 1.001;
        assert_eq!(
            count(|| {
                // warm from the previous solution, at perturbed data
                fh.closed_form_warm(&a2, &b, &f, 2.5).unwrap();
                fh.closed_form_warm(&a, &b, &f, 2.0).unwrap();
            }),
            0,
            "warm closed form n={n}"
        );
        fh.integrate(&a, &b, &q, &r, Some(&s), &f, 0.5, 1e-8)
            .unwrap();
        assert_eq!(
            count(|| {
                fh.integrate(&a, &b, &q, &r, Some(&s), &f, 0.5, 1e-8)
                    .unwrap();
            }),
            0,
            "integrate n={n}"
        );

        let mut sw = DiscreteRiccatiSweep::new(n, m, 20);
        sw.sweep_constant(&ad, &b, &q, &r, Some(&s), &f).unwrap();
        assert_eq!(
            count(|| {
                sw.sweep_constant(&ad, &b, &q, &r, Some(&s), &f).unwrap();
            }),
            0,
            "sweep n={n}"
        );
    }
}
