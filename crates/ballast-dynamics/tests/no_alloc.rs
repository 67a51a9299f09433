//! After `Data::new`, no algorithm allocates: a counting global allocator proves it.
use ballast_testkit::{allocations as allocs, CountingAllocator};

use ballast_dynamics::*;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn algorithms_do_not_allocate() {
    let root = ballast_testkit::repo_root();
    // the Panda also with its finger mimic coupled (body scratch, reduced outputs)
    // and floating (free-flyer base, also with coupled mimic joints, and a quadruped tree)
    for (f, enforce_mimic, floating_base) in [
        ("tests/data/dynamics/panda.urdf", false, false),
        ("tests/data/dynamics/panda.urdf", true, false),
        ("models/paper_arm.urdf", false, false),
        ("tests/data/dynamics/panda.urdf", false, true),
        ("tests/data/dynamics/panda.urdf", true, true),
        ("tests/data/dynamics-floating/solo12.urdf", false, true),
    ] {
        let opts = LoadOptions {
            enforce_mimic,
            floating_base,
            ..Default::default()
        };
        let m = Model::from_urdf_file(root.join(f), &opts).unwrap().model;
        assert_eq!(m.coupled_mimic_joints().len(), usize::from(enforce_mimic));
        let mut d = Data::new(&m);
        let n = m.nv();
        let mut q: Vec<f64> = (0..m.nq()).map(|i| 0.1 * i as f64).collect();
        if floating_base {
            q[3..7].copy_from_slice(&[0.5, -0.5, 0.5, 0.5]);
        }
        let mut q_out = vec![0.0; m.nq()];
        let mut v_out = vec![0.0; n];
        let qd: Vec<f64> = (0..n).map(|i| 0.2 - 0.05 * i as f64).collect();
        let tip = m.frame_id(m.leaf_links()[0].as_str()).unwrap();
        let before = allocs();
        for _ in 0..10 {
            rnea(&m, &mut d, &q, &qd, &qd).unwrap();
            crba(&m, &mut d, &q).unwrap();
            gravity(&m, &mut d, &q).unwrap();
            nonlinear_effects(&m, &mut d, &q, &qd).unwrap();
            forward_kinematics(&m, &mut d, &q).unwrap();
            coriolis_matrix(&m, &mut d, &q, &qd).unwrap();
            aba(&m, &mut d, &q, &qd, &qd).unwrap();
            mass_matrix_inverse(&m, &mut d, &q).unwrap();
            mass_matrix_solve(&m, &mut d, &q, &qd).unwrap();
            frame_placement(&m, &mut d, &q, tip).unwrap();
            frame_jacobian(&m, &mut d, &q, tip).unwrap();
            integrate(&m, &q, &qd, 0.01, &mut q_out).unwrap();
            difference(&m, &q, &q_out, &mut v_out).unwrap();
        }
        let after = allocs();
        assert_eq!(
            after - before,
            0,
            "{f}: {} allocations in the hot path",
            after - before
        );
        // the counter works: a Vec allocates
        let v = vec![1.0f64; 4];
        assert!(allocs() > after);
        drop(v);
    }
}

#[test]
fn rnea_batch_does_not_allocate() {
    let root = ballast_testkit::repo_root();
    // the vector path (fixed base) and the per-row path (floating base, coupled mimic)
    for (f, enforce_mimic, floating_base) in [
        ("tests/data/dynamics/panda.urdf", false, false),
        ("tests/data/dynamics/panda.urdf", true, false),
        ("tests/data/dynamics/panda.urdf", false, true),
    ] {
        let opts = LoadOptions {
            enforce_mimic,
            floating_base,
            ..Default::default()
        };
        let m = Model::from_urdf_file(root.join(f), &opts).unwrap().model;
        let (nq, nv, n) = (m.nq(), m.nv(), 11);
        let mut q: Vec<f64> = (0..n * nq).map(|i| 0.01 * i as f64).collect();
        if floating_base {
            for k in 0..n {
                q[k * nq + 3..k * nq + 7].copy_from_slice(&[0.5, -0.5, 0.5, 0.5]);
            }
        }
        let qd: Vec<f64> = (0..n * nv).map(|i| 0.2 - 0.003 * i as f64).collect();
        let mut tau = vec![0.0; n * nv];
        let mut ws = RneaBatch::new(&m);
        let before = allocs();
        for _ in 0..10 {
            rnea_batch(&m, &mut ws, &q, &qd, &qd, &mut tau).unwrap();
        }
        assert_eq!(
            allocs() - before,
            0,
            "{f} (mimic {enforce_mimic}, floating {floating_base})"
        );
    }
}
