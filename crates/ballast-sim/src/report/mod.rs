//! Files of a finished run: the CSV of the record and the standard figures.
//!
//! CSV: the recorded columns (`t`, the state, `u*`, `u_cmd*`, diagnostics, extras) unchanged,
//! then, for arms, `q_des{i}` (the target, rad or m), `tip_x`, `tip_y`, `tip_z` (the tip frame's
//! origin in the world frame, m) and `g{i}` (the model's gravity torque g(q) at the recorded q,
//! N m or N); joints are 0-based in the order of the model. [`columns`] describes every column
//! (name, URDF joint, unit) for `summary.json`.
//!
//! Figures, each titled `<scenario> — <controller> + GC` (or `, no GC`), legends in a band right
//! of the plot. Arms: `joints` (q(t), each target dashed in its joint's colour, legends
//! `q{i} <URDF joint>`), `error_norm` (|q(t) − q_des| on a log scale), `inputs` (τ(t)),
//! `input_norm` (|τ| next to |g(q(t))|, the paper's Fig. 6), `trajectory` (3-D tip path with the
//! configuration at start and end, Fig. 4). Vehicles: `trajectory` (3-D, Fig. 9), `positions`
//! (Fig. 10), `error_norm` (|ξ1 − ξ1,des| on a log scale), `angles`, `forces` (world force
//! R F_B, Fig. 11), `rotors` (rpm, Fig. 12).

use crate::plot::{line_chart, path_3d, LineFigure, Path3dFigure, Series};
use crate::record::Recorder;
use crate::scenario::{ControllerKind, ControllerSpec};
use crate::setup::pieces::{PlantInfo, Setup};
use crate::sim::SimOutcome;
use crate::SimError;
use ballast_dynamics::{frame_placement, gravity, Data, JointType, Model};
use serde::Serialize;
use std::path::{Path, PathBuf};

mod aerial;
mod summary;
pub use crate::actuator::RotorSummary;
pub use summary::{summarize, tip_position, RunSummary};

/// The controller and gravity setting as a figure title reads it: `SDRE + GC`,
/// `PD, no GC`, `computed torque + GC`.
pub fn controller_title(spec: &ControllerSpec) -> String {
    let kind = match spec.kind {
        ControllerKind::PdGravity => "PD".to_string(),
        ControllerKind::ComputedTorque => "computed torque".to_string(),
        k => k.name().to_uppercase(),
    };
    if spec.gravity_compensation {
        format!("{kind} + GC")
    } else {
        format!("{kind}, no GC")
    }
}

/// The title of a run's figures: `xarm7 — SDRE + GC`.
pub fn run_title(name: &str, spec: &ControllerSpec) -> String {
    format!("{name} \u{2014} {}", controller_title(spec))
}

/// One column of the run's CSV, as `summary.json` lists it.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Column {
    /// Header name.
    pub name: String,
    /// The URDF joint the column belongs to (0-based index in the name), if any.
    pub joint: Option<String>,
    /// Unit (`rad`, `m`, `rad/s`, `N m`, `s`, ...); empty for dimensionless columns and flags.
    pub unit: String,
}

/// Splits `q_des3` into ("q_des", 3).
fn indexed(name: &str) -> Option<(&str, usize)> {
    let k = name.len() - name.bytes().rev().take_while(u8::is_ascii_digit).count();
    if k == name.len() || k == 0 {
        return None;
    }
    Some((&name[..k], name[k..].parse().ok()?))
}

/// Describes the columns `names` of a run of `setup` (see the module doc).
pub fn columns(setup: &Setup, names: &[String]) -> Vec<Column> {
    let arm = match &setup.info {
        PlantInfo::Arm { model, .. } => Some(model),
        PlantInfo::Vehicle { .. } | PlantInfo::Aerial(_) => None,
    };
    let aerial = matches!(setup.info, PlantInfo::Aerial(_));
    let nq = setup.x0.len() / 2;
    names
        .iter()
        .map(|n| {
            let (mut joint, mut unit) = (None, "");
            match (arm, indexed(n)) {
                (Some(model), Some((p, i))) if i < nq => {
                    let prismatic = model.joint_types().get(i) == Some(&JointType::Prismatic);
                    let u = match p {
                        "q" | "q_des" => Some(if prismatic { "m" } else { "rad" }),
                        "qd" => Some(if prismatic { "m/s" } else { "rad/s" }),
                        "u" | "u_cmd" | "g" => Some(if prismatic { "N" } else { "N m" }),
                        _ => None,
                    };
                    if let Some(u) = u {
                        unit = u;
                        joint = model.joint_names().get(i).cloned();
                    }
                }
                (None, Some(("q", _))) if aerial => unit = "rad",
                (None, Some(("qd", _))) if aerial => unit = "rad/s",
                (None, Some(("u" | "u_cmd", i))) if !aerial => {
                    unit = if i < 3 { "N" } else { "N m" }
                }
                (None, Some(("rotor", _))) => unit = "rpm",
                _ => {}
            }
            if unit.is_empty() {
                unit = match n.as_str() {
                    "t" => "s",
                    "tip_x" | "tip_y" | "tip_z" => "m",
                    "fastest_pole" => "rad/s",
                    _ if n.ends_with("_rpm") => "rpm",
                    "x" | "y" | "z" if arm.is_none() => "m",
                    "phi" | "theta" | "psi" if arm.is_none() => "rad",
                    "u" | "v" | "w" if arm.is_none() => "m/s",
                    "p" | "q" | "r" if arm.is_none() => "rad/s",
                    _ => "",
                };
            }
            Column {
                name: n.clone(),
                joint,
                unit: unit.to_string(),
            }
        })
        .collect()
}

/// The header of [`csv_table`].
pub fn csv_names(setup: &Setup, out: &SimOutcome) -> Vec<String> {
    let mut names = out.record.names().to_vec();
    if let PlantInfo::Arm { .. } = setup.info {
        let nq = setup.x0.len() / 2;
        names.extend((0..nq).map(|i| format!("q_des{i}")));
        names.extend(["tip_x", "tip_y", "tip_z"].map(String::from));
        names.extend((0..nq).map(|i| format!("g{i}")));
    }
    names
}

/// The run's table as written to CSV: the record with, for arms, `q_des{i}`, `tip_x/y/z` and
/// `g{i}` appended (see the module doc). Allocates (after the run).
pub fn csv_table(setup: &Setup, out: &SimOutcome) -> Recorder {
    let rec = &out.record;
    let PlantInfo::Arm { model, tip, .. } = &setup.info else {
        return rec.clone();
    };
    let nq = setup.x0.len() / 2;
    let names = csv_names(setup, out);
    let qi: Vec<Option<usize>> = (0..nq).map(|i| rec.index(&format!("q{i}"))).collect();
    let mut table = Recorder::new(names, rec.rows());
    let mut d = Data::new(model);
    let (mut q, mut row) = (vec![0.0; nq], Vec::new());
    for r in 0..rec.rows() {
        let src = rec.row(r);
        for (k, j) in qi.iter().enumerate() {
            q[k] = j.map_or(f64::NAN, |j| src[j]);
        }
        row.clear();
        row.extend_from_slice(src);
        row.extend(setup.x_des.iter().take(nq));
        let finite = q.iter().all(|v| v.is_finite());
        match frame_placement(model, &mut d, &q, *tip) {
            Ok(p) if finite => row.extend(p.translation.iter()),
            _ => row.extend([f64::NAN; 3]),
        }
        match gravity(model, &mut d, &q) {
            Ok(g) if finite => row.extend(g.iter()),
            _ => row.extend(std::iter::repeat_n(f64::NAN, nq)),
        }
        table.push_row(&row);
    }
    table
}

/// `summary.json` of `ballast run`: the [`RunSummary`] (the same keys as `--json` before), then
/// `columns` (the CSV's columns), and for a `target.tip_position` run `target_q` (the solved IK
/// target, rad) and `tip_frame`.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport<'a> {
    /// The run's summary.
    #[serde(flatten)]
    pub summary: &'a RunSummary,
    /// The CSV's columns in order.
    pub columns: Vec<Column>,
    /// The joint target the IK solved for `target.tip_position` (arms with a tip target).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_q: Option<Vec<f64>>,
    /// The tip frame of a `target.tip_position` run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tip_frame: Option<String>,
}

impl<'a> RunReport<'a> {
    /// The report of a run whose CSV has the columns `names`.
    pub fn new(setup: &Setup, summary: &'a RunSummary, names: &[String]) -> Self {
        let (target_q, tip_frame) = match &setup.info {
            PlantInfo::Arm {
                tip_name,
                tip_target: Some(_),
                ..
            } => (
                Some(
                    setup
                        .x_des
                        .iter()
                        .take(setup.x0.len() / 2)
                        .copied()
                        .collect(),
                ),
                Some(tip_name.clone()),
            ),
            _ => (None, None),
        };
        RunReport {
            summary,
            columns: columns(setup, names),
            target_q,
            tip_frame,
        }
    }
}

fn col(out: &SimOutcome, name: &str) -> Vec<f64> {
    out.record.column_by_name(name)
}

/// Joint-frame origins from the base to the tip at `q` (for drawing a configuration).
pub fn skeleton(model: &Model, tip: ballast_dynamics::FrameId, q: &[f64]) -> Vec<[f64; 3]> {
    let mut d = Data::new(model);
    let mut pts = vec![[0.0, 0.0, 0.0]];
    for j in model.joint_names() {
        if let Some(f) = model.frame_id(j) {
            if let Ok(p) = frame_placement(model, &mut d, q, f) {
                let v = p.translation;
                pts.push([v.x, v.y, v.z]);
            }
        }
    }
    if let Ok(p) = frame_placement(model, &mut d, q, tip) {
        let v = p.translation;
        pts.push([v.x, v.y, v.z]);
    }
    pts
}

/// Writes `<dir>/<prefix>.csv` and the figures `<dir>/<prefix>_<figure>.{png,svg}`; returns the
/// files written.
pub fn write_run(
    dir: &Path,
    prefix: &str,
    title: &str,
    setup: &Setup,
    out: &SimOutcome,
    figures: bool,
) -> Result<Vec<PathBuf>, SimError> {
    std::fs::create_dir_all(dir).map_err(|e| SimError::Io {
        path: dir.to_path_buf(),
        source: e,
    })?;
    let csv = dir.join(format!("{prefix}.csv"));
    csv_table(setup, out).write_csv(&csv)?;
    let mut files = vec![csv];
    if !figures || out.record.rows() < 2 {
        return Ok(files);
    }
    let t = col(out, "t");
    let stem = |f: &str| dir.join(format!("{prefix}_{f}"));
    let nq = setup.x0.len() / 2;
    let m = setup.plant.input_dim();
    files.extend(line_chart(
        &stem("error_norm"),
        &error_norm_figure(title, setup, out),
    )?);
    match &setup.info {
        PlantInfo::Arm {
            model,
            tip,
            tip_name,
            tip_target,
        } => {
            let mut fig = LineFigure {
                title: format!("{title}: joint angles"),
                xlabel: "t [s]".into(),
                ylabel: "q [rad]".into(),
                ..Default::default()
            };
            // Legends name the URDF joint with its 0-based index (the CSV's `q{i}`); every
            // target is dashed in its joint's colour.
            let names = model.joint_names();
            for i in 0..nq {
                let label = match names.get(i) {
                    Some(n) if names.len() == nq => format!("q{i} {n}"),
                    _ => format!("q{i}"),
                };
                fig.series
                    .push(Series::new(label, t.clone(), col(out, &format!("q{i}"))).with_colour(i));
            }
            let (t0, t1) = (t[0], t[t.len() - 1]);
            for i in 0..nq {
                let q = setup.x_des[i];
                fig.series
                    .push(Series::dashed("", vec![t0, t1], vec![q, q]).with_colour(i));
            }
            fig.series
                .push(Series::dashed("targets (dashed)", vec![], vec![]).with_colour(8));
            files.extend(line_chart(&stem("joints"), &fig)?);
            let mut fig = LineFigure {
                title: format!("{title}: input torques"),
                xlabel: "t [s]".into(),
                ylabel: "tau [N m]".into(),
                ..Default::default()
            };
            for i in 0..m {
                fig.series.push(Series::new(
                    format!("tau{i}"),
                    t.clone(),
                    col(out, &format!("u{i}")),
                ));
            }
            files.extend(line_chart(&stem("inputs"), &fig)?);
            // |u| and |g(q(t))|.
            let mut d = Data::new(model);
            let rows = out.record.rows();
            let (mut un, mut gn) = (Vec::with_capacity(rows), Vec::with_capacity(rows));
            let qi: Vec<usize> = (0..nq)
                .map(|i| out.record.index(&format!("q{i}")).unwrap_or(0))
                .collect();
            let ui: Vec<usize> = (0..m)
                .map(|i| out.record.index(&format!("u{i}")).unwrap_or(0))
                .collect();
            let mut q = vec![0.0; nq];
            for r in 0..rows {
                let row = out.record.row(r);
                for (k, &j) in qi.iter().enumerate() {
                    q[k] = row[j];
                }
                un.push(ui.iter().map(|&j| row[j] * row[j]).sum::<f64>().sqrt());
                gn.push(
                    gravity(model, &mut d, &q)
                        .map(|g| g.norm())
                        .unwrap_or(f64::NAN),
                );
            }
            let fig = LineFigure {
                title: format!("{title}: |u| and |g(q)|"),
                xlabel: "t [s]".into(),
                ylabel: "norm [N m]".into(),
                series: vec![
                    Series::new("|u|", t.clone(), un),
                    Series::dashed("|g(q)|", t.clone(), gn),
                ],
                ..Default::default()
            };
            files.extend(line_chart(&stem("input_norm"), &fig)?);
            // 3-D tip path.
            let mut path = Vec::with_capacity(rows);
            for r in 0..rows {
                let row = out.record.row(r);
                for (k, &j) in qi.iter().enumerate() {
                    q[k] = row[j];
                }
                if let Ok(p) = frame_placement(model, &mut d, &q, *tip) {
                    let v = p.translation;
                    path.push([v.x, v.y, v.z]);
                }
            }
            let q0: Vec<f64> = setup.x0.iter().take(nq).copied().collect();
            let qf: Vec<f64> = out.final_x.iter().take(nq).copied().collect();
            let mut fig = Path3dFigure {
                title: format!("{title}: {tip_name} path"),
                paths: vec![("tip path".into(), path)],
                bodies: vec![
                    ("start".into(), skeleton(model, *tip, &q0)),
                    ("end".into(), skeleton(model, *tip, &qf)),
                ],
                points: vec![],
            };
            if let Some(b) = tip_target {
                fig.points.push(("target".into(), *b));
            }
            files.extend(path_3d(&stem("trajectory"), &fig)?);
        }
        PlantInfo::Aerial(info) => {
            files.extend(aerial::figures(dir, prefix, title, setup, info, out)?);
        }
        PlantInfo::Vehicle { params, .. } => {
            let (x, y, z) = (col(out, "x"), col(out, "y"), col(out, "z"));
            let path: Vec<[f64; 3]> = (0..x.len()).map(|i| [x[i], y[i], z[i]]).collect();
            let fig = Path3dFigure {
                title: format!("{title}: trajectory"),
                paths: vec![("CoM path".into(), path)],
                bodies: vec![],
                points: vec![
                    ("start".into(), [setup.x0[0], setup.x0[1], setup.x0[2]]),
                    (
                        "target".into(),
                        [setup.x_des[0], setup.x_des[1], setup.x_des[2]],
                    ),
                ],
            };
            files.extend(path_3d(&stem("trajectory"), &fig)?);
            let mut fig = LineFigure {
                title: format!("{title}: position"),
                xlabel: "t [s]".into(),
                ylabel: "[m]".into(),
                ..Default::default()
            };
            let (t0, t1) = (t[0], t[t.len() - 1]);
            for (k, n) in ["x", "y", "z"].iter().enumerate() {
                fig.series
                    .push(Series::new(*n, t.clone(), col(out, n)).with_colour(k));
                let v = setup.x_des[k];
                fig.series.push(
                    Series::dashed(format!("{n} des"), vec![t0, t1], vec![v, v]).with_colour(k),
                );
            }
            files.extend(line_chart(&stem("positions"), &fig)?);
            let mut fig = LineFigure {
                title: format!("{title}: attitude (ZYX Euler)"),
                xlabel: "t [s]".into(),
                ylabel: "[rad]".into(),
                ..Default::default()
            };
            let (t0, t1) = (t[0], t[t.len() - 1]);
            for (k, n) in ["phi", "theta", "psi"].iter().enumerate() {
                fig.series
                    .push(Series::new(*n, t.clone(), col(out, n)).with_colour(k));
                let v = setup.x_des[3 + k];
                fig.series.push(
                    Series::dashed(format!("{n} des"), vec![t0, t1], vec![v, v]).with_colour(k),
                );
            }
            files.extend(line_chart(&stem("angles"), &fig)?);
            // World force F = R(ξ2) F_B of the achieved wrench.
            let (ph, th, ps) = (col(out, "phi"), col(out, "theta"), col(out, "psi"));
            let (f0, f1, f2) = (col(out, "u0"), col(out, "u1"), col(out, "u2"));
            let mut fw = [Vec::new(), Vec::new(), Vec::new()];
            for i in 0..t.len() {
                let r = ballast_multirotor::geometry::r_zyx(ph[i], th[i], ps[i]);
                let f = r * nalgebra::Vector3::new(f0[i], f1[i], f2[i]);
                for k in 0..3 {
                    fw[k].push(f[k]);
                }
            }
            let [fx, fy, fz] = fw;
            let fig = LineFigure {
                title: format!("{title}: input force (world frame, achieved)"),
                xlabel: "t [s]".into(),
                ylabel: "F [N]".into(),
                series: vec![
                    Series::new("F_X", t.clone(), fx),
                    Series::new("F_Y", t.clone(), fy),
                    Series::new("F_Z", t.clone(), fz),
                ],
                hlines: vec![("m g".into(), params.mass * params.gravity)],
                ..Default::default()
            };
            files.extend(line_chart(&stem("forces"), &fig)?);
            let mut fig = LineFigure {
                title: format!("{title}: rotor speeds (commanded, after saturation)"),
                xlabel: "t [s]".into(),
                ylabel: "omega [rpm]".into(),
                ..Default::default()
            };
            for i in 1..=params.rotor_count {
                fig.series.push(Series::new(
                    format!("rotor {i}"),
                    t.clone(),
                    col(out, &format!("rotor{i}_rpm")),
                ));
            }
            if params.omega_max < 1e4 {
                let lo = ballast_multirotor::rad_s_to_rpm(params.omega_min);
                let hi = ballast_multirotor::rad_s_to_rpm(params.omega_max);
                fig.hlines.push((format!("limits {lo:.0}-{hi:.0} rpm"), lo));
                fig.hlines.push((String::new(), hi));
            } else if is_paper_vehicle(params) {
                // Unbounded run of the paper's vehicle: its Figure 12 band, for comparison.
                fig.hlines.push(("paper band 2700-2970 rpm".into(), 2700.0));
                fig.hlines.push((String::new(), 2970.0));
            }
            files.extend(line_chart(&stem("rotors"), &fig)?);
        }
    }
    Ok(files)
}

/// |q(t) − q_des| (arms, rad) or |ξ1(t) − ξ1,des| (vehicles, m) on a log axis.
fn error_norm_figure(title: &str, setup: &Setup, out: &SimOutcome) -> LineFigure {
    let (series, ylabel) = error_norm(setup, out);
    LineFigure {
        title: format!("{title}: error norm"),
        xlabel: "t [s]".into(),
        ylabel: ylabel.into(),
        series: vec![Series::new("", col(out, "t"), series)],
        log_y: true,
        ..Default::default()
    }
}

/// The error norm over a run: |q − q_des| (arms, all joints, rad) or |ξ1 − ξ1,des| (vehicles,
/// position, m), with its axis label.
pub fn error_norm(setup: &Setup, out: &SimOutcome) -> (Vec<f64>, &'static str) {
    let (k, label) = match setup.info {
        PlantInfo::Arm { .. } => (setup.x0.len() / 2, "|q - q_des| [rad]"),
        PlantInfo::Vehicle { .. } | PlantInfo::Aerial(_) => (3, "|position error| [m]"),
    };
    let idx: Vec<Option<usize>> = setup
        .state_names
        .iter()
        .take(k)
        .map(|n| out.record.index(n))
        .collect();
    let v = (0..out.record.rows())
        .map(|r| {
            let row = out.record.row(r);
            idx.iter()
                .enumerate()
                .map(|(i, j)| j.map_or(f64::NAN, |j| (row[j] - setup.x_des[i]).powi(2)))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    (v, label)
}

/// The paper's vehicle (Table 1: mass, rotors, geometry, lift), whatever its rotor band: only its
/// rotor figure carries the paper's [2700, 2970] rpm reference lines.
fn is_paper_vehicle(p: &ballast_multirotor::VehicleParams) -> bool {
    let d = ballast_multirotor::VehicleParams::default();
    p.mass == d.mass
        && p.rotor_count == d.rotor_count
        && p.arm_length == d.arm_length
        && p.alpha == d.alpha
        && p.beta == d.beta
        && p.lift_k == d.lift_k
}
