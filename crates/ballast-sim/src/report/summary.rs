//! The summary of a finished run (`ballast run --json`): final errors (joint, tip, position),
//! peak and final inputs, saturation and Riccati counts, rotor facts, failure, predicted and
//! sampled-loop diagnostics, warnings.

use crate::actuator::RotorSummary;
use crate::setup::pieces::{AerialInfo, PlantInfo, Setup};
use crate::sim::SimOutcome;
use crate::warnings::{pole_hold_warning, saturation_warning};
use crate::SimError;
use ballast_dynamics::{frame_placement, Data, FrameId, Model};
use nalgebra::Vector3;
use serde::Serialize;

/// Summary of one run (`ballast run --json`).
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// Simulated time reached, s.
    pub final_time_s: f64,
    /// q(t_end) − q_des per coordinate (rad or m; vehicles: x, y, z, φ, θ, ψ).
    pub final_joint_error_rad: Vec<f64>,
    /// max_i |q_i(t_end) − q_des,i|.
    pub max_abs_joint_error_rad: f64,
    /// Distance between the tip and its forward kinematics at the target, mm (arms).
    pub final_tip_error_mm: Option<f64>,
    /// Distance between the tip and `target.tip_position`, mm (arms with a tip target).
    pub final_tip_error_to_point_mm: Option<f64>,
    /// |ξ1(t_end) − ξ1,des|, mm (vehicles).
    pub position_error_mm: Option<f64>,
    /// Multibody vehicles: max over t of ‖p(t) − p_des‖ after the arm starts moving, mm
    /// (see the aerial case of [`summarize`]); null otherwise.
    pub body_peak_deviation_mm: Option<f64>,
    /// max over the run of |u_i| (applied, after saturation), per input.
    pub peak_input: Vec<f64>,
    /// The applied input at the end.
    pub final_input: Vec<f64>,
    /// Control steps with an actuator at a bound.
    pub saturated_steps: usize,
    /// Control steps in all.
    pub control_steps: usize,
    /// Control updates whose Riccati solution came from the warm-started path (SDRE); null for
    /// the other kinds.
    pub riccati_warm_steps: Option<usize>,
    /// Control updates whose Riccati solution came from a cold solve, including fallbacks inside
    /// the warm-started solve and the first update (SDRE); null for the other kinds.
    pub riccati_cold_steps: Option<usize>,
    /// Largest |Re λ| of the closed loop reported by the controller, rad/s.
    pub fastest_closed_loop_pole: Option<f64>,
    /// Wall-clock time of the simulation (excluding I/O), s.
    pub wall_s: f64,
    /// The integrator used (`"rk4"`, `"dopri5"`, `"implicit"`; `auto` resolved).
    pub integrator: &'static str,
    /// Rotor facts (vehicles).
    pub rotors: Option<RotorSummary>,
    /// Why the run stopped early, null on success.
    pub failure: Option<String>,
    /// When, s.
    pub failure_time_s: Option<f64>,
    /// Largest |λ|·h of a continuous-time law (see `SimOutcome::pole_hold_product`); null for
    /// discrete controllers and adaptive continuous runs.
    pub pole_hold_product: Option<f64>,
    /// Arms: q(t_end) − q_des, rad — the steady-state offset when the run has settled (the
    /// robustness studies' error: with `[truth]` the regulator rests where the truth's gravity
    /// meets the law).
    pub steady_state_offset_rad: Option<Vec<f64>>,
    /// Arms: the rest offset predicted from the gravity mismatch at the target through the
    /// linearised loop's DC gain (`ballast_sim::truth`), rad; null for vehicles or when the
    /// target gain cannot be formed.
    pub predicted_offset_rad: Option<Vec<f64>>,
    /// Spectral radius of the closed loop sampled under the zero-order hold at the control
    /// period, linearised at the start and at the target (the larger); ≥ 1: the held law
    /// chatters or diverges. Null under continuous control.
    pub sampled_loop_spectral_radius: Option<f64>,
    /// Things the user should know that did not stop the run: keys without effect for this kind,
    /// a closed loop too fast for its control period or step (|λ|·h > 2), loader warnings.
    pub warnings: Vec<String>,
}

/// Tip position (world, m) at joint coordinates `q`.
pub fn tip_position(model: &Model, tip: FrameId, q: &[f64]) -> Result<Vector3<f64>, SimError> {
    let mut d = Data::new(model);
    Ok(frame_placement(model, &mut d, q, tip)?.translation)
}

/// Summarizes a run.
pub fn summarize(setup: &Setup, out: &SimOutcome, wall_s: f64) -> RunSummary {
    let nq = setup.x0.len() / 2;
    let x = &out.final_x;
    let finite = x.iter().all(|v| v.is_finite());
    let err: Vec<f64> = (0..nq).map(|i| x[i] - setup.x_des[i]).collect();
    let max_abs = err.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let (mut tip_mm, mut tip_pt_mm, mut pos_mm, mut rotors) = (None, None, None, None);
    let mut body_peak = None;
    match &setup.info {
        PlantInfo::Arm {
            model,
            tip,
            tip_target,
            ..
        } => {
            if finite {
                let q: Vec<f64> = x.iter().take(nq).copied().collect();
                let qd: Vec<f64> = setup.x_des.iter().take(nq).copied().collect();
                if let (Ok(p), Ok(pd)) = (
                    tip_position(model, *tip, &q),
                    tip_position(model, *tip, &qd),
                ) {
                    tip_mm = Some((p - pd).norm() * 1e3);
                    if let Some(b) = tip_target {
                        tip_pt_mm = Some((p - Vector3::new(b[0], b[1], b[2])).norm() * 1e3);
                    }
                }
            }
        }
        PlantInfo::Aerial(info) => {
            (pos_mm, body_peak, rotors) = aerial_summary(setup, info, out);
        }
        PlantInfo::Vehicle { hover_rpm, .. } => {
            if finite {
                pos_mm = Some(
                    ((0..3).map(|i| (x[i] - setup.x_des[i]).powi(2)).sum::<f64>()).sqrt() * 1e3,
                );
            }
            rotors = setup.actuator.rotor_summary(*hover_rpm);
        }
    }
    RunSummary {
        scenario: setup.name.clone(),
        controller: setup.controller.name().to_string(),
        final_time_s: out.final_t,
        final_joint_error_rad: err.clone(),
        max_abs_joint_error_rad: max_abs,
        final_tip_error_mm: tip_mm,
        final_tip_error_to_point_mm: tip_pt_mm,
        position_error_mm: pos_mm,
        body_peak_deviation_mm: body_peak,
        peak_input: out.peak_input.iter().copied().collect(),
        final_input: out.final_u.iter().copied().collect(),
        saturated_steps: out.saturated_steps,
        control_steps: out.control_steps,
        riccati_warm_steps: out.riccati_warm_steps,
        riccati_cold_steps: out.riccati_cold_steps,
        fastest_closed_loop_pole: (out.fastest_pole > 0.0).then_some(out.fastest_pole),
        wall_s,
        integrator: out.integrator.as_str(),
        rotors,
        failure: out.failure.as_ref().map(|e| e.to_string()),
        failure_time_s: out.failure.as_ref().and_then(|e| e.time()),
        pole_hold_product: (out.pole_hold_product > 0.0).then_some(out.pole_hold_product),
        steady_state_offset_rad: matches!(setup.info, PlantInfo::Arm { .. }).then_some(err),
        predicted_offset_rad: setup.predicted_offset.clone(),
        sampled_loop_spectral_radius: setup.sampled_loop_spectral_radius,
        warnings: setup
            .warnings
            .iter()
            .cloned()
            .chain(pole_hold_warning(
                &setup.settings,
                out,
                setup.sampled_loop_spectral_radius,
            ))
            .chain(saturation_warning(out))
            .collect(),
    }
}

/// Aerial manipulators: position error at the end (mm), `body_peak_deviation_mm` (max over the
/// recorded t ≥ t_move of ‖p(t) − p_des‖, t_move the first recorded instant with an arm joint
/// rate |q̇_j| > 1e-9 rad/s), and the rotor facts of a run.
fn aerial_summary(
    setup: &Setup,
    info: &AerialInfo,
    out: &SimOutcome,
) -> (Option<f64>, Option<f64>, Option<RotorSummary>) {
    let x = &out.final_x;
    let pd = [setup.x_des[0], setup.x_des[1], setup.x_des[2]];
    let dist = |p: [f64; 3]| {
        ((p[0] - pd[0]).powi(2) + (p[1] - pd[1]).powi(2) + (p[2] - pd[2]).powi(2)).sqrt() * 1e3
    };
    let finite = x.iter().all(|v| v.is_finite());
    let pos = finite.then(|| dist([x[0], x[1], x[2]]));
    let rec = &out.record;
    let cols: Vec<Option<usize>> = ["x", "y", "z"].iter().map(|n| rec.index(n)).collect();
    let qd: Vec<usize> = (0..info.joints)
        .filter_map(|j| rec.index(&format!("qd{j}")))
        .collect();
    let mut peak: Option<f64> = None;
    let mut moving = false;
    if let [Some(cx), Some(cy), Some(cz)] = cols[..] {
        for i in 0..rec.rows() {
            let row = rec.row(i);
            moving = moving || qd.iter().any(|&c| row[c].abs() > 1e-9);
            if moving {
                let d = dist([row[cx], row[cy], row[cz]]);
                if d.is_finite() {
                    peak = Some(peak.map_or(d, |p: f64| p.max(d)));
                }
            }
        }
    }
    let rotors = setup.actuator.rotor_summary(info.hover_rpm);
    (pos, peak, rotors)
}
