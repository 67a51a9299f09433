//! A URDF parsed once into a `ModelBuilder` and built many times with different `LoadOptions`
//! gives, each time, the model that loading the file with those options gives (bit for bit:
//! the same joints, frames, limits, damping, and the same M(q), g(q) at seeded states), and
//! building never changes the builder. This is what lets a sweep worker parse each URDF once.
use ballast_dynamics::*;

fn root() -> std::path::PathBuf {
    ballast_testkit::repo_root()
}

fn same(a: &Model, b: &Model, what: &str) {
    assert_eq!(a.name(), b.name(), "{what}");
    assert_eq!(a.nv(), b.nv(), "{what}");
    assert_eq!(a.joint_names(), b.joint_names(), "{what}");
    assert_eq!(a.frame_names(), b.frame_names(), "{what}");
    assert_eq!(a.damping(), b.damping(), "{what}");
    assert_eq!(a.effort_limits(), b.effort_limits(), "{what}");
    assert_eq!(a.lower_limits(), b.lower_limits(), "{what}");
    assert_eq!(
        a.default_tip_frame().ok(),
        b.default_tip_frame().ok(),
        "{what}"
    );
    let (mut da, mut db) = (Data::new(a), Data::new(b));
    let mut q = a.neutral_configuration();
    for k in 0..a.nq() {
        q[k] += 0.1 + 0.37 * k as f64;
    }
    if a.is_floating() {
        // a unit quaternion
        for k in 3..7 {
            q[k] = 0.5;
        }
    }
    let q = q.as_slice();
    assert_eq!(
        crba(a, &mut da, q).unwrap(),
        crba(b, &mut db, q).unwrap(),
        "{what}"
    );
    assert_eq!(
        gravity(a, &mut da, q).unwrap(),
        gravity(b, &mut db, q).unwrap(),
        "{what}"
    );
}

#[test]
fn one_parse_builds_what_each_load_builds() {
    let path = root().join("models/panda.urdf");
    let spec = ModelBuilder::from_urdf_file(&path).unwrap();
    let before = spec.clone();
    let fingers = vec![
        ("panda_finger_joint1".to_string(), 0.01),
        ("panda_finger_joint2".to_string(), 0.02),
    ];
    let options = [
        LoadOptions::default(),
        LoadOptions {
            lock: fingers.clone(),
            ..LoadOptions::default()
        },
        LoadOptions {
            chain: Some(("panda_link0".into(), "panda_link7".into())),
            damping: Damping::None,
            ..LoadOptions::default()
        },
        LoadOptions {
            lock: fingers.clone(),
            damping: Damping::Values(vec![0.5; 7]),
            gravity: nalgebra::Vector3::new(0.0, 0.0, -1.62),
            ..LoadOptions::default()
        },
        LoadOptions {
            enforce_mimic: true,
            ..LoadOptions::default()
        },
        LoadOptions {
            lock: fingers,
            floating_base: true,
            ..LoadOptions::default()
        },
    ];
    // twice each, interleaved: a build must not depend on the builds before it
    for round in 0..2 {
        for (i, o) in options.iter().enumerate() {
            let direct = Model::from_urdf_file(&path, o).unwrap();
            let built = spec.build(o).unwrap();
            assert_eq!(
                format!("{:?}", direct.warnings),
                format!("{:?}", built.warnings)
            );
            same(
                &direct.model,
                &built.model,
                &format!("round {round}, options {i}"),
            );
        }
    }
    assert_eq!(spec, before, "building changed the builder");
    // a build error is the same error as the direct load's
    let bad = LoadOptions {
        lock: vec![("no_such_joint".into(), 0.0)],
        ..LoadOptions::default()
    };
    assert_eq!(
        spec.build(&bad).unwrap_err().to_string(),
        Model::from_urdf_file(&path, &bad).unwrap_err().to_string()
    );
    assert_eq!(spec.name, "panda");
    // an unnamed builder makes a model named "model"
    let mut anon = spec.clone();
    anon.name.clear();
    assert_eq!(
        anon.build(&LoadOptions::default()).unwrap().model.name(),
        "model"
    );
}

#[test]
fn an_unreadable_file_is_an_io_error_naming_it() {
    let e = ModelBuilder::from_urdf_file("/nonexistent/robot.urdf").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/robot.urdf"), "{e}");
}
