//! The DARE's warm path (`Dare::solve_warm`) against cold solves on sequences of slowly varying
//! `(A, B)`: a zero-order-hold discretised, linearised serial chain (the state-dependent
//! coefficient form `M(q) q̈ + D q̇ + K(q) q = u` of an arm with light distal links, sampled
//! along a joint trajectory), and the fall-backs. Tolerances: warm and cold both stop at the
//! rounding level of their residual (8 eps), and these problems are well conditioned (DARE
//! condition number < 1e4), so the two solutions differ by ≲ 1e-12 relative; 1e-10 is the
//! issue's bound.
use ballast_riccati::*;
use nalgebra::DMatrix;

/// `(A_d, B_d)` of the chain with `j` joints at joint angles `q`, sample time `dt`: inertia
/// `M = L Lᵀ` (`L_ik = s_i (1 + 0.3 cos(q_i − q_k)) / (1 + i − k)` for `k ≤ i`, link scales
/// `s_i = 10^(−i/(j−1))`: the distal links are 10x lighter, their modes faster), gravity
/// stiffness `K = diag(9.81 (j − i) sinc q_i)`, damping `D = 0.1 I`; continuous
/// `A = [[0, I], [−M⁻¹K, −M⁻¹D]]`, `B = [[0], [M⁻¹]]`.
fn chain(j: usize, q: &[f64], dt: f64, zoh: &mut Zoh) -> (DMatrix<f64>, DMatrix<f64>) {
    let scale = |i: usize| 10f64.powf(-(i as f64) / (j.max(2) - 1) as f64);
    let l = DMatrix::from_fn(j, j, |i, k| {
        if k <= i {
            scale(i) * (1.0 + 0.3 * (q[i] - q[k]).cos()) / (1.0 + (i - k) as f64)
        } else {
            0.0
        }
    });
    let m = &l * l.transpose();
    let minv = m.try_inverse().unwrap();
    let sinc = |x: f64| if x.abs() < 1e-8 { 1.0 } else { x.sin() / x };
    let k = DMatrix::from_fn(j, j, |i, c| {
        if i == c {
            9.81 * (j - i) as f64 * sinc(q[i])
        } else {
            0.0
        }
    });
    let n = 2 * j;
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, j);
    for i in 0..j {
        a[(i, j + i)] = 1.0;
    }
    let mk = -&minv * k;
    let md = -&minv * 0.1;
    for r in 0..j {
        for c in 0..j {
            a[(j + r, c)] = mk[(r, c)];
            a[(j + r, j + c)] = md[(r, c)];
            b[(j + r, c)] = minv[(r, c)];
        }
    }
    let (ad, bd) = zoh.discretize(&a, &b, dt).unwrap();
    (ad.clone(), bd.clone())
}

/// Joint angles at sample `k` of a smooth trajectory.
fn trajectory(j: usize, k: usize, dt: f64) -> Vec<f64> {
    let t = k as f64 * dt;
    (0..j)
        .map(|i| 0.6 * (0.7 * t + i as f64).sin() + 0.2 * i as f64)
        .collect()
}

struct Run {
    warm: usize,
    steps: usize,
    worst: f64,
    max_iterations: usize,
}

/// Warm solves along the trajectory, each from the previous warm result, against cold solves.
fn run(j: usize, steps: usize, eigenvalues: bool) -> Run {
    let n = 2 * j;
    let dt = 0.01;
    let mut zoh = Zoh::new(n, j);
    let q = DMatrix::from_fn(n, n, |i, c| {
        if i != c {
            0.0
        } else if i < j {
            10.0
        } else {
            0.01
        }
    });
    let r = DMatrix::identity(j, j);
    let s = DMatrix::from_fn(n, j, |i, c| if i == c { 1e-3 } else { 0.0 });
    let mut cold = Dare::new(n, j);
    let mut warm = Dare::new(n, j);
    warm.set_closed_loop_eigenvalues(eigenvalues);
    let (a, b) = chain(j, &trajectory(j, 0, dt), dt, &mut zoh);
    let mut x = cold.solve(&a, &b, &q, &r, Some(&s)).unwrap().x.clone();
    let mut out = Run {
        warm: 0,
        steps,
        worst: 0.0,
        max_iterations: 0,
    };
    for k in 1..=steps {
        let (a, b) = chain(j, &trajectory(j, k, dt), dt, &mut zoh);
        let c = cold.solve(&a, &b, &q, &r, Some(&s)).unwrap().clone();
        let w = warm
            .solve_warm(&a, &b, &q, &r, Some(&s), &x)
            .unwrap()
            .clone();
        assert!(!cold.last_solve_warm());
        if warm.last_solve_warm() {
            out.warm += 1;
            out.max_iterations = out.max_iterations.max(w.iterations);
        }
        let res_w = dare_rel_residual(&a, &b, &q, &r, Some(&s), &w.x);
        let res_c = dare_rel_residual(&a, &b, &q, &r, Some(&s), &c.x);
        assert!(
            res_w <= 1e-14 && res_c <= 1e-14,
            "j={j} k={k}: {res_w:e} {res_c:e}"
        );
        let d = (&w.x - &c.x).norm() / c.x.norm();
        out.worst = out.worst.max(d);
        assert!(d < 1e-10, "j={j} k={k}: rel diff {d:e}");
        let dg = (&w.gain - &c.gain).norm() / c.gain.norm();
        assert!(dg < 1e-10, "j={j} k={k}: gain rel diff {dg:e}");
        // the reported spectral radius is the anchor's on the certified warm path: with the
        // eigenvalues on, the closed loop at x0 (the previous sample's solution: one sample of
        // drift, 1e-7 here) or later, so within 1e-5 of the cold one; off, possibly several
        // samples old, it is only checked to be below one
        let rho_diff = (w.closed_loop_spectral_radius - c.closed_loop_spectral_radius).abs();
        assert!(
            !eigenvalues || rho_diff < 1e-5,
            "j={j} k={k}: rho {rho_diff:e}"
        );
        assert!(w.closed_loop_spectral_radius < 1.0);
        x = w.x;
    }
    out
}

/// Every step of the slowly varying sequence is solved on the warm path (counted) and agrees
/// with the cold solve (which takes 9-10 doubling steps and a Newton step; the warm path at most
/// 3 correction steps, printed).
#[test]
fn warm_sequence_of_discretised_chain_matches_cold() {
    for &(j, steps) in &[(3usize, 60usize), (7, 40), (12, 15)] {
        for eigenvalues in [true, false] {
            let r = run(j, steps, eigenvalues);
            println!(
                "chain j={j} eigenvalues={eigenvalues}: warm {}/{} max rel diff {:.1e} max iterations {}",
                r.warm, r.steps, r.worst, r.max_iterations
            );
            assert_eq!(r.warm, r.steps, "j={j}: warm path not taken on every step");
            // one correction on the previous anchor, a full Newton step, one simplified step
            assert!(
                r.max_iterations <= 3,
                "j={j}: {} corrections",
                r.max_iterations
            );
        }
    }
}

/// From a start that does not stabilize the closed loop (zero, with an unstable A), from a
/// non-finite one and from one of the wrong size, the warm solve falls back to the cold path
/// (not counted as warm) and returns the cold solution.
#[test]
fn warm_falls_back_to_cold() {
    let a = DMatrix::from_row_slice(3, 3, &[1.1, 0.3, 0.0, 0.0, 0.9, 0.4, 0.2, -0.1, 1.05]);
    let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.2, 1.0]);
    let q = DMatrix::identity(3, 3);
    let r = DMatrix::identity(1, 1);
    let mut d = Dare::new(3, 1);
    let cold = d.solve(&a, &b, &q, &r, None).unwrap().clone();
    let mut bad = DMatrix::zeros(3, 3);
    for x0 in [DMatrix::zeros(3, 3), DMatrix::zeros(2, 2), {
        bad[(1, 1)] = f64::NAN;
        bad.clone()
    }] {
        let w = d.solve_warm(&a, &b, &q, &r, None, &x0).unwrap().clone();
        assert!(!d.last_solve_warm());
        assert!((&w.x - &cold.x).norm() < 1e-13 * cold.x.norm());
        assert!(w.closed_loop_spectral_radius < 1.0);
    }
    // and from the solution itself it stays warm, with no correction step at all
    let w = d.solve_warm(&a, &b, &q, &r, None, &cold.x).unwrap().clone();
    assert!(d.last_solve_warm());
    assert!((&w.x - &cold.x).norm() < 1e-13 * cold.x.norm());
    // again, now with the previous solve's anchor kept: converged before any refactorization,
    // the solve factors its result's closed loop (eigenvalues on) and reports its spectral
    // radius, the cold one's to rounding; eigenvalues off, it keeps the anchor
    for eigenvalues in [true, false] {
        d.set_closed_loop_eigenvalues(eigenvalues);
        let w = d.solve_warm(&a, &b, &q, &r, None, &cold.x).unwrap().clone();
        assert!(d.last_solve_warm());
        assert_eq!(w.iterations, 0);
        assert!((&w.x - &cold.x).norm() < 1e-13 * cold.x.norm());
        let drho = (w.closed_loop_spectral_radius - cold.closed_loop_spectral_radius).abs();
        assert!(!eigenvalues || drho < 1e-12, "{drho:e}");
        assert!(w.closed_loop_spectral_radius < 1.0);
    }
}

/// A large jump of the data (the previous solution is a poor start, 30 % change of A) is still
/// solved to the cold result, on whichever path.
#[test]
fn warm_after_large_jump_meets_cold() {
    let mut zoh = Zoh::new(6, 3);
    let (a0, b0) = chain(3, &[0.0, 0.0, 0.0], 0.01, &mut zoh);
    let (a1, b1) = chain(3, &[1.2, -0.8, 0.9], 0.01, &mut zoh);
    let a1 = &a1 * 1.3;
    let q = DMatrix::identity(6, 6);
    let r = DMatrix::identity(3, 3);
    let mut d = Dare::new(6, 3);
    let x0 = d.solve(&a0, &b0, &q, &r, None).unwrap().x.clone();
    let c = d.solve(&a1, &b1, &q, &r, None).unwrap().clone();
    for eig in [true, false] {
        d.set_closed_loop_eigenvalues(eig);
        let w = d.solve_warm(&a1, &b1, &q, &r, None, &x0).unwrap().clone();
        assert!((&w.x - &c.x).norm() < 1e-10 * c.x.norm());
        assert!(dare_rel_residual(&a1, &b1, &q, &r, None, &w.x) <= 1e-14);
    }
}
