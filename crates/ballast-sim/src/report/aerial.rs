//! The figures of an aerial-manipulator run (state x = [p; η; q_arm; ṗ; η̇; q̇_arm]: world
//! position m, ZYX Euler angles rad, arm joints rad): the body path, the body error
//! ‖p − p_des‖ (mm), joints, rotor speeds (rpm, with the band), joint torques, and snapshots of
//! body and arm (world, m).

use crate::plot::{line_chart, path_3d, LineFigure, Path3dFigure, Series};
use crate::setup::pieces::{AerialInfo, Setup};
use crate::sim::SimOutcome;
use crate::SimError;
use ballast_dynamics::{frame_placement, Data, FrameId};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// The points drawn for the body (a closed polygon through the rotor centres) and the arm
/// (base origin, every joint frame, the tip) at state row `q` = [p; η; joints] (world, m).
pub fn snapshot(info: &AerialInfo, q: &[f64]) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let r = ballast_multirotor::geometry::r_zyx(q[3], q[4], q[5]);
    let p = Vector3::new(q[0], q[1], q[2]);
    let mut body: Vec<[f64; 3]> = info
        .rotor_positions
        .iter()
        .map(|c| {
            let w = p + r * Vector3::new(c[0], c[1], c[2]);
            [w.x, w.y, w.z]
        })
        .collect();
    if let Some(f) = body.first().copied() {
        body.push(f);
    }
    let model = &info.model;
    let quat = nalgebra::UnitQuaternion::from_euler_angles(q[3], q[4], q[5]);
    let c = quat.as_ref().coords;
    let mut qp = vec![q[0], q[1], q[2], c[0], c[1], c[2], c[3]];
    qp.extend_from_slice(&q[6..]);
    let mut d = Data::new(model);
    let mut arm = vec![[p.x, p.y, p.z]];
    let mut push = |f: FrameId, arm: &mut Vec<[f64; 3]>| {
        if let Ok(pl) = frame_placement(model, &mut d, &qp, f) {
            let v = pl.translation;
            arm.push([v.x, v.y, v.z]);
        }
    };
    for j in model.joint_names() {
        if let Some(f) = model.frame_id(j) {
            push(f, &mut arm);
        }
    }
    if let Some(t) = info.tip {
        push(t, &mut arm);
    }
    (body, arm)
}

/// The figures of an aerial run: `body_path` (3-D), `body_error` (‖p − p_des‖ in mm), `joints`
/// (angles with targets), `rotors` (rpm with the band), `joint_torques` (applied), `snapshot`
/// (3-D body and arm at five instants).
pub fn figures(
    dir: &Path,
    prefix: &str,
    title: &str,
    setup: &Setup,
    info: &AerialInfo,
    out: &SimOutcome,
) -> Result<Vec<PathBuf>, SimError> {
    let col = |n: &str| out.record.column_by_name(n);
    let stem = |f: &str| dir.join(format!("{prefix}_{f}"));
    let t = col("t");
    let mut files = Vec::new();
    let (x, y, z) = (col("x"), col("y"), col("z"));
    let path: Vec<[f64; 3]> = (0..x.len()).map(|i| [x[i], y[i], z[i]]).collect();
    let target = [setup.x_des[0], setup.x_des[1], setup.x_des[2]];
    files.extend(path_3d(
        &stem("body_path"),
        &Path3dFigure {
            title: format!("{title}: body path (base origin)"),
            paths: vec![("body path".into(), path)],
            bodies: vec![],
            points: vec![
                ("start".into(), [setup.x0[0], setup.x0[1], setup.x0[2]]),
                ("target".into(), target),
            ],
        },
    )?);
    let err: Vec<f64> = (0..x.len())
        .map(|i| {
            ((x[i] - target[0]).powi(2) + (y[i] - target[1]).powi(2) + (z[i] - target[2]).powi(2))
                .sqrt()
                * 1e3
        })
        .collect();
    let mut fig = LineFigure {
        title: format!("{title}: body position error"),
        xlabel: "t [s]".into(),
        ylabel: "|p - p_des| [mm]".into(),
        series: vec![Series::new("|p - p_des|", t.clone(), err)],
        ..Default::default()
    };
    for (k, n) in ["phi", "theta", "psi"].iter().enumerate() {
        let a: Vec<f64> = col(n)
            .iter()
            .map(|v| (v - setup.x_des[3 + k]) * 1e3)
            .collect();
        fig.series
            .push(Series::new(format!("{n} - des [mrad]"), t.clone(), a));
    }
    files.extend(line_chart(&stem("body_error"), &fig)?);
    let names = info.model.joint_names();
    let mut fig = LineFigure {
        title: format!("{title}: arm joints"),
        xlabel: "t [s]".into(),
        ylabel: "q [rad]".into(),
        ..Default::default()
    };
    for (j, name) in names.iter().enumerate().take(info.joints) {
        fig.series.push(Series::new(
            format!("q{j} {name}"),
            t.clone(),
            col(&format!("q{j}")),
        ));
        fig.series.push(Series::dashed(
            format!("q{j} target"),
            t.clone(),
            vec![setup.x_des[6 + j]; t.len()],
        ));
    }
    files.extend(line_chart(&stem("joints"), &fig)?);
    let mut fig = LineFigure {
        title: format!("{title}: rotor speeds (commanded, after saturation)"),
        xlabel: "t [s]".into(),
        ylabel: "omega [rpm]".into(),
        ..Default::default()
    };
    for i in 1..=info.rotor_positions.len() {
        fig.series.push(Series::new(
            format!("rotor {i}"),
            t.clone(),
            col(&format!("rotor{i}_rpm")),
        ));
    }
    let lo = info
        .rotor_band_rpm
        .iter()
        .map(|b| b.0)
        .fold(f64::INFINITY, f64::min);
    let hi = info.rotor_band_rpm.iter().map(|b| b.1).fold(0.0, f64::max);
    if hi < 1e5 {
        fig.hlines.push((format!("band {lo:.0}-{hi:.0} rpm"), lo));
        fig.hlines.push((String::new(), hi));
    }
    files.extend(line_chart(&stem("rotors"), &fig)?);
    let (elo, ehi) = {
        let p = &info.model;
        let e = p.effort_limits();
        (e.len() - info.joints, e.clone())
    };
    let mut fig = LineFigure {
        title: format!("{title}: joint torques (applied)"),
        xlabel: "t [s]".into(),
        ylabel: "tau [N m]".into(),
        ..Default::default()
    };
    for (j, name) in names.iter().enumerate().take(info.joints) {
        fig.series.push(Series::new(
            format!("tau{j} {name}"),
            t.clone(),
            col(&format!("u{}", 6 + j)),
        ));
    }
    let emax = (0..info.joints)
        .map(|j| ehi[elo + j])
        .filter(|v| v.is_finite())
        .fold(f64::NAN, f64::min);
    if emax.is_finite() {
        fig.hlines
            .push((format!("smallest effort limit +-{emax}"), emax));
        fig.hlines.push((String::new(), -emax));
    }
    files.extend(line_chart(&stem("joint_torques"), &fig)?);
    // Snapshots while the arm moves: t = 0, 0.1, 0.25, 0.5 and 1 × t_settle (the last recorded
    // instant at which an arm joint is more than 2 % of its initial error away from its
    // target), and the end.
    let nv = 6 + info.joints;
    let rows = out.record.rows();
    let qcols: Vec<usize> = setup.state_names[..nv]
        .iter()
        .filter_map(|n| out.record.index(n))
        .collect();
    let mut snap = Path3dFigure {
        title: format!("{title}: body and arm while the arm moves"),
        ..Default::default()
    };
    if qcols.len() == nv && rows > 0 {
        let tcol = out.record.index("t");
        let time = |i: usize| tcol.map_or(0.0, |c| out.record.row(i)[c]);
        let jerr = |i: usize| {
            let row = out.record.row(i);
            (6..nv).fold(0.0f64, |a, k| a.max((row[qcols[k]] - setup.x_des[k]).abs()))
        };
        let e0 = jerr(0);
        let settle = (0..rows).rev().find(|&i| jerr(i) > 0.02 * e0).unwrap_or(0);
        let ts = time(settle);
        let mut picks: Vec<usize> = [0.0, 0.1, 0.25, 0.5, 1.0]
            .iter()
            .map(|f| (0..rows).find(|&i| time(i) >= f * ts).unwrap_or(rows - 1))
            .collect();
        picks.push(rows - 1);
        picks.dedup();
        for i in picks {
            let row = out.record.row(i);
            let q: Vec<f64> = qcols.iter().map(|&c| row[c]).collect();
            let (mut line, arm) = snapshot(info, &q);
            // One polyline per instant (one colour): rotor polygon, back to the base origin,
            // then down the arm.
            line.extend(arm);
            snap.bodies.push((format!("t = {:.2} s", time(i)), line));
        }
        snap.points.push(("body target".into(), target));
    }
    files.extend(path_3d(&stem("snapshot"), &snap)?);
    Ok(files)
}
