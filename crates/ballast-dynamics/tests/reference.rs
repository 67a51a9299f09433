//! Every quantity of every sample of the Pinocchio 4.1.0 reference data, to the tolerance of
//! its README: `max_i |X_i - X_ref_i| <= 1e-9 * max(1, max_i |X_ref_i|)`.
//!
//! One runner over two directories:
//! * `tests/data/dynamics/*.json` (the five shared files: Panda, Panda arm, UR5, double
//!   pendulum, SO-100), one test each;
//! * `tests/data/dynamics-extra/*.json` (27 cases on URDFs of example-robot-data 6.0 and a
//!   synthetic "traps" URDF, written by `generate.py` there), one test over all files that
//!   reports every failing quantity of every file at once. These add optional keys:
//!   `tip_jacobians` (6 x nv LOCAL_WORLD_ALIGNED frame Jacobians, compared with
//!   `frame_jacobian`), `model.chain` (`{base, tip}`, loaded with `LoadOptions::chain`) and
//!   `model.enforce_mimic` (loaded with `LoadOptions::enforce_mimic`).
//!   A `qdd_fd` of `null` marks a sample whose M is singular (a moving subtree without
//!   mass): there `aba` must fail with `SingularMassMatrix`. A top-level `expected_error`
//!   (`{variant, link}`) marks a URDF that Pinocchio loads but our validation rejects.
//!
//! * `tests/data/dynamics-minv/<dir>/<file>` (Pinocchio's `computeMinverse`, written by
//!   `generate.py` there): `M⁻¹` of every sample of `<dir>/<file>`, compared with
//!   `mass_matrix_inverse` at the same tolerance (quantity `Minv`; a missing file fails).
//!
//! The README states that double-precision implementations with another operation order
//! agree to ~1e-13; 1e-9 leaves room for that and catches every modelling difference (axis,
//! rpy order, inertia frame, merged link, joint order), which shows up at 1e-6 or above.
use std::collections::BTreeMap;

use ballast_dynamics::*;
use serde_json::Value;

/// README tolerance, relative to the largest entry of the quantity (absolute below 1).
const TOL: f64 = 1e-9;

fn data_dir(sub: &str) -> std::path::PathBuf {
    ballast_testkit::data_dir().join(sub)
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

/// Worst relative error per quantity, and every check that failed.
#[derive(Default)]
struct Worst {
    per_quantity: BTreeMap<&'static str, f64>,
    failures: Vec<String>,
    checks: usize,
}
impl Worst {
    fn check(&mut self, quantity: &'static str, what: &str, got: &[f64], want: &[f64]) {
        self.checks += 1;
        if got.len() != want.len() {
            self.failures
                .push(format!("{what}: length {} vs {}", got.len(), want.len()));
            return;
        }
        let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        let err = got
            .iter()
            .zip(want)
            // a NaN must fail (f64::max would drop it)
            .map(|(a, b)| {
                if (a - b).is_nan() {
                    f64::INFINITY
                } else {
                    (a - b).abs()
                }
            })
            .fold(0.0f64, f64::max);
        if err > TOL * scale {
            self.failures.push(format!(
                "{what}: error {err:e} (scale {scale})\n got {got:?}\nwant {want:?}"
            ));
        }
        let e = self.per_quantity.entry(quantity).or_insert(0.0);
        *e = e.max(err / scale);
    }
    fn fail(&mut self, what: String) {
        self.checks += 1;
        self.failures.push(what);
    }
    fn worst(&self) -> f64 {
        self.per_quantity.values().fold(0.0f64, |m, x| m.max(*x))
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
        "translation",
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
    w.check("rotation", &format!("{what} rotation"), &got, &rr);
}

/// Runs one reference file; returns the per-quantity worst errors and the failures.
fn run_file(dir: &str, file: &str) -> Worst {
    let mut w = Worst::default();
    let path = data_dir(dir).join(file);
    let ref_: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let urdf = data_dir(dir).join(ref_["urdf_file"].as_str().unwrap());
    let mut opts = LoadOptions::default();
    if let Some(c) = ref_["model"].get("chain") {
        // chain cases: the off-path joints are listed as locked too; the chain option alone
        // must reproduce them (locked at 0)
        opts.chain = Some((
            c["base"].as_str().unwrap().into(),
            c["tip"].as_str().unwrap().into(),
        ));
    } else {
        for l in ref_["model"]["locked_joints"].as_array().unwrap() {
            opts.lock.push((
                l["joint"].as_str().unwrap().into(),
                l["value"].as_f64().unwrap(),
            ));
        }
    }
    opts.enforce_mimic = ref_["model"]
        .get("enforce_mimic")
        .and_then(|v| v.as_bool())
        .unwrap_or(false);
    opts.floating_base = ref_["model"]
        .get("floating_base")
        .and_then(|v| v.as_bool())
        .unwrap_or(false);
    opts.gravity = nalgebra::Vector3::from_vec(vecf(&ref_["gravity"]));
    let loaded = Model::from_urdf_file(&urdf, &opts);
    if let Some(x) = ref_.get("expected_error") {
        // a URDF that Pinocchio loads but the validation rejects
        let (variant, link) = (x["variant"].as_str().unwrap(), x["link"].as_str().unwrap());
        match loaded {
            Err(e) if e.variant_name() == variant && e.to_string().contains(link) => w.checks += 1,
            other => w.fail(format!(
                "{file}: expected {variant} naming {link}, got {other:?}"
            )),
        }
        return w;
    }
    let model = match loaded {
        Ok(l) => l.model,
        Err(e) => {
            w.fail(format!("{file}: load: {e}"));
            return w;
        }
    };
    let joints = ref_["model"]["joints"].as_array().unwrap();
    let names: Vec<String> = joints
        .iter()
        .map(|j| j["name"].as_str().unwrap().to_string())
        .collect();
    if model.joint_names() != &names[..] {
        w.fail(format!(
            "{file}: joint order\n got {:?}\nwant {names:?}",
            model.joint_names()
        ));
        return w;
    }
    for (i, j) in joints.iter().enumerate() {
        if model.damping()[i] != j["damping"].as_f64().unwrap() {
            w.fail(format!("{file}: damping of {}", names[i]));
        }
    }
    let mut d = Data::new(&model);
    let minv_path = data_dir("dynamics-minv").join(dir).join(file);
    let minv_ref: Value = match std::fs::read_to_string(&minv_path) {
        Ok(t) => serde_json::from_str(&t).unwrap(),
        Err(e) => {
            w.fail(format!("{}: {e}", minv_path.display()));
            Value::Null
        }
    };
    for (k, s) in ref_["samples"].as_array().unwrap().iter().enumerate() {
        let q = vecf(&s["q"]);
        let qd = vecf(&s["qd"]);
        let qdd = vecf(&s["qdd"]);
        let tr = vecf(&s["tau_random"]);
        let tag = |x: &str| format!("{file}#{k} {x}");
        w.check(
            "tau",
            &tag("tau"),
            rnea(&model, &mut d, &q, &qd, &qdd).unwrap().as_slice(),
            &vecf(&s["tau"]),
        );
        w.check(
            "M",
            &tag("M"),
            &rows(crba(&model, &mut d, &q).unwrap()),
            &matf(&s["M"]).concat(),
        );
        w.check(
            "g",
            &tag("g"),
            gravity(&model, &mut d, &q).unwrap().as_slice(),
            &vecf(&s["g"]),
        );
        w.check(
            "nle",
            &tag("nle"),
            nonlinear_effects(&model, &mut d, &q, &qd)
                .unwrap()
                .as_slice(),
            &vecf(&s["nle"]),
        );
        w.check(
            "C",
            &tag("C"),
            &rows(coriolis_matrix(&model, &mut d, &q, &qd).unwrap()),
            &matf(&s["C"]).concat(),
        );
        if let Some(x) = minv_ref["samples"].get(k) {
            match (&s["qdd_fd"], mass_matrix_inverse(&model, &mut d, &q)) {
                (Value::Null, Err(DynamicsError::SingularMassMatrix { .. })) => {}
                (_, Ok(got)) => {
                    w.check("Minv", &tag("Minv"), &rows(got), &matf(&x["Minv"]).concat())
                }
                (_, Err(e)) => w.fail(format!("{}: {e}", tag("Minv"))),
            }
        } else if !minv_ref.is_null() {
            w.fail(format!("{}: no Minv reference", tag("Minv")));
        }
        match (&s["qdd_fd"], aba(&model, &mut d, &q, &qd, &tr)) {
            (Value::Null, Err(DynamicsError::SingularMassMatrix { .. })) => {}
            (Value::Null, r) => w.fail(format!(
                "{}: M is singular, expected SingularMassMatrix, got {r:?}",
                tag("qdd_fd")
            )),
            (want, Ok(got)) => {
                w.check("qdd_fd", &tag("qdd_fd"), got.as_slice(), &vecf(want));
            }
            (_, Err(e)) => w.fail(format!("{}: {e}", tag("qdd_fd"))),
        }
        for (name, p) in s["tip_poses"].as_object().unwrap() {
            let Some(f) = model.frame_id_of_kind(name, FrameKind::Link) else {
                w.fail(format!("{file}: no link frame {name}"));
                continue;
            };
            let Placement {
                rotation: r,
                translation: t,
            } = frame_placement(&model, &mut d, &q, f).unwrap();
            check_pose(&mut w, &tag(name), &r, &t, p);
        }
        for (name, p) in s["joint_frame_poses"].as_object().unwrap() {
            let Some(f) = model.frame_id_of_kind(name, FrameKind::Joint) else {
                w.fail(format!("{file}: no joint frame {name}"));
                continue;
            };
            let Placement {
                rotation: r,
                translation: t,
            } = frame_placement(&model, &mut d, &q, f).unwrap();
            check_pose(&mut w, &tag(name), &r, &t, p);
        }
        if let Some(x) = s.get("integrate") {
            let mut out = vec![0.0; model.nq()];
            let (v, dt) = (vecf(&x["v"]), x["dt"].as_f64().unwrap());
            match integrate(&model, &q, &v, dt, &mut out) {
                Ok(()) => w.check("integrate", &tag("integrate"), &out, &vecf(&x["q"])),
                Err(e) => w.fail(format!("{}: {e}", tag("integrate"))),
            }
        }
        if let Some(x) = s.get("difference") {
            let mut out = vec![0.0; model.nv()];
            match difference(&model, &q, &vecf(&x["q1"]), &mut out) {
                Ok(()) => w.check("difference", &tag("difference"), &out, &vecf(&x["v"])),
                Err(e) => w.fail(format!("{}: {e}", tag("difference"))),
            }
        }
        if let Some(jacs) = s.get("tip_jacobians").and_then(|v| v.as_object()) {
            for (name, jref) in jacs {
                let Some(f) = model.frame_id_of_kind(name, FrameKind::Link) else {
                    w.fail(format!("{file}: no link frame {name}"));
                    continue;
                };
                let j = frame_jacobian(&model, &mut d, &q, f).unwrap();
                w.check(
                    "jacobian",
                    &tag(&format!("{name} jacobian")),
                    &rows(j),
                    &matf(jref).concat(),
                );
            }
        }
    }
    // all samples at once through the batched RNEA (four samples per vector block; the
    // sample count is not a multiple of four in general, so the padded last block is hit)
    let samples = ref_["samples"].as_array().unwrap();
    let stack = |key: &str| -> Vec<f64> { samples.iter().flat_map(|s| vecf(&s[key])).collect() };
    let (q, qd, qdd) = (stack("q"), stack("qd"), stack("qdd"));
    let mut tau = vec![0.0; samples.len() * model.nv()];
    let mut ws = RneaBatch::new(&model);
    rnea_batch(&model, &mut ws, &q, &qd, &qdd, &mut tau).unwrap();
    for (k, s) in samples.iter().enumerate() {
        let nv = model.nv();
        w.check(
            "tau_batch",
            &format!("{file}#{k} tau (rnea_batch)"),
            &tau[k * nv..(k + 1) * nv],
            &vecf(&s["tau"]),
        );
    }
    eprintln!(
        "{dir}/{file}: nv {}, {} checks, worst relative error {:e}, per quantity {:?}",
        model.nv(),
        w.checks,
        w.worst(),
        w.per_quantity
    );
    w
}

fn run(file: &str) -> f64 {
    let w = run_file("dynamics", file);
    assert!(w.failures.is_empty(), "{}", w.failures.join("\n"));
    w.worst()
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

/// All of `tests/data/dynamics-extra/*.json`; lists every failure of every file.
#[test]
fn extra_robots() {
    // generate.py writes 27 cases; a missing file must not pass silently
    run_dir("dynamics-extra", 27);
}

/// All of `tests/data/dynamics-floating/*.json` (free-flyer base, with `integrate` and
/// `difference`): shared robots made floating and example-robot-data quadrupeds, humanoids
/// and multirotors.
#[test]
fn floating_robots() {
    run_dir("dynamics-floating", 12);
}

/// `M⁻¹` of the paper arm against Pinocchio's `computeMinverse`
/// (`tests/data/dynamics-minv/paper_arm.json`, own samples; tolerance as above).
#[test]
fn paper_arm_minv() {
    let file = "paper_arm.json";
    let r: Value = serde_json::from_str(
        &std::fs::read_to_string(data_dir("dynamics-minv").join(file)).unwrap(),
    )
    .unwrap();
    let urdf = ballast_testkit::repo_root().join("models/paper_arm.urdf");
    let m = Model::from_urdf_file(urdf, &LoadOptions::default())
        .unwrap()
        .model;
    let mut d = Data::new(&m);
    let mut w = Worst::default();
    let samples = r["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 8);
    for (k, s) in samples.iter().enumerate() {
        let got = mass_matrix_inverse(&m, &mut d, &vecf(&s["q"])).unwrap();
        w.check(
            "Minv",
            &format!("{file}#{k}"),
            &rows(got),
            &matf(&s["Minv"]).concat(),
        );
    }
    eprintln!("{file}: worst relative error {:e}", w.worst());
    assert!(w.failures.is_empty(), "{}", w.failures.join("\n"));
}

fn run_dir(dir: &str, min_files: usize) {
    let mut files: Vec<String> = std::fs::read_dir(data_dir(dir))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".json"))
        .collect();
    files.sort();
    assert!(
        files.len() >= min_files,
        "only {} reference files",
        files.len()
    );
    let mut failures = Vec::new();
    let mut worst: BTreeMap<&'static str, f64> = BTreeMap::new();
    let mut checks = 0;
    for f in &files {
        let w = run_file(dir, f);
        checks += w.checks;
        for (q, e) in &w.per_quantity {
            let x = worst.entry(q).or_insert(0.0);
            *x = x.max(*e);
        }
        failures.extend(w.failures.into_iter().take(5));
    }
    eprintln!(
        "{dir}: {} files, {checks} checks, worst per quantity {worst:?}",
        files.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
