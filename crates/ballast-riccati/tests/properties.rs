//! Property tests with a fixed seed: random stabilizable/detectable systems.
use ballast_riccati::*;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed};

fn config() -> Config {
    Config {
        cases: 40,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(0x5eed_2026),
        failure_persistence: None,
        ..Config::default()
    }
}

/// (n, m, entries): A, B, C (for Q = CᵀC + δI), D (R = DDᵀ + I) with entries in [-1, 1].
fn system() -> impl Strategy<Value = (usize, usize, Vec<f64>)> {
    (2usize..9, 1usize..4).prop_flat_map(|(n, m)| {
        let len = n * n + n * m + n * n + m * m + n * m;
        (
            Just(n),
            Just(m),
            proptest::collection::vec(-1.0f64..1.0, len),
        )
    })
}

#[allow(clippy::type_complexity)]
fn build(
    n: usize,
    m: usize,
    v: &[f64],
) -> (
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
) {
    let mut it = v.iter().copied();
    let mut take = |r: usize, c: usize| DMatrix::from_fn(r, c, |_, _| it.next().unwrap());
    let a = take(n, n) * 1.5;
    let b = take(n, m);
    let c = take(n, n);
    let d = take(m, m);
    let s = take(n, m) * 0.1;
    // Q = CᵀC + 0.1 I ≻ 0 (detectable); R = DDᵀ + I ≻ 0; small S keeps [[Q, S], [Sᵀ, R]] ⪰ 0
    let q = c.transpose() * &c + DMatrix::identity(n, n) * 0.1;
    let r = &d * d.transpose() + DMatrix::identity(m, m);
    (a, b, q, r, s)
}

fn min_sym_eig(x: &DMatrix<f64>) -> f64 {
    x.clone()
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
}

proptest! {
    #![proptest_config(config())]

    /// A random (A, B) with B of full column rank is controllable with probability one; Q ≻ 0.
    /// So the stabilizing CARE solution exists, is positive definite, and a backward-stable
    /// solver reaches a relative residual near n·eps; 1e-12 leaves a 100x margin.
    #[test]
    fn care_random(sys in system()) {
        let (n, m, v) = sys;
        let (a, b, q, r, s) = build(n, m, &v);
        prop_assume!(is_controllable(&a, &b));
        let sol = care(&a, &b, &q, &r, Some(&s)).unwrap();
        let res = care_rel_residual(&a, &b, &q, &r, Some(&s), &sol.x);
        prop_assert!(res < 1e-12, "residual {res}");
        prop_assert_eq!(&sol.x, &sol.x.transpose());
        prop_assert!(min_sym_eig(&sol.x) > -1e-12 * sol.x.norm());
        let acl = &a - &b * &sol.gain;
        let maxre = acl.complex_eigenvalues().iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        prop_assert!(maxre < 0.0);
    }

    /// DARE on the same systems (A scaled to have some eigenvalues outside the unit circle).
    #[test]
    fn dare_random(sys in system()) {
        let (n, m, v) = sys;
        let (a, b, q, r, s) = build(n, m, &v);
        let a = a * 0.8;
        prop_assume!(is_controllable(&a, &b));
        let sol = dare(&a, &b, &q, &r, Some(&s)).unwrap();
        let res = dare_rel_residual(&a, &b, &q, &r, Some(&s), &sol.x);
        prop_assert!(res < 1e-12, "residual {res}");
        prop_assert_eq!(&sol.x, &sol.x.transpose());
        prop_assert!(min_sym_eig(&sol.x) > -1e-12 * sol.x.norm());
        let acl = &a - &b * &sol.gain;
        let rho = acl.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
        prop_assert!(rho < 1.0);
    }

    /// The closed form (route a) and the integration (route b, rtol 1e-12) agree to 1e-8
    /// relative at several times-to-go up to 6 time units.
    #[test]
    fn finite_horizon_routes_agree(sys in system(), tau in 0.0f64..6.0) {
        let (n, m, v) = sys;
        let (a, b, q, r, s) = build(n, m, &v);
        prop_assume!(is_controllable(&a, &b));
        let f = DMatrix::identity(n, n) * 0.5;
        // The closed form adds P(τ) to Kss; when ‖Kss‖ ≫ ‖K(τ)‖ (nearly uncontrollable unstable
        // modes) it loses log10(‖Kss‖/‖K‖) digits to cancellation (see docs/riccati.md), so the
        // 1e-8 agreement is asserted for ‖Kss‖ ≤ 1e3 (‖F‖ = 0.5 √n).
        let kss = care(&a, &b, &q, &r, Some(&s)).unwrap().x;
        prop_assume!(kss.norm() <= 1e3);
        let mut fh = FiniteHorizonCare::new(n, m);
        let k1 = fh.closed_form(&a, &b, &q, &r, Some(&s), &f, tau).unwrap().clone();
        let k2 = fh.integrate(&a, &b, &q, &r, Some(&s), &f, tau, 1e-12).unwrap().clone();
        let rel = (&k1 - &k2).norm() / k2.norm();
        if rel >= 1e-8 {
            let k3 = fh.integrate(&a, &b, &q, &r, Some(&s), &f, tau, 1e-14).unwrap().clone();
            let k4 = fh.integrate(&a, &b, &q, &r, Some(&s), &f, tau, 1e-13).unwrap().clone();
            prop_assert!(false, "rel diff {rel} at tau {tau}; cf-1e14 {:e} int12-int14 {:e} int13-int14 {:e} |K| {:e} |Kss| {:e}",
                (&k1 - &k3).norm() / k3.norm(), (&k2 - &k3).norm() / k3.norm(), (&k4 - &k3).norm() / k3.norm(), k3.norm(), kss.norm());
        }
    }
}

/// Stiff long horizon at the paper arm's scale: |λ| τ ≈ 900 (fastest closed-loop pole ≈ −47
/// s⁻¹ over τ = 20 s; the paper arm has ≈ −90 s⁻¹ over 10 s). The textbook closed form overflows here; the stable arrangement must agree
/// with integration to 1e-8.
#[test]
fn stiff_long_horizon_routes_agree() {
    let n = 6;
    // three decoupled double integrators with stiff damping, input on velocities
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 3);
    for i in 0..3 {
        a[(i, 3 + i)] = 1.0;
        a[(3 + i, 3 + i)] = -(30.0 + 10.0 * i as f64);
        b[(3 + i, i)] = 1.0;
    }
    let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
        8100.0, 8100.0, 8100.0, 1.0, 1.0, 1.0,
    ]));
    let r = DMatrix::identity(3, 3) * 1e-2;
    let f = DMatrix::identity(n, n) * 10.0;
    let sol = care(&a, &b, &q, &r, None).unwrap();
    let acl = &a - &b * &sol.gain;
    let fastest = acl
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re.abs())
        .fold(0.0, f64::max);
    assert!(fastest > 40.0, "fastest pole {fastest}");
    let mut fh = FiniteHorizonCare::new(n, 3);
    for &tau in &[0.01, 0.5, 2.0, 10.0, 20.0] {
        let k1 = fh
            .closed_form(&a, &b, &q, &r, None, &f, tau)
            .unwrap()
            .clone();
        let k2 = fh
            .integrate(&a, &b, &q, &r, None, &f, tau, 1e-12)
            .unwrap()
            .clone();
        let rel = (&k1 - &k2).norm() / k2.norm();
        assert!(rel < 1e-8, "tau {tau}: {rel} (|λ|τ = {})", fastest * tau);
    }
}

#[test]
fn anti_stabilizing_solution() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -0.5]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let q = DMatrix::identity(2, 2);
    let r = DMatrix::identity(1, 1);
    let mut c = Care::new(2, 1);
    let xa = c
        .solve_anti_stabilizing(&a, &b, &q, &r, None)
        .unwrap()
        .clone();
    assert!(care_rel_residual(&a, &b, &q, &r, None, &xa.x) < 1e-13);
    let acl = &a - &b * &xa.gain;
    assert!(acl.complex_eigenvalues().iter().all(|z| z.re > 0.0));
    let xs = c.solve(&a, &b, &q, &r, None).unwrap();
    // X_stab − X_anti ≻ 0 (the gap of a Hamiltonian without imaginary eigenvalues)
    assert!(min_sym_eig(&(&xs.x - &xa.x)) > 0.0);
}

/// Warm start: from the previous solution it meets the cold residual in fewer iterations; from a
/// non-stabilizing X0 (zero, with unstable A) it falls back to the cold solve.
#[test]
fn warm_start_meets_cold_residual_and_falls_back() {
    let a = DMatrix::from_row_slice(3, 3, &[0.2, 1.0, 0.0, 0.0, 0.1, 1.0, -0.3, 0.5, 0.4]);
    let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]);
    let q = DMatrix::identity(3, 3);
    let r = DMatrix::identity(1, 1);
    let mut c = Care::new(3, 1);
    let cold = c.solve(&a, &b, &q, &r, None).unwrap().clone();
    let a2 = &a * 1.02;
    let cold2 = c.solve(&a2, &b, &q, &r, None).unwrap().clone();
    let warm = c
        .solve_warm(&a2, &b, &q, &r, None, &cold.x)
        .unwrap()
        .clone();
    let res_w = care_rel_residual(&a2, &b, &q, &r, None, &warm.x);
    let res_c = care_rel_residual(&a2, &b, &q, &r, None, &cold2.x);
    // both at the rounding level of the residual evaluation (≤ 1e-14 for this 3-state system)
    assert!(res_w < 1e-14 && res_c < 1e-14, "{res_w} {res_c}");
    assert!(
        warm.iterations < cold2.iterations,
        "{} vs {}",
        warm.iterations,
        cold2.iterations
    );
    assert!((&warm.x - &cold2.x).norm() < 1e-12 * cold2.x.norm());
    let fallback = c
        .solve_warm(&a2, &b, &q, &r, None, &DMatrix::zeros(3, 3))
        .unwrap();
    assert!((&fallback.x - &cold2.x).norm() < 1e-12 * cold2.x.norm());
    assert!(fallback.closed_loop_max_real_part < 0.0);
}

/// Fixed weights (`set_weights` once, `solve_ab` / `solve_warm_ab` per step) give bit for bit
/// the solutions, gains and eigenvalues of the solves that pass Q, R, S every time (same
/// arithmetic, only the validation and R's factorization are done once); without weights the
/// `_ab` solves are refused, naming Q.
#[test]
fn fixed_weights_match_per_call_weights() {
    let (n, m) = (6usize, 2usize);
    let a = DMatrix::from_fn(n, n, |i, j| {
        if j == i + 1 {
            1.0
        } else {
            0.2 * ((i + 2 * j) as f64).sin()
        }
    });
    let b = DMatrix::from_fn(n, m, |i, j| if i == n - 1 - j { 1.0 } else { 0.1 });
    let q = DMatrix::from_fn(n, n, |i, j| if i == j { 2.0 } else { 0.1 });
    let r = DMatrix::from_fn(m, m, |i, j| if i == j { 0.7 } else { 0.2 });
    let s = DMatrix::from_fn(n, m, |i, j| 0.03 * ((i + j) % 3) as f64);
    let mut fixed = Care::new(n, m);
    assert_eq!(
        fixed.solve_ab(&a, &b).unwrap_err().variant_name(),
        "InvalidInput"
    );
    fixed.set_weights(&q, &r, Some(&s)).unwrap();
    let mut each = Care::new(n, m);
    let mut x = each.solve(&a, &b, &q, &r, Some(&s)).unwrap().x.clone();
    let x_fixed = fixed.solve_ab(&a, &b).unwrap().x.clone();
    assert_eq!(x, x_fixed);
    for k in 1..=5 {
        let ak = &a * (1.0 + 1e-3 * k as f64);
        let e = each
            .solve_warm(&ak, &b, &q, &r, Some(&s), &x)
            .unwrap()
            .clone();
        let f = fixed.solve_warm_ab(&ak, &b, &x).unwrap().clone();
        assert_eq!(e.x, f.x, "k={k}");
        assert_eq!(e.gain, f.gain, "k={k}");
        assert_eq!(each.last_solve_warm(), fixed.last_solve_warm());
        assert_eq!(
            each.closed_loop_eigenvalues(),
            fixed.closed_loop_eigenvalues()
        );
        x = e.x;
    }
    // a wrong A is still checked per call
    let err = fixed
        .solve_ab(&DMatrix::zeros(n + 1, n + 1), &b)
        .unwrap_err();
    assert_eq!(err.variant_name(), "DimensionMismatch");
}

/// The closed-loop eigenvalues the solver reports: after a cold solve those of `A − B gain` (up
/// to the last Newton correction, at the rounding level: 1e-10 of the spectral radius); after a
/// warm solve those of the closed loop of the last factored iterate, here the start `x0`, the
/// solution for `A` when `A₂ = (1 + 1e-7) A`: `‖X − x0‖ ~ 1e-7 ‖X‖`, so with eigenvalue
/// condition numbers < 100 (3 states, well separated) they lie within 1e-4 ρ (they are compared
/// to the eigenvalues of `A₂ − B R⁻¹Bᵀx0` at 1e-10 ρ as well).
#[test]
fn reported_eigenvalues_are_the_closed_loop_ones() {
    let a = DMatrix::from_row_slice(3, 3, &[0.2, 1.0, 0.0, 0.0, 0.1, 1.0, -0.3, 0.5, 0.4]);
    let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]);
    let q = DMatrix::identity(3, 3);
    let r = DMatrix::identity(1, 1);
    let mut c = Care::new(3, 1);
    let x = c.solve(&a, &b, &q, &r, None).unwrap().x.clone();
    let a2 = &a * (1.0 + 1e-7);
    let close = |c: &Care, acl: DMatrix<f64>, tol: f64| {
        let ev = acl.complex_eigenvalues();
        let (wr, wi) = c.closed_loop_eigenvalues();
        let rho = ev.iter().map(|z| z.norm()).fold(0.0, f64::max);
        wr.iter().zip(wi).all(|(re, im)| {
            ev.iter()
                .map(|z| (z.re - re).hypot(z.im - im))
                .fold(f64::INFINITY, f64::min)
                < tol * rho
        })
    };
    let sol = c.solve(&a2, &b, &q, &r, None).unwrap().clone();
    assert!(close(&c, &a2 - &b * &sol.gain, 1e-10), "cold");
    let sol = c.solve_warm(&a2, &b, &q, &r, None, &x).unwrap().clone();
    assert!(c.last_solve_warm());
    assert!(
        close(&c, &a2 - &b * &sol.gain, 1e-4),
        "warm, final closed loop"
    );
    assert!(
        close(&c, &a2 - &b * (&b.transpose() * &x), 1e-10),
        "warm, anchor"
    );
}

/// SDRE-like use: a slowly varying sequence `A_k = A + k·δ·P` (δ = 1e-3 ‖A‖/n per step, as a
/// state trajectory sampled at a short control period), each problem warm-started from the
/// previous warm result. Each warm result must meet the cold residual (rounding level, ≤ 1e-14
/// in the README formula: both solvers stop at 8 eps in their own evaluation) and agree with
/// the cold solution to 1e-10 relative (the CARE condition number of these systems is < 1e4,
/// so two rounding-level solutions differ by ≲ 1e-12), and the warm path must be taken (fewer
/// steps than the cold SDA + Newton, which needs ≥ 6 here).
#[test]
fn warm_sequence_matches_cold() {
    for &(n, m) in &[(6usize, 3usize), (14, 7)] {
        let a0 = DMatrix::from_fn(n, n, |i, j| {
            if j == i + 1 {
                1.0
            } else if i == j {
                0.15 * (i as f64) - 0.6
            } else {
                0.1 * ((2 * i + 5 * j) as f64).cos()
            }
        });
        let b = DMatrix::from_fn(n, m, |i, j| {
            if i == 2 * j {
                1.0
            } else {
                0.1 * ((i + 3 * j) as f64).sin()
            }
        });
        let q = DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 + 0.1 * i as f64 } else { 0.0 });
        let r = DMatrix::from_fn(m, m, |i, j| if i == j { 0.5 } else { 0.05 });
        let s = DMatrix::from_fn(n, m, |i, j| 0.02 * ((i + 2 * j) % 3) as f64);
        let p = DMatrix::from_fn(n, n, |i, j| ((3 * i + 7 * j) as f64 * 0.37).sin());
        let delta = 1e-3 * a0.norm() / n as f64;
        let mut warm = Care::new(n, m);
        let mut cold = Care::new(n, m);
        let mut x = cold.solve(&a0, &b, &q, &r, Some(&s)).unwrap().x.clone();
        for k in 1..=40 {
            let ak = &a0 + &p * (delta * k as f64);
            let c = cold.solve(&ak, &b, &q, &r, Some(&s)).unwrap().clone();
            let w = warm
                .solve_warm(&ak, &b, &q, &r, Some(&s), &x)
                .unwrap()
                .clone();
            let res_w = care_rel_residual(&ak, &b, &q, &r, Some(&s), &w.x);
            let res_c = care_rel_residual(&ak, &b, &q, &r, Some(&s), &c.x);
            assert!(
                res_w <= 1e-14 && res_c <= 1e-14,
                "n={n} k={k}: {res_w:e} {res_c:e}"
            );
            let d = (&w.x - &c.x).norm() / c.x.norm();
            assert!(d < 1e-10, "n={n} k={k}: rel diff {d:e}");
            assert!(
                w.iterations < c.iterations,
                "n={n} k={k}: warm {} vs cold {} steps (fell back?)",
                w.iterations,
                c.iterations
            );
            assert!(w.closed_loop_max_real_part < 0.0);
            x = w.x;
        }
    }
}

/// The time-varying integration with A(t) = A, B(t) = B equals the frozen closed form, and a
/// scalar case with b = 2 matches its analytic solution: dk/dτ = 1 − 4k², so u = 2k obeys
/// du/dτ = 2(1 − u²): u = (u0 + tanh 2τ)/(1 + u0 tanh 2τ).
#[test]
fn time_varying_route() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -0.2]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let q = DMatrix::identity(2, 2);
    let r = DMatrix::identity(1, 1);
    let f = DMatrix::identity(2, 2) * 0.3;
    let times = [0.0, 1.0, 2.5, 4.0];
    let kc = dre_c(&a, &b, &q, &r, None, &f, 4.0, &times, DreRoute::ClosedForm).unwrap();
    let kt = dre_c_time_varying(
        |_, am, bm| {
            am.copy_from(&a);
            bm.copy_from(&b);
        },
        &q,
        &r,
        None,
        &f,
        4.0,
        &times,
        1e-12,
    )
    .unwrap();
    for (x, y) in kc.iter().zip(&kt) {
        assert!((x - y).norm() < 1e-9 * y.norm().max(1e-300));
    }
    // scalar: dk/dτ = −b² k² + 1 with b = 2 ⇒ k = tanh-type closed form
    let one = DMatrix::from_element(1, 1, 1.0);
    let f1 = DMatrix::from_element(1, 1, 0.1);
    let k = dre_c_time_varying(
        |_, am, bm| {
            am[(0, 0)] = 0.0;
            bm[(0, 0)] = 2.0;
        },
        &one,
        &one,
        None,
        &f1,
        3.0,
        &[0.0, 2.0],
        1e-12,
    )
    .unwrap();
    for (kk, tau) in k.iter().zip([3.0f64, 1.0]) {
        let u0 = 0.2;
        let th = (2.0 * tau).tanh();
        let want = (u0 + th) / (1.0 + u0 * th) / 2.0;
        assert!(
            (kk[(0, 0)] - want).abs() < 1e-10,
            "{} vs {want}",
            kk[(0, 0)]
        );
    }
}

/// The discrete SDRE's per-sample sweep over the remaining steps only: with constant (A, B),
/// `K_k..K_N`, `L_k..L_{N−1}` of the sweep from `first = k` equal a full sweep's bit for bit
/// (the recursion runs backward from `K_N = F`, the same arithmetic in the same order); the
/// entries below `k` are not touched; `first > N` is refused.
#[test]
fn remaining_sweep_equals_full_sweep_tail() {
    let (n, m, steps) = (4usize, 2usize, 12usize);
    let a = DMatrix::from_fn(n, n, |i, j| {
        0.3 * ((i + 2 * j) as f64).cos() + if i == j { 0.9 } else { 0.0 }
    });
    let b = DMatrix::from_fn(n, m, |i, j| 0.1 * (1 + i + j) as f64);
    let q = DMatrix::identity(n, n);
    let r = DMatrix::identity(m, m) * 0.3;
    let s = DMatrix::from_fn(n, m, |i, j| 0.01 * (i * j) as f64);
    let f = DMatrix::identity(n, n) * 2.0;
    let mut full = DiscreteRiccatiSweep::new(n, m, steps);
    full.sweep_constant(&a, &b, &q, &r, Some(&s), &f).unwrap();
    for first in [0, 1, 5, steps - 1, steps] {
        let mut part = DiscreteRiccatiSweep::new(n, m, steps);
        part.sweep_constant_remaining(first, &a, &b, &q, &r, Some(&s), &f)
            .unwrap();
        for k in first..=steps {
            assert_eq!(part.k(k), full.k(k), "first={first} K_{k}");
        }
        for k in first..steps {
            assert_eq!(part.l(k), full.l(k), "first={first} L_{k}");
        }
        for k in 0..first {
            assert!(
                part.k(k).iter().all(|v| *v == 0.0),
                "first={first}: K_{k} touched"
            );
        }
    }
    let mut part = DiscreteRiccatiSweep::new(n, m, steps);
    let err = part
        .sweep_constant_remaining(steps + 1, &a, &b, &q, &r, Some(&s), &f)
        .unwrap_err();
    assert_eq!(err.variant_name(), "InvalidInput");
}
