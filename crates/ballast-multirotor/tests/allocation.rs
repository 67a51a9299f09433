//! Allocation tests against independent references: hover by hand, yaw symmetry, and the bounded
//! least squares against brute-force enumeration of all 3^n active sets.

use ballast_multirotor::{
    rad_s_to_rpm, AllocationStrategy, AllocationWeights, Mixer, VehicleParams,
};
use nalgebra::{DMatrix, DVector, Vector6};

/// SplitMix64: a fixed-seed generator so every run tests the same wrenches.
struct Rng(u64);
impl Rng {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next_f64()
    }
}

fn mixer(s: AllocationStrategy) -> Mixer {
    Mixer::new(&VehicleParams::default(), s).unwrap()
}

#[test]
fn level_hover_gives_six_equal_speeds() {
    let p = VehicleParams::default();
    let mut mx = mixer(AllocationStrategy::Clip);
    let mg = p.mass * p.gravity;
    let r = mx
        .allocate(&Vector6::new(0.0, 0.0, mg, 0.0, 0.0, 0.0))
        .unwrap()
        .clone();
    // By hand: each rotor lifts k ω² cos α cos β vertically (the tilts' horizontal parts and all
    // torques cancel by symmetry), so 6 k ω² cos α cos β = m g:
    //   ω² = 1.2·9.81 / (6 · 2.98e-5 · 0.75) = 11.772 / 1.341e-4 = 87785.2 rad²/s²,
    //   ω  = 296.286 rad/s  = 296.286 · 60 / (2π) rpm = 2829.3 rpm,
    // the text's "around 2830 rpm", inside [2700, 2970] rpm: no rotor saturates.
    for i in 0..6 {
        assert!(
            (r.omega_sq[i] - 87785.2).abs() < 0.1,
            "rotor {i}: {}",
            r.omega_sq[i]
        );
        assert!((rad_s_to_rpm(r.omega[i]) - 2829.3).abs() < 0.1);
        assert!((r.omega[i] - r.omega[0]).abs() < 1e-9 * r.omega[0]);
    }
    assert_eq!(r.saturated_count, 0);
    assert_eq!(r.negative_count, 0);
    assert!(r.unallocated.norm() < 1e-12);
}

#[test]
fn yaw_torque_changes_odd_and_even_rotors_oppositely() {
    let p = VehicleParams::default();
    let mut mx = mixer(AllocationStrategy::Clip);
    let mg = p.mass * p.gravity;
    let base = mx
        .allocate(&Vector6::new(0.0, 0.0, mg, 0.0, 0.0, 0.0))
        .unwrap()
        .omega_sq
        .clone();
    let d = 0.01; // N m, small enough to stay inside the band
    let r = mx
        .allocate(&Vector6::new(0.0, 0.0, mg, 0.0, 0.0, d))
        .unwrap();
    assert_eq!(r.saturated_count, 0);
    let delta: Vec<f64> = (0..6).map(|i| r.omega_sq[i] - base[i]).collect();
    for i in 0..6 {
        assert!(delta[i].abs() > 1.0, "rotor {i} unchanged: {}", delta[i]);
        // Odd (paper numbering 1,3,5 = index 0,2,4) rotors move one way, even ones the other.
        assert!(delta[i] * delta[0] * if i % 2 == 0 { 1.0 } else { -1.0 } > 0.0);
        // and by the 3-fold symmetry all odd (even) changes are equal.
        assert!((delta[i] - delta[i % 2]).abs() < 1e-9 * delta[0].abs());
    }
    // Physics check of the sign: at these tilts the yaw moment of rotor i per unit ω² is
    // −L k sin α_i cos β + s_i k_ψ cos α cos β = −2.58e-6 + 0.855e-6 < 0 for odd rotors, so a
    // positive yaw torque needs less thrust on the odd rotors.
    assert!(delta[0] < 0.0 && delta[1] > 0.0);
}

#[test]
fn condition_number_reported() {
    let mx = mixer(AllocationStrategy::Clip);
    let c = mx.conditioning();
    println!(
        "singular values {:?} cond {}",
        c.singular_values, c.condition_number
    );
    assert_eq!(c.rank, 6);
    // M⁻¹ M = I to rounding (cond · eps).
    let e = (mx.inverse() * mx.matrix() - DMatrix::<f64>::identity(6, 6))
        .abs()
        .max();
    assert!(e < 1e-12 * c.condition_number);
}

/// Independent solution of min ½‖S(My − w)‖² on the box: enumerate every assignment of each rotor
/// to {lower, upper, free}; for each, solve the free rotors' least squares by SVD of the weighted
/// columns (not normal equations); keep the feasible candidate of least objective.
fn brute_force_bls(mx: &Mixer, w: &Vector6<f64>, s: &[f64; 6]) -> DVector<f64> {
    let m = mx.matrix();
    let n = m.ncols();
    let (lo, hi) = mx.omega_sq_bounds();
    let mut best = (f64::INFINITY, DVector::zeros(n));
    for code in 0..3usize.pow(n as u32) {
        let mut assign = vec![0usize; n];
        let mut c = code;
        for a in assign.iter_mut() {
            *a = c % 3;
            c /= 3;
        }
        let free: Vec<usize> = (0..n).filter(|&i| assign[i] == 2).collect();
        let mut y = DVector::zeros(n);
        let mut rhs = DVector::from_fn(6, |r, _| s[r] * w[r]);
        for i in 0..n {
            if assign[i] != 2 {
                y[i] = if assign[i] == 0 { lo } else { hi };
                for r in 0..6 {
                    rhs[r] -= s[r] * m[(r, i)] * y[i];
                }
            }
        }
        if !free.is_empty() {
            let a = DMatrix::from_fn(6, free.len(), |r, c| s[r] * m[(r, free[c])]);
            let sol = a.svd(true, true).solve(&rhs, 1e-14).unwrap();
            let mut ok = true;
            for (c, &i) in free.iter().enumerate() {
                // A free rotor landing on its bound within rounding is the same point as the
                // fixed assignment; accept a relative 1e-12 overshoot.
                if sol[c] < lo - 1e-12 * hi || sol[c] > hi + 1e-12 * hi {
                    ok = false;
                }
                y[i] = sol[c].clamp(lo, hi);
            }
            if !ok {
                continue;
            }
        }
        let f = mx.objective(y.as_slice(), w);
        if f < best.0 {
            best = (f, y);
        }
    }
    best.1
}

fn random_saturating_wrench(rng: &mut Rng, mx: &Mixer) -> Vector6<f64> {
    // ω² drawn from [0.5, 1.4] ω_max² (the band is [0.827, 1] ω_max²), mapped through M: the
    // unconstrained solution of this wrench is that ω², so most rotors saturate.
    let (_, hi) = mx.omega_sq_bounds();
    let y = DVector::from_fn(6, |_, _| rng.uniform(0.5, 1.4) * hi);
    let w = mx.matrix() * y;
    Vector6::from_iterator(w.iter().copied())
}

#[test]
fn bounded_ls_matches_brute_force_and_beats_clipping() {
    let mut rng = Rng(0x5EED_0005);
    let mut bls = mixer(AllocationStrategy::BoundedLeastSquares);
    let mut clip = mixer(AllocationStrategy::Clip);
    let d = AllocationWeights::default();
    let s = [
        d.force[0],
        d.force[1],
        d.force[2],
        d.torque[0],
        d.torque[1],
        d.torque[2],
    ];
    let (_, hi) = bls.omega_sq_bounds();
    let mut saturated = 0;
    let mut strictly_better = 0;
    let mut max_iter = 0;
    let mut max_dev: f64 = 0.0;
    for case in 0..60 {
        let w = random_saturating_wrench(&mut rng, &bls);
        let rb = bls.allocate(&w).unwrap().clone();
        let rc = clip.allocate(&w).unwrap().clone();
        assert!(rb.converged, "case {case}");
        max_iter = max_iter.max(rb.iterations);
        saturated += usize::from(rc.saturated());
        let reference = brute_force_bls(&bls, &w, &s);
        for i in 0..6 {
            max_dev = max_dev.max((rb.omega_sq[i] - reference[i]).abs() / hi);
            // 1e-9 of ω_max²: the SVD reference and the Cholesky active set differ by
            // cond(S M)² · eps ≈ 1e-11 relative at most.
            assert!(
                (rb.omega_sq[i] - reference[i]).abs() <= 1e-9 * hi,
                "case {case} rotor {i}: {} vs {}",
                rb.omega_sq[i],
                reference[i]
            );
        }
        let eb = bls.weighted_norm(&rb.unallocated);
        let ec = bls.weighted_norm(&rc.unallocated);
        // Guaranteed: the clipped point is feasible for the problem BLS solves.
        assert!(eb <= ec * (1.0 + 1e-12), "case {case}: {eb} > {ec}");
        strictly_better += usize::from(eb < 0.999 * ec);
        for i in 0..6 {
            assert!(rb.omega_sq[i] >= bls.omega_sq_bounds().0 && rb.omega_sq[i] <= hi);
        }
    }
    println!(
        "saturated {saturated}/60, BLS strictly better {strictly_better}, max iterations \
         {max_iter}, max deviation from brute force {max_dev:e} of omega_max^2"
    );
    assert!(saturated >= 55, "the test set must exercise saturation");
    assert!(
        strictly_better >= 30,
        "a test set where clipping is already optimal proves little"
    );
}

#[test]
fn torque_met_when_torque_alone_feasible() {
    let mut rng = Rng(0x7042_0005);
    let mut bls = mixer(AllocationStrategy::BoundedLeastSquares);
    let mut clip = mixer(AllocationStrategy::Clip);
    let (lo, hi) = bls.omega_sq_bounds();
    let mut worst_ratio: f64 = 0.0;
    let mut clip_torque_err_max: f64 = 0.0;
    for case in 0..200 {
        // Torque of a feasible ω² (so the torque alone is feasible), force pushed far outside.
        let y = DVector::from_fn(6, |_, _| rng.uniform(lo, hi));
        let w0 = bls.matrix() * y;
        let mut w = Vector6::from_iterator(w0.iter().copied());
        for j in 0..3 {
            w[j] += rng.uniform(-4.0, 4.0);
        }
        let rb = bls.allocate(&w).unwrap().clone();
        let rc = clip.allocate(&w).unwrap();
        let tb = rb.unallocated.fixed_rows::<3>(3).norm();
        let fb = rb.unallocated.fixed_rows::<3>(0).norm();
        let tc = rc.unallocated.fixed_rows::<3>(3).norm();
        clip_torque_err_max = clip_torque_err_max.max(tc);
        worst_ratio = worst_ratio.max(tb / fb.max(1e-300));
        // With weights 1 (force) and 1e4 (torque), the KKT conditions give ‖e_τ‖ ≈ ‖e_F‖ · c / 1e8
        // with c a force/torque coupling of M_X (measured worst ratio 3.4e-7, c ≈ 34 m⁻¹):
        // bound 1e-6 ‖e_F‖ (N m per N), i.e. < 4e-6 N m for the ≤ 4 N force errors here.
        assert!(
            tb <= 1e-6 * fb + 1e-12,
            "case {case}: torque error {tb} N m, force error {fb} N"
        );
    }
    println!("worst torque/force error ratio {worst_ratio:e}, clipping's worst torque error {clip_torque_err_max:e} N m");
    // Clipping ignores the torque: it misses it by orders of magnitude more on this set.
    assert!(clip_torque_err_max > 1e-3);
}

#[test]
fn inside_the_band_both_strategies_are_exact() {
    let mut rng = Rng(42);
    let mut bls = mixer(AllocationStrategy::BoundedLeastSquares);
    let (lo, hi) = bls.omega_sq_bounds();
    for _ in 0..50 {
        let y = DVector::from_fn(6, |_, _| rng.uniform(lo, hi));
        let w0 = bls.matrix() * &y;
        let w = Vector6::from_iterator(w0.iter().copied());
        let r = bls.allocate(&w).unwrap();
        assert_eq!(r.saturated_count, 0);
        assert_eq!(r.iterations, 0);
        for i in 0..6 {
            // cond(M) · eps relative to ω² ≈ 1e-13.
            assert!((r.omega_sq[i] - y[i]).abs() < 1e-9 * hi);
        }
    }
}

#[test]
fn negative_omega_sq_is_clipped_and_reported_never_nan() {
    // Without gravity compensation the controller asks for ~zero force: ω² ≈ 0 ± small, some < 0.
    for strategy in [
        AllocationStrategy::Clip,
        AllocationStrategy::BoundedLeastSquares,
    ] {
        let mut mx = mixer(strategy);
        let w = Vector6::new(0.3, -0.2, -1.0, 0.01, -0.02, 0.005);
        let r = mx.allocate(&w).unwrap();
        assert!(r.negative_count > 0);
        assert!(r.negative_rotors().count() == r.negative_count);
        for i in 0..6 {
            assert!(r.omega[i].is_finite());
            assert!(r.omega[i] >= 282.83 && r.omega[i] <= 311.02);
            if strategy == AllocationStrategy::Clip && r.negative_omega_sq[i] {
                assert!((r.omega[i] - 282.83).abs() < 1e-9, "clipped to omega_min");
                assert!(r.at_lower[i]);
            }
        }
        // All rotors want less than omega_min here: clipping puts all six on the lower bound.
        if strategy == AllocationStrategy::Clip {
            assert_eq!(r.saturated_rotors().count(), 6);
        }
    }
    let mut mx = mixer(AllocationStrategy::Clip);
    let e = mx
        .allocate(&Vector6::new(f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0))
        .unwrap_err();
    assert_eq!(e.variant_name(), "NonFinite");
}

#[test]
fn other_rotor_counts_use_the_pseudo_inverse() {
    for n in [4usize, 8] {
        let p = VehicleParams {
            rotor_count: n,
            ..VehicleParams::default()
        };
        let mut mx = Mixer::new(&p, AllocationStrategy::BoundedLeastSquares).unwrap();
        assert_eq!(mx.matrix().ncols(), n);
        // Reference: M⁺ = Mᵀ (M Mᵀ)⁻¹ for n = 8 (full row rank); (MᵀM)⁻¹ Mᵀ for n = 4.
        let m = mx.matrix().clone();
        let reference = if n > 6 {
            m.transpose() * (&m * m.transpose()).try_inverse().unwrap()
        } else {
            (m.transpose() * &m).try_inverse().unwrap() * m.transpose()
        };
        let scale = reference.abs().max();
        assert!((mx.inverse() - &reference).abs().max() < 1e-8 * scale);
        let mg = p.mass * p.gravity;
        let r = mx
            .allocate(&Vector6::new(0.0, 0.0, mg, 0.0, 0.0, 0.0))
            .unwrap();
        assert!(r.converged);
        assert!(r.omega.iter().all(|w| w.is_finite() && *w > 0.0));
    }
}

#[test]
fn flat_hexacopter_is_rank_4_and_leaves_lateral_force_unallocated() {
    // α = β = 0: all thrusts vertical, M_X has rank 4 (no fx, fy). The pseudo-inverse still
    // allocates hover exactly, and a lateral request is reported unallocated (no NaN, no panic).
    let p = VehicleParams {
        alpha: 0.0,
        beta: 0.0,
        ..VehicleParams::default()
    };
    for strategy in [
        AllocationStrategy::Clip,
        AllocationStrategy::BoundedLeastSquares,
    ] {
        let mut mx = Mixer::new(&p, strategy).unwrap();
        assert_eq!(mx.conditioning().rank, 4);
        assert!(mx.conditioning().condition_number.is_infinite());
        let mg = p.mass * p.gravity;
        // Flat: 6 k ω² = m g → ω² = 11.772 / (6 · 2.98e-5) = 65838.9, ω = 256.6 rad/s < ω_min:
        // clipped to ω_min = 282.83 rad/s; the excess lift 6 k ω_min² − m g = 2.531 N is reported.
        let r = mx
            .allocate(&Vector6::new(0.5, 0.0, mg, 0.0, 0.0, 0.0))
            .unwrap();
        assert!(r.omega.iter().all(|w| (w - 282.83).abs() < 1e-6));
        assert!((r.unallocated[0] - 0.5).abs() < 1e-12);
        assert!(
            (r.unallocated[2] + 2.531).abs() < 1e-3,
            "{}",
            r.unallocated[2]
        );
    }
}
