//! Files of a finished run: the CSV of the record and the standard figures.
//!
//! Arms: `joints` (q(t) with the targets dashed), `inputs` (τ(t)), `input_norm` (|τ| next to
//! |g(q(t))|, the paper's Fig. 6), `trajectory` (3-D tip path with the configuration at start and
//! end, Fig. 4). Vehicles: `trajectory` (3-D, Fig. 9), `positions` (Fig. 10), `angles`,
//! `forces` (world force R F_B, Fig. 11), `rotors` (rpm, Fig. 12).

use crate::plot::{line_chart, path_3d, LineFigure, Path3dFigure, Series};
use crate::setup::{PlantInfo, Setup};
use crate::sim::SimOutcome;
use crate::SimError;
use ballast_dynamics::{frame_placement, gravity, Data, Model};
use std::path::{Path, PathBuf};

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
    out.record.write_csv(&csv)?;
    let mut files = vec![csv];
    if !figures || out.record.rows() < 2 {
        return Ok(files);
    }
    let t = col(out, "t");
    let stem = |f: &str| dir.join(format!("{prefix}_{f}"));
    let nq = setup.x0.len() / 2;
    let m = setup.plant.input_dim();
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
            // target is a grey dashed line, labelled once.
            let names = model.joint_names();
            for i in 0..nq {
                let label = match names.get(i) {
                    Some(n) if names.len() == nq => format!("q{i} {n}"),
                    _ => format!("q{i}"),
                };
                fig.series
                    .push(Series::new(label, t.clone(), col(out, &format!("q{i}"))));
            }
            for i in 0..nq {
                let label = if i == 0 { "target (dashed)" } else { "" };
                fig.hlines.push((label.to_string(), setup.x_des[i]));
            }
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
                hlines: vec![],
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
            files.extend(crate::aerial::figures(
                dir, prefix, title, setup, info, out,
            )?);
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
            for (k, n) in ["x", "y", "z"].iter().enumerate() {
                fig.series.push(Series::new(*n, t.clone(), col(out, n)));
                fig.hlines.push((format!("{n} des"), setup.x_des[k]));
            }
            files.extend(line_chart(&stem("positions"), &fig)?);
            let mut fig = LineFigure {
                title: format!("{title}: attitude (ZYX Euler)"),
                xlabel: "t [s]".into(),
                ylabel: "[rad]".into(),
                ..Default::default()
            };
            for (k, n) in ["phi", "theta", "psi"].iter().enumerate() {
                fig.series.push(Series::new(*n, t.clone(), col(out, n)));
                fig.hlines.push((format!("{n} des"), setup.x_des[3 + k]));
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
