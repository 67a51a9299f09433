//! LQR of a double integrator by the continuous algebraic Riccati equation
//! `Aᵀ X + X A − X B R⁻¹ Bᵀ X + Q = 0` (closed form `X = [[√3, 1], [1, √3]]`, `K = [1, √3]`
//! for Q = I, R = 1), with the solver object used for repeated solves of one shape.
//!
//! `cargo run --release -p ballast-riccati --example double_integrator`
use ballast_riccati::{Care, RiccatiError};
use nalgebra::DMatrix;

fn main() -> Result<(), RiccatiError> {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let (q, r) = (DMatrix::identity(2, 2), DMatrix::identity(1, 1));
    let mut solver = Care::new(2, 1);
    let sol = solver.solve(&a, &b, &q, &r, None)?;
    println!("X = {:.15}", sol.x);
    println!("K = {:.15}", sol.gain);
    println!(
        "relative residual {:.1e}, slowest closed-loop real part {:.4}",
        sol.rel_residual, sol.closed_loop_max_real_part
    );
    assert!((sol.x[(0, 0)] - 3f64.sqrt()).abs() < 1e-14);
    assert!((sol.gain[(0, 1)] - 3f64.sqrt()).abs() < 1e-14);
    Ok(())
}
