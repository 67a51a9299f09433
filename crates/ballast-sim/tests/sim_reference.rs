//! The closed loop against closed-form references: a double integrator under LQR (Q = I, R = 1,
//! gain L = [1, √3] by hand from the 2×2 CARE), continuous and sampled with zero-order hold.
use ballast_control::{LinearPlant, Lqr, LqrConfig};
use ballast_sim::scenario::IntegratorKind;
use ballast_sim::sim::{simulate, Saturation, SimSettings};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};

fn run(settings: SimSettings, x0: [f64; 2]) -> DVector<f64> {
    let mut plant = LinearPlant::double_integrator_chain(1);
    let cfg = LqrConfig::new(
        DMatrix::identity(2, 2),
        DMatrix::identity(1, 1),
        DVector::zeros(2),
    );
    let mut ctrl = Lqr::new(cfg, &mut plant).unwrap();
    let mut act = Saturation::unbounded(1);
    let names = vec!["q".to_string(), "qd".to_string()];
    let out = simulate(
        &mut plant,
        &mut ctrl,
        &mut act,
        &DVector::from_row_slice(&x0),
        &names,
        &settings,
    )
    .unwrap();
    assert!(out.failure.is_none(), "{:?}", out.failure);
    out.final_x
}

/// x(t) = e^{A_cl t} x0 with A_cl = [[0, 1], [−1, −√3]]: eigenvalues −√3/2 ± i/2, so
/// x(t) = e^{−√3 t/2} (cos(t/2) I + 2 sin(t/2) (A_cl + √3/2 I)) x0.
fn exact_continuous(t: f64, x0: [f64; 2]) -> Vector2<f64> {
    let s3 = 3f64.sqrt();
    let acl = Matrix2::new(0.0, 1.0, -1.0, -s3);
    let e = (-s3 * t / 2.0).exp();
    let m = (Matrix2::identity() * (t / 2.0).cos()
        + (acl + Matrix2::identity() * (s3 / 2.0)) * (2.0 * (t / 2.0).sin()))
        * e;
    m * Vector2::new(x0[0], x0[1])
}

#[test]
fn continuous_control_matches_the_closed_form() {
    let x0 = [1.0, -0.5];
    let want = exact_continuous(3.0, x0);
    for (integ, tol) in [(IntegratorKind::Rk4, 1e-10), (IntegratorKind::Dopri5, 1e-8)] {
        let s = SimSettings {
            duration: 3.0,
            integrator: integ,
            step: 1e-3,
            control_period: Some(0.0),
            record_period: Some(0.1),
            rtol: 1e-10,
            atol: 1e-12,
            ..SimSettings::default()
        };
        let x = run(s, x0);
        // RK4 at h = 1 ms: global error ~ h^4 ≈ 1e-12; dopri5 at rtol 1e-10: ~1e-9.
        assert!(
            (x[0] - want[0]).abs() < tol && (x[1] - want[1]).abs() < tol,
            "{integ:?}: {x:?} vs {want:?}"
        );
    }
}

#[test]
fn sampled_control_matches_the_exact_zero_order_hold_recursion() {
    // x_{k+1} = (Φ − Γ L) x_k, Φ = [[1, Ts], [0, 1]], Γ = [Ts²/2, Ts], L = [1, √3].
    let ts = 0.1;
    let l = [1.0, 3f64.sqrt()];
    let mut x = [1.0, -0.5];
    for _ in 0..30 {
        let u = -(l[0] * x[0] + l[1] * x[1]);
        x = [x[0] + ts * x[1] + ts * ts / 2.0 * u, x[1] + ts * u];
    }
    let s = SimSettings {
        duration: 3.0,
        integrator: IntegratorKind::Rk4,
        step: 0.01,
        control_period: Some(ts),
        record_period: Some(0.05),
        ..SimSettings::default()
    };
    let got = run(s, [1.0, -0.5]);
    // Within a hold the plant is polynomial of degree 2 in t: RK4 is exact up to rounding.
    assert!(
        (got[0] - x[0]).abs() < 1e-12 && (got[1] - x[1]).abs() < 1e-12,
        "{got:?} vs {x:?}"
    );
    // And it differs from the continuous loop (the hold matters at this Ts).
    let c = exact_continuous(3.0, [1.0, -0.5]);
    assert!((got[0] - c[0]).abs() > 1e-4);
}
