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
//!
//! Bounds: the URDF and the input are read through the bounded reader (`--limit input_bytes`);
//! any sample key other than `q`, `qd`, `qdd`, `tau` is an error naming it; every sample is
//! checked (keys, types, lengths, finiteness; at most `--limit rows` samples, nv at most
//! `--limit matrix_size`) before any is computed (exit 2); a non-finite result is an error
//! naming the quantity and the sample (exit 1), never a `null`.
use std::io::Write;
use std::process::ExitCode;

use super::{failed, limits};

use anyhow::anyhow;
use ballast_dynamics::{
    aba, coriolis_matrix, crba, frame_placement, gravity, nonlinear_effects, rnea, Data,
    DynamicsError, LoadOptions, Model,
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
    failed(format!(
        "error: {} (sample {k})",
        e.to_string().replace('\n', " ")
    ))
}

/// A reading error (`Io: <file>: ...`) or a budget (`Limit: ...`).
fn sim_err(e: ballast_sim::SimError) -> anyhow::Error {
    match e {
        ballast_sim::SimError::Input { path, reason } => fail("Io", format!("{path}: {reason}")),
        other => anyhow!("error: {}", other.to_string().replace('\n', " ")),
    }
}

/// The keys of a sample.
const SAMPLE_KEYS: [&str; 4] = ["q", "qd", "qdd", "tau"];

/// Errors (exit 1) naming the quantity, the sample and the entry when `v` is not finite.
fn finite<'a>(what: &str, k: usize, v: impl IntoIterator<Item = &'a f64>) -> anyhow::Result<()> {
    if let Some((i, x)) = v.into_iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(failed(format!(
            "error: NonFinite: sample {k}: {what}[{i}] = {x} (the inputs overflow the \
             computation; scale q, qd, qdd or tau down)"
        )));
    }
    Ok(())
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
        Some(Value::Array(a)) => {
            if a.len() != n {
                return Err(fail(
                    "DimensionMismatch",
                    format!(
                        "sample {k}: {key} has length {}, expected {n} (one per joint)",
                        a.len()
                    ),
                ));
            }
            a.iter()
                .enumerate()
                .map(|(i, x)| {
                    x.as_f64().filter(|v| v.is_finite()).ok_or_else(|| {
                        fail(
                            "InvalidInput",
                            format!("sample {k}: {key}[{i}] is not a finite number: {x}"),
                        )
                    })
                })
                .collect()
        }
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

/// Output kept in memory before it is streamed to stdout: an error before this much output leaves
/// stdout empty.
const BUFFERED_OUTPUT: usize = 64 << 20;

/// Computes every sample and writes the JSON object; returns the warnings.
fn compute(args: &Args, sink: &mut Output) -> anyhow::Result<Vec<String>> {
    let opts = options(args)?;
    let lim = limits();
    let xml = ballast_sim::input::read_path(&args.urdf, lim.input_bytes).map_err(sim_err)?;
    let loaded = Model::from_urdf_str(&xml, &opts).map_err(|e| {
        anyhow!(
            "error: {} (in {})",
            e.to_string().replace('\n', " "),
            args.urdf.display()
        )
    })?;
    drop(xml);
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
    let n = model.nv();
    lim.check(
        "matrix_size",
        &args.urdf.display().to_string(),
        &format!("the mass matrix ({n} moving joints)"),
        n as u128,
    )
    .map_err(sim_err)?;
    let name = if args.input == "-" {
        ballast_sim::input::STDIN_NAME
    } else {
        args.input.as_str()
    };
    let text = ballast_sim::input::read_text(&args.input, lim.input_bytes).map_err(sim_err)?;
    let input =
        ballast_sim::input::parse_json(&text, name, lim.input_bytes / 16).map_err(|e| match e {
            ballast_sim::SimError::Input { path, reason } => {
                fail("InvalidInput", format!("{path}: {reason}"))
            }
            other => sim_err(other),
        })?;
    drop(text);
    let Value::Array(samples) = input else {
        return Err(fail(
            "InvalidInput",
            format!("{name}: the input must be a JSON array of samples"),
        ));
    };
    lim.check("rows", name, "the samples", samples.len() as u128)
        .map_err(sim_err)?;
    // Every sample is checked before the first is computed.
    let neutral = model.neutral_configuration();
    let mut parsed = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        let Some(obj) = s.as_object() else {
            return Err(fail("InvalidInput", format!("sample {k} is not an object")));
        };
        if let Some(bad) = obj.keys().find(|key| !SAMPLE_KEYS.contains(&key.as_str())) {
            return Err(fail(
                "InvalidInput",
                format!(
                    "sample {k}: unknown key {bad:?} (expected {})",
                    SAMPLE_KEYS.join(", ")
                ),
            ));
        }
        parsed.push([
            match s.get("q") {
                None | Some(Value::Null) => neutral.as_slice().to_vec(),
                Some(_) => vector(s, "q", model.nq(), k)?,
            },
            vector(s, "qd", n, k)?,
            vector(s, "qdd", n, k)?,
            vector(s, "tau", n, k)?,
        ]);
    }
    drop(samples);
    let mut d = Data::new(&model);
    sink.push(br#"{"format":"ballast-dynamics/1","joints":"#)?;
    sink.json(&json!(model.joint_names()))?;
    sink.push(format!(r#","nq":{},"nv":{},"samples":["#, model.nq(), model.nv()).as_bytes())?;
    for (k, [q, qd, qdd, tau]) in parsed.iter().enumerate() {
        let e = |e| dyn_err_at(e, k);
        let m = crba(&model, &mut d, q).map_err(e)?;
        finite("M", k, m.iter())?;
        let mm = rows(m);
        let g = gravity(&model, &mut d, q).map_err(e)?;
        finite("g", k, g.iter())?;
        let g = vecj(g);
        let c = coriolis_matrix(&model, &mut d, q, qd).map_err(e)?;
        finite("C", k, c.iter())?;
        let c = rows(c);
        let nle = nonlinear_effects(&model, &mut d, q, qd).map_err(e)?;
        finite("nle", k, nle.iter())?;
        let nle = vecj(nle);
        let r = rnea(&model, &mut d, q, qd, qdd).map_err(e)?;
        finite("rnea", k, r.iter())?;
        let r = vecj(r);
        let a = aba(&model, &mut d, q, qd, tau).map_err(e)?;
        finite("aba", k, a.iter())?;
        let a = vecj(a);
        let tip_json = match tip {
            Some(f) => {
                let p = frame_placement(&model, &mut d, q, f).map_err(e)?;
                let (rot, t) = (p.rotation, p.translation);
                finite("tip.rotation", k, rot.iter())?;
                finite("tip.translation", k, t.iter())?;
                let rot_rows: Vec<Vec<f64>> = (0..3)
                    .map(|i| (0..3).map(|j| rot[(i, j)]).collect())
                    .collect();
                json!({"frame": model.frame_name(f).unwrap_or_default(),
                       "translation": [t.x, t.y, t.z], "rotation": rot_rows})
            }
            None => Value::Null,
        };
        if k > 0 {
            sink.push(b",")?;
        }
        sink.json(&json!({
            "M": mm, "g": g, "C": c, "nle": nle, "rnea": r, "aba": a, "tip": tip_json,
        }))?;
    }
    sink.push(b"]}\n")?;
    Ok(warnings)
}

/// stdout, buffered in memory up to [`BUFFERED_OUTPUT`].
struct Output {
    buf: Vec<u8>,
}

impl Output {
    fn push(&mut self, b: &[u8]) -> anyhow::Result<()> {
        self.buf.extend_from_slice(b);
        if self.buf.len() > BUFFERED_OUTPUT {
            self.flush()?;
        }
        Ok(())
    }
    fn json(&mut self, v: &Value) -> anyhow::Result<()> {
        serde_json::to_writer(&mut self.buf, v).map_err(|e| failed(fail("Output", e)))?;
        self.push(b"")
    }
    fn flush(&mut self) -> anyhow::Result<()> {
        let mut out = std::io::stdout().lock();
        out.write_all(&self.buf)
            .and_then(|_| out.flush())
            .map_err(|e| failed(fail("Output", format!("writing stdout: {e}"))))?;
        self.buf.clear();
        Ok(())
    }
}

/// Run `ballast dynamics`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    let mut sink = Output { buf: Vec::new() };
    let warnings = compute(&args, &mut sink)?;
    for w in warnings {
        eprintln!("{w}");
    }
    sink.flush()?;
    Ok(ExitCode::SUCCESS)
}
