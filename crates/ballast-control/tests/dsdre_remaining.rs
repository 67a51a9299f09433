//! The discrete SDRE sweeps only the remaining steps at each sample (issue 13 item 5): at
//! sample k of an N-step horizon the recursion of eq. 33 runs N − k times (counted by the
//! sweep), N(N + 1)/2 steps per run instead of N² for a full sweep per sample, and the gain
//! applied is still the one of the full N-step recursion at index k.
//!
//! System: the 12-state chain of six double integrators, N_d = 49 (48 steps, 10 s),
//! Q = I, R = I, F = 10 Q. Reference: the recursion written out with nalgebra (explicit inverse
//! of BᵀKB + R, products in the paper's order), on the ZOH pair of the controller's own
//! discretization of the same (A, B) (ZOH of a nilpotent A: exact to rounding). Tolerance 1e-9
//! relative (48 steps of well-conditioned 12 × 12 algebra agree to ~1e-14; the margin absorbs
//! the different product order, and fails on a gain read from the wrong index, which differs
//! by ≥ 1e-3 between neighbouring steps here).

mod common;

use ballast_control::{
    AfterHorizon, Controller, DiscreteSdre, DiscreteSdreConfig, HorizonSpec, LinearPlant,
};
use ballast_riccati::zoh;
use common::riccati_recursion;
use nalgebra::{DMatrix, DVector};

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

fn controller(after: AfterHorizon) -> (DiscreteSdre, LinearPlant, DMatrix<f64>, DMatrix<f64>) {
    let mut plant = LinearPlant::double_integrator_chain(6);
    let n = 12;
    let q = DMatrix::identity(n, n);
    let r = DMatrix::identity(6, 6);
    let f = &q * 10.0;
    let spec = HorizonSpec {
        horizon: Some(10.0),
        sample_time: None,
        points: Some(49),
    };
    let mut cfg = DiscreteSdreConfig::new(q, r, f, spec, DVector::zeros(n));
    cfg.after_horizon = after;
    let ctrl = DiscreteSdre::new(cfg, &mut plant).unwrap();
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 6);
    for i in 0..6 {
        a[(i, 6 + i)] = 1.0;
        b[(6 + i, i)] = 1.0;
    }
    let ts = ctrl.horizon().sample_time;
    let (ad, bd) = zoh(&a, &b, ts).unwrap();
    (ctrl, plant, ad, bd)
}

#[test]
fn discrete_sdre_sweeps_only_the_remaining_steps() {
    let (mut ctrl, mut plant, ad, bd) = controller(AfterHorizon::HoldTerminal);
    let steps = ctrl.horizon().steps;
    assert_eq!(steps, 48);
    let ts = ctrl.horizon().sample_time;
    let (q, r) = (DMatrix::identity(12, 12), DMatrix::identity(6, 6));
    let f = &q * 10.0;
    let mut u = DVector::zeros(6);
    let mut total = 0;
    for k in 0..steps {
        let x = DVector::from_fn(12, |i, _| 0.1 * (i as f64 + 1.0) * (k as f64 * 0.3).cos());
        let d = ctrl.control(k as f64 * ts, &x, &mut plant, &mut u).unwrap();
        let (gain, feedback) = (d.gain.clone(), d.feedback.clone());
        assert_eq!(
            ctrl.last_sweep_steps(),
            steps - k,
            "sample {k}: the sweep must run the N − k remaining steps only"
        );
        total += ctrl.last_sweep_steps();
        if k % 7 == 0 || k + 1 == steps {
            let (kref, lref) = riccati_recursion(&ad, &bd, &q, &r, &f, steps - k);
            assert!(
                rel(&gain, &kref) < 1e-9,
                "sample {k}: K {:e}",
                rel(&gain, &kref)
            );
            assert!(
                rel(&feedback, &lref) < 1e-9,
                "sample {k}: L {:e}",
                rel(&feedback, &lref)
            );
        }
    }
    // O(remaining): N(N + 1)/2 recursion steps per run, not N² (a full sweep per sample)
    assert_eq!(total, steps * (steps + 1) / 2);
    // after the horizon (hold terminal): the one-step-to-go gain, one step swept
    let x = DVector::from_element(12, 0.05);
    ctrl.control(10.5, &x, &mut plant, &mut u).unwrap();
    assert_eq!(ctrl.last_sweep_steps(), 1);
}

#[test]
fn receding_mode_after_the_horizon_sweeps_the_whole_horizon() {
    let (mut ctrl, mut plant, _, _) = controller(AfterHorizon::Receding);
    let mut u = DVector::zeros(6);
    let x = DVector::from_element(12, 0.05);
    ctrl.control(11.0, &x, &mut plant, &mut u).unwrap();
    assert_eq!(ctrl.last_sweep_steps(), ctrl.horizon().steps);
}
