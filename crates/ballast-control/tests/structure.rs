//! `ArmPlant::controllable_by_structure`: the controllers skip the per-step rank test on arms
//! because B(x) = [0; M⁻¹] makes (A(x), B(x)) controllable at every state. Checked here against
//! the rank test itself (`ControllabilityTest`, relative tolerance 1e-10) at 200 pseudo-random
//! states (fixed-seed LCG, joint positions in ±π, velocities in ±3 rad/s) of four arms: the Panda,
//! the UR10, the xArm7 (light, heavily damped wrist links) and a 20-joint chain; and an SDRE step
//! on an arm reports rank n.
mod common;

use std::sync::Arc;

use ballast_control::arm::ArmPlant;
use ballast_control::{Controller, Plant, Sdre, SdreConfig};
use ballast_dynamics::{LoadOptions, Model};
use ballast_linalg::ControllabilityTest;
use nalgebra::{DMatrix, DVector};
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn arms() -> Vec<(&'static str, ArmPlant)> {
    let lock = LoadOptions {
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
        ..Default::default()
    };
    let file = |p: &str, o: &LoadOptions| ArmPlant::from_urdf_file(root().join(p), o).unwrap();
    let chain = Model::from_urdf_str(&common::chain_urdf(20), &LoadOptions::default()).unwrap();
    vec![
        ("panda", file("models/panda.urdf", &lock)),
        (
            "ur10",
            file(
                "tests/data/dynamics-extra/ur10_robot.urdf",
                &Default::default(),
            ),
        ),
        (
            "xarm7",
            file("tests/data/dynamics-extra/xarm7.urdf", &Default::default()),
        ),
        ("chain20", ArmPlant::new(Arc::new(chain.model)).unwrap()),
    ]
}

#[test]
fn arm_sdc_pairs_pass_the_rank_test_they_skip() {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut unif = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for (name, mut plant) in arms() {
        assert!(plant.controllable_by_structure(), "{name}");
        let (n, m) = (plant.state_dim(), plant.input_dim());
        let mut test = ControllabilityTest::new(n);
        let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
        for _ in 0..50 {
            let x = DVector::from_fn(n, |i, _| {
                if i < n / 2 {
                    std::f64::consts::PI * unif()
                } else {
                    3.0 * unif()
                }
            });
            plant.sdc(&x, &mut a, &mut b).unwrap();
            assert_eq!(test.rank(&a, &b), n, "{name} at {x:?}");
        }
    }
}

#[test]
fn sdre_on_an_arm_reports_full_rank_without_the_test() {
    let (_, mut plant) = arms().remove(0);
    let n = plant.state_dim();
    let mut w = vec![100.0; 7];
    w.extend(vec![1.0; 7]);
    let q = DMatrix::from_diagonal(&DVector::from_vec(w));
    let r = DMatrix::identity(7, 7) * 0.1;
    let mut ctrl = Sdre::new(SdreConfig::new(q, r, DVector::zeros(n)), &mut plant).unwrap();
    let mut x = DVector::zeros(n);
    x[1] = -std::f64::consts::FRAC_PI_4;
    x[3] = -3.0 * std::f64::consts::FRAC_PI_4;
    let mut u = DVector::zeros(7);
    let d = ctrl.control(0.0, &x, &mut plant, &mut u).unwrap();
    assert!(d.controllable);
    assert_eq!(d.controllable_rank, n);
}
