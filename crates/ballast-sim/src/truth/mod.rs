//! The simulated truth when it differs from the controller's model (`[truth]` in a scenario).
//!
//! The controller keeps the nominal model (its SDC, its g(q)); the integrator flies a second,
//! perturbed plant. Without `[truth]` nothing here is built and every run is bit-identical to
//! one without this module.
//!
//! **Arms** (x = [q; q̇], input τ in N m or N): the truth is the URDF with
//! - `payload = { mass, frame, com, inertia }`: a rigid body welded to `frame` (a link, or the
//!   child link of a joint frame; default `plant.tip`), CoM at `com` (m, in that frame), inertia
//!   about the CoM in that frame's axes (`[ixx, iyy, izz]` or `[ixx, ixy, ixz, iyy, iyz, izz]`,
//!   kg m²; default 0: a point mass);
//! - `link_mass_scale`, `link_inertia_scale`: a factor for every link, or a table link → factor
//!   (the links not named keep 1); mass and inertia tensor about the CoM are scaled independently;
//! - `damping`, `viscous` (N m s/rad, **added** to the URDF damping: both linear, they add up),
//!   `coulomb` (N m, τ_c = −c tanh(q̇/ε), ε = 0.01 rad/s: smooth, so RK4 sees a finite
//!   stiffness c/ε), a scalar for every joint or one per joint;
//! - `input_gain` (per joint factor k: τ_true = k ∘ sat(u));
//! - `input_delay` (s): the truth receives the command latched at the latest control update
//!   t_j ≤ t − delay (zero torque before the first one arrives), so the delay acts rounded up to
//!   the control updates (exact for multiples of the control period).
//!
//! Truth dynamics: M_t q̈ + C_t q̇ + (D_urdf + D_add) q̇ + g_t(q) = k ∘ u(t − delay) + τ_c(q̇).
//!
//! **Vehicles**: `mass_scale`, `inertia_scale` (all three principal moments),
//! `thrust_coefficient_scale` (lift k), `drag_coefficient_scale` (rotor reaction-torque constant
//! k_ψ, not the translational drag D_f), `rotor_efficiency` (per rotor factor on the wrench
//! column of rotor i: thrust and reaction torque of that rotor scaled together). The mixer keeps
//! the nominal M_X; the truth flies M_X,true (η ∘ ω²).
//!
//! **Predicted offset.** At rest under u = −K e + g_m(q) the truth holds
//! k ∘ (−K_q e + g_m(q)) = g_t(q); linearised at q_des,
//! e ≈ (k ∘ K_q + ∂g_t − k ∘ ∂g_m)⁻¹ (k ∘ g_m(q_des) − g_t(q_des)),
//! with K the gain of the law at the target: the CARE gain of the SDC at x_des (lqr, sdre,
//! sddre), the DARE gain of its ZOH discretisation at the sample time (dlqr, dsdre), kp
//! (pd-gravity) or M(q_des) kp (computed-torque). Coulomb friction and the delay do not enter
//! (static friction makes the rest point a set, a delay does not move it).
//!
//! Files: `spec` (the values of the `[truth]` table, read by the scenario schema's
//! `scenario/truth.rs`), `builder` (the truth arm's model spec), `arm_actuator` (the actuator
//! flying the truth arm), `offset` (the predicted rest offset); here the truth arm is assembled
//! from them.

mod arm_actuator;
mod builder;
mod offset;
mod spec;

use spec::err;

pub use arm_actuator::{ArmTruthActuator, COULOMB_EPS};
pub use builder::truth_builder;
pub use offset::{arm_predicted_offset, predicted_offset, target_position_gain};
pub use spec::{LinkScale, Payload, TruthSpec};

use crate::actuator::Actuator;
use crate::SimError;
use ballast_control::arm::ArmPlant;
use ballast_dynamics::ModelBuilder;
use nalgebra::DVector;

/// What the arm branch of the setup needs from `[truth]`: the actuator flying the truth arm.
pub struct ArmTruth {
    /// The actuator (nominal saturation, then the truth).
    pub actuator: Box<dyn Actuator + Send>,
    /// The truth arm's gravity torque, for the predicted offset.
    pub truth_plant: ArmPlant,
    /// Per joint input gain.
    pub gain: DVector<f64>,
}

/// Builds the truth arm of `spec` around the nominal `plant` (built from the parsed URDF
/// `nominal` with `opts`): that spec with the payload and link scales applied (when any), the added friction, gain and
/// delay. `period` is the control period in force (0: continuous), `step` the RK4 step.
#[allow(clippy::too_many_arguments)]
pub fn arm_truth(
    file: &str,
    spec: &TruthSpec,
    nominal: &ModelBuilder,
    opts: &ballast_dynamics::LoadOptions,
    plant: &ArmPlant,
    tip_name: &str,
    saturation: Box<dyn Actuator + Send>,
    period: f64,
    step: f64,
) -> Result<ArmTruth, SimError> {
    let nv = plant.nv();
    let truth_plant = if spec.changes_urdf() {
        let loaded = truth_builder(file, nominal, spec, tip_name)?
            .build(opts)
            .map_err(|e| err(file, "payload", format!("truth model: {e}")))?;
        if loaded.model.nv() != nv || loaded.model.joint_names() != plant.model().joint_names() {
            return Err(err(
                file,
                "payload",
                "the truth model's joints differ from the nominal model's",
            ));
        }
        ArmPlant::new(std::sync::Arc::new(loaded.model))
            .map_err(|e| err(file, "payload", e.to_string()))?
    } else {
        plant.clone()
    };
    let damping = TruthSpec::per_joint(file, "damping", &spec.damping, nv, 0.0)?;
    let viscous = TruthSpec::per_joint(file, "viscous", &spec.viscous, nv, 0.0)?;
    let coulomb = TruthSpec::per_joint(file, "coulomb", &spec.coulomb, nv, 0.0)?;
    let gain = TruthSpec::per_joint(file, "input_gain", &spec.input_gain, nv, 1.0)?;
    let delay = spec.input_delay.unwrap_or(0.0);
    // Latches within one delay: one per control update, or up to 4 per RK4 step (every stage)
    // under continuous control or a discrete law's continuous gravity term.
    let h = if period > 0.0 { period.min(step) } else { step } / 4.0;
    let max_latches = (delay / h).ceil() + 8.0;
    if max_latches > 1e6 {
        return Err(err(
            file,
            "input_delay",
            format!(
                "{delay} s is more than 250000 integrator steps of {step} s: shorten the delay \
                 or lengthen sim.step"
            ),
        ));
    }
    let actuator = ArmTruthActuator::new(
        saturation,
        truth_plant.clone(),
        gain.clone(),
        &damping + &viscous,
        coulomb,
        delay,
        max_latches as usize,
    );
    Ok(ArmTruth {
        actuator: Box::new(actuator),
        truth_plant,
        gain,
    })
}
