//! Dormand–Prince 5(4) (`ballast_linalg::ode`): the tableau's order conditions, solutions
//! against closed forms, exact landing on `t_end`, the failure modes, and no allocation per
//! call (counting allocator).
use ballast_linalg::ode::{
    CarryAfterLast, Dopri, DopriError, DopriOptions, DOPRI_A, DOPRI_BHAT, DOPRI_C, DOPRI_E,
};
use ballast_testkit::{allocations, CountingAllocator};
use std::convert::Infallible;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn tableau_meets_the_order_conditions() {
    // Quadrature conditions Σ b_j c_j^(k−1) = 1/k: k ≤ 5 for b, k ≤ 4 for b̂ (and b̂ fails at
    // k = 5, else the error estimate would vanish); row sums of A equal c. Rounding of
    // 7 terms of size ≤ 12: 1e-14.
    let b = DOPRI_A[6];
    for k in 1..=5 {
        let s: f64 = (0..6).map(|j| b[j] * DOPRI_C[j].powi(k - 1)).sum();
        assert!((s - 1.0 / k as f64).abs() < 1e-14, "b, k = {k}: {s}");
        let sh: f64 = (0..7).map(|j| DOPRI_BHAT[j] * DOPRI_C[j].powi(k - 1)).sum();
        if k <= 4 {
            assert!((sh - 1.0 / k as f64).abs() < 1e-14, "b̂, k = {k}: {sh}");
        } else {
            assert!((sh - 0.2).abs() > 1e-6);
        }
    }
    for (s, row) in DOPRI_A.iter().enumerate() {
        let sum: f64 = row.iter().sum();
        assert!((sum - DOPRI_C[s]).abs() < 1e-14, "row {s}");
    }
    // A second-order condition for order 5: Σ_s b_s Σ_j a_sj c_j = 1/6.
    let bac: f64 = (0..6)
        .map(|s| b[s] * (0..s).map(|j| DOPRI_A[s][j] * DOPRI_C[j]).sum::<f64>())
        .sum();
    assert!((bac - 1.0 / 6.0).abs() < 1e-14);
    for j in 0..7 {
        let bj = if j < 6 { b[j] } else { 0.0 };
        // The two roundings of b − b̂ agree to a few ulps of the weights (≤ 0.7).
        assert!((DOPRI_E[j] - (bj - DOPRI_BHAT[j])).abs() < 1e-16, "E[{j}]");
    }
}

/// x'' + 0.4 x' + 4 x = 0, x(0) = 1, x'(0) = 0 (ζω = 0.2, ω_d = √3.96).
fn osc(_t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Infallible> {
    dy[0] = y[1];
    dy[1] = -4.0 * y[0] - 0.4 * y[1];
    Ok(())
}

fn osc_exact(t: f64) -> [f64; 2] {
    let wd = 3.96f64.sqrt();
    let e = (-0.2 * t).exp();
    [
        e * ((wd * t).cos() + 0.2 / wd * (wd * t).sin()),
        e * (-4.0 / wd) * (wd * t).sin(),
    ]
}

#[test]
fn both_presets_meet_their_tolerance_on_an_oscillator() {
    for opts in [
        DopriOptions::rms(1e-10, 1e-12),
        DopriOptions::mixed_max(1e-10, 100_000),
    ] {
        let mut dp = Dopri::new(2, opts);
        let mut y = [1.0, 0.0];
        // 0.3 s segments: the step carried from one to the next.
        for k in 0..20 {
            dp.integrate(&mut y, k as f64 * 0.3, (k + 1) as f64 * 0.3, 0.0, osc)
                .unwrap();
        }
        let want = osc_exact(6.0);
        // Global error: local tolerance 1e-10 accumulated over a few hundred steps; 1e-8.
        assert!(
            (y[0] - want[0]).abs() < 1e-8 && (y[1] - want[1]).abs() < 1e-8,
            "{opts:?}: {y:?} vs {want:?}"
        );
        assert!(
            dp.accepted() > 20 && dp.accepted() < 5000,
            "{}",
            dp.accepted()
        );
    }
}

#[test]
fn error_falls_with_the_tolerance_at_fifth_order() {
    // y' = y (1 − y), y(0) = 0.1: y = 1 / (1 + 9 e^(−t)). The step count for rtol/10^5
    // grows by ≈ 10 (order 5: h ∝ tol^(1/5)); the error falls at least 100-fold.
    let logistic = |_t: f64, y: &[f64], dy: &mut [f64]| -> Result<(), Infallible> {
        dy[0] = y[0] * (1.0 - y[0]);
        Ok(())
    };
    let run = |rtol: f64| {
        let mut dp = Dopri::new(1, DopriOptions::rms(rtol, rtol * 1e-2));
        let mut y = [0.1];
        dp.integrate(&mut y, 0.0, 8.0, 0.0, logistic).unwrap();
        (
            (y[0] - 1.0 / (1.0 + 9.0 * (-8.0f64).exp())).abs(),
            dp.accepted(),
        )
    };
    let (e1, n1) = run(1e-5);
    let (e2, n2) = run(1e-10);
    assert!(e2 < e1 / 100.0, "{e1:e} -> {e2:e}");
    let ratio = n2 as f64 / n1 as f64;
    assert!((5.0..20.0).contains(&ratio), "steps {n1} -> {n2}");
}

#[test]
fn lands_on_t_end_and_never_evaluates_past_it() {
    let mut dp = Dopri::new(2, DopriOptions::mixed_max(1e-12, 100_000));
    let mut y = [1.0, 0.0];
    let mut tmax = 0.0f64;
    for k in 1..=7 {
        let t_end = k as f64 * 0.137;
        dp.integrate(&mut y, (k - 1) as f64 * 0.137, t_end, 0.0, |t, y, dy| {
            tmax = tmax.max(t);
            assert!(t <= t_end, "evaluated at {t} > {t_end}");
            osc(t, y, dy)
        })
        .unwrap();
    }
    assert!((tmax - 7.0 * 0.137).abs() < 1e-15);
    let want = osc_exact(7.0 * 0.137);
    assert!((y[0] - want[0]).abs() < 1e-10);
}

#[test]
fn carried_step_after_a_landing() {
    // Unshortened carry keeps the long step for the next interval; the last-step carry
    // starts it from the (short) landing step.
    let short_then = |carry: CarryAfterLast| {
        let mut o = DopriOptions::rms(1e-6, 1e-9);
        o.carry = carry;
        let mut dp = Dopri::new(2, o);
        let mut y = [1.0, 0.0];
        dp.integrate(&mut y, 0.0, 1.0, 0.05, osc).unwrap();
        dp.integrate(&mut y, 1.0, 1.001, 0.0, osc).unwrap();
        dp.step_size()
    };
    let long = short_then(CarryAfterLast::Unshortened);
    let short = short_then(CarryAfterLast::LastStep);
    assert!(long > 0.01 && short <= 0.001 + 1e-15, "{long} {short}");
}

#[test]
fn failures_are_reported() {
    // y' = y², y(0) = 1 escapes at t = 1 (both tests, relative, accept steps a hair past
    // it in rounding: y is then ~1e150).
    let blow = |_t: f64, y: &[f64], dy: &mut [f64]| -> Result<(), Infallible> {
        dy[0] = y[0] * y[0];
        Ok(())
    };
    let mut y = [1.0];
    let r = Dopri::new(1, DopriOptions::rms(1e-8, 1e-10)).integrate(&mut y, 0.0, 2.0, 0.0, blow);
    assert!(
        matches!(r, Err(DopriError::StepSizeTooSmall { t, .. }) if t > 0.99 && t < 1.001),
        "{r:?}"
    );
    let mut y = [1.0];
    let r = Dopri::new(1, DopriOptions::mixed_max(1e-8, 2_000_000))
        .integrate(&mut y, 0.0, 2.0, 0.0, blow);
    assert!(
        matches!(
            r,
            Err(DopriError::StepSizeTooSmall { t, .. } | DopriError::NotFinite { t }) if t > 0.99 && t < 1.001
        ),
        "{r:?}"
    );
    let mut y = [1.0, 0.0];
    let r = Dopri::new(2, DopriOptions::mixed_max(1e-12, 3)).integrate(&mut y, 0.0, 5.0, 0.0, osc);
    assert!(
        matches!(r, Err(DopriError::TooManySteps { steps: 4, .. })),
        "{r:?}"
    );
    let mut y = [1.0, 0.0];
    let r = Dopri::new(2, DopriOptions::rms(1e-8, 1e-10)).integrate(
        &mut y,
        0.0,
        1.0,
        0.1,
        |t, _, _| {
            if t > 0.5 {
                Err("rhs refused")
            } else {
                Ok(())
            }
        },
    );
    assert!(matches!(r, Err(DopriError::Rhs("rhs refused"))), "{r:?}");
    // A not-finite estimate (NaN right-hand side) under the mixed test stops.
    let mut y = [1.0];
    let r = Dopri::new(1, DopriOptions::mixed_max(1e-8, 1000)).integrate(
        &mut y,
        0.0,
        1.0,
        0.1,
        |t, _, dy: &mut [f64]| -> Result<(), Infallible> {
            dy[0] = if t > 0.0 { f64::NAN } else { 1.0 };
            Ok(())
        },
    );
    assert!(matches!(r, Err(DopriError::NotFinite { .. })), "{r:?}");
    // Empty or backward spans do nothing.
    let mut y = [1.0, 0.0];
    let mut dp = Dopri::new(2, DopriOptions::rms(1e-8, 1e-10));
    dp.integrate(&mut y, 1.0, 1.0, 0.0, osc).unwrap();
    dp.integrate(&mut y, 1.0, 0.5, 0.0, osc).unwrap();
    assert_eq!((y, dp.accepted()), ([1.0, 0.0], 0));
}

#[test]
fn integrate_allocates_nothing() {
    let mut dp = Dopri::new(2, DopriOptions::rms(1e-9, 1e-12));
    let mut y = [1.0, 0.0];
    dp.integrate(&mut y, 0.0, 0.1, 0.0, osc).unwrap();
    let before = allocations();
    for k in 1..50 {
        dp.integrate(&mut y, k as f64 * 0.1, (k + 1) as f64 * 0.1, 0.0, osc)
            .unwrap();
    }
    assert_eq!(allocations() - before, 0);
}
