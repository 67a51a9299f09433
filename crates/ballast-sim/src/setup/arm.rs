//! A fixed-base arm from `[plant] urdf = …`: the URDF loaded with the scenario's options (lock,
//! base→tip chain, mimic, gravity, damping; errors filed under `plant.urdf`/`plant.tip`/…),
//! x = [q; q̇] (rad or m; rad/s or m/s, the model's joint order), the target from `target.q` or
//! solved by IK from `target.tip_position`, input limits τ ∈ [lo, hi] (N m or N) from
//! `controller.input_limits`, and the `[truth]` plant and predicted rest offset when asked.

use super::controller::build_controller;
use super::pieces::{scen_err, PlantInfo, Setup};
use crate::actuator::{Actuator, Saturation};
use crate::reuse::{ControllerKey, Reuse};
use crate::scenario::{
    check_joint_limits, check_len, InputLimits, PlantSpec, Scenario, TargetSpec,
};
use crate::sim::SimSettings;
use crate::warnings::arm_warnings;
use crate::SimError;
use ballast_control::arm::ArmPlant;
use ballast_dynamics::{frame_placement, Data, IkOptions, LoadOptions};
use nalgebra::{DVector, Vector3};

/// Builds the run of an arm scenario (`s.plant` is a [`PlantSpec::Arm`]).
pub(super) fn build(
    s: &Scenario,
    settings: SimSettings,
    reuse: &mut Reuse,
) -> Result<Setup, SimError> {
    let file = s.file.as_str();
    let PlantSpec::Arm {
        urdf,
        lock,
        tip,
        base,
        enforce_mimic,
        gravity,
        damping,
    } = &s.plant
    else {
        return Err(scen_err(file, "plant", "not an arm (plant.urdf)"));
    };
    crate::input::check_file(urdf, s.limits.input_bytes)
        .map_err(|e| scen_err(file, "plant.urdf", e.to_string()))?;
    let opts = LoadOptions {
        lock: lock.clone(),
        chain: base.clone().zip(tip.clone()),
        enforce_mimic: *enforce_mimic,
        gravity: Vector3::new(gravity[0], gravity[1], gravity[2]),
        damping: damping.clone(),
        ..LoadOptions::default()
    };
    let (loaded, plant_key) = reuse.arm_model(urdf, &opts).map_err(|e| {
        use ballast_dynamics::DynamicsError as D;
        let key = match &e {
            D::UnknownLink { link } if Some(link) == tip.as_ref() => "plant.tip",
            D::UnknownLink { .. } | D::NoChain { .. } => "plant.base",
            D::UnknownJoint { joint, .. } if lock.iter().any(|(j, _)| j == joint) => "plant.lock",
            D::InvalidOption {
                option: "damping", ..
            } => "plant.damping",
            _ => "plant.urdf",
        };
        let hint = if matches!(e, D::UnknownLink { .. }) {
            " (a base->tip chain runs between links: give link names, not joint names)"
        } else {
            ""
        };
        scen_err(file, key, format!("{e}{hint}"))
    })?;
    // A joint that moves no mass makes M(q) singular everywhere: nothing can be
    // simulated or controlled; refuse the model (not the controller, not at a time).
    if let Some(ballast_dynamics::Warning::MasslessSubtree { joint }) = loaded
        .warnings
        .iter()
        .find(|w| matches!(w, ballast_dynamics::Warning::MasslessSubtree { .. }))
    {
        return Err(scen_err(
            file,
            "plant.urdf",
            format!(
                "joint {joint:?} moves no mass (the links below it are massless): the \
                 mass matrix is singular, the arm cannot be simulated; give those links \
                 a mass or lock the joint with plant.lock"
            ),
        ));
    }
    let mut warnings: Vec<String> = loaded.warnings.iter().map(|w| w.to_string()).collect();
    warnings.extend(s.warnings.iter().cloned());
    let model = loaded.model.clone();
    let nv = model.nv();
    s.limits.check(
        "matrix_size",
        &format!("{file}: plant.urdf"),
        &format!("the state (2 x {nv} moving joints)"),
        2 * nv as u128,
    )?;
    let tip_id = match tip {
        Some(name) => model.frame_id(name).ok_or_else(|| {
            scen_err(
                file,
                "plant.tip",
                format!("no frame named {name:?} in the model"),
            )
        })?,
        None => model
            .default_tip_frame()
            .map_err(|e| scen_err(file, "plant.tip", e.to_string()))?,
    };
    let tip_name = model.frame_name(tip_id).unwrap_or("tip").to_string();
    let what = format!(
        "one per moving joint: {}",
        crate::input::abbreviate(model.joint_names(), "joints")
    );
    check_len(file, "initial.q", &s.initial_q, nv, &what)?;
    let qd0 = s.initial_qd.clone().unwrap_or_else(|| vec![0.0; nv]);
    check_len(file, "initial.qd", &qd0, nv, &what)?;
    warnings.extend(check_joint_limits(
        file,
        "initial.q",
        &s.initial_q,
        model.lower_limits().as_slice(),
        model.upper_limits().as_slice(),
        model.joint_names(),
        s.joint_limits,
    )?);
    let mut data = Data::new(&model);
    let (q_des, qd_des, tip_target) = match &s.target {
        TargetSpec::Joints { q, qd } => {
            check_len(file, "target.q", q, nv, &what)?;
            let qd = qd.clone().unwrap_or_else(|| vec![0.0; nv]);
            check_len(file, "target.qd", &qd, nv, &what)?;
            warnings.extend(check_joint_limits(
                file,
                "target.q",
                q,
                model.lower_limits().as_slice(),
                model.upper_limits().as_slice(),
                model.joint_names(),
                s.joint_limits,
            )?);
            (q.clone(), qd, None)
        }
        TargetSpec::Tip { position, seed } => {
            let seed = seed.clone().unwrap_or_else(|| s.initial_q.clone());
            check_len(file, "target.ik_seed", &seed, nv, &what)?;
            let p = Vector3::new(position[0], position[1], position[2]);
            let q = ballast_dynamics::inverse_kinematics(
                &model,
                &mut data,
                tip_id,
                &p,
                &seed,
                &IkOptions {
                    tolerance: 1e-7,
                    ..IkOptions::default()
                },
            )
            .map_err(|e| {
                scen_err(
                    file,
                    "target.tip_position",
                    format!("{e} (outside the workspace of {tip_name:?}?)"),
                )
            })?;
            (q.as_slice().to_vec(), vec![0.0; nv], Some(*position))
        }
    };
    let mut plant =
        ArmPlant::new(model.clone()).map_err(|e| scen_err(file, "plant.urdf", e.to_string()))?;
    let (lo, hi) = match &s.controller.input_limits {
        InputLimits::None => (
            DVector::from_element(nv, f64::NEG_INFINITY),
            DVector::from_element(nv, f64::INFINITY),
        ),
        InputLimits::Urdf => {
            let e = model.effort_limits();
            let hi = e.map(|v| if v > 0.0 { v } else { f64::INFINITY });
            (-hi.clone(), hi)
        }
        InputLimits::Explicit(v) => {
            if v.len() != nv {
                return Err(scen_err(
                    file,
                    "controller.input_limits",
                    format!("expected {nv} [lo, hi] pairs ({what}), got {}", v.len()),
                ));
            }
            (
                DVector::from_iterator(nv, v.iter().map(|p| p.0)),
                DVector::from_iterator(nv, v.iter().map(|p| p.1)),
            )
        }
    };
    warnings.extend(arm_warnings(
        &model,
        &s.initial_q,
        &q_des,
        &lo,
        &hi,
        &s.controller,
        &settings,
    )?);
    let mut x0 = DVector::zeros(2 * nv);
    let mut x_des = DVector::zeros(2 * nv);
    for i in 0..nv {
        x0[i] = s.initial_q[i];
        x0[nv + i] = qd0[i];
        x_des[i] = q_des[i];
        x_des[nv + i] = qd_des[i];
    }
    let ckey = ControllerKey::new(&s.controller, &plant_key, &x_des, s.sim.duration, false);
    let controller = reuse.controller(&ckey, || {
        build_controller(
            file,
            &s.controller,
            &mut plant,
            &x_des,
            s.sim.duration,
            false,
        )
    })?;
    reuse.lend(ckey);
    let mut names: Vec<String> = (0..nv).map(|i| format!("q{i}")).collect();
    names.extend((0..nv).map(|i| format!("qd{i}")));
    let _ = frame_placement(&model, &mut data, &s.initial_q, tip_id)?;
    let saturation: Box<dyn Actuator + Send> = Box::new(Saturation::new(lo, hi));
    let (actuator, predicted_offset) = match &s.truth {
        None => {
            let p =
                crate::truth::arm_predicted_offset(file, &s.controller, &mut plant, &x_des, None);
            (saturation, p)
        }
        Some(t) => {
            let period = controller
                .sample_time()
                .unwrap_or(settings.resolved_control_period());
            let mut at = crate::truth::arm_truth(
                file,
                t,
                &loaded.spec,
                &opts,
                &plant,
                &tip_name,
                saturation,
                period,
                settings.step,
            )?;
            let p = crate::truth::arm_predicted_offset(
                file,
                &s.controller,
                &mut plant,
                &x_des,
                Some((&mut at.truth_plant, &at.gain)),
            );
            (at.actuator, p)
        }
    };
    Ok(Setup {
        name: s.name.clone(),
        plant: Box::new(plant),
        controller,
        actuator,
        predicted_offset,
        x0,
        x_des,
        state_names: names,
        settings,
        info: PlantInfo::Arm {
            model,
            tip: tip_id,
            tip_name,
            tip_target,
        },
        warnings,
        sampled_loop_spectral_radius: None,
    })
}
