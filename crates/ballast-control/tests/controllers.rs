//! Controllers on plants with known answers (closed forms written out below).

mod common;

use ballast_control::{
    AfterHorizon, CommonOptions, ComputedTorque, ControlError, Controller, DiscreteSdre,
    DiscreteSdreConfig, Dlqr, DlqrConfig, FailurePolicy, GravityEvaluation, HorizonSpec,
    LinearPlant, Lqr, LqrConfig, PdConfig, PdGravity, Pendulum, Plant, PointMass, Saturation,
    Sddre, SddreConfig, Sdre, SdreConfig,
};
use common::{riccati_recursion, simulate};
use nalgebra::{dmatrix, dvector, DMatrix, DVector};

/// CARE of the damped double integrator A = [[0, 1], [0, −α]], B = [0; β], Q = diag(q1, q2),
/// R = r, solved by hand entrywise (K = [[a, b], [b, c]]):
///   q1 − β² b² / r = 0,   a − α b − β² b c / r = 0,   2b − 2α c − β² c² / r + q2 = 0.
fn care_2x2(alpha: f64, beta: f64, q1: f64, q2: f64, r: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let b = (q1 * r).sqrt() / beta;
    let c =
        (-alpha + (alpha * alpha + beta * beta * (2.0 * b + q2) / r).sqrt()) * r / (beta * beta);
    let a = alpha * b + beta * beta * b * c / r;
    let k = dmatrix![a, b; b, c];
    let l = dmatrix![beta * b / r, beta * c / r];
    (k, l)
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn lqr_double_integrator_matches_closed_form() {
    let mut plant = LinearPlant::double_integrator_chain(1);
    let (q1, q2, r) = (3.0, 0.5, 0.2);
    let cfg = LqrConfig::new(dmatrix![q1, 0.0; 0.0, q2], dmatrix![r], dvector![1.0, 0.0]);
    let mut lqr = Lqr::new(cfg, &mut plant).unwrap();
    let (k, l) = care_2x2(0.0, 1.0, q1, q2, r);
    let d = lqr.diagnostics();
    // Backward-stable CARE solvers reach ~1e-14 relative here; 1e-10 leaves room.
    assert!(rel(&d.gain, &k) < 1e-10, "K {} vs {}", d.gain, k);
    assert!(rel(&d.feedback, &l) < 1e-10);
    assert!(d.riccati_residual < 1e-10);
    // Poles of s² + L2 s + L1.
    let disc = l[1] * l[1] - 4.0 * l[0];
    let fastest = if disc >= 0.0 {
        0.5 * (l[1] + disc.sqrt())
    } else {
        0.5 * l[1]
    };
    assert!((d.fastest_closed_loop_pole - fastest).abs() < 1e-9 * fastest);
    // One step: u = −L e.
    let mut u = DVector::zeros(1);
    let x = dvector![0.2, -0.3];
    lqr.control(0.0, &x, &mut plant, &mut u).unwrap();
    let e = &x - dvector![1.0, 0.0];
    assert!((u[0] + (l[0] * e[0] + l[1] * e[1])).abs() < 1e-12);
}

#[test]
fn pendulum_lqr_and_sdre_match_closed_form_and_hold_target() {
    let p = Pendulum {
        mass: 1.5,
        length: 0.7,
        damping: 0.3,
        g0: 9.81,
    };
    let inertia = p.mass * p.length * p.length;
    let (q1, q2, r) = (10.0, 1.0, 0.1);
    let target = dvector![1.0, 0.0];
    let mut plant = p.clone();
    let q = dmatrix![q1, 0.0; 0.0, q2];
    let mut lqr = Lqr::new(
        LqrConfig::new(q.clone(), dmatrix![r], target.clone()),
        &mut plant,
    )
    .unwrap();
    let (k, l) = care_2x2(p.damping / inertia, 1.0 / inertia, q1, q2, r);
    assert!(rel(&lqr.diagnostics().gain, &k) < 1e-10);
    // The pendulum's SDC does not depend on x: SDRE = LQR at every state.
    let mut sdre = Sdre::new(
        SdreConfig::new(q.clone(), dmatrix![r], target.clone()),
        &mut plant,
    )
    .unwrap();
    let (mut u1, mut u2) = (DVector::zeros(1), DVector::zeros(1));
    for x in [dvector![0.0, 0.0], dvector![2.0, -1.0], dvector![-0.5, 3.0]] {
        lqr.control(0.0, &x, &mut plant, &mut u1).unwrap();
        let d = sdre.control(0.0, &x, &mut plant, &mut u2).unwrap();
        assert!(rel(&d.gain, &k) < 1e-10);
        assert!((u1[0] - u2[0]).abs() < 1e-9 * u1[0].abs().max(1.0));
        // u = −L e + m g l sin q
        let e = &x - &target;
        let expect = -(l[0] * e[0] + l[1] * e[1]) + p.mass * p.g0 * p.length * x[0].sin();
        assert!((u1[0] - expect).abs() < 1e-9 * expect.abs().max(1.0));
    }
    // Closed loop: with gravity compensation the target is reached exactly.
    let run = simulate(&mut sdre, &mut plant, &dvector![0.0, 0.0], 1e-3, 10.0, 100).unwrap();
    assert!((run.x_final[0] - 1.0).abs() < 1e-8, "{}", run.x_final);
    // Without it the pendulum settles where L1 (q − q_des) + m g l sin q = 0 (bisection below).
    let mut cfg = LqrConfig::new(q, dmatrix![r], target.clone());
    cfg.gravity_compensation = false;
    let mut lqr_nogc = Lqr::new(cfg, &mut plant).unwrap();
    let run = simulate(
        &mut lqr_nogc,
        &mut plant,
        &dvector![0.0, 0.0],
        1e-3,
        20.0,
        100,
    )
    .unwrap();
    let f = |qq: f64| l[0] * (qq - 1.0) + p.mass * p.g0 * p.length * qq.sin();
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    let offset_q = 0.5 * (lo + hi);
    assert!(offset_q < 0.99, "the offset must be visible: {offset_q}");
    // Settled to 1e-6 after 20 s (slowest pole ~ -0.9 /s → e^-18).
    assert!(
        (run.x_final[0] - offset_q).abs() < 1e-6,
        "{} vs {}",
        run.x_final[0],
        offset_q
    );
}

#[test]
fn gravity_compensated_sdre_on_point_mass_is_lqr_plus_mg() {
    let (mass, g0) = (2.5, 9.81);
    let mut plant = PointMass { mass, g0 };
    let (q1, q2, r) = (100.0, 10.0, 0.5);
    let target = dvector![1.2, 0.0];
    let mut sdre = Sdre::new(
        SdreConfig::new(dmatrix![q1, 0.0; 0.0, q2], dmatrix![r], target.clone()),
        &mut plant,
    )
    .unwrap();
    let (_, l) = care_2x2(0.0, 1.0 / mass, q1, q2, r);
    let mut u = DVector::zeros(1);
    for x in [dvector![0.0, 0.0], dvector![1.0, 1.0], dvector![5.0, -2.0]] {
        sdre.control(0.0, &x, &mut plant, &mut u).unwrap();
        let e = &x - &target;
        let lqr_plus_mg = -(l[0] * e[0] + l[1] * e[1]) + mass * g0;
        assert!(
            (u[0] - lqr_plus_mg).abs() < 1e-9 * lqr_plus_mg.abs(),
            "{} {}",
            u[0],
            lqr_plus_mg
        );
    }
    let run = simulate(&mut sdre, &mut plant, &dvector![0.0, 0.0], 1e-3, 15.0, 100).unwrap();
    assert!((run.x_final[0] - 1.2).abs() < 1e-7);
    let last = run.samples.last().unwrap();
    assert!((last.u[0] - mass * g0).abs() < 1e-5);
}

/// Reference for the discrete tests: ZOH of the double integrator in closed form and the
/// recursion of eq. 33 written out with explicit inverses.
fn zoh_double_integrator(ts: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    (dmatrix![1.0, ts; 0.0, 1.0], dmatrix![0.5 * ts * ts; ts])
}

#[test]
fn horizon_spec_counts_like_the_paper_and_refuses_inconsistent_triples() {
    let h = HorizonSpec {
        horizon: Some(10.0),
        sample_time: None,
        points: Some(49),
    }
    .resolve()
    .unwrap();
    assert_eq!(h.steps, 48);
    assert!((h.sample_time - 10.0 / 48.0).abs() < 1e-15);
    let h = HorizonSpec {
        horizon: Some(2.0),
        sample_time: Some(0.5),
        points: None,
    }
    .resolve()
    .unwrap();
    assert_eq!((h.points, h.steps), (5, 4));
    let h = HorizonSpec {
        horizon: None,
        sample_time: Some(0.25),
        points: Some(9),
    }
    .resolve()
    .unwrap();
    assert!((h.horizon - 2.0).abs() < 1e-15);
    // Consistent triple accepted, inconsistent refused (Ts = tf/N_d is the other reading).
    assert!(HorizonSpec {
        horizon: Some(2.0),
        sample_time: Some(0.25),
        points: Some(9)
    }
    .resolve()
    .is_ok());
    let err = HorizonSpec {
        horizon: Some(2.0),
        sample_time: Some(2.0 / 9.0),
        points: Some(9),
    }
    .resolve()
    .unwrap_err();
    assert_eq!(err.variant_name(), "InvalidConfig");
    assert!(HorizonSpec {
        horizon: Some(2.0),
        sample_time: Some(0.3),
        points: None
    }
    .resolve()
    .is_err());
    assert!(HorizonSpec {
        horizon: Some(2.0),
        sample_time: None,
        points: None
    }
    .resolve()
    .is_err());
    assert!(HorizonSpec {
        horizon: Some(2.0),
        sample_time: None,
        points: Some(1)
    }
    .resolve()
    .is_err());
}

#[test]
fn discrete_sdre_gain_is_eq32_over_the_remaining_steps() {
    let mut plant = LinearPlant::double_integrator_chain(1);
    let q = dmatrix![1.0, 0.0; 0.0, 0.2];
    let r = dmatrix![0.5];
    let f = &q * 10.0;
    let spec = HorizonSpec {
        horizon: Some(2.0),
        sample_time: None,
        points: Some(21),
    };
    let mut ctrl = DiscreteSdre::new(
        DiscreteSdreConfig::new(q.clone(), r.clone(), f.clone(), spec, dvector![0.0, 0.0]),
        &mut plant,
    )
    .unwrap();
    let ts = ctrl.horizon().sample_time;
    assert_eq!(ctrl.sample_time(), Some(ts));
    let (ad, bd) = zoh_double_integrator(ts);
    let mut u = DVector::zeros(1);
    let x = dvector![0.3, -0.1];
    for k in [0usize, 5, 19] {
        let t = k as f64 * ts;
        let d = ctrl.control(t, &x, &mut plant, &mut u).unwrap();
        let (kref, lref) = riccati_recursion(&ad, &bd, &q, &r, &f, 20 - k);
        // Recursions of ≤ 20 steps of well-conditioned 2×2 algebra: agreement ~1e-13.
        assert!(
            rel(&d.feedback, &lref) < 1e-9,
            "k={k}: {} vs {}",
            d.feedback,
            lref
        );
        assert!(rel(&d.gain, &kref) < 1e-9);
        assert!(d.riccati_residual < 1e-10);
        assert!((u[0] + (lref * &x)[0]).abs() < 1e-9);
    }
    // After the horizon: the one-step-to-go gain (hold terminal).
    let d = ctrl.control(5.0, &x, &mut plant, &mut u).unwrap();
    let (_, l1) = riccati_recursion(&ad, &bd, &q, &r, &f, 1);
    assert!(rel(&d.feedback, &l1) < 1e-9);
}

#[test]
fn dlqr_matches_converged_recursion_and_holds_with_gravity() {
    let (mass, g0) = (2.0, 9.81);
    let mut plant = PointMass { mass, g0 };
    let q = dmatrix![2.0, 0.0; 0.0, 0.5];
    let r = dmatrix![0.1];
    let ts = 0.02;
    let mut cfg = DlqrConfig::new(q.clone(), r.clone(), dvector![0.5, 0.0], ts);
    cfg.gravity_evaluation = GravityEvaluation::AtSample;
    let mut dlqr = Dlqr::new(cfg, &mut plant).unwrap();
    let (ad, bd) = zoh_double_integrator(ts);
    let bd = bd / mass;
    let (kref, lref) = riccati_recursion(&ad, &bd, &q, &r, &q, 5000);
    assert!(rel(&dlqr.diagnostics().gain, &kref) < 1e-8);
    assert!(rel(&dlqr.diagnostics().feedback, &lref) < 1e-8);
    let run = simulate(&mut dlqr, &mut plant, &dvector![0.0, 0.0], 1e-3, 20.0, 10).unwrap();
    assert!((run.x_final[0] - 0.5).abs() < 1e-7, "{}", run.x_final);
}

#[test]
fn discrete_sdre_gravity_after_the_hold_reaches_target_on_pendulum() {
    // Both gravity evaluations reach the target on a pendulum (g varies with q).
    for eval in [GravityEvaluation::Continuous, GravityEvaluation::AtSample] {
        let mut plant = Pendulum {
            mass: 1.0,
            length: 0.5,
            damping: 0.05,
            g0: 9.81,
        };
        let q = dmatrix![5.0, 0.0; 0.0, 0.5];
        let spec = HorizonSpec {
            horizon: Some(6.0),
            sample_time: Some(0.01),
            points: None,
        };
        let mut cfg =
            DiscreteSdreConfig::new(q.clone(), dmatrix![0.1], q * 10.0, spec, dvector![0.8, 0.0]);
        cfg.gravity_evaluation = eval;
        let mut ctrl = DiscreteSdre::new(cfg, &mut plant).unwrap();
        let run = simulate(&mut ctrl, &mut plant, &dvector![0.0, 0.0], 1e-3, 6.0, 10).unwrap();
        // Tolerance: the terminal weight only pins the error to ~1e-4 rad at t_f with these weights.
        assert!(
            (run.x_final[0] - 0.8).abs() < 2e-3,
            "{eval:?}: {}",
            run.x_final
        );
    }
}

#[test]
fn sddre_matches_sdre_far_from_horizon_and_f_at_horizon() {
    let mut plant = LinearPlant::double_integrator_chain(2);
    let q = DMatrix::from_diagonal(&dvector![1.0, 2.0, 0.5, 0.3]);
    let r = DMatrix::from_diagonal(&dvector![0.2, 0.4]);
    let f = &q * 2.0;
    let x_des = DVector::zeros(4);
    let mut sddre = Sddre::new(
        SddreConfig::new(q.clone(), r.clone(), f.clone(), 20.0, x_des.clone()),
        &mut plant,
    )
    .unwrap();
    let mut sdre = Sdre::new(
        SdreConfig::new(q.clone(), r.clone(), x_des.clone()),
        &mut plant,
    )
    .unwrap();
    let x = dvector![0.1, 0.2, 0.3, 0.4];
    let mut u = DVector::zeros(2);
    let kss = sdre
        .control(0.0, &x, &mut plant, &mut u)
        .unwrap()
        .gain
        .clone();
    // τ = 20 s with slowest closed-loop pole ~ -1 /s: K(τ) = K_ss to e^-40.
    let k0 = sddre
        .control(0.0, &x, &mut plant, &mut u)
        .unwrap()
        .gain
        .clone();
    assert!(rel(&k0, &kss) < 1e-8, "{k0} vs {kss}");
    // At t = t_f, K = F; after t_f, held at F (default).
    let k_tf = sddre
        .control(20.0, &x, &mut plant, &mut u)
        .unwrap()
        .gain
        .clone();
    assert!(rel(&k_tf, &f) < 1e-12);
    let k_after = sddre
        .control(25.0, &x, &mut plant, &mut u)
        .unwrap()
        .gain
        .clone();
    assert!(rel(&k_after, &f) < 1e-12);
    // Receding: after t_f the time-to-go is the full horizon again.
    let mut cfg = SddreConfig::new(q.clone(), r.clone(), f.clone(), 20.0, x_des.clone());
    cfg.after_horizon = AfterHorizon::Receding;
    cfg.dre_residual = true;
    let mut rec = Sddre::new(cfg, &mut plant).unwrap();
    let d = rec.control(25.0, &x, &mut plant, &mut u).unwrap();
    assert!(rel(&d.gain, &kss) < 1e-8);
    // The DRE residual by central difference: O(δ²) + rounding/δ ≈ 1e-6 at worst here.
    let d = rec.control(19.0, &x, &mut plant, &mut u).unwrap();
    assert!(d.riccati_residual < 1e-5, "{}", d.riccati_residual);
    // Integration route agrees with the closed form (rtol 1e-10 → ~1e-8 relative).
    let mut cfg = SddreConfig::new(q, r, f, 20.0, x_des);
    cfg.route = ballast_control::SddreRoute::Integration { rtol: 1e-10 };
    let mut int = Sddre::new(cfg, &mut plant).unwrap();
    let ki = int
        .control(18.5, &x, &mut plant, &mut u)
        .unwrap()
        .gain
        .clone();
    let kc = sddre
        .control(18.5, &x, &mut plant, &mut u)
        .unwrap()
        .gain
        .clone();
    assert!(rel(&ki, &kc) < 1e-7, "{ki} vs {kc}");
}

/// A plant whose input vanishes at x[0] = 0: B(x) = [0; x0], A = [[0, 1], [0, 0]].
struct VanishingInput;
impl Plant for VanishingInput {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn sdc(
        &mut self,
        x: &DVector<f64>,
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        a.fill(0.0);
        a[(0, 1)] = 1.0;
        b[(0, 0)] = 0.0;
        b[(1, 0)] = x[0];
        Ok(())
    }
    fn gravity(&mut self, _x: &DVector<f64>, g: &mut DVector<f64>) -> Result<(), ControlError> {
        g.fill(0.0);
        Ok(())
    }
    fn dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xd: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        xd[0] = x[1];
        xd[1] = x[0] * u[0];
        Ok(())
    }
}

#[test]
fn loss_of_controllability_is_a_typed_error_or_a_held_gain() {
    let mut plant = VanishingInput;
    let q = DMatrix::identity(2, 2);
    let r = dmatrix![1.0];
    let mut u = DVector::zeros(1);
    let mut stop = Sdre::new(
        SdreConfig::new(q.clone(), r.clone(), dvector![1.0, 0.0]),
        &mut plant,
    )
    .unwrap();
    let err = stop
        .control(0.7, &dvector![0.0, 0.5], &mut plant, &mut u)
        .unwrap_err();
    match &err {
        ControlError::Uncontrollable { t, state, rank, n } => {
            assert_eq!(*t, Some(0.7));
            assert_eq!(state, &vec![0.0, 0.5]);
            assert_eq!((*rank, *n), (0, 2)); // B(x) = 0: nothing reachable
        }
        other => panic!("wrong error {other}"),
    }
    assert_eq!(err.time(), Some(0.7));
    // Hold last gain: a good step first, then the bad state is bridged with the old gain.
    let mut cfg = SdreConfig::new(q.clone(), r.clone(), dvector![1.0, 0.0]);
    cfg.common.failure_policy = FailurePolicy::HoldLastGain;
    let mut hold = Sdre::new(cfg.clone(), &mut plant).unwrap();
    // The very first step has nothing to hold: error.
    assert!(hold
        .control(0.0, &dvector![0.0, 0.0], &mut plant, &mut u)
        .is_err());
    let l_good = hold
        .control(0.1, &dvector![0.5, 0.0], &mut plant, &mut u)
        .unwrap()
        .feedback
        .clone();
    let d = hold
        .control(0.2, &dvector![0.0, 0.1], &mut plant, &mut u)
        .unwrap();
    assert!(d.held_gain);
    assert!(!d.controllable);
    assert_eq!(d.failure, Some("Uncontrollable"));
    assert_eq!(d.feedback, l_good);
    let e = dvector![-1.0, 0.1];
    assert!((u[0] + (&l_good * e)[0]).abs() < 1e-12);
    // Back to a good state: fresh gain again.
    let d = hold
        .control(0.3, &dvector![0.5, 0.0], &mut plant, &mut u)
        .unwrap();
    assert!(!d.held_gain && d.controllable);
    // Non-finite state: typed error, never a panic.
    let err = stop
        .control(0.0, &dvector![f64::NAN, 0.0], &mut plant, &mut u)
        .unwrap_err();
    assert_eq!(err.variant_name(), "NonFinite");
    // Wrong dimension.
    let err = stop
        .control(0.0, &dvector![0.0], &mut plant, &mut u)
        .unwrap_err();
    assert_eq!(err.variant_name(), "DimensionMismatch");
}

#[test]
fn saturation_is_applied_outside_the_law_and_reported() {
    let mut plant = LinearPlant::double_integrator_chain(2)
        .with_bounds(dvector![-1.0, -0.5], dvector![1.0, 0.5]);
    let q = DMatrix::identity(4, 4) * 100.0;
    let r = DMatrix::identity(2, 2);
    let mut lqr = Lqr::new(
        LqrConfig::new(q.clone(), r.clone(), DVector::zeros(4)),
        &mut plant,
    )
    .unwrap();
    let mut u = DVector::zeros(2);
    let d = lqr
        .control(0.0, &dvector![1.0, 0.001, 0.0, 0.0], &mut plant, &mut u)
        .unwrap();
    assert!(d.saturated);
    assert_eq!(d.saturated_inputs, 1);
    assert_eq!(u[0], -1.0);
    assert!(d.u_unsaturated[0] < -1.0);
    assert!(u[1].abs() < 0.5);
    // Saturation off.
    let mut cfg = LqrConfig::new(q, r, DVector::zeros(4));
    cfg.common.saturation = Saturation::None;
    let mut free = Lqr::new(cfg, &mut plant).unwrap();
    let d = free
        .control(0.0, &dvector![1.0, 0.001, 0.0, 0.0], &mut plant, &mut u)
        .unwrap();
    assert!(!d.saturated && u[0] < -1.0);
}

#[test]
fn a_closed_loop_faster_than_the_step_is_reported() {
    // Tiny inertia (1e-5 kg m²) with a velocity weight: closed loop s² + β L2 s + β L1 with
    // β = 1e5, poles ≈ −1e4 and −10 (from the closed-form gain).
    let p = Pendulum {
        mass: 1e-3,
        length: 0.1,
        damping: 0.0,
        g0: 9.81,
    };
    let mut plant = p.clone();
    let (q1, q2, r) = (1.0, 1e-2, 1.0);
    let mut sdre = Sdre::new(
        SdreConfig::new(dmatrix![q1, 0.0; 0.0, q2], dmatrix![r], dvector![0.5, 0.0]),
        &mut plant,
    )
    .unwrap();
    let beta = 1.0 / (p.mass * p.length * p.length);
    let (_, l) = care_2x2(0.0, beta, q1, q2, r);
    let (c1, c0) = (beta * l[1], beta * l[0]);
    let fastest = 0.5 * (c1 + (c1 * c1 - 4.0 * c0).sqrt());
    let mut u = DVector::zeros(1);
    let d = sdre
        .control(0.0, &dvector![0.0, 0.0], &mut plant, &mut u)
        .unwrap();
    assert!(fastest > 9e3 && fastest < 1.1e4, "{fastest}");
    assert!((d.fastest_closed_loop_pole - fastest).abs() < 1e-6 * fastest);
    assert!(d.exceeds_step(1e-3));
    assert!(!d.exceeds_step(1e-5));
    // And indeed RK4 at 1 ms blows up, at 10 µs it does not.
    assert!(simulate(&mut sdre, &mut plant, &dvector![0.0, 0.0], 1e-3, 0.2, 1000).is_err());
    let run = simulate(&mut sdre, &mut plant, &dvector![0.0, 0.0], 1e-5, 0.01, 1000).unwrap();
    assert!(run.x_final.iter().all(|v| v.is_finite()));
}

#[test]
fn baselines_reach_the_target_with_gravity_and_miss_without() {
    let p = Pendulum {
        mass: 1.0,
        length: 0.5,
        damping: 0.1,
        g0: 9.81,
    };
    let target = dvector![1.0, 0.0];
    for gc in [true, false] {
        let mut plant = p.clone();
        let mut cfg = PdConfig::new(dvector![20.0], dvector![4.0], target.clone());
        cfg.gravity_compensation = gc;
        let mut pd = PdGravity::new(cfg.clone(), &mut plant).unwrap();
        let run = simulate(&mut pd, &mut plant, &dvector![0.0, 0.0], 1e-3, 20.0, 100).unwrap();
        let mut ct_cfg = PdConfig::new(dvector![25.0], dvector![10.0], target.clone());
        ct_cfg.gravity_compensation = gc;
        let mut ct = ComputedTorque::new(ct_cfg, &mut plant).unwrap();
        let run_ct = simulate(&mut ct, &mut plant, &dvector![0.0, 0.0], 1e-3, 10.0, 100).unwrap();
        if gc {
            assert!((run.x_final[0] - 1.0).abs() < 1e-6, "{}", run.x_final);
            assert!((run_ct.x_final[0] - 1.0).abs() < 1e-6, "{}", run_ct.x_final);
        } else {
            assert!((run.x_final[0] - 1.0).abs() > 0.05);
            assert!((run_ct.x_final[0] - 1.0).abs() > 0.05);
        }
    }
    let mut plant = p;
    let ct = ComputedTorque::new(
        PdConfig::new(dvector![25.0], dvector![10.0], target),
        &mut plant,
    )
    .unwrap();
    // s² + 10 s + 25: double root at −5.
    let _ = ct;
}

#[test]
fn computed_torque_refuses_a_plant_without_mechanical_terms_at_construction() {
    // A linear plant has no M(q), h(q, q̇): refused when built (it used to fail at the first
    // step with NotMechanical, after a simulation had started).
    let mut plant = LinearPlant::double_integrator_chain(1);
    let r = ComputedTorque::new(
        PdConfig::new(dvector![25.0], dvector![10.0], dvector![0.0, 0.0]),
        &mut plant,
    );
    match r {
        Err(ballast_control::ControlError::InvalidConfig { field, .. }) => {
            assert_eq!(field, "plant")
        }
        Err(other) => panic!("{other:?}"),
        Ok(_) => panic!("a linear plant was accepted"),
    }
}

#[test]
fn invalid_configurations_are_refused() {
    let mut plant = LinearPlant::double_integrator_chain(1);
    let bad_r = LqrConfig::new(DMatrix::identity(2, 2), dmatrix![0.0], dvector![0.0, 0.0]);
    assert_eq!(
        Lqr::new(bad_r, &mut plant).unwrap_err().variant_name(),
        "InvalidConfig"
    );
    let asym = LqrConfig::new(
        dmatrix![1.0, 0.5; 0.0, 1.0],
        dmatrix![1.0],
        dvector![0.0, 0.0],
    );
    assert_eq!(
        Lqr::new(asym, &mut plant).unwrap_err().variant_name(),
        "InvalidConfig"
    );
    let wrong = LqrConfig::new(DMatrix::identity(3, 3), dmatrix![1.0], dvector![0.0, 0.0]);
    assert_eq!(
        Lqr::new(wrong, &mut plant).unwrap_err().variant_name(),
        "DimensionMismatch"
    );
    let mut c = SddreConfig::new(
        DMatrix::identity(2, 2),
        dmatrix![1.0],
        DMatrix::identity(2, 2),
        -1.0,
        dvector![0.0, 0.0],
    );
    assert!(Sddre::new(c.clone(), &mut plant).is_err());
    c.horizon = 1.0;
    c.common = CommonOptions {
        saturation: Saturation::Bounds {
            lo: dvector![1.0],
            hi: dvector![0.0],
        },
        ..CommonOptions::default()
    };
    assert!(Sddre::new(c, &mut plant).is_err());
}

/// A state-dependent toy plant: A(x) = [[0, 1], [−x0², −0.1]], B(x) = [0; 1 + x1²].
struct Varying;
impl Plant for Varying {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn sdc(
        &mut self,
        x: &DVector<f64>,
        a: &mut DMatrix<f64>,
        b: &mut DMatrix<f64>,
    ) -> Result<(), ControlError> {
        a.copy_from(&dmatrix![0.0, 1.0; -x[0] * x[0], -0.1]);
        b[(0, 0)] = 0.0;
        b[(1, 0)] = 1.0 + x[1] * x[1];
        Ok(())
    }
    fn gravity(&mut self, _x: &DVector<f64>, g: &mut DVector<f64>) -> Result<(), ControlError> {
        g.fill(0.0);
        Ok(())
    }
    fn dynamics(
        &mut self,
        x: &DVector<f64>,
        u: &DVector<f64>,
        xd: &mut DVector<f64>,
    ) -> Result<(), ControlError> {
        xd[0] = x[1];
        xd[1] = -x[0].powi(3) - 0.1 * x[1] + (1.0 + x[1] * x[1]) * u[0];
        Ok(())
    }
}

#[test]
fn warm_started_sdre_meets_the_cold_residual_along_a_path() {
    let mut plant = Varying;
    let cfg = SdreConfig::new(
        dmatrix![2.0, 0.0; 0.0, 1.0],
        dmatrix![0.5],
        dvector![0.0, 0.0],
    );
    let mut warm = Sdre::new(cfg.clone(), &mut plant).unwrap();
    let mut cold_cfg = cfg;
    cold_cfg.warm_start = false;
    let mut cold = Sdre::new(cold_cfg, &mut plant).unwrap();
    let (mut u1, mut u2) = (DVector::zeros(1), DVector::zeros(1));
    for k in 0..200 {
        let s = k as f64 * 0.02;
        let x = dvector![2.0 * (1.0 - s / 4.0) * s.cos(), 1.5 * s.sin()];
        let dw = warm.control(s, &x, &mut plant, &mut u1).unwrap().clone();
        let dc = cold.control(s, &x, &mut plant, &mut u2).unwrap();
        // Same residual class as a cold solve (the riccati crate's contract), same solution.
        assert!(
            dw.riccati_residual <= (10.0 * dc.riccati_residual).max(1e-12),
            "{k}"
        );
        assert!(rel(&dw.gain, &dc.gain) < 1e-9, "{k}");
        assert!((u1[0] - u2[0]).abs() < 1e-9 * u2[0].abs().max(1.0));
    }
    assert_eq!(warm.cold_fallbacks, 0);
}

#[test]
fn a_failed_riccati_solve_is_a_typed_error_with_state_and_time() {
    // Unstabilizable: an unstable mode the input does not reach. With the rank test off, the CARE
    // itself must fail and say so.
    let a = dmatrix![1.0, 0.0; 0.0, 0.0];
    let b = dmatrix![0.0; 1.0];
    let mut plant = LinearPlant::new(a, b, dvector![0.0]).unwrap();
    let mut cfg = SdreConfig::new(DMatrix::identity(2, 2), dmatrix![1.0], dvector![0.0, 0.0]);
    cfg.common.check_controllability = false;
    let mut sdre = Sdre::new(cfg, &mut plant).unwrap();
    let mut u = DVector::zeros(1);
    let err = sdre
        .control(1.25, &dvector![0.1, 0.2], &mut plant, &mut u)
        .unwrap_err();
    assert_eq!(err.variant_name(), "Riccati");
    assert_eq!(err.time(), Some(1.25));
    assert_eq!(err.state(), Some(&[0.1, 0.2][..]));
}
