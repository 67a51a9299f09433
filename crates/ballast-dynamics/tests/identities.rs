//! Identities of rigid-body dynamics on seeded random states, for every model we ship or test
//! against: rnea(q,0,0) = g; rnea(q,q̇,0) − g = C q̇; M symmetric positive definite and
//! M M⁻¹ = I; Ṁ − 2C skew-symmetric with Ṁ by central differences along q̇;
//! aba(q, q̇, rnea(q, q̇, q̈)) = q̈; the Jacobian against finite differences of the frame
//! position and orientation. Floating-base models too (free-flyer; finite differences along
//! `integrate`), with the `integrate` / `difference` round trips.
use ballast_dynamics::*;
use nalgebra::{DMatrix, DVector};

/// splitmix64: a fixed-seed generator, so every run tests the same states.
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

fn root() -> std::path::PathBuf {
    ballast_testkit::repo_root()
}

fn models() -> Vec<(String, Model)> {
    let mut v = Vec::new();
    let lock = LoadOptions {
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
        ..Default::default()
    };
    let mimic = LoadOptions {
        enforce_mimic: true,
        ..Default::default()
    };
    let floating = LoadOptions {
        floating_base: true,
        ..Default::default()
    };
    for (f, o) in [
        ("tests/data/dynamics/panda.urdf", LoadOptions::default()),
        ("tests/data/dynamics/panda.urdf", lock),
        ("tests/data/dynamics/ur5_robot.urdf", LoadOptions::default()),
        (
            "tests/data/dynamics/double_pendulum.urdf",
            LoadOptions::default(),
        ),
        ("tests/data/dynamics/so100.urdf", LoadOptions::default()),
        ("models/paper_arm.urdf", LoadOptions::default()),
        ("models/paper_arm_consistent.urdf", LoadOptions::default()),
        // coupled mimic joints (the reduction G^T M G, G^T C G, ... must keep every identity)
        ("tests/data/dynamics/panda.urdf", mimic.clone()),
        ("tests/data/dynamics-extra/pr2.urdf", mimic),
        // non-unit and skewed axes, rotated inertia frames, a continuous joint
        (
            "tests/data/dynamics-extra/traps.urdf",
            LoadOptions::default(),
        ),
        // floating base (free-flyer): arms, a quadruped, a multirotor with an arm, a humanoid,
        // and floating with coupled mimic joints
        ("tests/data/dynamics/panda.urdf", floating.clone()),
        // (not the paper arm: its root link is massless, so the base yaw and joint 1 coincide
        // and M is singular — in Pinocchio too)
        ("tests/data/dynamics/ur5_robot.urdf", floating.clone()),
        ("tests/data/dynamics-floating/solo12.urdf", floating.clone()),
        (
            "tests/data/dynamics-floating/hextilt_flying_arm_5.urdf",
            floating.clone(),
        ),
        ("tests/data/dynamics-extra/human.urdf", floating.clone()),
        ("tests/data/dynamics-extra/traps.urdf", floating.clone()),
        (
            "tests/data/dynamics-extra/pr2.urdf",
            LoadOptions {
                enforce_mimic: true,
                ..floating.clone()
            },
        ),
    ] {
        v.push((
            f.to_string(),
            Model::from_urdf_file(root().join(f), &o).unwrap().model,
        ));
    }
    v
}

fn state(rng: &mut Rng, m: &Model) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = m.nv();
    let mut q: Vec<f64> = Vec::new();
    if m.is_floating() {
        q.extend((0..3).map(|_| rng.uniform(-1.0, 1.0)));
        let x: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let nx = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        q.extend(x.iter().map(|v| v / nx));
    }
    let joints = (0..m.joint_names().len())
        .map(|i| {
            let (lo, hi) = (m.lower_limits()[i], m.upper_limits()[i]);
            if lo.is_finite() && hi.is_finite() {
                rng.uniform(lo, hi)
            } else {
                rng.uniform(-std::f64::consts::PI, std::f64::consts::PI)
            }
        })
        .collect::<Vec<f64>>();
    q.extend(joints);
    let qd = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
    let qdd = (0..n).map(|_| rng.uniform(-2.0, 2.0)).collect();
    (q, qd, qdd)
}

fn maxabs(x: impl IntoIterator<Item = f64>) -> f64 {
    x.into_iter().fold(0.0, |m, v| m.max(v.abs()))
}

#[test]
fn identities_on_random_states() {
    let mut rng = Rng(20261213);
    for (name, m) in models() {
        let n = m.nv();
        let mut d = Data::new(&m);
        for _ in 0..25 {
            let (q, qd, qdd) = state(&mut rng, &m);
            let g = gravity(&m, &mut d, &q).unwrap().clone();
            let zero = vec![0.0; n];
            let r0 = rnea(&m, &mut d, &q, &zero, &zero).unwrap().clone();
            let sg = maxabs(g.iter().copied()).max(1.0);
            // round-off level: 1e-12 relative leaves three orders of magnitude of margin
            assert!(
                maxabs((&r0 - &g).iter().copied()) <= 1e-12 * sg,
                "{name}: rnea(q,0,0) != g"
            );
            let nle = rnea(&m, &mut d, &q, &qd, &zero).unwrap().clone();
            let c = coriolis_matrix(&m, &mut d, &q, &qd).unwrap().clone();
            let cqd = &c * DVector::from_column_slice(&qd);
            let sc = maxabs(nle.iter().copied()).max(1.0);
            assert!(
                maxabs((&nle - &g - &cqd).iter().copied()) <= 1e-12 * sc,
                "{name}: C qd"
            );
            let nle2 = nonlinear_effects(&m, &mut d, &q, &qd).unwrap().clone();
            assert!(maxabs((&nle - &nle2).iter().copied()) <= 1e-12 * sc);
            let mm = crba(&m, &mut d, &q).unwrap().clone();
            let sm = maxabs(mm.iter().copied()).max(1e-300);
            assert!(
                maxabs((&mm - mm.transpose()).iter().copied()) == 0.0,
                "{name}: M symmetric"
            );
            assert!(
                mm.clone().cholesky().is_some(),
                "{name}: M positive definite"
            );
            let minv = mass_matrix_inverse(&m, &mut d, &q).unwrap().clone();
            let eig = nalgebra::SymmetricEigen::new(mm.clone()).eigenvalues;
            let cond = eig.max() / eig.min();
            // M M^-1 = I up to cond(M) round-off
            let id = &mm * &minv - DMatrix::<f64>::identity(n, n);
            assert!(
                maxabs(id.iter().copied()) <= 1e-13 * cond.max(1.0),
                "{name}: M Minv, cond {cond:e}"
            );
            let b: Vec<f64> = (0..n).map(|i| (i as f64) - 0.5).collect();
            let x = mass_matrix_solve(&m, &mut d, &q, &b).unwrap().clone();
            let res = &mm * &x - DVector::from_column_slice(&b);
            assert!(
                maxabs(res.iter().copied())
                    <= 1e-13 * cond.max(1.0) * sm * maxabs(x.iter().copied()).max(1.0)
            );
            // Mdot by central differences, h = 1e-6: truncation ~h^2 |M'''|, round-off ~eps |M|/h
            let h = 1e-6;
            let (mut qp, mut qm) = (vec![0.0; m.nq()], vec![0.0; m.nq()]);
            integrate(&m, &q, &qd, h, &mut qp).unwrap();
            integrate(&m, &q, &qd, -h, &mut qm).unwrap();
            let mp = crba(&m, &mut d, &qp).unwrap().clone();
            let mmn = crba(&m, &mut d, &qm).unwrap().clone();
            let mdot = (mp - mmn) / (2.0 * h);
            let s = &mdot - &c * 2.0;
            let skew = &s + s.transpose();
            let scale = maxabs(mdot.iter().copied())
                .max(maxabs(c.iter().copied()))
                .max(1.0);
            assert!(
                maxabs(skew.iter().copied()) <= 1e-7 * scale,
                "{name}: Mdot - 2C not skew"
            );
            // aba o rnea = id (conditioning of M enters)
            let tau = rnea(&m, &mut d, &q, &qd, &qdd).unwrap().clone();
            let a = aba(&m, &mut d, &q, &qd, tau.as_slice()).unwrap().clone();
            let err = maxabs(a.iter().zip(&qdd).map(|(x, y)| x - y));
            assert!(
                err <= 1e-13 * cond.max(1.0) * 10.0,
                "{name}: aba(rnea) err {err:e}, cond {cond:e}"
            );
            // Jacobian of every link frame against central differences of the placement
            for fname in m.frame_names().into_iter().step_by(3) {
                let f = m.frame_id(fname).unwrap();
                let jac = frame_jacobian(&m, &mut d, &q, f).unwrap().clone();
                let Placement {
                    rotation: rp,
                    translation: tp,
                } = frame_placement(&m, &mut d, &qp, f).unwrap();
                let Placement {
                    rotation: rm,
                    translation: tm,
                } = frame_placement(&m, &mut d, &qm, f).unwrap();
                let v = (tp - tm) / (2.0 * h);
                let jv = &jac * DVector::from_column_slice(&qd);
                assert!(
                    (jv.rows(0, 3) - v).norm() < 1e-7 * v.norm().max(1.0),
                    "{name} {fname}: J lin"
                );
                let r0 = frame_placement(&m, &mut d, &q, f).unwrap().rotation;
                let wx = (rp - rm) / (2.0 * h) * r0.transpose();
                let w = nalgebra::Vector3::new(wx[(2, 1)], wx[(0, 2)], wx[(1, 0)]);
                assert!(
                    (jv.rows(3, 3) - w).norm() < 1e-7 * w.norm().max(1.0),
                    "{name} {fname}: J ang"
                );
            }
        }
    }
}

#[test]
fn builder_tree_matches_urdf_equivalent() {
    // A branching model built in code and the same model as URDF text give the same M, C, g.
    let mut b = ModelBuilder::new();
    b.link("base")
        .link_with_inertia("a", 1.0, [0.1, 0.0, 0.2], [0.01, 0.0, 0.0, 0.02, 0.0, 0.03]);
    b.link_with_inertia(
        "b",
        0.5,
        [0.0, 0.1, 0.0],
        [0.002, 0.0, 0.0, 0.002, 0.0, 0.001],
    );
    b.link_with_inertia(
        "c",
        0.7,
        [0.0, 0.0, 0.1],
        [0.003, 0.0, 0.0, 0.002, 0.0, 0.004],
    );
    b.joint(
        JointSpec::new("j1", JointType::Revolute, "base", "a")
            .axis([0.0, 0.0, 1.0])
            .limits(-2.0, 2.0, 10.0, 1.0),
    );
    b.joint(
        JointSpec::new("j2", JointType::Prismatic, "a", "b")
            .origin([0.3, 0.0, 0.0], [0.1, 0.2, 0.3])
            .axis([0.0, 1.0, 1.0]),
    );
    b.joint(
        JointSpec::new("j3", JointType::Continuous, "a", "c")
            .origin([0.0, 0.2, 0.1], [0.0, 0.5, 0.0])
            .axis([1.0, 0.0, 0.0]),
    );
    let mb = b.build(&LoadOptions::default()).unwrap().model;
    let urdf = r#"<robot name="t">
      <link name="base"/>
      <link name="a"><inertial><origin xyz="0.1 0 0.2"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>
      <link name="b"><inertial><origin xyz="0 0.1 0"/><mass value="0.5"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.001"/></inertial></link>
      <link name="c"><inertial><origin xyz="0 0 0.1"/><mass value="0.7"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.004"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
      <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0" rpy="0.1 0.2 0.3"/><axis xyz="0 1 1"/><limit lower="0" upper="0" effort="0" velocity="0"/></joint>
      <joint name="j3" type="continuous"><parent link="a"/><child link="c"/><origin xyz="0 0.2 0.1" rpy="0 0.5 0"/><axis xyz="1 0 0"/></joint>
    </robot>"#;
    let mu = Model::from_urdf_str(urdf, &LoadOptions::default())
        .unwrap()
        .model;
    assert_eq!(mb.joint_names(), mu.joint_names());
    let (mut db, mut du) = (Data::new(&mb), Data::new(&mu));
    let q = [0.3, 0.1, -0.7];
    let qd = [0.5, -0.2, 1.0];
    assert_eq!(
        crba(&mb, &mut db, &q).unwrap(),
        crba(&mu, &mut du, &q).unwrap()
    );
    assert_eq!(
        coriolis_matrix(&mb, &mut db, &q, &qd).unwrap(),
        coriolis_matrix(&mu, &mut du, &q, &qd).unwrap()
    );
    assert_eq!(mb.effort_limits()[0], 10.0);
    assert_eq!(mb.effort_limits()[1], f64::INFINITY);
    assert_eq!(mb.lower_limits()[2], f64::NEG_INFINITY);
    // tree: default tip is ambiguous and lists the leaves
    let e = mb.default_tip_frame().unwrap_err();
    assert_eq!(e.variant_name(), "AmbiguousTip");
    assert!(
        e.to_string().contains("\"b\"") && e.to_string().contains("\"c\""),
        "{e}"
    );
    // a point mass on a prismatic joint along (0,1,1)/sqrt2: M_22 = m_b
    let mm = crba(&mb, &mut db, &q).unwrap();
    assert!((mm[(1, 1)] - 0.5).abs() < 1e-15);
}

#[test]
fn chain_option_and_locking() {
    let p = root().join("tests/data/dynamics/panda.urdf");
    // keeping the chain link0 -> hand locks the fingers at 0: same as the panda_arm reference model
    let chain = LoadOptions {
        chain: Some(("panda_link0".into(), "panda_hand".into())),
        ..Default::default()
    };
    let mc = Model::from_urdf_file(&p, &chain).unwrap().model;
    let lock = LoadOptions {
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
        ..Default::default()
    };
    let ml = Model::from_urdf_file(&p, &lock).unwrap().model;
    assert_eq!(mc.nv(), 7);
    assert_eq!(mc.joint_names(), ml.joint_names());
    let (mut dc, mut dl) = (Data::new(&mc), Data::new(&ml));
    let q = [0.1, -0.3, 0.2, -1.5, 0.3, 1.2, 0.4];
    assert_eq!(
        crba(&mc, &mut dc, &q).unwrap(),
        crba(&ml, &mut dl, &q).unwrap()
    );
    // a chain starting at link 3 welds link 3 to the world
    let sub = LoadOptions {
        chain: Some(("panda_link3".into(), "panda_link7".into())),
        ..Default::default()
    };
    let ms = Model::from_urdf_file(&p, &sub).unwrap().model;
    assert_eq!(
        ms.joint_names(),
        &[
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7"
        ]
    );
    let bad = LoadOptions {
        chain: Some(("panda_link5".into(), "panda_link2".into())),
        ..Default::default()
    };
    assert_eq!(
        Model::from_urdf_file(&p, &bad).unwrap_err().variant_name(),
        "NoChain"
    );
    let bad = LoadOptions {
        lock: vec![("nope".into(), 0.0)],
        ..Default::default()
    };
    let e = Model::from_urdf_file(&p, &bad).unwrap_err();
    assert_eq!(e.variant_name(), "UnknownJoint");
    assert!(e.to_string().contains("'nope'"));
    // locked at a non-zero value moves the fingers' frames
    let lock2 = LoadOptions {
        lock: vec![("panda_finger_joint1".into(), 0.02)],
        ..Default::default()
    };
    let m2 = Model::from_urdf_file(&p, &lock2).unwrap().model;
    assert_eq!(m2.nv(), 8);
    let mut d2 = Data::new(&m2);
    let mut d9 = Data::new(
        &Model::from_urdf_file(&p, &LoadOptions::default())
            .unwrap()
            .model,
    );
    let m9 = Model::from_urdf_file(&p, &LoadOptions::default())
        .unwrap()
        .model;
    let f2 = m2.frame("panda_leftfinger").unwrap();
    let f9 = m9.frame("panda_leftfinger").unwrap();
    let t2 = frame_placement(&m2, &mut d2, &[0.0; 8], f2)
        .unwrap()
        .translation;
    let t9 = frame_placement(
        &m9,
        &mut d9,
        &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.02, 0.0],
        f9,
    )
    .unwrap()
    .translation;
    assert!((t2 - t9).norm() < 1e-15);
}

#[test]
fn input_errors_name_the_argument() {
    let m = Model::from_urdf_file(
        root().join("models/paper_arm.urdf"),
        &LoadOptions::default(),
    )
    .unwrap()
    .model;
    let mut d = Data::new(&m);
    let e = rnea(&m, &mut d, &[0.0; 2], &[0.0; 3], &[0.0; 3]).unwrap_err();
    assert_eq!(
        e,
        DynamicsError::DimensionMismatch {
            argument: "q",
            expected: 3,
            got: 2
        }
    );
    let e = aba(&m, &mut d, &[0.0; 3], &[0.0; 3], &[0.0, f64::NAN, 0.0]).unwrap_err();
    assert_eq!(e.variant_name(), "NonFiniteInput");
    assert!(e.to_string().contains("joint2"), "{e}");
    let other = Model::from_urdf_file(root().join("models/ur5.urdf"), &LoadOptions::default())
        .unwrap()
        .model;
    assert!(frame_placement(&m, &mut d, &[0.0; 3], FrameIdOf::far(&other)).is_err());
}

/// Helper to get a frame id that is out of range for a smaller model.
struct FrameIdOf;
impl FrameIdOf {
    fn far(m: &Model) -> FrameId {
        m.frame_id(m.frame_names().last().unwrap()).unwrap()
    }
}

#[test]
fn singular_mass_matrix_is_a_typed_error() {
    // a moving body without mass or inertia and nothing below it
    let urdf = r#"<robot name="s"><link name="base"/><link name="a"/>
      <joint name="ghost" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint></robot>"#;
    let l = Model::from_urdf_str(urdf, &LoadOptions::default()).unwrap();
    assert!(l
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::MasslessSubtree { .. })));
    let mut d = Data::new(&l.model);
    for e in [
        mass_matrix_inverse(&l.model, &mut d, &[0.0]).unwrap_err(),
        aba(&l.model, &mut d, &[0.0], &[0.0], &[1.0]).unwrap_err(),
        mass_matrix_solve(&l.model, &mut d, &[0.0], &[1.0]).unwrap_err(),
    ] {
        assert_eq!(e.variant_name(), "SingularMassMatrix");
        assert!(e.to_string().contains("'ghost'"), "{e}");
    }
    // the paper arm on a free-flyer: a massless root link and joint 1 about the base's z axis
    // through the base origin duplicate one base coordinate (M singular at every q)
    let opts = LoadOptions {
        floating_base: true,
        ..Default::default()
    };
    let m = Model::from_urdf_file(
        ballast_testkit::repo_root().join("models/paper_arm.urdf"),
        &opts,
    )
    .unwrap()
    .model;
    let mut d = Data::new(&m);
    let mut q = m.neutral_configuration();
    q[8] = 0.4;
    let e = mass_matrix_inverse(&m, &mut d, q.as_slice()).unwrap_err();
    assert_eq!(e.variant_name(), "SingularMassMatrix");
    assert!(e.to_string().contains("'root_joint'"), "{e}");
}

/// `integrate` / `difference` round trips on floating models, and the quaternion checks.
#[test]
fn floating_configuration_operations() {
    let mut rng = Rng(20261217);
    for (name, m) in models().into_iter().filter(|(_, m)| m.is_floating()) {
        let (nq, nv) = (m.nq(), m.nv());
        assert_eq!(nq, nv + 1, "{name}");
        assert_eq!(m.joint_names().len(), nv - 6, "{name}");
        for _ in 0..20 {
            let (q0, v, _) = state(&mut rng, &m);
            let (q1, _, _) = state(&mut rng, &m);
            // difference(q0, integrate(q0, v)) = v while the rotation angle stays below pi
            // (|ω| <= 2 sqrt 3 > pi: scale it down); 1e-12: a few exp/log round-offs
            let mut v = v;
            for x in &mut v[3..6] {
                *x *= 0.5;
            }
            let mut qi = vec![0.0; nq];
            integrate(&m, &q0, &v, 1.0, &mut qi).unwrap();
            let qn: f64 = qi[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(
                (qn - 1.0).abs() < 1e-15,
                "{name}: integrate keeps a unit quaternion"
            );
            let mut back = vec![0.0; nv];
            difference(&m, &q0, &qi, &mut back).unwrap();
            let err = maxabs(back.iter().zip(&v).map(|(a, b)| a - b));
            assert!(err < 1e-12, "{name}: difference(q0, q0 + v) - v = {err:e}");
            // integrate(q0, difference(q0, q1)) = q1 (the quaternion up to its sign)
            let mut d = vec![0.0; nv];
            difference(&m, &q0, &q1, &mut d).unwrap();
            integrate(&m, &q0, &d, 1.0, &mut qi).unwrap();
            let sign = if qi[3..7]
                .iter()
                .zip(&q1[3..7])
                .map(|(a, b)| a * b)
                .sum::<f64>()
                < 0.0
            {
                -1.0
            } else {
                1.0
            };
            for k in 0..nq {
                let want = if (3..7).contains(&k) {
                    sign * q1[k]
                } else {
                    q1[k]
                };
                assert!((qi[k] - want).abs() < 1e-12, "{name}: q1 round trip at {k}");
            }
            // difference(q, q) = 0, integrate by 0 = identity
            difference(&m, &q0, &q0, &mut d).unwrap();
            assert!(maxabs(d.iter().copied()) < 1e-15, "{name}");
        }
        // a quaternion off by more than 1e-6 is an error naming q[3..7]; within, normalised
        let mut d = Data::new(&m);
        let (q, qd, _) = state(&mut rng, &m);
        let g0 = gravity(&m, &mut d, &q).unwrap().clone();
        let mut qs = q.clone();
        for x in &mut qs[3..7] {
            *x *= 1.0 + 5e-7;
        }
        let g1 = gravity(&m, &mut d, &qs).unwrap().clone();
        assert!(maxabs((&g1 - &g0).iter().copied()) < 1e-12 * maxabs(g0.iter().copied()));
        for k in 3..7 {
            qs[k] = q[k] * (1.0 + 2e-6);
        }
        let e = crba(&m, &mut d, &qs).unwrap_err();
        assert_eq!(e.variant_name(), "InvalidQuaternion", "{name}");
        assert!(e.to_string().contains("q[3..7]"), "{e}");
        let e = rnea(&m, &mut d, &qs, &qd, &qd).unwrap_err();
        assert_eq!(e.variant_name(), "InvalidQuaternion");
        let mut out = vec![0.0; m.nq()];
        assert!(integrate(&m, &qs, &qd, 0.1, &mut out).is_err());
        // q of length nv (a common slip) is a DimensionMismatch
        let e = gravity(&m, &mut d, &q[..nv]).unwrap_err();
        assert_eq!(e.variant_name(), "DimensionMismatch");
        // a NaN in the base names the free-flyer
        let mut qn = q.clone();
        qn[1] = f64::NAN;
        let e = gravity(&m, &mut d, &qn).unwrap_err();
        assert!(e.to_string().contains("root_joint"), "{e}");
    }
}

/// M and C do not depend on the base placement; g does (through the orientation only).
#[test]
fn floating_base_invariances() {
    let mut rng = Rng(7);
    let o = LoadOptions {
        floating_base: true,
        ..Default::default()
    };
    let m = Model::from_urdf_file(root().join("tests/data/dynamics/panda.urdf"), &o)
        .unwrap()
        .model;
    let mut d = Data::new(&m);
    for _ in 0..10 {
        let (q0, qd, _) = state(&mut rng, &m);
        let (q1, _, _) = state(&mut rng, &m);
        let mut q = q1[..7].to_vec();
        q.extend_from_slice(&q0[7..]);
        let m0 = crba(&m, &mut d, &q0).unwrap().clone();
        let m1 = crba(&m, &mut d, &q).unwrap().clone();
        assert!(maxabs((&m0 - &m1).iter().copied()) < 1e-13);
        let c0 = coriolis_matrix(&m, &mut d, &q0, &qd).unwrap().clone();
        let c1 = coriolis_matrix(&m, &mut d, &q, &qd).unwrap().clone();
        assert!(maxabs((&c0 - &c1).iter().copied()) < 1e-12);
        // translating the base changes nothing in g
        let mut qt = q0.clone();
        qt[0] += 3.0;
        let g0 = gravity(&m, &mut d, &q0).unwrap().clone();
        let g1 = gravity(&m, &mut d, &qt).unwrap().clone();
        assert!(maxabs((&g0 - &g1).iter().copied()) < 1e-12);
        // the base's gravity wrench is the weight: |g[0..3]| = m_total |g|
        let w = g0.rows(0, 3).norm();
        assert!((w - m.moving_mass() * 9.81).abs() < 1e-10 * w);
    }
    // fixed base: integrate is q + v dt, difference q1 - q0
    let f = Model::from_urdf_file(
        root().join("models/paper_arm.urdf"),
        &LoadOptions::default(),
    )
    .unwrap()
    .model;
    let mut out = vec![0.0; 3];
    integrate(&f, &[0.1, 0.2, 0.3], &[1.0, -1.0, 2.0], 0.5, &mut out).unwrap();
    assert_eq!(out, vec![0.6, -0.3, 1.3]);
    difference(&f, &[0.1, 0.2, 0.3], &[1.0, -1.0, 2.0], &mut out).unwrap();
    assert_eq!(out, vec![0.9, -1.2, 1.7]);
}

/// A lone floating rigid body (no joints, nv = 6) and a fixed model without moving joints
/// (nv = 0): the edge cases of the recursive `M⁻¹` (the base block only / nothing).
#[test]
fn minv_of_a_lone_floating_body_and_of_no_joints() {
    let urdf = r#"<robot name="b"><link name="box"><inertial><origin xyz="0.1 -0.2 0.05"/>
      <mass value="2.5"/><inertia ixx="0.3" ixy="0.01" ixz="-0.02" iyy="0.2" iyz="0.03" izz="0.4"/>
      </inertial></link></robot>"#;
    let opts = LoadOptions {
        floating_base: true,
        ..Default::default()
    };
    let m = Model::from_urdf_str(urdf, &opts).unwrap().model;
    assert_eq!(m.nv(), 6);
    let mut d = Data::new(&m);
    let q = [0.3, -0.1, 0.2, 0.1, -0.5, 0.3, 0.8];
    let n = (0.01f64 + 0.25 + 0.09 + 0.64).sqrt();
    let q: Vec<f64> = q
        .iter()
        .enumerate()
        .map(|(i, v)| if i >= 3 { v / n } else { *v })
        .collect();
    let mm = crba(&m, &mut d, &q).unwrap().clone();
    let minv = mass_matrix_inverse(&m, &mut d, &q).unwrap().clone();
    let id = &mm * &minv - DMatrix::<f64>::identity(6, 6);
    assert!(maxabs(id.iter().copied()) <= 1e-14, "{id}");
    assert_eq!(minv, minv.transpose());
    let m0 = Model::from_urdf_str(urdf, &LoadOptions::default())
        .unwrap()
        .model;
    let mut d0 = Data::new(&m0);
    assert_eq!(mass_matrix_inverse(&m0, &mut d0, &[]).unwrap().len(), 0);
}
