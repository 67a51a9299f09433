//! A multibody vehicle from `[plant] vehicle = …` (a vehicle file with `urdf = "…"` and
//! `[[rotor]]` entries, read by `super::vehicle_file`, modelled by `ballast_multirotor::aerial`):
//! airframe and arm on a floating base, flown by the [`AerialActuator`] under rotor-speed and joint-effort saturation.
//!
//! State x = [x, y, z, φ, θ, ψ, q0…, ẋ, ẏ, ż, φ̇, θ̇, ψ̇, q̇0…] (world position m, ZYX Euler angles
//! rad, joint angles; their time derivatives); input u = [F_B; τ_η; τ_joints]. The reported
//! hover speed is the unconstrained allocation of the gravity wrench g(x_des).

use super::controller::build_controller;
use super::pieces::{scen_err, AerialInfo, PlantInfo, Setup};
use super::vehicle_file::MultibodyVehicleFile;
use crate::actuator::AerialActuator;
use crate::scenario::{check_len, Scenario, TargetSpec, VehicleDynamics};
use crate::sim::SimSettings;
use crate::SimError;
use ballast_control::Plant;
use ballast_dynamics::Model;
use ballast_multirotor::{rad_s_to_rpm, AerialManipulator, AllocationStrategy, MixerForceInput};
use nalgebra::{DVector, Vector3};
use std::path::Path;
use std::sync::Arc;

/// True when the vehicle file at `path` is a multibody vehicle (a top-level `urdf` key).
pub fn is_aerial_file(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .map(|t| super::vehicle_file::is_multibody_vehicle(&t))
        .unwrap_or(false)
}

/// Builds the run of a scenario whose `plant.vehicle` is a multibody vehicle file.
pub fn build(
    s: &Scenario,
    path: &Path,
    allocation: AllocationStrategy,
    rotor_limits_rpm: Option<(f64, f64)>,
    mixer_force: MixerForceInput,
    dynamics: VehicleDynamics,
    settings: SimSettings,
) -> Result<Setup, SimError> {
    let file = s.file.as_str();
    if mixer_force != MixerForceInput::Body {
        return Err(scen_err(
            file,
            "plant.mixer_force",
            "only \"body\" for a multibody vehicle (urdf = ...)",
        ));
    }
    if dynamics != VehicleDynamics::RigidBody {
        return Err(scen_err(
            file,
            "plant.dynamics",
            "only \"rigid_body\" for a multibody vehicle (the articulated-body dynamics fly)",
        ));
    }
    if s.truth.is_some() {
        return Err(scen_err(
            file,
            "truth",
            "[truth] is not supported for a multibody vehicle (urdf = ...)",
        ));
    }
    let strategy = allocation;
    let mut vf = MultibodyVehicleFile::from_toml_file(path, s.limits.input_bytes)
        .map_err(|e| scen_err(file, "plant.vehicle", super::vehicle_file::reason(&e)))?;
    if let Some((lo, hi)) = rotor_limits_rpm {
        for r in vf.rotor.iter_mut() {
            r.omega_min = ballast_multirotor::rpm_to_rad_s(lo);
            r.omega_max = if hi.is_finite() {
                ballast_multirotor::rpm_to_rad_s(hi)
            } else {
                1e5
            };
        }
    }
    let urdf = vf.urdf_path(path);
    crate::input::check_file(&urdf, s.limits.input_bytes)
        .map_err(|e| scen_err(file, "plant.vehicle", format!("urdf: {e}")))?;
    let opts = ballast_dynamics::LoadOptions {
        floating_base: true,
        gravity: Vector3::new(0.0, 0.0, -vf.gravity),
        ..Default::default()
    };
    let loaded = Model::from_urdf_file(&urdf, &opts)
        .map_err(|e| scen_err(file, "plant.vehicle", format!("{}: {e}", urdf.display())))?;
    let mut warnings = s.warnings.clone();
    warnings.extend(loaded.warnings.iter().map(|w| w.to_string()));
    let model = Arc::new(loaded.model);
    let rotors = ballast_multirotor::aerial::resolve_rotors(&model, &vf.rotor)
        .map_err(|e| scen_err(file, "plant.vehicle", e.to_string()))?;
    let mut plant = AerialManipulator::new(model.clone(), rotors, strategy, vf.gravity)
        .map_err(|e| scen_err(file, "plant.vehicle", e.to_string()))?;
    let cond = plant.mixer().conditioning();
    if cond.rank < 6 {
        return Err(scen_err(
            file,
            "plant.vehicle",
            format!(
                "the vehicle is not fully actuated: its allocation matrix has rank {} < 6",
                cond.rank
            ),
        ));
    }
    let nv = model.nv();
    let nj = nv - 6;
    let what = format!("x, y, z (m), phi, theta, psi (rad), then {nj} joint coordinates");
    check_len(file, "initial.q", &s.initial_q, nv, &what)?;
    let qd0 = s.initial_qd.clone().unwrap_or_else(|| vec![0.0; nv]);
    check_len(
        file,
        "initial.qd",
        &qd0,
        nv,
        "the time derivatives of initial.q",
    )?;
    let (q_des, qd_des) = match &s.target {
        TargetSpec::Joints { q, qd } => {
            check_len(file, "target.q", q, nv, &what)?;
            let qd = qd.clone().unwrap_or_else(|| vec![0.0; nv]);
            check_len(
                file,
                "target.qd",
                &qd,
                nv,
                "the time derivatives of target.q",
            )?;
            (q.clone(), qd)
        }
        TargetSpec::Tip { .. } => return Err(scen_err(
            file,
            "target.tip_position",
            "only valid for fixed-base arms; give target.q = [x, y, z, phi, theta, psi, joints...]",
        )),
    };
    for (key, q) in [("initial.q[4]", &s.initial_q), ("target.q[4]", &q_des)] {
        if q[4].cos().abs() < 1e-6 {
            return Err(scen_err(
                file,
                key,
                format!("pitch theta = {} rad is at the ZYX gimbal lock", q[4]),
            ));
        }
    }
    let x0 = DVector::from_iterator(2 * nv, s.initial_q.iter().chain(&qd0).copied());
    let x_des = DVector::from_iterator(2 * nv, q_des.iter().chain(&qd_des).copied());
    // Hover check at the target: the unconstrained rotor speeds that hold g(x_des).
    let mut g = DVector::zeros(nv);
    plant
        .gravity(&x_des, &mut g)
        .map_err(|e| scen_err(file, "target.q", e.to_string()))?;
    let rep = plant
        .allocate(&x_des, &g)
        .map_err(|e| scen_err(file, "target.q", e.to_string()))?;
    let need: Vec<f64> = rep
        .omega_sq_unconstrained
        .iter()
        .map(|y| rad_s_to_rpm(y.max(0.0).sqrt()))
        .collect();
    let hover_rpm = need.iter().sum::<f64>() / need.len() as f64;
    let band: Vec<(f64, f64)> = plant
        .rotors()
        .iter()
        .map(|r| (rad_s_to_rpm(r.omega_min), rad_s_to_rpm(r.omega_max)))
        .collect();
    if let Some(i) = (0..need.len()).find(|&i| need[i] < band[i].0 || need[i] > band[i].1) {
        warnings.push(format!(
            "holding the target needs rotor {} at {:.1} rpm, outside its band [{:.1}, {:.1}] rpm \
             (all: {:?})",
            i + 1,
            need[i],
            band[i].0,
            band[i].1,
            need.iter()
                .map(|v| (v * 10.0).round() / 10.0)
                .collect::<Vec<_>>()
        ));
    }
    let truth = plant.clone();
    let controller = build_controller(
        file,
        &s.controller,
        &mut plant,
        &x_des,
        s.sim.duration,
        true,
    )?;
    let mut names: Vec<String> = ["x", "y", "z", "phi", "theta", "psi"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    names.extend((0..nj).map(|i| format!("q{i}")));
    names.extend(
        ["xd", "yd", "zd", "phid", "thetad", "psid"]
            .iter()
            .map(|s| s.to_string()),
    );
    names.extend((0..nj).map(|i| format!("qd{i}")));
    let info = AerialInfo {
        rotor_positions: plant
            .rotors()
            .iter()
            .map(|r| [r.position.x, r.position.y, r.position.z])
            .collect(),
        rotor_band_rpm: band,
        hover_rpm,
        tip: model.default_tip_frame().ok(),
        joints: nj,
        model,
    };
    Ok(Setup {
        name: s.name.clone(),
        plant: Box::new(plant),
        controller,
        actuator: Box::new(AerialActuator::new(truth)),
        x0,
        x_des,
        state_names: names,
        settings,
        info: PlantInfo::Aerial(Box::new(info)),
        warnings,
        predicted_offset: None,
        sampled_loop_spectral_radius: None,
    })
}
