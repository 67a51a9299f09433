//! The aerial manipulator (`models/aerial-manipulator.{urdf,toml}`) against references:
//! floating-base M and g against Pinocchio 4.1.0 (`tests/data/aerial/`, written by its
//! `generate.py`), the Euler-coordinate M_e = Sᵀ M S and g_e = Sᵀ g computed there in numpy, the
//! rotor list against the paper's allocation matrix (`geometry::allocation_matrix` of Table 1),
//! and the SDC against the articulated-body dynamics. (The model is `ballast-multirotor`'s; the
//! file is read by `ballast_sim::setup::vehicle_file`, whose unit tests check the file formats.)

use ballast_control::Plant;
use ballast_dynamics::{crba, gravity, Data};
use ballast_multirotor::{geometry, AerialManipulator, AllocationStrategy, VehicleParams};
use ballast_sim::setup::vehicle_file::load_aerial_manipulator;
use nalgebra::{DMatrix, DVector};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load() -> AerialManipulator {
    let path = root().join("models/aerial-manipulator.toml");
    load_aerial_manipulator(&path, AllocationStrategy::Clip, 1 << 24)
        .expect("model loads")
        .0
}

fn vec_of(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn mat_of(v: &serde_json::Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = v.as_array().unwrap().iter().map(vec_of).collect();
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

/// Relative error max|a − b| / max(1, max|b|).
fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

#[test]
fn mass_matrix_and_gravity_match_pinocchio_in_both_coordinates() {
    let text =
        std::fs::read_to_string(root().join("tests/data/aerial/aerial_manipulator_reference.json"))
            .unwrap();
    let refj: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut p = load();
    let model = p.model().clone();
    let nv = model.nv();
    assert_eq!(nv, refj["nv"].as_u64().unwrap() as usize);
    let mut d = Data::new(&model);
    let cases = refj["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 4);
    for c in cases {
        let qe = vec_of(&c["q_euler"]);
        let q_pin = vec_of(&c["q_pinocchio"]);
        // The configuration map (ZYX Euler angles → quaternion) agrees with Pinocchio's (up to
        // the sign of the quaternion, which both normalise to the same hemisphere here).
        let mut x = DVector::zeros(2 * nv);
        x.rows_mut(0, nv).copy_from_slice(&qe);
        let q = p.configuration(&x).unwrap().clone();
        let sign = if q[6] * q_pin[6] < 0.0 { -1.0 } else { 1.0 };
        for k in 0..q.len() {
            let want = if (3..7).contains(&k) {
                sign * q_pin[k]
            } else {
                q_pin[k]
            };
            assert!((q[k] - want).abs() < 1e-12, "q[{k}] {} vs {want}", q[k]);
        }
        // Floating-base M and g (quaternion/body-twist coordinates), 1e-12 relative: Pinocchio's
        // algorithms and ours agree to ~1e-15 (tests/data/dynamics-floating), the margin covers
        // the 17-digit JSON round trip of q.
        let m = crba(&model, &mut d, q.as_slice()).unwrap().clone();
        assert!(rel(&m, &mat_of(&c["M"])) < 1e-12);
        let g = gravity(&model, &mut d, q.as_slice()).unwrap().clone();
        let gref = DMatrix::from_column_slice(nv, 1, &vec_of(&c["g"]));
        assert!(rel(&DMatrix::from_column_slice(nv, 1, g.as_slice()), &gref) < 1e-12);
        // Euler coordinates: M_e = Sᵀ M S (numpy), and G g_u = Sᵀ g with G = blockdiag(R, I, I).
        let (me, _) = p.euler_mass_coriolis(&x).unwrap();
        assert!(rel(me, &mat_of(&c["M_euler"])) < 1e-12);
        let mut gu = DVector::zeros(nv);
        p.gravity(&x, &mut gu).unwrap();
        let r = geometry::r_zyx(qe[3], qe[4], qe[5]);
        let gp = r * nalgebra::Vector3::new(gu[0], gu[1], gu[2]);
        let ge = vec_of(&c["g_euler"]);
        for k in 0..nv {
            let got = if k < 3 { gp[k] } else { gu[k] };
            assert!(
                (got - ge[k]).abs() < 1e-12 * 20.0,
                "g_e[{k}] {got} vs {}",
                ge[k]
            );
        }
        // The world force part of g_e is the whole weight m g e3.
        let mg = c["total_mass"].as_f64().unwrap() * 9.81;
        assert!((ge[2] - mg).abs() < 1e-12 && ge[0].abs() < 1e-12 && ge[1].abs() < 1e-12);
        assert!((p.total_mass() - c["total_mass"].as_f64().unwrap()).abs() < 1e-14);
    }
}

#[test]
fn the_rotor_list_is_the_papers_hexacopter() {
    // The URDF rotor frames (rpy written by generate.py from R_P,i = Rz(λ_i) Rx(α_i) Ry(β)) and
    // the TOML spins give Table 1's allocation matrix (docs/multirotor.md), entries ~1e-5.
    let p = load();
    let paper = geometry::allocation_matrix(&VehicleParams::default());
    let mx = p.mixer().matrix();
    assert!((mx - &paper).amax() < 1e-15, "{}", (mx - &paper).amax());
    assert_eq!(p.mixer().conditioning().rank, 6);
}

#[test]
fn the_sdc_reproduces_the_articulated_body_dynamics() {
    // A x + B u − B g(x) (CRBA, Coriolis matrix, the S map) against ABA + S⁻¹ (an independent
    // route), on seeded random states up to |φ|, |θ| = 1.2 rad and rates up to 2 rad/s.
    let mut p = load();
    let nv = p.model().nv();
    let n = 2 * nv;
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = |s: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        s * ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0)
    };
    let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, nv));
    let (mut g, mut f, mut u) = (DVector::zeros(nv), DVector::zeros(n), DVector::zeros(nv));
    let mut worst = 0.0f64;
    for _ in 0..200 {
        let mut x = DVector::zeros(n);
        for k in 0..n {
            x[k] = match k {
                3 | 4 => rnd(1.2),
                5 => rnd(3.0),
                k if k < nv => rnd(2.0),
                _ => rnd(2.0),
            };
        }
        for k in 0..nv {
            u[k] = rnd(5.0);
        }
        p.sdc(&x, &mut a, &mut b).unwrap();
        p.gravity(&x, &mut g).unwrap();
        let sdc = &a * &x + &b * (&u - &g);
        p.ideal_dynamics(&x, &u, &mut f).unwrap();
        let e = (&sdc - &f).amax() / f.amax().max(1.0);
        worst = worst.max(e);
    }
    // Both sides are O(10–100); the two routes differ by rounding (measured below 1e-12).
    assert!(worst < 1e-10, "worst relative difference {worst:e}");
}

#[test]
fn the_euler_coriolis_matrix_is_christoffel_consistent() {
    // Ṁ_e − 2 C_e is skew (Ṁ_e by central differences of M_e along q̇, h = 1e-6: error ~1e-9).
    let mut p = load();
    let nv = p.model().nv();
    let x: Vec<f64> = vec![
        0.1, -0.2, 0.3, 0.3, -0.25, 0.7, 0.4, -0.6, 0.9, 0.2, -0.1, 0.3, 0.5, -0.4, 0.8, 1.1, -0.7,
        0.6,
    ];
    assert_eq!(x.len(), 2 * nv);
    let x = DVector::from_vec(x);
    let h = 1e-6;
    let shift = |s: f64| {
        let mut y = x.clone();
        for k in 0..nv {
            y[k] += s * x[nv + k];
        }
        y
    };
    let mp = p.euler_mass_coriolis(&shift(h)).unwrap().0.clone();
    let mm = p.euler_mass_coriolis(&shift(-h)).unwrap().0.clone();
    let mdot = (mp - mm) / (2.0 * h);
    let c = p.euler_mass_coriolis(&x).unwrap().1.clone();
    let n = &mdot - 2.0 * &c;
    let skew = (&n + n.transpose()).amax();
    assert!(
        skew < 1e-7 * mdot.amax().max(1.0),
        "Ṁ − 2C not skew: {skew:e}"
    );
    // Not trivially: the matrix is not zero.
    assert!(n.amax() > 1e-3);
}
