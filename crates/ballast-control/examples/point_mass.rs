//! Gravity-compensated LQR, `u = −K (x − x_des) + g`, holding a 2 kg point mass 1 m up against
//! gravity (explicit Euler, 1 ms, 10 s), and the controller's diagnostics.
//!
//! `cargo run --release -p ballast-control --example point_mass`
use ballast_control::{Controller, Lqr, LqrConfig, Plant, PointMass};
use nalgebra::{dmatrix, dvector, DVector};

fn main() {
    let mut plant = PointMass {
        mass: 2.0,
        g0: 9.81,
    };
    let cfg = LqrConfig::new(
        dmatrix![100.0, 0.0; 0.0, 10.0],
        dmatrix![1.0],
        dvector![1.0, 0.0],
    );
    let mut lqr = Lqr::new(cfg, &mut plant).expect("a stabilizable plant");
    let (mut x, mut u, mut xdot) = (dvector![0.0, 0.0], DVector::zeros(1), DVector::zeros(2));
    for k in 0..10_000 {
        lqr.control(k as f64 * 1e-3, &x, &mut plant, &mut u)
            .expect("control step");
        plant.dynamics(&x, &u, &mut xdot).expect("dynamics");
        x += &xdot * 1e-3;
    }
    println!("x(10 s) = [{:.6} m, {:.2e} m/s]", x[0], x[1]);
    println!("u(10 s) = {:.4} N (m g0 = {:.4} N)", u[0], 2.0 * 9.81);
    println!("feedback = {:?}", lqr.diagnostics().feedback.as_slice());
    assert!((x[0] - 1.0).abs() < 1e-6);
}
