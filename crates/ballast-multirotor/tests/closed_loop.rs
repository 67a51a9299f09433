//! Closed loop with `ballast_control::Lqr` through the `Plant` interface: with gravity
//! compensation the vehicle reaches the target; without it the rotors are asked for negative ω²,
//! get clipped to ω_min, and the vehicle sinks (the paper's failure, seen as physics, not NaN).

use ballast_control::{Controller, Lqr, LqrConfig, Plant};
use ballast_multirotor::{ActuatedVehicle, AllocationStrategy, VehicleParams};
use nalgebra::{DMatrix, DVector};

fn run(
    gravity_compensation: bool,
    strategy: AllocationStrategy,
) -> (DVector<f64>, ActuatedVehicle) {
    let p = VehicleParams::default();
    let mut v = ActuatedVehicle::new(&p, strategy).unwrap();
    let mut x_des = DVector::zeros(12);
    x_des[0] = 0.3;
    x_des[1] = -0.2;
    x_des[2] = 0.5;
    let mut qd = vec![10.0; 3];
    qd.extend([10.0; 3]);
    qd.extend([1.0; 3]);
    qd.extend([0.1; 3]);
    let q = DMatrix::from_diagonal(&DVector::from_vec(qd));
    let mut cfg = LqrConfig::new(q, DMatrix::identity(6, 6), x_des);
    cfg.gravity_compensation = gravity_compensation;
    let mut lqr = Lqr::new(cfg, &mut v).unwrap();
    let (mut x, mut u, mut xd) = (DVector::zeros(12), DVector::zeros(6), DVector::zeros(12));
    let dt = 1e-3;
    for k in 0..15_000 {
        lqr.control(k as f64 * dt, &x, &mut v, &mut u).unwrap();
        v.dynamics(&x, &u, &mut xd).unwrap();
        x += &xd * dt;
        assert!(x.iter().all(|c| c.is_finite()), "step {k}");
    }
    (x, v)
}

#[test]
fn lqr_with_gravity_compensation_reaches_the_target() {
    for strategy in [
        AllocationStrategy::Clip,
        AllocationStrategy::BoundedLeastSquares,
    ] {
        let (x, v) = run(true, strategy);
        let e = ((x[0] - 0.3).powi(2) + (x[1] + 0.2).powi(2) + (x[2] - 0.5).powi(2)).sqrt();
        println!(
            "{strategy:?}: final position error {e:e} m, stats {:?}",
            v.stats()
        );
        // Level target: the trim speeds (2829 rpm) are inside the band, so the loop settles
        // exactly (explicit Euler at 1 ms keeps the equilibrium); 15 s ≫ the slowest pole.
        assert!(e < 1e-3, "{strategy:?}: {e}");
        assert_eq!(v.last_allocation().saturated_count, 0);
    }
}

#[test]
fn without_gravity_compensation_the_vehicle_sinks() {
    let (x, v) = run(false, AllocationStrategy::Clip);
    let s = v.stats();
    println!("final z {} m, stats {s:?}", x[2]);
    assert!(s.negative_calls > 0);
    assert_eq!(s.first_negative_call, Some(0));
    // It ends below the start (0 m), far from the 0.5 m target.
    assert!(x[2] < 0.0, "{}", x[2]);
}
