//! Solve one symmetric positive definite system two ways, Cholesky and LU, on column-major
//! slices without allocating, and check the residual `‖A x − b‖∞`.
//!
//! `cargo run --release -p ballast-linalg --example spd_solve`
use ballast_linalg::{chol_solve, cholesky_checked, gemm, lu_factor, lu_solve};

fn main() {
    let n = 3;
    // A = [[4, 1, 0], [1, 3, 1], [0, 1, 2]], column-major
    let a = [4.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 2.0];
    let b = [1.0, 2.0, 3.0];

    let mut l = a;
    cholesky_checked(n, &mut l, 1e-13).expect("A is positive definite");
    let mut x_chol = b;
    chol_solve(n, &l, &mut x_chol, 1);

    let (mut lu, mut piv) = (a, [0usize; 3]);
    let rcond = lu_factor(n, &mut lu, &mut piv);
    let mut x_lu = b;
    lu_solve(n, &lu, &piv, &mut x_lu, 1);

    let mut ax = [0.0; 3];
    gemm(n, 1, n, 1.0, &a, n, &x_chol, n, 0.0, &mut ax, n);
    let res = ax
        .iter()
        .zip(&b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    println!("x (Cholesky) = {x_chol:?}");
    println!("x (LU)       = {x_lu:?}  (pivot ratio {rcond:.3})");
    println!("‖A x − b‖∞  = {res:.1e}");
    assert!(res < 1e-14);
    assert!(x_chol.iter().zip(&x_lu).all(|(p, q)| (p - q).abs() < 1e-14));
}
