//! The warnings of a run: things the user should know that do not stop it, each checking a
//! condition that really makes the run misbehave (tests: `crates/ballast-sim/tests/first_run.rs`,
//! `tests/unseen_inputs.rs`; silent on the damped arms of `tests/stiff_arms.rs`).
//!
//! - [`arm_warnings`] (setup): gravity at the target beyond the input limits; named RK4 on a
//!   plant whose joint damping is beyond RK4's reach at the step;
//! - [`hover_warning`] (setup): hover outside the rotor band;
//! - [`saturation_warning`] (after the run): inputs at their limits most of the time;
//! - [`pole_hold_warning`] (after the run): the sampled loop's spectral radius ≥ 1, or a
//!   continuous law too fast for the RK4 step.
//!
//! Each is printed once per run (`ballast run`) and once per comparison (`ballast compare`,
//! naming the runs it applies to when not all).

use crate::scenario::{ControllerSpec, IntegratorKind};
use crate::sim::{SimOutcome, SimSettings};
use crate::SimError;
use ballast_dynamics::{Data, Model};
use ballast_multirotor::{rad_s_to_rpm, ActuatedVehicle, VehicleParams};
use nalgebra::{DMatrix, DVector, Vector3};

/// Setup checks of an arm run that do not stop it:
/// - with gravity compensation, a joint whose gravity torque g_i(q_des) at the target lies outside
///   its input limits: the arm cannot be held at the target (it settles where the limit meets g);
/// - with `integrator = "rk4"` named: an open-loop damping pole beyond explicit RK4's reach:
///   the largest eigenvalue p of M(q0)⁻¹D (D = diag of the model's damping, `plant.damping`;
///   computed as the symmetric L⁻¹ D L⁻ᵀ with M = L Lᵀ) with p·h > 2.785 for the RK4 step h —
///   the plant itself is too stiff for the step, whatever the controller (`auto`, the default,
///   switches to the implicit integrator there).
pub fn arm_warnings(
    model: &Model,
    q0: &[f64],
    q_des: &[f64],
    lo: &DVector<f64>,
    hi: &DVector<f64>,
    ctrl: &ControllerSpec,
    settings: &SimSettings,
) -> Result<Vec<String>, SimError> {
    let mut w = Vec::new();
    let mut data = Data::new(model);
    let names = model.joint_names();
    if ctrl.gravity_compensation {
        let g = ballast_dynamics::gravity(model, &mut data, q_des)?;
        let bad: Vec<String> = (0..g.len())
            .filter(|&i| g[i] < lo[i] || g[i] > hi[i])
            .map(|i| {
                format!(
                    "{} needs {:.4} but is limited to [{:.4}, {:.4}]",
                    names[i], g[i], lo[i], hi[i]
                )
            })
            .collect();
        if !bad.is_empty() {
            w.push(format!(
                "the gravity torque at the target exceeds the input limits ({}): the arm cannot \
                 be held at target.q and will settle short of it (controller.input_limits)",
                bad.join("; ")
            ));
        }
    }
    if settings.integrator == IntegratorKind::Rk4 && model.damping().iter().any(|d| *d > 0.0) {
        let m = ballast_dynamics::crba(model, &mut data, q0)?.clone();
        if let Some(ch) = m.clone().cholesky() {
            let l_inv = ch.l().try_inverse().unwrap_or_else(|| DMatrix::zeros(0, 0));
            if l_inv.nrows() == m.nrows() {
                let d = DMatrix::from_diagonal(model.damping());
                let sym = &l_inv * d * l_inv.transpose();
                let p = sym
                    .symmetric_eigenvalues()
                    .iter()
                    .fold(0.0f64, |a, b| a.max(*b));
                if p * settings.step > 2.785 {
                    w.push(format!(
                        "the joint damping gives an open-loop pole of {p:.4e} rad/s at \
                         initial.q; RK4 with sim.step = {:e} s is unstable beyond |lambda| h = \
                         2.785: use integrator = \"implicit\" (or leave sim.integrator out: \
                         \"auto\" picks it), or sim.step < {:.3e} s",
                        settings.step,
                        2.785 / p
                    ));
                }
            }
        }
    }
    Ok(w)
}

/// A warning when hovering at attitude η = (φ, θ, ψ) is outside the rotor band: the
/// unconstrained allocation of the weight, ω²_h = M_X⁻¹ [R(η)ᵀ m g e3; 0] (R = Rz(ψ)Ry(θ)Rx(φ),
/// body force, no torque), has a rotor below ω_min or above ω_max (or a negative ω²). Such a
/// vehicle cannot hold itself at rest in that attitude: with `clip` it falls, climbs or tumbles.
/// `what` names the pose in the message ("the initial attitude", "the target attitude").
pub fn hover_warning(
    vehicle: &ActuatedVehicle,
    p: &VehicleParams,
    eta: [f64; 3],
    what: &str,
) -> Option<String> {
    let inv = vehicle.mixer().inverse();
    let rot = nalgebra::Rotation3::from_euler_angles(eta[0], eta[1], eta[2]);
    let f_b = rot.inverse() * Vector3::new(0.0, 0.0, p.mass * p.gravity);
    let (lo, hi) = vehicle.mixer().omega_sq_bounds();
    let bad: Vec<String> = (0..inv.nrows())
        .filter_map(|i| {
            let y = inv[(i, 0)] * f_b.x + inv[(i, 1)] * f_b.y + inv[(i, 2)] * f_b.z;
            (y < lo || y > hi).then(|| {
                if y < 0.0 {
                    format!("rotor {} needs omega^2 = {y:.4e} < 0", i + 1)
                } else {
                    format!("rotor {} needs {:.1} rpm", i + 1, rad_s_to_rpm(y.sqrt()))
                }
            })
        })
        .collect();
    if bad.is_empty() {
        return None;
    }
    Some(format!(
        "hover at {what} (phi, theta, psi = {:.4}, {:.4}, {:.4} rad) is outside the rotor band \
         [{:.1}, {:.1}] rpm ({}): the vehicle cannot hold itself at rest there; widen \
         plant.rotor_limits_rpm or the vehicle's omega_min/omega_max, or use a milder attitude",
        eta[0],
        eta[1],
        eta[2],
        rad_s_to_rpm(lo.sqrt()),
        rad_s_to_rpm(hi.max(0.0).sqrt()),
        bad.join(", ")
    ))
}

/// A warning when the actuators sat at a bound in more than half of the control steps (at
/// least 10): the optimal laws' guarantees do not cover saturated intervals, and a run that
/// saturates this much chatters, limit-cycles or cannot reach its target within the limits.
pub fn saturation_warning(out: &SimOutcome) -> Option<String> {
    let (sat, all) = (out.saturated_steps, out.control_steps);
    (sat >= 10 && 2 * sat > all).then(|| {
        format!(
            "inputs at their limits in {sat} of {all} control steps: the law is not optimal \
             (nor proven stable) while saturated; check controller.input_limits against the \
             torques the move needs, or soften the weights"
        )
    })
}

/// |λ|·h beyond which a held (ZOH) continuous-time law is reported as too fast for its period:
/// a gain k on an integrator held for h gives x⁺ = (1 − k h) x, unstable for k h > 2.
pub const POLE_HOLD_LIMIT: f64 = 2.0;

/// Sampled-loop spectral radius at or beyond which the hold is reported (no margin: ρ < 1 is
/// a stable held loop; slow modes sit at ρ = e^{−|λ|h} just below 1 and must not be flagged).
pub const SAMPLED_RADIUS_LIMIT: f64 = 1.0;

/// The warning for a law too fast for its hold or step, if any:
/// - sampled control (`radius` known): when the sampled closed loop's spectral radius is
///   ≥ [`SAMPLED_RADIUS_LIMIT`] (a fast but passive damping mode under a slow law does not
///   count; `pole_hold_product` is still reported in the summary);
/// - continuous control under RK4: when |λ_fastest|·step > [`POLE_HOLD_LIMIT`] (the law is
///   evaluated at every RK4 stage, so its pole meets RK4's stability limit).
pub fn pole_hold_warning(s: &SimSettings, out: &SimOutcome, radius: Option<f64>) -> Option<String> {
    let r = out.pole_hold_product;
    if let Some(rho) = radius {
        if rho.is_nan() || rho < SAMPLED_RADIUS_LIMIT {
            return None;
        }
        return Some(format!(
            "the closed loop sampled under the zero-order hold at sim.control_period {:e} s has \
             spectral radius {rho:.4} >= {SAMPLED_RADIUS_LIMIT} (fastest closed-loop pole \
             {:.4e} rad/s): the held law chatters at the input bounds or diverges; shorten the \
             period, soften the law (larger R, smaller velocity weights or kd), or use a \
             discrete controller (dlqr, dsdre)",
            s.resolved_control_period(),
            out.fastest_pole
        ));
    }
    if s.resolved_control_period() > 0.0 || out.integrator != IntegratorKind::Rk4 {
        return None;
    }
    if r.is_nan() || r <= POLE_HOLD_LIMIT {
        return None;
    }
    Some(format!(
        "fastest closed-loop pole {:.4e} rad/s x RK4 step (sim.step) {:e} s = {r:.3} > \
         {POLE_HOLD_LIMIT}: the integrated law is unstable; shorten the step below {:.3e} s, \
         soften the law (larger R, smaller velocity weights or kd), or use a discrete controller \
         (dlqr, dsdre)",
        out.fastest_pole,
        s.step,
        POLE_HOLD_LIMIT / out.fastest_pole.max(f64::MIN_POSITIVE)
    ))
}
