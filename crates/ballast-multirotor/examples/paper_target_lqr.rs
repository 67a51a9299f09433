//! The paper's target x_des = [-0.5, -0.75, 0.8, 0.1, 0.05, -0.05, 0...] with its Q, R = I, flown
//! by a constant-gain LQR (gravity compensated) through the mixer, both strategies; prints the
//! final error and how many allocations saturated. (The paper uses a discrete SDRE; this is a
//! quick look at what the rotor band does to the target attitude.)
use ballast_control::{Controller, Lqr, LqrConfig, Plant};
use ballast_multirotor::{rad_s_to_rpm, ActuatedVehicle, AllocationStrategy, VehicleParams};
use nalgebra::{DMatrix, DVector};

fn main() {
    // `-- wide`: a band containing the speeds the target needs, [240, 340] rad/s.
    let mut p = VehicleParams::default();
    if std::env::args().any(|a| a == "wide") {
        p.omega_min = 240.0;
        p.omega_max = 340.0;
    }
    let xd: [f64; 12] = [
        -0.5, -0.75, 0.8, 0.1, 0.05, -0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    let x_des = DVector::from_row_slice(&xd);
    let mut qd = vec![0.1; 3];
    qd.extend([0.01; 3]);
    qd.extend([0.2; 3]);
    qd.extend([0.001; 3]);
    for strategy in [
        AllocationStrategy::Clip,
        AllocationStrategy::BoundedLeastSquares,
    ] {
        let mut v = ActuatedVehicle::new(&p, strategy).unwrap();
        let q = DMatrix::from_diagonal(&DVector::from_vec(qd.clone()));
        let cfg = LqrConfig::new(q, DMatrix::identity(6, 6), x_des.clone());
        let mut lqr = Lqr::new(cfg, &mut v).unwrap();
        let (mut x, mut u, mut xdot) = (DVector::zeros(12), DVector::zeros(6), DVector::zeros(12));
        let dt = 1e-3;
        for k in 0..10_000 {
            lqr.control(k as f64 * dt, &x, &mut v, &mut u).unwrap();
            v.dynamics(&x, &u, &mut xdot).unwrap();
            x += &xdot * dt;
        }
        let e = &x - &x_des;
        let rpm: Vec<String> = v
            .last_allocation()
            .omega
            .iter()
            .map(|w| format!("{:.0}", rad_s_to_rpm(*w)))
            .collect();
        println!(
            "{strategy:?}: position error {:.4} m, attitude (phi, theta, psi) = ({:.4}, {:.4}, {:.4}), \
             final rpm [{}], saturated {} of {} allocations",
            e.rows(0, 3).norm(),
            x[3],
            x[4],
            x[5],
            rpm.join(", "),
            v.stats().saturated_calls,
            v.stats().calls
        );
    }
}
