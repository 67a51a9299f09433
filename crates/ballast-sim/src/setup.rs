//! From a [`Scenario`] to runnable pieces: plant, controller, actuator, initial and target state,
//! settings — and from a finished run to its [`RunSummary`].
//!
//! Composition only: the arm plant is `ballast_control::arm::ArmPlant`, the vehicle's SDC is
//! `ballast_multirotor::HoverModel`, rotor allocation is `ballast_multirotor::ActuatedVehicle`,
//! controllers are `ballast_control`'s; this module maps scenario keys onto their configs.

use crate::scenario::{
    check_joint_limits, check_len, ControllerKind, ControllerSpec, InputLimits, MatrixSpec,
    PlantSpec, Scenario, TargetSpec,
};
use crate::sim::{Actuator, Saturation, SimOutcome, SimSettings};
use crate::SimError;
use ballast_control::arm::ArmPlant;
use ballast_control::{
    AfterHorizon, CommonOptions, ComputedTorque, Controller, DiscreteSdre, DiscreteSdreConfig,
    Dlqr, DlqrConfig, FailurePolicy, GravityEvaluation, HorizonSpec, Lqr, LqrConfig, PdConfig,
    PdGravity, Plant, Saturation as CtlSaturation, Sddre, SddreConfig, SddreRoute, Sdre,
    SdreConfig,
};
use ballast_dynamics::{frame_placement, Data, FrameId, IkOptions, LoadOptions, Model};
use ballast_multirotor::model::State;
use ballast_multirotor::{
    rad_s_to_rpm, ActuatedVehicle, AllocationStrategy, HoverModel, MixerForceInput, VehicleParams,
};
use nalgebra::{DMatrix, DVector, Vector3, Vector6};
use serde::Serialize;
use std::sync::Arc;

pub use crate::warnings::{
    arm_warnings, hover_warning, pole_hold_warning, saturation_warning, POLE_HOLD_LIMIT,
    SAMPLED_RADIUS_LIMIT,
};

/// What kind of plant a run has, with what the summary needs.
pub enum PlantInfo {
    /// An arm.
    Arm {
        /// The model (shared).
        model: Arc<Model>,
        /// Tip frame.
        tip: FrameId,
        /// Tip frame name.
        tip_name: String,
        /// The point asked for in `target.tip_position`, if any.
        tip_target: Option<[f64; 3]>,
    },
    /// A multirotor.
    Vehicle {
        /// Parameters.
        params: VehicleParams,
        /// Level-hover rotor speed, rpm (unconstrained allocation of [0, 0, m g, 0, 0, 0]).
        hover_rpm: f64,
    },
    /// A multibody vehicle (airframe + arm on a floating base, `crate::aerial`).
    Aerial(Box<crate::aerial::AerialInfo>),
}

/// Everything a run needs.
pub struct Setup {
    /// Scenario name.
    pub name: String,
    /// The plant the controller sees.
    pub plant: Box<dyn Plant + Send>,
    /// The controller.
    pub controller: Box<dyn Controller + Send>,
    /// Between controller and truth.
    pub actuator: Box<dyn Actuator + Send>,
    /// Initial state.
    pub x0: DVector<f64>,
    /// Target state.
    pub x_des: DVector<f64>,
    /// State names.
    pub state_names: Vec<String>,
    /// Simulation settings.
    pub settings: SimSettings,
    /// Plant kind and details.
    pub info: PlantInfo,
    /// Loader warnings (URDF).
    pub warnings: Vec<String>,
    /// Arms: the rest offset predicted from the gravity mismatch at the target through the
    /// linearised loop (`crate::truth::predicted_offset`), rad.
    pub predicted_offset: Option<Vec<f64>>,
    /// Spectral radius of the closed loop sampled under the zero-order hold
    /// ([`sampled_loop_spectral_radius`]); `None` under continuous control.
    pub sampled_loop_spectral_radius: Option<f64>,
}

pub(crate) fn scen_err(file: &str, key: &str, reason: impl Into<String>) -> SimError {
    SimError::Scenario {
        file: file.into(),
        key: key.into(),
        reason: reason.into(),
    }
}

/// A controller construction error, under the scenario key of the refused field when there is
/// one (`InvalidConfig { field: "Q" }` → `controller.Q`, `points` → `controller.steps`,
/// `x_des` → `target.q`), else under `key`.
fn ctl_err(file: &str, key: &str, e: ballast_control::ControlError) -> SimError {
    let key = match &e {
        ballast_control::ControlError::InvalidConfig { field, .. } => match *field {
            "Q" => "controller.Q",
            "R" => "controller.R",
            "F" => "controller.F",
            "horizon" => "controller.horizon",
            "sample_time" => "controller.sample_time",
            "points" => "controller.steps",
            "kp/kd" => "controller.kp/kd",
            "x_des" => "target.q",
            "plant" => "controller.kind",
            _ => key,
        },
        _ => key,
    };
    // A dynamics failure while the controller is built (a massless link makes M(q) singular)
    // is the model's fault: blame the URDF, without the construction's `t = NaN`.
    if let ballast_control::ControlError::Dynamics { source, .. } = &e {
        return scen_err(
            file,
            "plant.urdf",
            format!("{source} (while building the controller at the target state)"),
        );
    }
    scen_err(file, key, e.to_string())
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

fn mr_err(e: ballast_multirotor::MultirotorError) -> SimError {
    SimError::Multirotor(e.to_string())
}

impl Actuator for RotorActuator {
    fn latch(&mut self, t: f64, x: &DVector<f64>, u: &DVector<f64>) -> Result<usize, SimError> {
        self.xs.copy_from_slice(x.as_slice());
        let u6 = Vector6::from_column_slice(u.as_slice());
        self.u_held = u6;
        let rep = self.vehicle.allocate(&self.xs, &u6).map_err(mr_err)?;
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
        r.map_err(mr_err)?;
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

    fn as_any(&self) -> Option<&dyn std::any::Any> {
        Some(self)
    }
}

fn mat(
    file: &str,
    key: &str,
    spec: Option<&MatrixSpec>,
    n: usize,
) -> Result<Option<DMatrix<f64>>, SimError> {
    spec.map(|s| s.to_matrix(file, key, n)).transpose()
}

fn gains(
    file: &str,
    key: &str,
    spec: Option<&MatrixSpec>,
    n: usize,
    default: f64,
) -> Result<DVector<f64>, SimError> {
    match spec {
        None => Ok(DVector::from_element(n, default)),
        Some(MatrixSpec::Scalar(s)) => Ok(DVector::from_element(n, *s)),
        Some(MatrixSpec::Diag(v)) => {
            check_len(file, key, v, n, "one gain per joint")?;
            Ok(DVector::from_column_slice(v))
        }
        Some(MatrixSpec::Rows(_)) => Err(scen_err(
            file,
            key,
            "expected a scalar or one gain per joint",
        )),
    }
}

/// Builds the controller of `spec` for `plant` with target `x_des`; `duration` is the default
/// horizon. The actuator limits are applied by the simulation (the controller's own saturation is
/// off), so that the same limits act on every controller.
pub fn build_controller(
    file: &str,
    spec: &ControllerSpec,
    plant: &mut dyn Plant,
    x_des: &DVector<f64>,
    duration: f64,
    gravity_at_sample: bool,
) -> Result<Box<dyn Controller + Send>, SimError> {
    let n = plant.state_dim();
    let m = plant.input_dim();
    let q = mat(file, "controller.Q", spec.q.as_ref(), n)?;
    let r = mat(file, "controller.R", spec.r.as_ref(), m)?;
    let f = mat(file, "controller.F", spec.f.as_ref(), n)?;
    let common = CommonOptions {
        saturation: CtlSaturation::None,
        failure_policy: if spec.on_failure == "hold" {
            FailurePolicy::HoldLastGain
        } else {
            FailurePolicy::Stop
        },
        ..CommonOptions::default()
    };
    let gc = spec.gravity_compensation;
    let need = |v: Option<DMatrix<f64>>, k: &str| v.ok_or_else(|| scen_err(file, k, "missing"));
    let horizon = spec.horizon.unwrap_or(duration);
    let after = if spec.after_horizon == "hold" {
        AfterHorizon::HoldTerminal
    } else {
        AfterHorizon::Receding
    };
    let c: Box<dyn Controller + Send> = match spec.kind {
        ControllerKind::Lqr => {
            let mut cfg = LqrConfig::new(
                need(q, "controller.Q")?,
                need(r, "controller.R")?,
                x_des.clone(),
            );
            cfg.gravity_compensation = gc;
            cfg.common = common;
            Box::new(Lqr::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
        }
        ControllerKind::Dlqr => {
            let ts = spec.sample_time.ok_or_else(|| {
                scen_err(
                    file,
                    "controller.sample_time",
                    "missing (required for dlqr)",
                )
            })?;
            let mut cfg = DlqrConfig::new(
                need(q, "controller.Q")?,
                need(r, "controller.R")?,
                x_des.clone(),
                ts,
            );
            cfg.gravity_compensation = gc;
            cfg.common = common;
            Box::new(Dlqr::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
        }
        ControllerKind::Sdre => {
            let mut cfg = SdreConfig::new(
                need(q, "controller.Q")?,
                need(r, "controller.R")?,
                x_des.clone(),
            );
            cfg.gravity_compensation = gc;
            cfg.common = common;
            Box::new(Sdre::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
        }
        ControllerKind::Sddre => {
            let q = need(q, "controller.Q")?;
            let f = f.unwrap_or_else(|| q.clone());
            let mut cfg = SddreConfig::new(q, need(r, "controller.R")?, f, horizon, x_des.clone());
            cfg.gravity_compensation = gc;
            cfg.common = common;
            cfg.after_horizon = after;
            if spec.route == "integration" {
                cfg.route = SddreRoute::Integration { rtol: 1e-9 };
            }
            Box::new(Sddre::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
        }
        ControllerKind::Dsdre => {
            let q = need(q, "controller.Q")?;
            let f = f.unwrap_or_else(|| q.clone());
            let hs = HorizonSpec {
                horizon: Some(horizon),
                sample_time: spec.sample_time,
                // `steps` is the number of moves N; the controller counts points N_d = N + 1.
                points: spec.steps.map(|s| s + 1),
            };
            let hs = if hs.sample_time.is_none() && hs.points.is_none() {
                return Err(scen_err(
                    file,
                    "controller.steps",
                    "dsdre needs `steps` (control moves N) or `sample_time`",
                ));
            } else {
                hs
            };
            let mut cfg =
                DiscreteSdreConfig::new(q, need(r, "controller.R")?, f, hs, x_des.clone());
            cfg.gravity_compensation = gc;
            cfg.common = common;
            cfg.after_horizon = after;
            if gravity_at_sample {
                cfg.gravity_evaluation = GravityEvaluation::AtSample;
            }
            Box::new(DiscreteSdre::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
        }
        ControllerKind::PdGravity | ControllerKind::ComputedTorque => {
            let dof = plant.dof();
            let ct = spec.kind == ControllerKind::ComputedTorque;
            let (kp0, kd0) = if ct { (100.0, 20.0) } else { (50.0, 10.0) };
            let mut kp = gains(file, "controller.kp", spec.kp.as_ref(), dof, kp0)?;
            let mut kd = gains(file, "controller.kd", spec.kd.as_ref(), dof, kd0)?;
            // pd-gravity without kp/kd on a plant with M(q): gains scaled to M_ii(q_des) for
            // PD_BANDWIDTH and PD_DAMPING_RATIO (docs/control.md); an explicit key keeps its
            // value; vehicles keep 50, 10.
            if !ct && (spec.kp.is_none() || spec.kd.is_none()) {
                if let Some((mkp, mkd)) = PdConfig::model_gains(
                    plant,
                    x_des,
                    ballast_control::PD_BANDWIDTH,
                    ballast_control::PD_DAMPING_RATIO,
                )
                .map_err(|e| ctl_err(file, "controller.kp/kd", e))?
                {
                    if spec.kp.is_none() {
                        kp = mkp;
                    }
                    if spec.kd.is_none() {
                        kd = mkd;
                    }
                }
            }
            let mut cfg = PdConfig::new(kp, kd, x_des.clone());
            cfg.gravity_compensation = gc;
            cfg.common = common;
            if ct {
                Box::new(
                    ComputedTorque::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?,
                )
            } else {
                Box::new(PdGravity::new(cfg, plant).map_err(|e| ctl_err(file, "controller", e))?)
            }
        }
    };
    Ok(c)
}

fn settings_of(s: &Scenario) -> SimSettings {
    let sim = &s.sim;
    let cp = sim.control_period.unwrap_or(sim.step);
    let rp = sim
        .record_period
        .unwrap_or_else(|| sim.step.max(cp).max(sim.duration / 2000.0));
    SimSettings {
        duration: sim.duration,
        integrator: sim.integrator,
        step: sim.step,
        control_period: cp,
        record_period: rp,
        rtol: sim.rtol,
        atol: sim.atol,
        divergence_limit: sim.divergence_limit,
    }
}

/// Builds the run described by a scenario (loads the URDF or vehicle file, solves the IK target,
/// checks every size against the plant).
pub fn build(s: &Scenario) -> Result<Setup, SimError> {
    let mut setup = build_parts(s)?;
    let vehicle = matches!(setup.info, PlantInfo::Vehicle { .. } | PlantInfo::Aerial(_));
    setup.sampled_loop_spectral_radius =
        sampled_loop_spectral_radius(&s.file, &s.controller, &mut setup, s.sim.duration, vehicle);
    Ok(setup)
}

/// Spectral radius ρ of the sampled closed loop at the hold h (the controller's own sample
/// time, else `sim.control_period`), linearised at the start and at the target, the larger of
/// the two: with the SDC pair (A(x), B(x)) the controller sees, the zero-order-hold pair
/// (Φ, Γ) = (e^{Ah}, ∫₀ʰ e^{As} ds B) and the controller's gain L at x (u = −L e, a probe
/// controller built like the run's), ρ = max |eig(Φ − Γ L)|. ρ < 1: the held law is stable
/// near both points; ρ ≥ 1: it chatters or diverges. Unlike |λ_fastest|·h this counts a fast
/// passive mode (a heavily damped light joint: e^{λh} ≈ 0) as the stable mode it is. `None`
/// under continuous control or when a probe step fails. Allocates (setup only).
pub fn sampled_loop_spectral_radius(
    file: &str,
    spec: &ControllerSpec,
    setup: &mut Setup,
    duration: f64,
    gravity_at_sample: bool,
) -> Option<f64> {
    let h = setup
        .controller
        .sample_time()
        .unwrap_or(setup.settings.control_period);
    if h.is_nan() || h <= 0.0 {
        return None;
    }
    let plant = setup.plant.as_mut();
    let (n, m) = (plant.state_dim(), plant.input_dim());
    let mut probe =
        build_controller(file, spec, plant, &setup.x_des, duration, gravity_at_sample).ok()?;
    let (mut a, mut b, mut u) = (
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, m),
        DVector::zeros(m),
    );
    let mut rho = 0.0f64;
    for x in [setup.x0.clone(), setup.x_des.clone()] {
        probe.reset();
        let l = probe.control(0.0, &x, plant, &mut u).ok()?.feedback.clone();
        plant.sdc(&x, &mut a, &mut b).ok()?;
        let (ad, bd) = ballast_riccati::zoh(&a, &b, h).ok()?;
        let cl = ad - bd * l;
        if cl.iter().any(|v| !v.is_finite()) {
            return None;
        }
        rho = rho.max(
            cl.complex_eigenvalues()
                .iter()
                .fold(0.0, |r, z| r.max(z.norm())),
        );
    }
    Some(rho)
}

fn build_parts(s: &Scenario) -> Result<Setup, SimError> {
    let file = s.file.as_str();
    let settings = settings_of(s);
    match &s.plant {
        PlantSpec::Arm {
            urdf,
            lock,
            tip,
            base,
            enforce_mimic,
            gravity,
            damping,
        } => {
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
            let loaded = Model::from_urdf_file(urdf, &opts).map_err(|e| {
                use ballast_dynamics::DynamicsError as D;
                let key = match &e {
                    D::UnknownLink { link } if Some(link) == tip.as_ref() => "plant.tip",
                    D::UnknownLink { .. } | D::NoChain { .. } => "plant.base",
                    D::UnknownJoint { joint, .. } if lock.iter().any(|(j, _)| j == joint) => {
                        "plant.lock"
                    }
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
            let model = Arc::new(loaded.model);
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
            let mut plant = ArmPlant::new(model.clone())
                .map_err(|e| scen_err(file, "plant.urdf", e.to_string()))?;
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
            let controller = build_controller(
                file,
                &s.controller,
                &mut plant,
                &x_des,
                s.sim.duration,
                false,
            )?;
            let mut names: Vec<String> = (0..nv).map(|i| format!("q{i}")).collect();
            names.extend((0..nv).map(|i| format!("qd{i}")));
            let _ = frame_placement(&model, &mut data, &s.initial_q, tip_id)?;
            let saturation: Box<dyn Actuator + Send> = Box::new(Saturation::new(lo, hi));
            let (actuator, predicted_offset) = match &s.truth {
                None => {
                    let p = crate::truth::arm_predicted_offset(
                        file,
                        &s.controller,
                        &mut plant,
                        &x_des,
                        None,
                    );
                    (saturation, p)
                }
                Some(t) => {
                    let period = controller.sample_time().unwrap_or(settings.control_period);
                    let mut at = crate::truth::arm_truth(
                        file,
                        t,
                        urdf,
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
        PlantSpec::Vehicle {
            path,
            allocation,
            rotor_limits_rpm,
            mixer_force,
            dynamics,
        } => {
            crate::input::check_file(path, s.limits.input_bytes)
                .map_err(|e| scen_err(file, "plant.vehicle", e.to_string()))?;
            if crate::aerial::is_aerial_file(path) {
                return crate::aerial::build(
                    s,
                    path,
                    allocation,
                    *rotor_limits_rpm,
                    mixer_force,
                    dynamics,
                    settings,
                );
            }
            let mut params = VehicleParams::from_toml_file(path)
                .map_err(|e| scen_err(file, "plant.vehicle", e.to_string()))?;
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
            let strategy = if allocation == "desaturate" {
                AllocationStrategy::BoundedLeastSquares
            } else {
                AllocationStrategy::Clip
            };
            let force_input = if mixer_force == "world_unrotated" {
                MixerForceInput::WorldUnrotated
            } else {
                MixerForceInput::Body
            };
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
            let mut plant = HoverModel::new(&params)
                .map_err(|e| scen_err(file, "plant.vehicle", e.to_string()))?;
            let x0 = DVector::from_iterator(12, s.initial_q.iter().chain(&qd0).copied());
            let x_des = DVector::from_iterator(12, q_des.iter().chain(&qd_des).copied());
            let controller = build_controller(
                file,
                &s.controller,
                &mut plant,
                &x_des,
                s.sim.duration,
                true,
            )?;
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
                    let a = if dynamics == "hover" {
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
    }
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
    /// (`crate::aerial`); null otherwise.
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
            (pos_mm, body_peak, rotors) = crate::aerial::summary(setup, info, out);
        }
        PlantInfo::Vehicle { hover_rpm, .. } => {
            if finite {
                pos_mm = Some(
                    ((0..3).map(|i| (x[i] - setup.x_des[i]).powi(2)).sum::<f64>()).sqrt() * 1e3,
                );
            }
            let act = setup
                .actuator
                .as_any()
                .and_then(|a| a.downcast_ref::<RotorActuator>());
            if let Some(a) = act {
                let ok = a.rpm_range.0.is_finite();
                rotors = Some(RotorSummary {
                    rotor_rpm_min: ok.then_some(a.rpm_range.0),
                    rotor_rpm_max: ok.then_some(a.rpm_range.1),
                    hover_rpm: *hover_rpm,
                    final_rotor_rpm: a.rpm().to_vec(),
                    first_negative_omega_sq_s: a.first_negative_time,
                    first_negative_rotors: a.first_negative_rotors.clone(),
                    negative_omega_sq_steps: a.negative_steps,
                });
            }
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

/// Builds and runs a scenario; returns the setup (for plots), the outcome and the summary.
pub fn run_scenario(s: &Scenario) -> Result<(Setup, SimOutcome, RunSummary), SimError> {
    let mut setup = build(s)?;
    let (out, sum) = run_setup(&mut setup)?;
    Ok((setup, out, sum))
}

/// Simulates a built setup; returns the outcome and its summary.
pub fn run_setup(setup: &mut Setup) -> Result<(SimOutcome, RunSummary), SimError> {
    let t0 = std::time::Instant::now();
    let out = crate::sim::simulate(
        setup.plant.as_mut(),
        setup.controller.as_mut(),
        setup.actuator.as_mut(),
        &setup.x0,
        &setup.state_names,
        &setup.settings,
    )?;
    let wall = t0.elapsed().as_secs_f64();
    let sum = summarize(setup, &out, wall);
    Ok((out, sum))
}
