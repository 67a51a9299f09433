//! The URDF loader on broken and hostile input: one structured mutation of a valid URDF per
//! error class (typed error naming the joint or link), random mutations and random bytes
//! (proptest, fixed seed), entity expansion, deep nesting and a 3000-joint chain. Every case
//! must return `Ok` or `Err` quickly and never panic.
use std::time::{Duration, Instant};

use ballast_dynamics::*;
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

const ARM: &str = include_str!("../../../models/paper_arm.urdf");

fn load(s: &str) -> Result<Loaded, DynamicsError> {
    Model::from_urdf_str(s, &LoadOptions::default())
}

fn expect(s: &str, variant: &str, names: &[&str]) {
    let t = Instant::now();
    let e = match load(s) {
        Ok(_) => panic!("expected {variant}, got a model"),
        Err(e) => e,
    };
    assert!(t.elapsed() < Duration::from_secs(10));
    assert_eq!(e.variant_name(), variant, "{e}");
    let msg = e.to_string();
    assert!(msg.starts_with(&format!("{variant}: ")), "{msg}");
    assert!(!msg.contains('\n'), "one line: {msg}");
    for n in names {
        assert!(msg.contains(n), "{msg} should name {n}");
    }
}

fn replace_once(s: &str, from: &str, to: &str) -> String {
    assert!(s.contains(from), "mutation anchor {from:?} not found");
    s.replacen(from, to, 1)
}

#[test]
fn valid_file_loads() {
    assert_eq!(load(ARM).unwrap().model.nv(), 3);
}

#[test]
fn every_error_class_is_typed_and_named() {
    // malformed XML
    expect(&ARM[..ARM.len() / 2], "MalformedXml", &[]);
    expect(
        "<robot name='x'><link name='a'></robot>",
        "MalformedXml",
        &[],
    );
    expect("", "MalformedXml", &[]);
    expect("<notarobot/>", "MalformedUrdf", &["notarobot"]);
    // missing links
    expect(
        &replace_once(ARM, r#"<child link="link2"/>"#, r#"<child link="nolink"/>"#),
        "MissingLink",
        &["joint2", "nolink"],
    );
    expect(
        &replace_once(
            ARM,
            r#"<parent link="link2"/>"#,
            r#"<parent link="ghost"/>"#,
        ),
        "MissingLink",
        &["joint3", "ghost"],
    );
    // cycle: joint1 hangs link1 from link3
    expect(
        &replace_once(
            ARM,
            r#"<parent link="base_link"/>"#,
            r#"<parent link="link3"/>"#,
        ),
        "Cycle",
        &["link"],
    );
    // a link with two parents
    let two = replace_once(
        ARM,
        "</robot>",
        r#"<joint name="extra" type="fixed"><parent link="base_link"/><child link="link3"/></joint></robot>"#,
    );
    expect(&two, "MultipleParents", &["link3", "joint3", "extra"]);
    // several roots
    expect(
        &replace_once(ARM, "</robot>", r#"<link name="island"/></robot>"#),
        "MultipleRoots",
        &["island", "base_link"],
    );
    // duplicates
    expect(
        &replace_once(ARM, "</robot>", r#"<link name="link2"/></robot>"#),
        "DuplicateLink",
        &["link2"],
    );
    let dj = replace_once(
        ARM,
        "</robot>",
        r#"<link name="x"/><joint name="joint3" type="fixed"><parent link="tip"/><child link="x"/></joint></robot>"#,
    );
    expect(&dj, "DuplicateJoint", &["joint3"]);
    // unknown and unsupported joint types
    expect(
        &replace_once(
            ARM,
            r#"name="joint2" type="continuous""#,
            r#"name="joint2" type="hinge""#,
        ),
        "UnknownJointType",
        &["joint2", "hinge"],
    );
    expect(
        &replace_once(
            ARM,
            r#"name="joint2" type="continuous""#,
            r#"name="joint2" type="floating""#,
        ),
        "UnsupportedJointType",
        &["joint2", "floating"],
    );
    expect(
        &replace_once(
            ARM,
            r#"name="joint1" type="continuous""#,
            r#"name="joint1" type="planar""#,
        ),
        "UnsupportedJointType",
        &["joint1", "planar"],
    );
    // zero axis
    expect(
        &replace_once(ARM, r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#),
        "ZeroAxis",
        &["joint1"],
    );
    // negative mass
    expect(
        &replace_once(ARM, r#"<mass value="0.25"/>"#, r#"<mass value="-0.25"/>"#),
        "NegativeMass",
        &["payload"],
    );
    // inertia with a negative eigenvalue (diagonal, and indefinite through a product of inertia)
    expect(
        &replace_once(ARM, r#"ixx="0.0417""#, r#"ixx="-0.0417""#),
        "InvalidInertia",
        &["link2"],
    );
    expect(
        &replace_once(ARM, r#"ixx="0.0267" ixy="0""#, r#"ixx="0.0267" ixy="0.5""#),
        "InvalidInertia",
        &["link3"],
    );
    // non-finite numbers
    expect(
        &replace_once(ARM, r#"<mass value="0.25"/>"#, r#"<mass value="nan"/>"#),
        "NonFinite",
        &["payload", "mass"],
    );
    expect(
        &replace_once(
            ARM,
            r#"<origin xyz="0.5 0 0" rpy="0 0 0"/>"#,
            r#"<origin xyz="inf 0 0" rpy="0 0 0"/>"#,
        ),
        "NonFinite",
        &["joint3"],
    );
    expect(
        &replace_once(ARM, r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 NaN"/>"#),
        "NonFinite",
        &["joint1", "axis"],
    );
    // mimic of a joint that does not exist
    expect(
        &replace_once(
            ARM,
            r#"<axis xyz="0 0 1"/>"#,
            r#"<axis xyz="0 0 1"/><mimic joint="joint9"/>"#,
        ),
        "MimicMissingJoint",
        &["joint1", "joint9"],
    );
    // wrong vector length in the file (q length is tested in identities.rs)
    expect(
        &replace_once(ARM, r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 1"/>"#),
        "MalformedUrdf",
        &[],
    );
    // missing attributes
    expect(
        &replace_once(
            ARM,
            r#"<joint name="joint2" type="continuous">"#,
            r#"<joint type="continuous">"#,
        ),
        "MalformedUrdf",
        &["name"],
    );
    expect(
        &replace_once(
            ARM,
            r#"<joint name="joint2" type="continuous">"#,
            r#"<joint name="joint2">"#,
        ),
        "MalformedUrdf",
        &["joint2", "type"],
    );
    // no links
    expect("<robot name='empty'/>", "NoRoot", &[]);
}

#[test]
fn huge_inertia_entries_do_not_hang() {
    let s = replace_once(ARM, r#"ixx="0.0417" ixy="0""#, r#"ixx="1e308" ixy="1e308""#);
    let t = Instant::now();
    let r = load(&s);
    assert!(t.elapsed() < Duration::from_secs(10));
    // [[1e308, 1e308, 0], [1e308, 6.25e-4, 0], ...] is indefinite
    assert_eq!(r.unwrap_err().variant_name(), "InvalidInertia");
    let big = replace_once(ARM, r#"ixx="0.0417""#, r#"ixx="1e308""#);
    assert!(load(&big).is_ok());
}

#[test]
fn mimic_is_independent_with_a_warning() {
    let s = replace_once(
        ARM,
        r#"<axis xyz="0 0 1"/>"#,
        r#"<axis xyz="0 0 1"/><mimic joint="joint2" multiplier="2"/>"#,
    );
    let l = load(&s).unwrap();
    assert_eq!(l.model.nv(), 3);
    assert!(l
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::MimicIndependent { joint, .. } if joint == "joint1")));
    // enforced: joint1 follows 2 q_joint2, two coordinates left, no warning
    let enforce = LoadOptions {
        enforce_mimic: true,
        ..Default::default()
    };
    let c = Model::from_urdf_str(&s, &enforce).unwrap();
    assert_eq!(c.model.nv(), 2);
    assert_eq!(c.model.joint_names(), &["joint2", "joint3"]);
    assert_eq!(
        c.model.coupled_mimic_joints(),
        &[ballast_dynamics::CoupledMimic {
            joint: "joint1".to_string(),
            mimic: ballast_dynamics::Mimic {
                joint: "joint2".to_string(),
                multiplier: 2.0,
                offset: 0.0
            }
        }]
    );
    assert!(!c
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::MimicIndependent { .. })));
}

/// `enforce_mimic` against the independent model: `M_c = Gᵀ M G`, `τ_c = Gᵀ τ(G q + o)`
/// with `G = ∂q_full/∂q_c` (the Pinocchio mimic references are in `reference.rs`).
#[test]
fn enforced_mimic_is_the_reduction_of_the_independent_model() {
    let s = replace_once(
        ARM,
        r#"<axis xyz="0 0 1"/>"#,
        r#"<axis xyz="0 0 1"/><mimic joint="joint3" multiplier="-0.5" offset="0.2"/>"#,
    );
    let free = load(&s).unwrap().model;
    let enforce = LoadOptions {
        enforce_mimic: true,
        ..Default::default()
    };
    let c = Model::from_urdf_str(&s, &enforce).unwrap().model;
    assert_eq!(c.joint_names(), &["joint2", "joint3"]);
    let (qc, qdc, qddc) = ([0.4, -0.7], [0.3, 1.1], [-0.2, 0.5]);
    // q_full = (-0.5 q3 + 0.2, q2, q3); G = [[0, -0.5], [1, 0], [0, 1]]
    let g = nalgebra::DMatrix::from_row_slice(3, 2, &[0.0, -0.5, 1.0, 0.0, 0.0, 1.0]);
    let qf = [-0.5 * qc[1] + 0.2, qc[0], qc[1]];
    let full = |x: [f64; 2]| [-0.5 * x[1], x[0], x[1]];
    let (mut df, mut dc) = (Data::new(&free), Data::new(&c));
    let mf = crba(&free, &mut df, &qf).unwrap().clone();
    let want_m = g.transpose() * &mf * &g;
    let got_m = crba(&c, &mut dc, &qc).unwrap().clone();
    // same sums in another order: round-off only
    assert!((&got_m - &want_m).amax() < 1e-14, "{got_m} vs {want_m}");
    let tf = rnea(&free, &mut df, &qf, &full(qdc), &full(qddc))
        .unwrap()
        .clone();
    let want_t = g.transpose() * tf;
    let got_t = rnea(&c, &mut dc, &qc, &qdc, &qddc).unwrap().clone();
    assert!((&got_t - &want_t).amax() < 1e-13, "{got_t} vs {want_t}");
    let cf = coriolis_matrix(&free, &mut df, &qf, &full(qdc))
        .unwrap()
        .clone();
    let want_c = g.transpose() * cf * &g;
    let got_c = coriolis_matrix(&c, &mut dc, &qc, &qdc).unwrap().clone();
    assert!((&got_c - &want_c).amax() < 1e-13);
    // aba inverts rnea on the coupled model
    let qdd = aba(&c, &mut dc, &qc, &qdc, got_t.as_slice()).unwrap();
    assert!((qdd[0] - qddc[0]).abs() < 1e-11 && (qdd[1] - qddc[1]).abs() < 1e-11);
    // Jacobian: J_c = J G, and the coupled joint's frame follows its source
    let tip = c.frame("tip").unwrap();
    let jf = frame_jacobian(&free, &mut df, &qf, free.frame("tip").unwrap())
        .unwrap()
        .clone();
    let jc = frame_jacobian(&c, &mut dc, &qc, tip).unwrap().clone();
    assert!((jc - jf * &g).amax() < 1e-14);
    let Placement {
        rotation: rf,
        translation: tf,
    } = frame_placement(&free, &mut df, &qf, free.frame("joint1").unwrap()).unwrap();
    let Placement {
        rotation: rc,
        translation: tc,
    } = frame_placement(&c, &mut dc, &qc, c.frame("joint1").unwrap()).unwrap();
    assert!((rf - rc).amax() < 1e-15 && (tf - tc).amax() < 1e-15);
}

/// Couplings that cannot be enforced are `InvalidMimic`; a mimic of a locked joint is
/// locked with it.
#[test]
fn invalid_mimic_couplings_and_locked_sources() {
    let enforce = LoadOptions {
        enforce_mimic: true,
        ..Default::default()
    };
    // mimic of a fixed joint (ARM's payload joint is fixed)
    let fixed_name = "payload_joint";
    assert!(ARM.contains(fixed_name), "anchor");
    let s = replace_once(
        ARM,
        r#"<axis xyz="0 0 1"/>"#,
        &format!(r#"<axis xyz="0 0 1"/><mimic joint="{fixed_name}"/>"#),
    );
    let e = Model::from_urdf_str(&s, &enforce).unwrap_err();
    assert_eq!(e.variant_name(), "InvalidMimic", "{e}");
    assert!(e.to_string().contains("joint1") && e.to_string().contains("fixed"));
    // a chain of mimics: joint1 -> joint2 -> joint3
    let s = replace_once(
        ARM,
        r#"<axis xyz="0 0 1"/>"#,
        r#"<axis xyz="0 0 1"/><mimic joint="joint2"/>"#,
    );
    let s = replace_once(
        &s,
        r#"<joint name="joint2" type="continuous">"#,
        r#"<joint name="joint2" type="continuous"><mimic joint="joint3"/>"#,
    );
    let e = Model::from_urdf_str(&s, &enforce).unwrap_err();
    assert_eq!(e.variant_name(), "InvalidMimic", "{e}");
    // the Panda's finger 2 mimics finger 1: locking finger 1 at 0.02 locks finger 2 there
    let panda = ballast_testkit::data_dir().join("dynamics/panda.urdf");
    let one = LoadOptions {
        enforce_mimic: true,
        lock: vec![("panda_finger_joint1".into(), 0.02)],
        ..Default::default()
    };
    let both = LoadOptions {
        lock: vec![
            ("panda_finger_joint1".into(), 0.02),
            ("panda_finger_joint2".into(), 0.02),
        ],
        ..Default::default()
    };
    let a = Model::from_urdf_file(&panda, &one).unwrap().model;
    let b = Model::from_urdf_file(&panda, &both).unwrap().model;
    assert_eq!(a.nv(), 7);
    let q = [0.1, -0.3, 0.2, -1.5, 0.3, 1.2, 0.4];
    let (mut da, mut db) = (Data::new(&a), Data::new(&b));
    assert_eq!(
        crba(&a, &mut da, &q).unwrap(),
        crba(&b, &mut db, &q).unwrap()
    );
}

#[test]
fn legal_edge_cases_load() {
    // massless tool frames, massless intermediate links with massive children, singular PSD
    // inertia (a point mass: all zeros; a thin rod: one zero moment)
    let s = replace_once(
        ARM,
        r#"<mass value="2"/>
      <inertia ixx="0.0417" ixy="0" ixz="0" iyy="6.25e-4" iyz="0" izz="6.25e-4"/>"#,
        r#"<mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>"#,
    );
    let l = load(&s).unwrap();
    let mut d = Data::new(&l.model);
    assert!(mass_matrix_inverse(&l.model, &mut d, &[0.1, 0.2, 0.3]).is_ok());
    let rod = replace_once(
        ARM,
        r#"ixx="0.0267" ixy="0" ixz="0" iyy="6.25e-4" iyz="0" izz="6.25e-4""#,
        r#"ixx="0" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03""#,
    );
    assert!(load(&rod).is_ok());
}

#[test]
fn entity_expansion_is_rejected_quickly() {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<!DOCTYPE lolz [\n<!ENTITY lol \"lol\">\n");
    for i in 1..10 {
        s.push_str(&format!(
            "<!ENTITY lol{i} \"{}\">\n",
            format!("&lol{};", i - 1)
                .repeat(10)
                .replace("&lol0;", "&lol;")
        ));
    }
    s.push_str("]>\n<robot name=\"&lol9;\"><link name=\"&lol9;\"/></robot>");
    let t = Instant::now();
    let r = load(&s);
    assert!(t.elapsed() < Duration::from_secs(10));
    assert!(r.is_err(), "entities must not be expanded");
    // an external entity is not fetched either
    let ext = "<?xml version=\"1.0\"?><!DOCTYPE r [<!ENTITY x SYSTEM \"file:///etc/passwd\">]><robot name=\"a\"><link name=\"&x;\"/></robot>";
    assert!(load(ext).is_err());
}

#[test]
fn deep_nesting_is_rejected_without_stack_overflow() {
    let depth = 200_000;
    let s = format!(
        "<robot name=\"d\">{}{}</robot>",
        "<a>".repeat(depth),
        "</a>".repeat(depth)
    );
    let t = Instant::now();
    assert_eq!(load(&s).unwrap_err().variant_name(), "MalformedXml");
    assert!(t.elapsed() < Duration::from_secs(10));
}

fn chain_urdf(n: usize) -> String {
    let mut s = String::from("<robot name=\"chain\"><link name=\"l0\"/>\n");
    for i in 1..=n {
        s.push_str(&format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"0.1\"/><inertia ixx=\"1e-4\" ixy=\"0\" ixz=\"0\" iyy=\"1e-4\" iyz=\"0\" izz=\"1e-5\"/></inertial></link>\n\
             <joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"{}\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
            i - 1,
            if i % 2 == 0 { "0 1 0" } else { "1 0 0" }
        ));
    }
    s.push_str("</robot>");
    s
}

#[test]
fn three_thousand_joint_chain_loads_fast() {
    let s = chain_urdf(3000);
    let t = Instant::now();
    let m = load(&s).unwrap().model;
    let dt = t.elapsed();
    assert!(dt < Duration::from_secs(10), "took {dt:?}");
    assert_eq!(m.nv(), 3000);
    let mut d = Data::new(&m);
    let q = vec![0.01; 3000];
    let g = gravity(&m, &mut d, &q).unwrap();
    assert!(g.iter().all(|v| v.is_finite()));
    assert!(aba(&m, &mut d, &q, &q, &q)
        .unwrap()
        .iter()
        .all(|v| v.is_finite()));
    assert_eq!(m.default_tip_frame().unwrap(), m.frame("l3000").unwrap());
}

/// Structured random mutations of the valid file: the loader answers Ok or Err, never panics.
#[test]
fn random_mutations_never_panic() {
    let cfg = Config {
        cases: 400,
        rng_algorithm: RngAlgorithm::ChaCha,
        ..Config::default()
    };
    let mut runner = TestRunner::new_with_rng(
        cfg.clone(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7u8; 32]),
    );
    let tokens = [
        "",
        "0",
        "-1",
        "nan",
        "inf",
        "-inf",
        "1e308",
        "1e-320",
        "x",
        "\"",
        "<",
        ">",
        "&",
        "&amp;",
        "0 0",
        "0 0 0 0",
        "link1",
        "joint1",
        "base_link",
        "fixed",
        "floating",
        "revolute",
        "prismatic",
        "<link name=\"z\"/>",
        "</joint>",
        "<joint>",
        "<!--",
        "]]>",
        // mimic couplings (chains, self, fixed, missing) and cut-off bases
        "<mimic joint=\"joint2\" multiplier=\"-2\" offset=\"0.1\"/>",
        "<mimic joint=\"joint1\"/>",
        "<mimic joint=\"payload_joint\"/>",
        "planar",
    ];
    let strat = proptest::collection::vec(
        (0usize..ARM.len(), 0usize..40, 0usize..tokens.len(), 0u8..4),
        1..6,
    );
    // half of the cases mutate the arm with joint3 mimicking joint2, so that the coupled
    // paths are reached
    let mimic_arm = replace_once(
        ARM,
        r#"<joint name="joint3" type="continuous">"#,
        r#"<joint name="joint3" type="continuous"><mimic joint="joint2" multiplier="-1.5"/>"#,
    );
    let enforce = LoadOptions {
        enforce_mimic: true,
        ..Default::default()
    };
    let chain = LoadOptions {
        enforce_mimic: true,
        chain: Some(("link1".into(), "tip".into())),
        ..Default::default()
    };
    let mut coupled_seen = 0;
    for case in 0..cfg.cases {
        let muts = strat.new_tree(&mut runner).unwrap().current();
        let base = if case % 2 == 0 { ARM } else { &mimic_arm };
        let mut s: Vec<u8> = base.as_bytes().to_vec();
        for (pos, len, tok, kind) in muts {
            let pos = pos.min(s.len());
            let end = (pos + len).min(s.len());
            match kind {
                0 => {
                    s.splice(pos..end, tokens[tok].bytes());
                }
                1 => {
                    let chunk: Vec<u8> = s[pos..end].to_vec();
                    s.splice(pos..pos, chunk);
                }
                2 => {
                    s.drain(pos..end);
                }
                _ => {
                    // replace the attribute value under the cursor
                    if let Some(q1) = s[pos..].iter().position(|&c| c == b'"') {
                        let a = pos + q1 + 1;
                        if let Some(q2) = s[a..].iter().position(|&c| c == b'"') {
                            s.splice(a..a + q2, tokens[tok].bytes());
                        }
                    }
                }
            }
        }
        let text = String::from_utf8_lossy(&s);
        let t = Instant::now();
        let _ = load(&text);
        // the coupled-mimic and chain paths, and the algorithms on what loads
        for opts in [&enforce, &chain] {
            if let Ok(l) = Model::from_urdf_str(&text, opts) {
                let m = l.model;
                coupled_seen += usize::from(!m.coupled_mimic_joints().is_empty());
                let mut d = Data::new(&m);
                let z = vec![0.1; m.nv()];
                let _ = rnea(&m, &mut d, &z, &z, &z);
                let _ = crba(&m, &mut d, &z);
                let _ = coriolis_matrix(&m, &mut d, &z, &z);
                let _ = aba(&m, &mut d, &z, &z, &z);
                let _ = mass_matrix_inverse(&m, &mut d, &z);
                if let Ok(f) = m.default_tip_frame() {
                    let _ = frame_jacobian(&m, &mut d, &z, f);
                }
            }
        }
        assert!(t.elapsed() < Duration::from_secs(10));
    }
    // the mutations do reach coupled models
    assert!(
        coupled_seen > 0,
        "no mutation produced a coupled mimic model"
    );
    eprintln!("coupled mimic models among the mutations: {coupled_seen}");
}

#[test]
fn random_bytes_never_panic() {
    let cfg = Config {
        cases: 300,
        rng_algorithm: RngAlgorithm::ChaCha,
        ..Config::default()
    };
    let mut runner = TestRunner::new_with_rng(
        cfg.clone(),
        TestRng::from_seed(RngAlgorithm::ChaCha, &[11u8; 32]),
    );
    let strat = proptest::collection::vec(proptest::num::u8::ANY, 0..400);
    for i in 0..cfg.cases {
        let mut b = strat.new_tree(&mut runner).unwrap().current();
        if i % 2 == 0 {
            // give half of them a URDF-looking prefix so they get past the first byte
            let mut p = b"<robot name=\"r\"><link name=\"a\"/>".to_vec();
            p.append(&mut b);
            b = p;
        }
        let _ = load(&String::from_utf8_lossy(&b));
    }
}

/// Found on example-robot-data URDFs (iCub, Romeo, TIAGo): geometry that urdf-rs alone
/// rejects (a `<mesh>` without `filename`, an empty `<texture/>`), `<gazebo>` and
/// `<transmission>` tags. None of it concerns the dynamics: the model must be the same as
/// without it.
#[test]
fn visual_collision_gazebo_transmission_are_ignored() {
    let s = replace_once(
        ARM,
        r#"<link name="link1">"#,
        r#"<link name="link1">
    <visual><geometry><mesh/></geometry>
      <material name="metal"><texture/></material></visual>
    <collision><geometry><capsule radius="-1"/></geometry></collision>"#,
    );
    let s = replace_once(
        &s,
        "</robot>",
        r#"<material name="top"><texture/></material>
  <gazebo reference="link1"><selfCollide>true</selfCollide></gazebo>
  <transmission name="t"><type>x</type><joint name="joint1"/></transmission>
</robot>"#,
    );
    let a = load(ARM).unwrap().model;
    let b = load(&s).unwrap().model;
    let q = [0.3, -0.4, 0.5];
    let (mut da, mut db) = (Data::new(&a), Data::new(&b));
    // same model, same operations: bit-identical
    assert_eq!(
        crba(&a, &mut da, &q).unwrap(),
        crba(&b, &mut db, &q).unwrap()
    );
}

/// TIAGo's `base_antenna_left_link` (welded to the base) has an indefinite inertia; it never
/// enters the dynamics, so it is a warning (an error in strict mode). On a moving link the
/// same tensor is an error (`every_error_class_is_typed_and_named`).
#[test]
fn indefinite_inertia_welded_to_the_world_is_a_warning() {
    // the consistent arm: strict mode has no triangle-inequality error to report first
    let s = replace_once(
        include_str!("../../../models/paper_arm_consistent.urdf"),
        r#"<link name="base_link"/>"#,
        r#"<link name="base_link"><inertial><mass value="1e-6"/>
      <inertia ixx="2.4e-8" ixy="6.1e-8" ixz="1.2e-8" iyy="2.8e-8" iyz="7.7e-9" izz="3.8e-8"/>
    </inertial></link>"#,
    );
    let l = load(&s).unwrap();
    assert!(l.warnings.iter().any(|w| matches!(
        w,
        Warning::IgnoredInvalidInertia { link, min_eigenvalue } if link == "base_link" && *min_eigenvalue < 0.0
    )));
    let strict = LoadOptions {
        strict: true,
        ..Default::default()
    };
    let e = Model::from_urdf_str(&s, &strict).unwrap_err();
    assert_eq!(e.variant_name(), "InvalidInertia");
    assert!(e.to_string().contains("base_link"));
}

/// iCub's point-mass links write `ixz = 1.35525e-20` and zeros elsewhere: eigenvalues
/// `±1.4e-20` kg m², round-off, accepted (absolute tolerance 1e-15 kg m²).
#[test]
fn round_off_inertia_is_accepted() {
    let s = replace_once(
        ARM,
        r#"ixx="0.0417" ixy="0" ixz="0" iyy="6.25e-4" iyz="0" izz="6.25e-4""#,
        r#"ixx="0" ixy="0" ixz="1.35525e-20" iyy="0" iyz="0" izz="0""#,
    );
    assert!(load(&s).is_ok());
    // but a real negative moment is still rejected
    let s = replace_once(
        ARM,
        r#"ixx="0.0417" ixy="0" ixz="0" iyy="6.25e-4" iyz="0" izz="6.25e-4""#,
        r#"ixx="0" ixy="0" ixz="1e-6" iyy="0" iyz="0" izz="0""#,
    );
    assert_eq!(load(&s).unwrap_err().variant_name(), "InvalidInertia");
}

fn extra(name: &str) -> std::path::PathBuf {
    ballast_testkit::data_dir()
        .join("dynamics-extra")
        .join(name)
}

/// `default_tip_frame` on real URDFs: UR10 (leaves `base` on the world, `ee_link` and
/// `tool0` on the last body) gives the last moving link; a chain gives its tip; a tree
/// (TIAGo, whole) stays ambiguous.
#[test]
fn default_tip_of_serial_arms_chains_and_trees() {
    let ur = Model::from_urdf_file(extra("ur10_robot.urdf"), &LoadOptions::default())
        .unwrap()
        .model;
    let f = ur.default_tip_frame().unwrap();
    assert_eq!(ur.frame_name(f), Some("wrist_3_link"));
    assert_eq!(ur.frame_kind(f), Some(FrameKind::Link));
    let opts = LoadOptions {
        chain: Some(("base_footprint".into(), "arm_7_link".into())),
        ..Default::default()
    };
    let tiago = Model::from_urdf_file(extra("tiago_no_hand.urdf"), &opts)
        .unwrap()
        .model;
    let f = tiago.default_tip_frame().unwrap();
    assert_eq!(tiago.frame_name(f), Some("arm_7_link"));
    let whole = Model::from_urdf_file(extra("tiago_no_hand.urdf"), &LoadOptions::default())
        .unwrap()
        .model;
    assert_eq!(
        whole.default_tip_frame().unwrap_err().variant_name(),
        "AmbiguousTip"
    );
}

/// A floating (or planar) base is an `UnsupportedJointType` error, unless a chain starts
/// below it: `z1_floating.urdf` (z1 on a floating joint) loads as the chain
/// link00 -> gripperMover (compared with Pinocchio in `reference.rs`).
#[test]
fn floating_and_planar_joints_above_a_chain_base_are_cut_off() {
    let f = extra("z1_floating.urdf");
    let e = Model::from_urdf_file(&f, &LoadOptions::default()).unwrap_err();
    assert_eq!(e.variant_name(), "UnsupportedJointType");
    assert!(e.to_string().contains("base_static_joint"), "{e}");
    let chain = LoadOptions {
        chain: Some(("link00".into(), "gripperMover".into())),
        ..Default::default()
    };
    assert_eq!(Model::from_urdf_file(&f, &chain).unwrap().model.nv(), 7);
    // planar joint1 of the paper arm: cut off by a chain from link1, an error otherwise
    let s = replace_once(
        ARM,
        r#"<joint name="joint1" type="continuous">"#,
        r#"<joint name="joint1" type="planar">"#,
    );
    expect(&s, "UnsupportedJointType", &["joint1", "planar"]);
    let chain = LoadOptions {
        chain: Some(("link1".into(), "tip".into())),
        ..Default::default()
    };
    let m = Model::from_urdf_str(&s, &chain).unwrap().model;
    assert_eq!(m.joint_names(), &["joint2", "joint3"]);
}

/// `LoadOptions::damping`: the URDF values by default, zeros with `None`, the given values
/// with `Values` (length and sign checked, naming the joint). xArm7 URDF damping: 10, 10, 5,
/// 5, 5, 2, 2 N m s/rad (example-robot-data `xarm7.urdf`).
#[test]
fn damping_option_urdf_none_values() {
    use ballast_dynamics::{Damping, DynamicsError, LoadOptions, Model};
    let path = ballast_testkit::data_dir().join("dynamics-extra/xarm7.urdf");
    let load = |d: Damping| {
        Model::from_urdf_file(
            &path,
            &LoadOptions {
                damping: d,
                ..Default::default()
            },
        )
    };
    let urdf = load(Damping::Urdf).unwrap().model;
    assert_eq!(
        urdf.damping().as_slice(),
        &[10.0, 10.0, 5.0, 5.0, 5.0, 2.0, 2.0]
    );
    let none = load(Damping::None).unwrap().model;
    assert!(none.damping().iter().all(|d| *d == 0.0) && none.damping().len() == 7);
    let v = vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];
    assert_eq!(
        load(Damping::Values(v.clone()))
            .unwrap()
            .model
            .damping()
            .as_slice(),
        &v[..]
    );
    match load(Damping::Values(vec![1.0; 3])) {
        Err(DynamicsError::InvalidOption {
            option: "damping",
            reason,
        }) => {
            assert!(reason.contains("expected 7"), "{reason}")
        }
        other => panic!("{other:?}"),
    }
    let mut bad = v.clone();
    bad[4] = -1.0;
    match load(Damping::Values(bad)) {
        Err(DynamicsError::InvalidOption { reason, .. }) => {
            assert!(reason.contains(&urdf.joint_names()[4]), "{reason}")
        }
        other => panic!("{other:?}"),
    }
}
