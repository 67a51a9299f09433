//! The closed-loop simulation: controller → actuator (saturation, mixer, held commands) → plant,
//! integrated with RK4, Dormand–Prince or the implicit ROS2, recorded at a chosen rate.
//!
//! Integrators (`SimSettings::integrator`): `Rk4` (fixed step), `Dopri5` (adaptive),
//! `Implicit` (fixed-step linearly implicit ROS2, order 2, L-stable; its matrix J is the
//! plant's [`Plant::stiff_jacobian`] with the input held — for arms the joint damping — or,
//! when the plant offers none, forward differences of the plant dynamics with the input held;
//! the control law itself is never differenced, under continuous control it stays explicit),
//! and `Auto`, resolved once before the run by [`resolve_integrator`]: RK4 when every
//! eigenvalue λ of J at x0 has |R_RK4(1.25·hλ)| ≤ 1 (inside RK4's stability region with a
//! 25 % margin for the configuration dependence of M(q)), else `Implicit`.
//!
//! Timing model:
//! - **sampled control** (period `Ts > 0`, or the controller's own `sample_time()`): at
//!   `t_k = k Ts` the law is evaluated at `x(t_k)`, the actuator latches its command (zero-order
//!   hold: arm torques, or the hexacopter's rotor speeds), and the plant is integrated over
//!   `[t_k, t_{k+1}]` with that command held; RK4 steps are shortened so that they land on every
//!   sample instant;
//! - **continuous control** (`control_period = 0`): the law is evaluated and latched at every
//!   integrator stage, so the closed loop `ẋ = f(x, κ(t, x))` is integrated as one ODE.
//!
//! After every accepted step the state is checked: a non-finite component, or one beyond
//! `divergence_limit`, ends the run with [`SimError::Diverged`] at that time. The outcome keeps
//! what was recorded up to the failure.

use crate::ode::{
    forward_difference_jacobian, rk4_amplification, Dopri5, Dopri5Options, OdeSystem, Rk4, Ros2,
};
use crate::record::Recorder;
use crate::scenario::IntegratorKind;
use crate::SimError;
use ballast_control::{Controller, Diagnostics, Plant};
use nalgebra::{DMatrix, DVector};

pub use crate::actuator::{Actuator, Saturation};
pub use crate::scenario::SimSettings;

/// What a run produced (also when it failed part-way).
#[derive(Debug)]
pub struct SimOutcome {
    /// Recorded samples: `t`, states, applied inputs, `u_cmd_*` commanded inputs, `V`,
    /// `riccati_residual`, `saturated`, `fastest_pole`, then the actuator's extras.
    pub record: Recorder,
    /// State at the end (or at the failure).
    pub final_x: DVector<f64>,
    /// Time reached, s.
    pub final_t: f64,
    /// Applied input at the end.
    pub final_u: DVector<f64>,
    /// Control updates performed.
    pub control_steps: usize,
    /// Control updates with at least one actuator channel at a bound.
    pub saturated_steps: usize,
    /// max over the run of |u_i| (applied), per input.
    pub peak_input: DVector<f64>,
    /// Largest `fastest_closed_loop_pole` reported by the controller over the updates that are
    /// applied for a non-zero time (the update at t = duration is excluded: a finite-horizon gain
    /// there is K = F, whose pole is never flown), rad/s.
    pub fastest_pole: f64,
    /// Largest product |λ|·h over the applied updates of a continuous-time law, where h is the
    /// hold (control period) under sampled control, or the RK4 step under continuous control;
    /// 0 for discrete controllers (designed for their sample time) and for continuous control
    /// with dopri5 (adaptive). Beyond ~2 the held or integrated loop is unstable or chatters
    /// between the input bounds (a continuous gain k on an integrator held for h is unstable
    /// when k·h > 2; explicit RK4's real-axis limit is 2.785).
    pub pole_hold_product: f64,
    /// Controller updates where the gain was held after a failed solve.
    pub held_gain_steps: usize,
    /// Control updates whose Riccati solution came from the warm-started path
    /// (`Diagnostics::riccati_warm == Some(true)`); `None` when the controller reports no warm
    /// start (every kind but the SDRE).
    pub riccati_warm_steps: Option<usize>,
    /// Control updates whose Riccati solution came from a cold solve, including the fallbacks
    /// inside a warm-started solve and the first update; `None` as for `riccati_warm_steps`.
    pub riccati_cold_steps: Option<usize>,
    /// The integrator used (`Auto` resolved).
    pub integrator: IntegratorKind,
    /// The failure that ended the run early, if any.
    pub failure: Option<SimError>,
}

/// State names for recording: `q0.. qd0..` for mechanical plants or `x0..`.
pub fn default_state_names(n: usize) -> Vec<String> {
    (0..n).map(|i| format!("x{i}")).collect()
}

struct Loop<'a> {
    plant: &'a mut dyn Plant,
    ctrl: &'a mut dyn Controller,
    act: &'a mut dyn Actuator,
    u: DVector<f64>,
    continuous: bool,
    /// Sampled controller whose `held_output` is consulted between samples.
    held_output: bool,
    // last diagnostics (copied scalars)
    v: f64,
    residual: f64,
    pole: f64,
    held: bool,
    sat: usize,
    // updates whose Riccati solution was warm / cold (`Diagnostics::riccati_warm`)
    riccati_warm: usize,
    riccati_cold: usize,
    // forward-difference buffers of the implicit integrator's J (allocated once)
    fd_x: DVector<f64>,
    fd_f0: DVector<f64>,
    fd_f1: DVector<f64>,
}

impl Loop<'_> {
    fn update(&mut self, t: f64, x: &DVector<f64>) -> Result<(), SimError> {
        let d: &Diagnostics = self
            .ctrl
            .control(t, x, self.plant, &mut self.u)
            .map_err(|e| SimError::Control {
                time: t,
                source: Box::new(e),
            })?;
        self.v = d.v;
        self.residual = d.riccati_residual;
        self.pole = d.fastest_closed_loop_pole;
        self.held = d.held_gain;
        match d.riccati_warm {
            Some(true) => self.riccati_warm += 1,
            Some(false) => self.riccati_cold += 1,
            None => {}
        }
        self.sat = self.act.latch(t, x, &self.u)?;
        Ok(())
    }
}

impl OdeSystem for Loop<'_> {
    fn rhs(&mut self, t: f64, x: &DVector<f64>, xdot: &mut DVector<f64>) -> Result<(), SimError> {
        if self.continuous {
            self.update(t, x)?;
        } else if self.held_output {
            let changed = self
                .ctrl
                .held_output(t, x, self.plant, &mut self.u)
                .map_err(|e| SimError::Control {
                    time: t,
                    source: Box::new(e),
                })?;
            if changed {
                self.sat = self.act.latch(t, x, &self.u)?;
            }
        }
        self.act.dynamics(t, self.plant, x, xdot)
    }

    fn jacobian(
        &mut self,
        t: f64,
        x: &DVector<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Result<bool, SimError> {
        if self.act.jacobian(t, self.plant, x, jac)? {
            return Ok(true);
        }
        // Forward differences of the plant with the latched command (the law is not
        // differenced), δ_j = √ε · max(|x_j|, 1).
        self.act.dynamics(t, self.plant, x, &mut self.fd_f0)?;
        let (act, plant) = (&mut *self.act, &mut *self.plant);
        forward_difference_jacobian(
            |y, fy| act.dynamics(t, plant, y, fy),
            x,
            &self.fd_f0,
            &mut self.fd_x,
            &mut self.fd_f1,
            jac,
        )?;
        Ok(true)
    }
}

/// Safety factor of [`resolve_integrator`]: RK4 is chosen only when 1.25·hλ is still inside
/// its stability region for every eigenvalue λ of the stiff Jacobian at x0.
pub const AUTO_MARGIN: f64 = 1.25;

/// Resolves `IntegratorKind::Auto` for a run from `x0` with the actuator's latched command:
/// `Rk4` when every eigenvalue λ of the stiff Jacobian J (as the implicit integrator uses it)
/// satisfies |R_RK4(AUTO_MARGIN·hλ)| ≤ 1 + 1e-12 (the zero eigenvalues of positions give
/// |R| = 1), else `Implicit`. Other kinds are returned unchanged. Also returns the largest
/// |λ| of J (rad/s). Allocates (an eigenvalue solve): call once before a run.
pub fn resolve_integrator(
    plant: &mut dyn Plant,
    act: &mut dyn Actuator,
    x0: &DVector<f64>,
    settings: &SimSettings,
) -> Result<(IntegratorKind, f64), SimError> {
    let n = x0.len();
    let mut jac = DMatrix::zeros(n, n);
    if !act.jacobian(0.0, plant, x0, &mut jac)? {
        let (mut f0, mut f1, mut xp) = (DVector::zeros(n), DVector::zeros(n), x0.clone());
        act.dynamics(0.0, plant, x0, &mut f0)?;
        forward_difference_jacobian(
            |y, fy| act.dynamics(0.0, plant, y, fy),
            x0,
            &f0,
            &mut xp,
            &mut f1,
            &mut jac,
        )?;
    }
    if jac.iter().any(|v| !v.is_finite()) {
        return Ok((
            match settings.integrator {
                IntegratorKind::Auto => IntegratorKind::Implicit,
                k => k,
            },
            f64::INFINITY,
        ));
    }
    let eig = jac.complex_eigenvalues();
    let fastest = eig.iter().fold(0.0f64, |a, l| a.max(l.norm()));
    let h = settings.step * AUTO_MARGIN;
    let inside = eig.iter().all(|l| rk4_amplification(l * h) <= 1.0 + 1e-12);
    let kind = match settings.integrator {
        IntegratorKind::Auto if inside => IntegratorKind::Rk4,
        IntegratorKind::Auto => IntegratorKind::Implicit,
        k => k,
    };
    Ok((kind, fastest))
}

fn check_state(t: f64, x: &DVector<f64>, limit: f64, names: &[String]) -> Result<(), SimError> {
    for (i, v) in x.iter().enumerate() {
        if !v.is_finite() || v.abs() > limit {
            return Err(SimError::Diverged {
                time: t,
                index: i,
                name: names.get(i).cloned().unwrap_or_else(|| format!("x{i}")),
                value: *v,
                reason: if v.is_finite() {
                    format!("exceeds divergence_limit {limit:e}")
                } else {
                    "non-finite".into()
                },
            });
        }
    }
    Ok(())
}

/// Runs the closed loop from `x0` over `[0, settings.duration]`.
///
/// `state_names` label the state columns (and divergence errors); the inputs are `u0..`.
/// Errors in the settings are returned as `Err`; failures during the run end it and are
/// reported in [`SimOutcome::failure`] with everything recorded up to then.
pub fn simulate(
    plant: &mut dyn Plant,
    ctrl: &mut dyn Controller,
    act: &mut dyn Actuator,
    x0: &DVector<f64>,
    state_names: &[String],
    settings: &SimSettings,
) -> Result<SimOutcome, SimError> {
    let n = plant.state_dim();
    let m = plant.input_dim();
    if x0.len() != n {
        return Err(SimError::InvalidSettings {
            key: "x0",
            reason: format!("expected {n} states, got {}", x0.len()),
        });
    }
    let s = settings;
    let (control_period, record_period) = (s.resolved_control_period(), s.resolved_record_period());
    if !(s.duration > 0.0 && s.step > 0.0 && record_period > 0.0) || control_period < 0.0 {
        return Err(SimError::InvalidSettings {
            key: "sim",
            reason: format!(
                "need duration, step, record_period > 0 and control_period >= 0, got {s:?}"
            ),
        });
    }
    let period = ctrl.sample_time().unwrap_or(control_period);
    let continuous = period == 0.0;
    let extras = act.extra_names();
    let mut names = vec!["t".to_string()];
    names.extend(state_names.iter().cloned());
    names.extend((0..m).map(|i| format!("u{i}")));
    names.extend((0..m).map(|i| format!("u_cmd{i}")));
    for k in ["V", "riccati_residual", "saturated", "fastest_pole"] {
        names.push(k.into());
    }
    names.extend(extras.iter().cloned());
    let rows = (s.duration / record_period).ceil() as usize + 2;
    let mut rec = Recorder::new(names, rows);
    let mut row = vec![0.0; rec.width()];

    let ctrl_is_discrete = ctrl.sample_time().is_some();
    let held_output = ctrl_is_discrete && !act.holds_commands();
    ctrl.reset();
    let mut lp = Loop {
        plant,
        ctrl,
        act,
        u: DVector::zeros(m),
        continuous,
        held_output: false,
        v: f64::NAN,
        residual: f64::NAN,
        pole: f64::NAN,
        held: false,
        riccati_warm: 0,
        riccati_cold: 0,
        sat: 0,
        fd_x: DVector::zeros(n),
        fd_f0: DVector::zeros(n),
        fd_f1: DVector::zeros(n),
    };
    lp.held_output = held_output;
    let integrator = match s.integrator {
        IntegratorKind::Auto => resolve_integrator(lp.plant, lp.act, x0, s)?.0,
        k => k,
    };
    let mut ros2 = Ros2::new(if integrator == IntegratorKind::Implicit {
        n
    } else {
        0
    });
    let mut x = x0.clone();
    let mut t = 0.0;
    let mut rk4 = Rk4::new(n);
    let mut dp = Dopri5::new(
        n,
        Dopri5Options {
            rtol: s.rtol,
            atol: s.atol,
            h_max: s.step.max(1e-9) * 100.0,
            ..Default::default()
        },
    );
    let mut peak = DVector::zeros(m);
    let mut fastest = 0.0f64;
    let mut pole_hold = 0.0f64;
    // The interval a continuous-time law's output is held (sampled) or integrated over (RK4).
    let hold = match (ctrl_is_discrete, continuous, integrator) {
        (true, _, _) => 0.0,
        (false, false, _) => period,
        (false, true, IntegratorKind::Dopri5) => 0.0,
        (false, true, _) => s.step,
    };
    let (mut control_steps, mut saturated_steps, mut held_steps) = (0usize, 0usize, 0usize);
    let eps = 1e-9 * s.step.min(if continuous { s.step } else { period });
    // Segment boundaries: sample instants (sampled control) and record instants.
    let (mut ks, mut kr) = (0usize, 0usize);

    let record = |lp: &Loop, t: f64, x: &DVector<f64>, rec: &mut Recorder, row: &mut [f64]| {
        row[0] = t;
        let mut j = 1;
        for v in x.iter() {
            row[j] = *v;
            j += 1;
        }
        for v in lp.act.applied().iter() {
            row[j] = *v;
            j += 1;
        }
        for v in lp.u.iter() {
            row[j] = *v;
            j += 1;
        }
        row[j] = lp.v;
        row[j + 1] = lp.residual;
        row[j + 2] = lp.sat as f64;
        row[j + 3] = lp.pole;
        j += 4;
        lp.act.extras(&mut row[j..]);
        rec.push_row(row);
    };

    let failure = 'run: {
        loop {
            // Control update at sample instants (sampled control) or at every boundary
            // (continuous control, so that the recorded diagnostics belong to (t, x)).
            let at_sample = continuous || t + eps >= ks as f64 * period;
            if at_sample {
                if let Err(e) = lp.update(t, &x) {
                    break 'run Some(e);
                }
                if !continuous {
                    ks += 1;
                    control_steps += 1;
                    if lp.sat > 0 {
                        saturated_steps += 1;
                    }
                    if lp.held {
                        held_steps += 1;
                    }
                }
                if lp.pole.is_finite() && t < s.duration - eps {
                    fastest = fastest.max(lp.pole);
                    pole_hold = pole_hold.max(lp.pole * hold);
                }
            }
            for (p, v) in peak.iter_mut().zip(lp.act.applied().iter()) {
                *p = f64::max(*p, v.abs());
            }
            if t + eps >= kr as f64 * record_period {
                record(&lp, t, &x, &mut rec, &mut row);
                kr += 1;
            }
            if t >= s.duration - eps {
                break 'run None;
            }
            let next_s = if continuous {
                f64::INFINITY
            } else {
                ks as f64 * period
            };
            let next_r = kr as f64 * record_period;
            let t_end = next_s.min(next_r).min(s.duration);
            let t_end = if s.duration - t_end < eps {
                s.duration
            } else {
                t_end
            };
            let res = match integrator {
                IntegratorKind::Rk4 | IntegratorKind::Implicit | IntegratorKind::Auto => {
                    let span = t_end - t;
                    let nsteps = ((span / s.step) - 1e-9).ceil().max(1.0) as usize;
                    let h = span / nsteps as f64;
                    let mut r = Ok(());
                    for i in 0..nsteps {
                        let ti = t + i as f64 * h;
                        r = if integrator == IntegratorKind::Implicit {
                            ros2.step(&mut lp, ti, &mut x, h)
                        } else {
                            rk4.step(&mut lp, ti, &mut x, h)
                        };
                        if r.is_err() {
                            break;
                        }
                        if continuous {
                            // Continuous control: one control step per integrator step.
                            control_steps += 1;
                            if lp.sat > 0 {
                                saturated_steps += 1;
                            }
                            if lp.held {
                                held_steps += 1;
                            }
                        }
                        if let Err(e) = check_state(ti + h, &x, s.divergence_limit, state_names) {
                            r = Err(e);
                            break;
                        }
                    }
                    r
                }
                IntegratorKind::Dopri5 => dp
                    .advance(&mut lp, t, t_end, &mut x, s.step)
                    .and_then(|_| check_state(t_end, &x, s.divergence_limit, state_names)),
            };
            if let Err(e) = res {
                if let SimError::Diverged { time, .. } = &e {
                    t = *time;
                }
                break 'run Some(e);
            }
            t = t_end;
        }
    };
    // Record the final state when the last row is not it.
    if rec.last().map(|r| (r[0] - t).abs() > eps).unwrap_or(true) && x.iter().all(|v| v.is_finite())
    {
        record(&lp, t, &x, &mut rec, &mut row);
    }
    let final_u = lp.act.applied().clone();
    Ok(SimOutcome {
        record: rec,
        final_x: x,
        final_t: t,
        final_u,
        control_steps,
        saturated_steps,
        peak_input: peak,
        fastest_pole: fastest,
        pole_hold_product: pole_hold,
        held_gain_steps: held_steps,
        riccati_warm_steps: (lp.riccati_warm + lp.riccati_cold > 0).then_some(lp.riccati_warm),
        riccati_cold_steps: (lp.riccati_warm + lp.riccati_cold > 0).then_some(lp.riccati_cold),
        integrator,
        failure,
    })
}
