//! `ballast dynamics`: rigid-body terms of a URDF model on JSON samples.
//!
//! ```text
//! ballast dynamics --urdf FILE [--lock JOINT=VALUE]... [--chain BASE,TIP] [--tip FRAME]
//!                  [--gravity X,Y,Z] [--strict] [--enforce-mimic] [--floating]
//!                  --input SAMPLES.json|-
//! ```
//! Input: a JSON array of `{"q": [...], "qd": [...], "qdd": [...], "tau": [...]}` (missing
//! vectors are zeros — a missing `q` of a floating model is the neutral configuration, unit
//! quaternion — order of `joints`). Output (stdout, one JSON object, f64 round-trip):
//! `{"format": "ballast-dynamics/1", "joints": [...], "nq", "nv", "samples": [{"M", "g", "C",
//! "nle", "rnea", "aba", "tip": {"frame", "translation", "rotation"}}]}`. Warnings go to
//! stderr; errors are one stderr line `error: <Variant>: <message>` with empty stdout.
//!
//! `--floating` puts a free-flyer (Pinocchio's `JointModelFreeFlyer`) under the URDF root:
//! `q` has `nq = nv + 1` entries `[x, y, z, qx, qy, qz, qw, joints…]`, `qd`, `qdd`, `tau`
//! have `nv` entries `[base linear, base angular (body frame), joints…]`, `joints` lists the
//! URDF's moving joints only (nv − 6 names), and on a tree without `--tip` the `tip` is
//! null (no error).
use std::io::Read;
use std::process::ExitCode;

use anyhow::anyhow;
use ballast_dynamics::{
    aba, coriolis_matrix, crba, frame_pose, gravity, nonlinear_effects, rnea, Data, DynamicsError,
    LoadOptions, Model,
};
use nalgebra::{DMatrix, DVector, Vector3};
use serde_json::{json, Value};

/// Arguments of `ballast dynamics`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// URDF file of the robot.
    #[arg(long, value_name = "FILE")]
    pub urdf: std::path::PathBuf,
    /// Lock a joint at a value (rad or m), making it fixed; repeatable.
    #[arg(long, value_name = "JOINT=VALUE", allow_hyphen_values = true)]
    pub lock: Vec<String>,
    /// Keep only the chain from link BASE (welded to the world) to link TIP; moving joints
    /// below BASE that are off the path are locked at 0 (or at their --lock value).
    #[arg(long, value_name = "BASE,TIP")]
    pub chain: Option<String>,
    /// Frame whose world placement is reported (any link or joint frame). Default: the
    /// chain's tip with --chain, else the last link of a serial chain (the only leaf link on
    /// a moving body, or the child link of the last moving joint when several fixed leaf
    /// links hang off it); a tree is an error listing its leaves.
    #[arg(long, value_name = "FRAME")]
    pub tip: Option<String>,
    /// World gravity in m/s^2 (default 0,0,-9.81).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub gravity: Option<String>,
    /// Turn physically questionable inertias (triangle inequality) into errors.
    #[arg(long)]
    pub strict: bool,
    /// Couple `<mimic>` joints (q = multiplier q_mimicked + offset): they leave `joints`
    /// and the vectors. Default: independent joints with a warning.
    #[arg(long)]
    pub enforce_mimic: bool,
    /// Floating base: a free-flyer joint between the world and the URDF root link
    /// (q = [x, y, z, qx, qy, qz, qw, joints...], v = [base linear, base angular, joints...]).
    #[arg(long)]
    pub floating: bool,
    /// JSON file with the samples, or `-` for stdin.
    ///
    /// Sample format: a JSON array of objects, one per sample, each with optional vectors
    /// `q` (rad or m), `qd`, `qdd`, `tau` in the order of the moving joints (parents first,
    /// after --lock; missing vectors are zeros), e.g.
    ///   [{"q": [0.1, -0.4, 0.3], "qd": [0, 0, 0.2]}, {"q": [0, 0, 0], "tau": [1, 0, 0]}]
    /// With --floating, q is [x, y, z, qx, qy, qz, qw, joints...] (nq = nv + 1; a missing q
    /// is the neutral configuration) and qd, qdd, tau start with the 6 base components
    /// (linear, angular, base frame).
    /// Output: {"format": "ballast-dynamics/1", "joints": [...], "nq", "nv", "samples":
    /// [{"M", "g", "C", "nle", "rnea", "aba", "tip"}]} on stdout (tip null for a floating
    /// tree without --tip). Shipped examples: models/samples/.
    #[arg(long, value_name = "SAMPLES.json", verbatim_doc_comment)]
    pub input: String,
}

fn fail(variant: &str, msg: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("error: {variant}: {}", msg.to_string().replace('\n', " "))
}

fn dyn_err(e: DynamicsError) -> anyhow::Error {
    anyhow!("error: {}", e.to_string().replace('\n', " "))
}

fn dyn_err_at(e: DynamicsError, k: usize) -> anyhow::Error {
    anyhow!("error: {} (sample {k})", e.to_string().replace('\n', " "))
}

fn parse_f64(s: &str, what: &str) -> anyhow::Result<f64> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| fail("InvalidArgument", format!("{what}: '{s}' is not a number")))?;
    if !v.is_finite() {
        return Err(fail(
            "InvalidArgument",
            format!("{what}: '{s}' is not finite"),
        ));
    }
    Ok(v)
}

fn options(args: &Args) -> anyhow::Result<LoadOptions> {
    let mut opts = LoadOptions {
        strict: args.strict,
        enforce_mimic: args.enforce_mimic,
        floating_base: args.floating,
        ..Default::default()
    };
    for l in &args.lock {
        let Some((j, v)) = l.split_once('=') else {
            return Err(fail(
                "InvalidArgument",
                format!("--lock '{l}' must be JOINT=VALUE"),
            ));
        };
        opts.lock
            .push((j.trim().to_string(), parse_f64(v, &format!("--lock {j}"))?));
    }
    if let Some(c) = &args.chain {
        let Some((base, tip)) = c.split_once(',') else {
            return Err(fail(
                "InvalidArgument",
                format!("--chain '{c}' must be BASE,TIP"),
            ));
        };
        opts.chain = Some((base.trim().to_string(), tip.trim().to_string()));
    }
    if let Some(g) = &args.gravity {
        let parts: Vec<&str> = g.split(',').collect();
        if parts.len() != 3 {
            return Err(fail(
                "InvalidArgument",
                format!("--gravity '{g}' must be X,Y,Z"),
            ));
        }
        let mut v = [0.0; 3];
        for (i, p) in parts.iter().enumerate() {
            v[i] = parse_f64(p, "--gravity")?;
        }
        opts.gravity = Vector3::new(v[0], v[1], v[2]);
    }
    Ok(opts)
}

fn vector(s: &Value, key: &str, n: usize, k: usize) -> anyhow::Result<Vec<f64>> {
    match s.get(key) {
        None | Some(Value::Null) => Ok(vec![0.0; n]),
        Some(Value::Array(a)) => a
            .iter()
            .enumerate()
            .map(|(i, x)| {
                x.as_f64().ok_or_else(|| {
                    fail(
                        "InvalidInput",
                        format!("sample {k}: {key}[{i}] is not a number"),
                    )
                })
            })
            .collect(),
        Some(_) => Err(fail(
            "InvalidInput",
            format!("sample {k}: {key} is not an array"),
        )),
    }
}

fn rows(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| json!(m.row(i).iter().collect::<Vec<_>>()))
            .collect(),
    )
}

fn vecj(v: &DVector<f64>) -> Value {
    json!(v.as_slice())
}

/// Everything on success, as the JSON object to print.
fn compute(args: &Args) -> anyhow::Result<(Value, Vec<String>)> {
    let opts = options(args)?;
    let loaded = Model::from_urdf_file(&args.urdf, &opts).map_err(dyn_err)?;
    let warnings = loaded
        .warnings
        .iter()
        .map(|w| format!("warning: {w}"))
        .collect();
    let model = loaded.model;
    let tip = match &args.tip {
        Some(t) => Some(model.frame(t).map_err(dyn_err)?),
        // a floating tree (quadruped, humanoid) has no tip: null
        None if model.is_floating() => match model.default_tip_frame() {
            Ok(f) => Some(f),
            Err(DynamicsError::AmbiguousTip { .. }) => None,
            Err(e) => return Err(dyn_err(e)),
        },
        None => Some(model.default_tip_frame().map_err(dyn_err)?),
    };
    let text = if args.input == "-" {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .map_err(|e| fail("Io", format!("cannot read stdin: {e}")))?;
        s
    } else {
        std::fs::read_to_string(&args.input)
            .map_err(|e| fail("Io", format!("cannot read '{}': {e}", args.input)))?
    };
    let input: Value = serde_json::from_str(&text).map_err(|e| {
        fail(
            "InvalidInput",
            format!("'{}' is not valid JSON: {e}", args.input),
        )
    })?;
    let Value::Array(samples) = input else {
        return Err(fail(
            "InvalidInput",
            "the input must be a JSON array of samples",
        ));
    };
    let n = model.nv();
    let neutral = model.neutral_configuration();
    let mut d = Data::new(&model);
    let mut out = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        if !s.is_object() {
            return Err(fail("InvalidInput", format!("sample {k} is not an object")));
        }
        let q = match s.get("q") {
            None | Some(Value::Null) => neutral.as_slice().to_vec(),
            Some(_) => vector(s, "q", n, k)?,
        };
        let qd = vector(s, "qd", n, k)?;
        let qdd = vector(s, "qdd", n, k)?;
        let tau = vector(s, "tau", n, k)?;
        let e = |e| dyn_err_at(e, k);
        let mm = rows(crba(&model, &mut d, &q).map_err(e)?);
        let g = vecj(gravity(&model, &mut d, &q).map_err(e)?);
        let c = rows(coriolis_matrix(&model, &mut d, &q, &qd).map_err(e)?);
        let nle = vecj(nonlinear_effects(&model, &mut d, &q, &qd).map_err(e)?);
        let r = vecj(rnea(&model, &mut d, &q, &qd, &qdd).map_err(e)?);
        let a = vecj(aba(&model, &mut d, &q, &qd, &tau).map_err(e)?);
        let tip_json = match tip {
            Some(f) => {
                let (rot, t) = frame_pose(&model, &mut d, &q, f).map_err(e)?;
                let rot_rows: Vec<Vec<f64>> = (0..3)
                    .map(|i| (0..3).map(|j| rot[(i, j)]).collect())
                    .collect();
                json!({"frame": model.frame_name(f).unwrap_or_default(),
                       "translation": [t.x, t.y, t.z], "rotation": rot_rows})
            }
            None => Value::Null,
        };
        out.push(json!({
            "M": mm, "g": g, "C": c, "nle": nle, "rnea": r, "aba": a, "tip": tip_json,
        }));
    }
    Ok((
        json!({"format": "ballast-dynamics/1", "joints": model.joint_names(),
               "nq": model.nq(), "nv": model.nv(), "samples": out}),
        warnings,
    ))
}

/// Run `ballast dynamics`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let (out, warnings) = compute(&args)?;
    for w in warnings {
        eprintln!("{w}");
    }
    let s = serde_json::to_string(&out).map_err(|e| fail("Output", e))?;
    println!("{s}");
    Ok(ExitCode::SUCCESS)
}
