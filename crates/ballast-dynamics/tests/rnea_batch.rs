//! `rnea_batch` against the single-sample `rnea`, row by row, on seeded random batches of
//! every kind of model we load: fixed-base chains and trees, skewed and non-unit axes,
//! prismatic and continuous joints (the vector path), coupled mimic joints and floating
//! bases (the per-row path). Tolerance `1e-12 · max(1, max |τ|)`: the same operations in
//! another order agree to a few ulp of the largest torque (1e-16 relative each, summed over
//! at most a few hundred terms); a modelling slip shows at 1e-3 or above. The Pinocchio
//! reference of every sample is checked through `rnea_batch` in `reference.rs`.
use ballast_dynamics::*;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn load(f: &str, mimic: bool, floating: bool) -> Model {
    let o = LoadOptions {
        enforce_mimic: mimic,
        floating_base: floating,
        ..Default::default()
    };
    Model::from_urdf_file(ballast_testkit::repo_root().join(f), &o)
        .unwrap()
        .model
}

/// `n` random rows of (q, q̇, q̈); joint angles over several turns (both signs, every
/// quadrant of the sine's reduction) and, on one row, beyond its range (1e6 rad).
fn batch(rng: &mut Rng, m: &Model, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (nq, nv) = (m.nq(), m.nv());
    let (mut q, mut qd, mut qdd) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..n {
        let mut row: Vec<f64> = (0..nq).map(|_| rng.uniform(-9.0, 9.0)).collect();
        if m.is_floating() {
            let x: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let nx = x.iter().map(|v| v * v).sum::<f64>().sqrt();
            for i in 0..4 {
                row[3 + i] = x[i] / nx;
            }
        }
        if k == 5 {
            let last = nq - 1;
            row[last] = 1.0e6 + 0.3;
        }
        q.extend(row);
        qd.extend((0..nv).map(|_| rng.uniform(-3.0, 3.0)));
        qdd.extend((0..nv).map(|_| rng.uniform(-10.0, 10.0)));
    }
    (q, qd, qdd)
}

#[test]
fn rows_equal_single_sample_rnea() {
    let mut rng = Rng(0x5eed_ba7c);
    for (f, mimic, floating) in [
        ("tests/data/dynamics/panda.urdf", false, false),
        ("tests/data/dynamics/ur5_robot.urdf", false, false),
        ("tests/data/dynamics/double_pendulum.urdf", false, false),
        ("tests/data/dynamics/so100.urdf", false, false),
        ("models/paper_arm.urdf", false, false),
        // skewed and non-unit axes, rotated inertia frames, prismatic and continuous joints
        ("tests/data/dynamics-extra/traps.urdf", false, false),
        // trees: a humanoid, a dual-arm robot, a hand
        ("tests/data/dynamics-extra/human.urdf", false, false),
        ("tests/data/dynamics-extra/baxter.urdf", false, false),
        (
            "tests/data/dynamics-extra/allegro_right_hand.urdf",
            false,
            false,
        ),
        ("tests/data/dynamics-extra/pr2.urdf", false, false),
        // per-row path: coupled mimic joints, floating bases
        ("tests/data/dynamics-extra/pr2.urdf", true, false),
        ("tests/data/dynamics/panda.urdf", false, true),
        ("tests/data/dynamics-floating/solo12.urdf", false, true),
    ] {
        let m = load(f, mimic, floating);
        let mut d = Data::new(&m);
        let mut ws = RneaBatch::new(&m);
        let nv = m.nv();
        // 13: three full blocks of four and a padded one; 1: a lone padded block
        for n in [13, 1, 4] {
            let (q, qd, qdd) = batch(&mut rng, &m, n);
            let mut tau = vec![f64::NAN; n * nv];
            rnea_batch(&m, &mut ws, &q, &qd, &qdd, &mut tau).unwrap();
            let nq = m.nq();
            for k in 0..n {
                let want = rnea(
                    &m,
                    &mut d,
                    &q[k * nq..(k + 1) * nq],
                    &qd[k * nv..(k + 1) * nv],
                    &qdd[k * nv..(k + 1) * nv],
                )
                .unwrap();
                let got = &tau[k * nv..(k + 1) * nv];
                let scale = want.iter().fold(1.0f64, |a, x| a.max(x.abs()));
                for i in 0..nv {
                    let e = (got[i] - want[i]).abs();
                    assert!(
                        e <= 1e-12 * scale,
                        "{f} (mimic {mimic}, floating {floating}) n {n} row {k} τ[{i}]: {} vs {} (scale {scale})",
                        got[i],
                        want[i]
                    );
                }
            }
        }
    }
}

#[test]
fn bad_input_is_refused_before_work() {
    let m = load("models/paper_arm.urdf", false, false);
    let other = load("tests/data/dynamics/panda.urdf", false, false);
    let mut ws = RneaBatch::new(&m);
    let nv = m.nv();
    let (q, qd, qdd) = (vec![0.1; 3 * nv], vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    let mut tau = vec![0.0; 3 * nv];
    // a row length that does not divide, and a mismatch between arguments
    let e = rnea_batch(&m, &mut ws, &q[1..], &qd, &qdd, &mut tau).unwrap_err();
    assert!(
        matches!(e, DynamicsError::DimensionMismatch { argument: "q", .. }),
        "{e}"
    );
    let e = rnea_batch(&m, &mut ws, &q, &qd[..nv], &qdd, &mut tau).unwrap_err();
    assert!(
        matches!(e, DynamicsError::DimensionMismatch { argument: "qd", .. }),
        "{e}"
    );
    // a non-finite entry names its argument and joint
    let mut bad = qdd.clone();
    bad[2 * nv + 1] = f64::NAN;
    let e = rnea_batch(&m, &mut ws, &q, &qd, &bad, &mut tau).unwrap_err();
    match &e {
        DynamicsError::NonFiniteInput {
            argument,
            index,
            joint,
        } => {
            assert_eq!((*argument, *index), ("qdd", 1));
            assert_eq!(joint, &m.joint_names()[1]);
        }
        other => panic!("{other}"),
    }
    // a workspace made for another model
    let mut ws_other = RneaBatch::new(&other);
    assert!(rnea_batch(&m, &mut ws_other, &q, &qd, &qdd, &mut tau).is_err());
    // an empty batch is fine
    rnea_batch(&m, &mut ws, &[], &[], &[], &mut []).unwrap();
}
