//! A multirotor from `[plant] vehicle = …` (a vehicle TOML; a multibody vehicle file goes to
//! `setup::aerial`): x = [x, y, z, φ, θ, ψ, u, v, w, p, q, r] (world position m, ZYX Euler angles
//! rad, body-frame velocities m/s and rates rad/s), u = [F_B; τ_η]; the mixer (allocation
//! strategy, force input, rotor band) and the full-actuation check rank M_X = 6; the hover/SDC
//! model of eq. 38 as the controller's plant; the `[truth]` vehicle when asked.

use super::controller::build_controller;
use super::pieces::{scen_err, PlantInfo, Setup};
use crate::actuator::RotorActuator;
use crate::reuse::{ControllerKey, PlantKey, Reuse};
use crate::scenario::{check_len, PlantSpec, Scenario, TargetSpec, VehicleDynamics};
use crate::sim::SimSettings;
use crate::warnings::hover_warning;
use crate::SimError;
use ballast_multirotor::{
    rad_s_to_rpm, ActuatedVehicle, AllocationStrategy, HoverModel, VehicleParams,
};
use nalgebra::DVector;

/// Builds the run of a vehicle scenario (`s.plant` is a [`PlantSpec::Vehicle`]).
pub(super) fn build(
    s: &Scenario,
    settings: SimSettings,
    reuse: &mut Reuse,
) -> Result<Setup, SimError> {
    let file = s.file.as_str();
    let PlantSpec::Vehicle {
        path,
        allocation,
        rotor_limits_rpm,
        mixer_force,
        dynamics,
    } = &s.plant
    else {
        return Err(scen_err(file, "plant", "not a vehicle (plant.vehicle)"));
    };
    crate::input::check_file(path, s.limits.input_bytes)
        .map_err(|e| scen_err(file, "plant.vehicle", e.to_string()))?;
    if super::aerial::is_aerial_file(path) {
        return super::aerial::build(
            s,
            path,
            *allocation,
            *rotor_limits_rpm,
            *mixer_force,
            *dynamics,
            settings,
        );
    }
    let mut params = super::vehicle_file::read_vehicle_params(path, s.limits.input_bytes)
        .map_err(|e| scen_err(file, "plant.vehicle", super::vehicle_file::reason(&e)))?;
    if let Some((lo, hi)) = rotor_limits_rpm {
        params.omega_min = ballast_multirotor::rpm_to_rad_s(*lo);
        // "none": no upper bound in practice (1e5 rad/s), the mixer needs a finite box.
        params.omega_max = if hi.is_finite() {
            ballast_multirotor::rpm_to_rad_s(*hi)
        } else {
            1e5
        };
        params
            .validate()
            .map_err(|e| scen_err(file, "plant.rotor_limits_rpm", e.to_string()))?;
    }
    let what = "x, y, z (m), phi, theta, psi (rad)";
    let whatd = "u, v, w (m/s), p, q, r (rad/s), body frame";
    check_len(file, "initial.q", &s.initial_q, 6, what)?;
    let qd0 = s.initial_qd.clone().unwrap_or_else(|| vec![0.0; 6]);
    check_len(file, "initial.qd", &qd0, 6, whatd)?;
    let (q_des, qd_des) = match &s.target {
        TargetSpec::Joints { q, qd } => {
            check_len(file, "target.q", q, 6, what)?;
            let qd = qd.clone().unwrap_or_else(|| vec![0.0; 6]);
            check_len(file, "target.qd", &qd, 6, whatd)?;
            (q.clone(), qd)
        }
        TargetSpec::Tip { .. } => {
            return Err(scen_err(
                file,
                "target.tip_position",
                "only valid for arms; give target.q = [x, y, z, phi, theta, psi]",
            ))
        }
    };
    for (key, q) in [("initial.q[4]", &s.initial_q), ("target.q[4]", &q_des)] {
        if q[4].cos().abs() < 1e-6 {
            return Err(scen_err(
                file,
                key,
                format!(
                    "pitch theta = {} rad is at the ZYX gimbal lock (|cos theta| < 1e-6): \
                     the Euler-rate map and the SDC model are singular there",
                    q[4]
                ),
            ));
        }
    }
    let (strategy, force_input) = (*allocation, *mixer_force);
    let vehicle = ActuatedVehicle::new(&params, strategy)
        .map_err(|e| scen_err(file, "plant.vehicle", e.to_string()))?
        .with_force_input(force_input);
    let cond = vehicle.mixer().conditioning();
    if cond.rank < 6 {
        return Err(scen_err(
            file,
            "plant.vehicle",
            format!(
                "the vehicle is not fully actuated: the allocation matrix M_X has rank {} \
                 < 6 (rotor_count = {}, alpha = {}, beta = {}); the 6-input controllers \
                 need 6 independent wrench directions (tilt the rotors, or use >= 6)",
                cond.rank, params.rotor_count, params.alpha, params.beta
            ),
        ));
    }
    let mut warnings = s.warnings.clone();
    let eta0 = [s.initial_q[3], s.initial_q[4], s.initial_q[5]];
    let eta_des = [q_des[3], q_des[4], q_des[5]];
    warnings.extend(hover_warning(
        &vehicle,
        &params,
        eta0,
        "the initial attitude",
    ));
    if eta_des != eta0 {
        warnings.extend(hover_warning(
            &vehicle,
            &params,
            eta_des,
            "the target attitude",
        ));
    }
    let hover_rpm = hover_rpm(&vehicle, &params);
    let mut plant =
        HoverModel::new(&params).map_err(|e| scen_err(file, "plant.vehicle", e.to_string()))?;
    let x0 = DVector::from_iterator(12, s.initial_q.iter().chain(&qd0).copied());
    let x_des = DVector::from_iterator(12, q_des.iter().chain(&qd_des).copied());
    let ckey = ControllerKey::new(
        &s.controller,
        &PlantKey::vehicle(&params),
        &x_des,
        s.sim.duration,
        true,
    );
    let controller = reuse.controller(&ckey, || {
        build_controller(
            file,
            &s.controller,
            &mut plant,
            &x_des,
            s.sim.duration,
            true,
        )
    })?;
    reuse.lend(ckey);
    let names = ballast_multirotor::model::STATE_NAMES
        .iter()
        .map(|s| s.to_string())
        .collect();
    Ok(Setup {
        name: s.name.clone(),
        plant: Box::new(plant),
        controller,
        actuator: Box::new({
            let a = RotorActuator::new(vehicle);
            let a = if *dynamics == VehicleDynamics::Hover {
                a.hover_truth()
            } else {
                a
            };
            match &s.truth {
                Some(t) => a.with_truth(vehicle_truth(file, t, &params, strategy)?),
                None => a,
            }
        }),
        x0,
        x_des,
        state_names: names,
        settings,
        info: PlantInfo::Vehicle { params, hover_rpm },
        warnings,
        predicted_offset: None,
        sampled_loop_spectral_radius: None,
    })
}

/// The truth vehicle of `[truth]`: `params` with mass, inertia and rotor constants scaled, and
/// the per-rotor efficiencies (a scalar for every rotor, or one per rotor).
fn vehicle_truth(
    file: &str,
    t: &crate::truth::TruthSpec,
    params: &VehicleParams,
    strategy: AllocationStrategy,
) -> Result<(ActuatedVehicle, Vec<f64>), SimError> {
    let mut p = params.clone();
    p.mass *= t.mass_scale.unwrap_or(1.0);
    for i in p.inertia.iter_mut() {
        *i *= t.inertia_scale.unwrap_or(1.0);
    }
    p.lift_k *= t.thrust_coefficient_scale.unwrap_or(1.0);
    p.drag_k *= t.drag_coefficient_scale.unwrap_or(1.0);
    let eff = crate::truth::TruthSpec::per_joint(
        file,
        "truth.rotor_efficiency",
        &t.rotor_efficiency,
        p.rotor_count,
        1.0,
    )
    .map_err(|e| match e {
        SimError::Scenario { file, reason, .. } => SimError::Scenario {
            file,
            key: "truth.rotor_efficiency".into(),
            reason: reason.replace("joint", "rotor"),
        },
        other => other,
    })?;
    let v = ActuatedVehicle::new(&p, strategy)
        .map_err(|e| scen_err(file, "truth", format!("truth vehicle: {e}")))?;
    Ok((v, eff.iter().copied().collect()))
}

/// Level-hover rotor speed in rpm: the unconstrained allocation ω² = M_X⁻¹ [0, 0, m g, 0, 0, 0].
/// (Mean over rotors; all equal by symmetry for the paper's vehicle.)
pub fn hover_rpm(vehicle: &ActuatedVehicle, p: &VehicleParams) -> f64 {
    let inv = vehicle.mixer().inverse();
    let n = inv.nrows();
    let w = p.mass * p.gravity;
    let mean: f64 = (0..n)
        .map(|i| inv[(i, 2)] * w)
        .map(|y| y.max(0.0).sqrt())
        .sum::<f64>()
        / n as f64;
    rad_s_to_rpm(mean)
}
