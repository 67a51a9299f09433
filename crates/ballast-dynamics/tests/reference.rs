//! Every quantity of every sample of the Pinocchio 4.1.0 reference data
//! (`tests/data/dynamics/*.json`) to the tolerance of its README:
//! `max_i |X_i - X_ref_i| <= 1e-9 * max(1, max_i |X_ref_i|)`.
//! The README states that double-precision implementations with another operation order
//! agree to ~1e-13; 1e-9 leaves room for that and catches every modelling difference.
use ballast_dynamics::*;
use serde_json::Value;

fn data_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/dynamics")
}

fn vecf(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
fn matf(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(vecf).collect()
}

#[derive(Default)]
struct Worst(Vec<(String, f64)>);
impl Worst {
    fn check(&mut self, what: &str, got: &[f64], want: &[f64]) {
        assert_eq!(got.len(), want.len(), "{what}: length");
        let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let err = got
            .iter()
            .zip(want)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            err <= 1e-9 * scale,
            "{what}: error {err:e} (scale {scale})\n got {got:?}\nwant {want:?}"
        );
        self.0.push((what.to_string(), err / scale));
    }
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    let mut v = Vec::new();
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            v.push(m[(i, j)]);
        }
    }
    v
}

fn check_pose(
    w: &mut Worst,
    what: &str,
    r: &nalgebra::Matrix3<f64>,
    t: &nalgebra::Vector3<f64>,
    p: &Value,
) {
    w.check(
        &format!("{what} translation"),
        t.as_slice(),
        &vecf(&p["translation"]),
    );
    let rr: Vec<f64> = matf(&p["rotation"]).concat();
    let mut got = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            got.push(r[(i, j)]);
        }
    }
    w.check(&format!("{what} rotation"), &got, &rr);
}

fn run(file: &str) -> f64 {
    let ref_: Value =
        serde_json::from_str(&std::fs::read_to_string(data_dir().join(file)).unwrap()).unwrap();
    let urdf = data_dir().join(ref_["urdf_file"].as_str().unwrap());
    let mut opts = LoadOptions::default();
    for l in ref_["model"]["locked_joints"].as_array().unwrap() {
        opts.lock.push((
            l["joint"].as_str().unwrap().into(),
            l["value"].as_f64().unwrap(),
        ));
    }
    opts.gravity = nalgebra::Vector3::from_vec(vecf(&ref_["gravity"]));
    let model = Model::from_urdf_file(&urdf, &opts).unwrap().model;
    let names: Vec<String> = ref_["model"]["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["name"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(model.joint_names(), &names[..], "{file}: joint order");
    // limits, damping as listed
    for (i, j) in ref_["model"]["joints"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        assert_eq!(
            model.damping()[i],
            j["damping"].as_f64().unwrap(),
            "{file} damping"
        );
    }
    let mut d = Data::new(&model);
    let mut w = Worst::default();
    for (k, s) in ref_["samples"].as_array().unwrap().iter().enumerate() {
        let q = vecf(&s["q"]);
        let qd = vecf(&s["qd"]);
        let qdd = vecf(&s["qdd"]);
        let tr = vecf(&s["tau_random"]);
        let tag = |x: &str| format!("{file}#{k} {x}");
        w.check(
            &tag("tau"),
            rnea(&model, &mut d, &q, &qd, &qdd).unwrap().as_slice(),
            &vecf(&s["tau"]),
        );
        w.check(
            &tag("M"),
            &rows(crba(&model, &mut d, &q).unwrap()),
            &matf(&s["M"]).concat(),
        );
        w.check(
            &tag("g"),
            gravity(&model, &mut d, &q).unwrap().as_slice(),
            &vecf(&s["g"]),
        );
        w.check(
            &tag("nle"),
            nonlinear_effects(&model, &mut d, &q, &qd)
                .unwrap()
                .as_slice(),
            &vecf(&s["nle"]),
        );
        w.check(
            &tag("C"),
            &rows(coriolis_matrix(&model, &mut d, &q, &qd).unwrap()),
            &matf(&s["C"]).concat(),
        );
        w.check(
            &tag("qdd_fd"),
            aba(&model, &mut d, &q, &qd, &tr).unwrap().as_slice(),
            &vecf(&s["qdd_fd"]),
        );
        for (name, p) in s["tip_poses"].as_object().unwrap() {
            let f = model
                .frame_id(name)
                .unwrap_or_else(|| panic!("{file}: no frame {name}"));
            let (r, t) = frame_pose(&model, &mut d, &q, f).unwrap();
            check_pose(&mut w, &tag(name), &r, &t, p);
        }
        for (name, p) in s["joint_frame_poses"].as_object().unwrap() {
            let f = model
                .frame_id_of_kind(name, FrameKind::Joint)
                .unwrap_or_else(|| panic!("{file}: no frame {name}"));
            let (r, t) = frame_pose(&model, &mut d, &q, f).unwrap();
            check_pose(&mut w, &tag(name), &r, &t, p);
        }
    }
    let worst = w.0.iter().fold(0.0f64, |m, x| m.max(x.1));
    eprintln!(
        "{file}: worst relative error {worst:e} over {} checks",
        w.0.len()
    );
    worst
}

#[test]
fn panda() {
    run("panda.json");
}
#[test]
fn panda_arm_fingers_locked() {
    run("panda_arm.json");
}
#[test]
fn ur5() {
    run("ur5.json");
}
#[test]
fn double_pendulum() {
    run("double_pendulum.json");
}
#[test]
fn so100() {
    run("so100.json");
}
