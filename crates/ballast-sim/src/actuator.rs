//! The actuators: between the controller's output u and the integrated truth. The
//! [`Actuator`] contract: `latch(t, x, u)` holds a command (returns the channels at a bound),
//! `dynamics(x)` integrates under the held command, `applied()` is the input actually acting
//! (after saturation, allocation, delay). Implementations here:
//! - [`Saturation`]: u clamped to [lo, hi] per input, applied to the controller's own plant
//!   (arms);
//! - [`RotorActuator`] (multirotor): u = [F_B; τ_η] allocated once per control update (mixer
//!   with saturation, eq. 43), the rotor speeds ω held (zero-order hold), the rigid body flown
//!   under M_X ω² (or, with `plant.dynamics = "hover"`, the hover/SDC model of eq. 38 under the
//!   held u);
//! - [`AerialActuator`] (multibody vehicle): the wrench part allocated like the rotor actuator,
//!   the joint torques clipped at the URDF effort limits and held, the articulated-body dynamics
//!   flown under M_X ω² and the held joint torques.
//!
//! Record columns of the rotor actuators: `rotor1_rpm` … `rotorN_rpm` (rpm, 1-based), then
//! `negative_omega_sq` (rotors whose latest unconstrained allocation asked for ω² < 0).
//! The arm truth's actuator (gain, delay, friction) is `crate::truth`'s.

use crate::SimError;
use ballast_control::Plant;
use ballast_multirotor::model::State;
use ballast_multirotor::{rad_s_to_rpm, ActuatedVehicle, AerialManipulator};
use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use serde::Serialize;

/// Between the controller's output `u` and the plant: input saturation, a mixer, anything held
/// over a control period. `latch` is called when the controller output changes; `dynamics` then
/// integrates with the latched command.
pub trait Actuator {
    /// Latch the command for controller output `u` at `(t, x)`; returns how many actuator channels
    /// are at a bound (0: none saturated).
    fn latch(&mut self, t: f64, x: &DVector<f64>, u: &DVector<f64>) -> Result<usize, SimError>;
    /// `ẋ = f(x, latched command)` at simulation time `t` (s; stamped on the errors).
    fn dynamics(
        &mut self,
        t: f64,
        plant: &mut dyn Plant,
        x: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), SimError>;
    /// The applied input in controller coordinates after saturation/allocation (for recording).
    fn applied(&self) -> &DVector<f64>;
    /// True when the actuator holds its own command over a control period (e.g. rotor speeds),
    /// so the controller's `held_output` (continuous g(q(t)) after the hold) is not consulted.
    fn holds_commands(&self) -> bool {
        false
    }
    /// The stiff part of ∂ẋ/∂x with the latched command held (for the implicit integrator):
    /// writes it into `jac` and returns Ok(true), or Ok(false) when there is none (the
    /// simulation then differences [`Actuator::dynamics`]). `t`: as for `dynamics`.
    /// Default: Ok(false).
    fn jacobian(
        &mut self,
        _t: f64,
        _plant: &mut dyn Plant,
        _x: &DVector<f64>,
        _jac: &mut DMatrix<f64>,
    ) -> Result<bool, SimError> {
        Ok(false)
    }
    /// The rotor facts of the run so far, for the summary: rotor actuators only (`None`
    /// otherwise). `hover_rpm`: the level-hover speed of the plant's parameters, rpm.
    fn rotor_summary(&self, _hover_rpm: f64) -> Option<RotorSummary> {
        None
    }
    /// Names of extra recorded channels (e.g. rotor speeds in rpm).
    fn extra_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// Values of the extra channels for the latched command (`out.len() == extra_names().len()`).
    fn extras(&self, _out: &mut [f64]) {}
}

/// Rotor facts of a multirotor run.
#[derive(Debug, Clone, Serialize)]
pub struct RotorSummary {
    /// Smallest commanded rotor speed after saturation, over all rotors and control steps, rpm.
    pub rotor_rpm_min: Option<f64>,
    /// Largest, rpm.
    pub rotor_rpm_max: Option<f64>,
    /// Level-hover speed from the parameters, rpm.
    pub hover_rpm: f64,
    /// The six speeds at the end, rpm.
    pub final_rotor_rpm: Vec<f64>,
    /// Time of the first control step that asked for a negative ω², s.
    pub first_negative_omega_sq_s: Option<f64>,
    /// Rotors (1-based) with negative ω² at that time.
    pub first_negative_rotors: Vec<usize>,
    /// Control steps with a negative ω² somewhere.
    pub negative_omega_sq_steps: usize,
}

/// Clamps the controller output to per-input bounds and applies it to `Plant::dynamics` (arms and
/// any plant without a mixer).
#[derive(Debug, Clone)]
pub struct Saturation {
    lo: DVector<f64>,
    hi: DVector<f64>,
    u: DVector<f64>,
}

impl Saturation {
    /// Bounds `lo ≤ u ≤ hi` (use ±∞ for none).
    pub fn new(lo: DVector<f64>, hi: DVector<f64>) -> Self {
        let u = DVector::zeros(lo.len());
        Saturation { lo, hi, u }
    }

    /// No bounds for `m` inputs.
    pub fn unbounded(m: usize) -> Self {
        Self::new(
            DVector::from_element(m, f64::NEG_INFINITY),
            DVector::from_element(m, f64::INFINITY),
        )
    }
}

impl Actuator for Saturation {
    fn latch(&mut self, _t: f64, _x: &DVector<f64>, u: &DVector<f64>) -> Result<usize, SimError> {
        let mut n = 0;
        for i in 0..u.len() {
            let v = u[i].clamp(self.lo[i], self.hi[i]);
            // At a bound counts as saturated (also when the controller clipped already).
            if v >= self.hi[i] || v <= self.lo[i] {
                n += 1;
            }
            self.u[i] = v;
        }
        Ok(n)
    }

    fn dynamics(
        &mut self,
        t: f64,
        plant: &mut dyn Plant,
        x: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), SimError> {
        plant
            .dynamics(x, &self.u, xdot)
            .map_err(|e| SimError::Control {
                time: t,
                source: Box::new(e),
            })
    }

    fn applied(&self) -> &DVector<f64> {
        &self.u
    }

    fn jacobian(
        &mut self,
        t: f64,
        plant: &mut dyn Plant,
        x: &DVector<f64>,
        jac: &mut DMatrix<f64>,
    ) -> Result<bool, SimError> {
        plant
            .stiff_jacobian(x, &self.u, jac)
            .map_err(|e| SimError::Control {
                time: t,
                source: Box::new(e),
            })
    }
}

/// Rotor-speed actuator of a multirotor: at each control update the controller's u = [F_B; τ_η]
/// is allocated once (mixer with saturation) and the rotor speeds are held until the next update
/// (zero-order hold on ω); between updates the full rigid-body model flies under M_X ω².
/// With [`RotorActuator::hover_truth`] the hover/SDC model (eq. 38) flies the held command u
/// instead, and the rotor speeds are only computed and reported (the paper's simulation).
pub struct RotorActuator {
    vehicle: ActuatedVehicle,
    /// `[truth]`: the vehicle the integrator flies and the per-rotor efficiency (the mixer
    /// allocates with `vehicle`).
    truth: Option<(ActuatedVehicle, Vec<f64>)>,
    omega_sq_eff: Vec<f64>,
    hover_truth: bool,
    u_held: Vector6<f64>,
    omega_sq: Vec<f64>,
    rpm: Vec<f64>,
    applied: DVector<f64>,
    xs: State,
    xd: State,
    neg: usize,
    /// First time a negative unconstrained ω² was asked for, s.
    pub first_negative_time: Option<f64>,
    /// Rotors (1-based) with negative ω² at that first time.
    pub first_negative_rotors: Vec<usize>,
    /// Control updates with at least one negative ω².
    pub negative_steps: usize,
    /// Smallest / largest commanded rotor speed after saturation over all updates, rpm.
    pub rpm_range: (f64, f64),
}

impl RotorActuator {
    /// Wrap a vehicle.
    pub fn new(vehicle: ActuatedVehicle) -> Self {
        let n = vehicle.mixer().rotor_count();
        RotorActuator {
            vehicle,
            truth: None,
            omega_sq_eff: vec![0.0; n],
            hover_truth: false,
            u_held: Vector6::zeros(),
            omega_sq: vec![0.0; n],
            rpm: vec![0.0; n],
            applied: DVector::zeros(6),
            xs: State::zeros(),
            xd: State::zeros(),
            neg: 0,
            first_negative_time: None,
            first_negative_rotors: Vec::new(),
            negative_steps: 0,
            rpm_range: (f64::INFINITY, f64::NEG_INFINITY),
        }
    }

    /// Fly the hover model under the held command u instead of the rigid body under the rotor
    /// speeds (`plant.dynamics = "hover"`): applied input = commanded, rotors reported only.
    pub fn hover_truth(mut self) -> Self {
        self.hover_truth = true;
        self
    }

    /// Fly `truth` (its mass, inertia, rotor constants) with the rotor wrench columns scaled by
    /// `efficiency` (one per rotor), while allocating with the nominal vehicle.
    pub fn with_truth(mut self, truth: (ActuatedVehicle, Vec<f64>)) -> Self {
        self.truth = Some(truth);
        self
    }

    /// Rotor speeds of the latched command, rpm.
    pub fn rpm(&self) -> &[f64] {
        &self.rpm
    }
}

/// The per-rotor record columns of a rotor actuator: `rotor1_rpm` … `rotorN_rpm` (1-based, as
/// the paper numbers rotors), then `negative_omega_sq`.
pub(crate) fn rotor_extra_names(rotors: usize) -> Vec<String> {
    let mut v: Vec<String> = (1..=rotors).map(|i| format!("rotor{i}_rpm")).collect();
    v.push("negative_omega_sq".into());
    v
}

/// Writes the values of [`rotor_extra_names`]' columns: the applied rotor speeds (rpm) and the
/// number of rotors whose latest allocation asked for ω² < 0.
pub(crate) fn write_rotor_extras(rpm: &[f64], negative_omega_sq: usize, out: &mut [f64]) {
    out[..rpm.len()].copy_from_slice(rpm);
    out[rpm.len()] = negative_omega_sq as f64;
}

impl Actuator for RotorActuator {
    fn latch(&mut self, t: f64, x: &DVector<f64>, u: &DVector<f64>) -> Result<usize, SimError> {
        self.xs.copy_from_slice(x.as_slice());
        let u6 = Vector6::from_column_slice(u.as_slice());
        self.u_held = u6;
        let rep = self.vehicle.allocate(&self.xs, &u6)?;
        for i in 0..self.omega_sq.len() {
            self.omega_sq[i] = rep.omega_sq[i];
            self.rpm[i] = rad_s_to_rpm(rep.omega[i]);
            self.rpm_range.0 = self.rpm_range.0.min(self.rpm[i]);
            self.rpm_range.1 = self.rpm_range.1.max(self.rpm[i]);
        }
        self.neg = rep.negative_count;
        if rep.negative_count > 0 {
            self.negative_steps += 1;
            if self.first_negative_time.is_none() {
                self.first_negative_time = Some(t);
                self.first_negative_rotors = rep.negative_rotors().map(|i| i + 1).collect();
            }
        }
        // Applied input in controller coordinates: F_B as achieved, τ_η = Wᵀ τ_B.
        let a = rep.achieved;
        let w = ballast_multirotor::kinematics::w_matrix(x[3], x[4]);
        let tau = w.transpose() * Vector3::new(a[3], a[4], a[5]);
        let sat = rep.saturated_count;
        if self.hover_truth {
            self.applied.copy_from(u);
        } else {
            self.applied
                .copy_from_slice(&[a[0], a[1], a[2], tau.x, tau.y, tau.z]);
        }
        Ok(sat)
    }

    fn dynamics(
        &mut self,
        _t: f64,
        _plant: &mut dyn Plant,
        x: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), SimError> {
        self.xs.copy_from_slice(x.as_slice());
        let r = match (&self.truth, self.hover_truth) {
            (None, true) => {
                self.vehicle
                    .hover_model()
                    .derivative(&self.xs, &self.u_held, &mut self.xd)
            }
            (None, false) => {
                self.vehicle
                    .dynamics_with_rotor_speeds(&self.xs, &self.omega_sq, &mut self.xd)
            }
            (Some((t, _)), true) => {
                t.hover_model()
                    .derivative(&self.xs, &self.u_held, &mut self.xd)
            }
            (Some((t, eff)), false) => {
                for (i, e) in eff.iter().enumerate() {
                    self.omega_sq_eff[i] = self.omega_sq[i] * e;
                }
                t.dynamics_with_rotor_speeds(&self.xs, &self.omega_sq_eff, &mut self.xd)
            }
        };
        r?;
        xdot.copy_from_slice(self.xd.as_slice());
        Ok(())
    }

    fn applied(&self) -> &DVector<f64> {
        &self.applied
    }

    fn holds_commands(&self) -> bool {
        true
    }

    fn extra_names(&self) -> Vec<String> {
        rotor_extra_names(self.rpm.len())
    }

    fn extras(&self, out: &mut [f64]) {
        write_rotor_extras(&self.rpm, self.neg, out);
    }

    fn rotor_summary(&self, hover_rpm: f64) -> Option<RotorSummary> {
        let ok = self.rpm_range.0.is_finite();
        Some(RotorSummary {
            rotor_rpm_min: ok.then_some(self.rpm_range.0),
            rotor_rpm_max: ok.then_some(self.rpm_range.1),
            hover_rpm,
            final_rotor_rpm: self.rpm.clone(),
            first_negative_omega_sq_s: self.first_negative_time,
            first_negative_rotors: self.first_negative_rotors.clone(),
            negative_omega_sq_steps: self.negative_steps,
        })
    }
}

/// Rotor speeds and joint torques held over a control period (module docs).
pub struct AerialActuator {
    plant: AerialManipulator,
    omega_sq: Vec<f64>,
    tau_j: Vec<f64>,
    rpm: Vec<f64>,
    applied: DVector<f64>,
    neg: usize,
    /// First time a negative unconstrained ω² was asked for, s.
    pub first_negative_time: Option<f64>,
    /// Rotors (1-based) with negative ω² at that first time.
    pub first_negative_rotors: Vec<usize>,
    /// Control updates with at least one negative ω².
    pub negative_steps: usize,
    /// Control updates with at least one joint torque at its effort limit.
    pub joint_saturated_steps: usize,
    /// Smallest / largest commanded rotor speed after saturation over all updates, rpm.
    pub rpm_range: (f64, f64),
}

impl AerialActuator {
    /// Wrap the truth plant.
    pub fn new(plant: AerialManipulator) -> Self {
        let n = plant.mixer().rotor_count();
        let nj = plant.joint_count();
        AerialActuator {
            omega_sq: vec![0.0; n],
            tau_j: vec![0.0; nj],
            rpm: vec![0.0; n],
            applied: DVector::zeros(6 + nj),
            neg: 0,
            first_negative_time: None,
            first_negative_rotors: Vec::new(),
            negative_steps: 0,
            joint_saturated_steps: 0,
            rpm_range: (f64::INFINITY, f64::NEG_INFINITY),
            plant,
        }
    }

    /// Rotor speeds of the latched command, rpm.
    pub fn rpm(&self) -> &[f64] {
        &self.rpm
    }
}

/// The aerial plant's error at simulation time `t`.
fn ctl(t: f64) -> impl FnOnce(ballast_control::ControlError) -> SimError {
    move |e| SimError::Control {
        time: t,
        source: Box::new(e),
    }
}

impl Actuator for AerialActuator {
    fn latch(&mut self, t: f64, x: &DVector<f64>, u: &DVector<f64>) -> Result<usize, SimError> {
        let rep = self.plant.allocate(x, u).map_err(ctl(t))?;
        for i in 0..self.omega_sq.len() {
            self.omega_sq[i] = rep.omega_sq[i];
            self.rpm[i] = rad_s_to_rpm(rep.omega[i]);
            self.rpm_range.0 = self.rpm_range.0.min(self.rpm[i]);
            self.rpm_range.1 = self.rpm_range.1.max(self.rpm[i]);
        }
        self.neg = rep.negative_count;
        if rep.negative_count > 0 {
            self.negative_steps += 1;
            if self.first_negative_time.is_none() {
                self.first_negative_time = Some(t);
                self.first_negative_rotors = rep.negative_rotors().map(|i| i + 1).collect();
            }
        }
        let a = rep.achieved;
        let mut sat = rep.saturated_count;
        // Applied input in controller coordinates: F_B as achieved, τ_η = Wᵀ τ_B, clipped τ_j.
        let w = ballast_multirotor::kinematics::w_matrix(x[3], x[4]);
        let tau = w.transpose() * Vector3::new(a[3], a[4], a[5]);
        for k in 0..3 {
            self.applied[k] = a[k];
            self.applied[3 + k] = tau[k];
        }
        let (lo, hi) = self.plant.joint_effort_limits();
        let mut jsat = 0;
        for j in 0..self.tau_j.len() {
            let c = u[6 + j].clamp(lo[j], hi[j]);
            jsat += usize::from(c != u[6 + j]);
            self.tau_j[j] = c;
            self.applied[6 + j] = c;
        }
        if jsat > 0 {
            self.joint_saturated_steps += 1;
        }
        sat += jsat;
        Ok(sat)
    }

    fn dynamics(
        &mut self,
        t: f64,
        _plant: &mut dyn Plant,
        x: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), SimError> {
        self.plant
            .dynamics_with_rotor_speeds(x, &self.omega_sq, &self.tau_j, xdot)
            .map_err(ctl(t))
    }

    fn applied(&self) -> &DVector<f64> {
        &self.applied
    }

    fn holds_commands(&self) -> bool {
        true
    }

    fn extra_names(&self) -> Vec<String> {
        rotor_extra_names(self.rpm.len())
    }

    fn extras(&self, out: &mut [f64]) {
        write_rotor_extras(&self.rpm, self.neg, out);
    }

    fn rotor_summary(&self, hover_rpm: f64) -> Option<RotorSummary> {
        let ok = self.rpm_range.0.is_finite();
        Some(RotorSummary {
            rotor_rpm_min: ok.then_some(self.rpm_range.0),
            rotor_rpm_max: ok.then_some(self.rpm_range.1),
            hover_rpm,
            final_rotor_rpm: self.rpm.clone(),
            first_negative_omega_sq_s: self.first_negative_time,
            first_negative_rotors: self.first_negative_rotors.clone(),
            negative_omega_sq_steps: self.negative_steps,
        })
    }
}
