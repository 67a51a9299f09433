//! The paper's two simulations (Section 5), as used by `ballast repro` and the integration tests.
//!
//! Both cases are the shipped scenario files `scenarios/paper-arm.toml` and
//! `scenarios/paper-hexacopter.toml` (embedded at compile time, so the numbers cannot drift from the
//! files), run with and without gravity compensation.

use crate::scenario::Scenario;
use crate::setup::{run_scenario, tip_position, PlantInfo, RunSummary, Setup};
use crate::sim::SimOutcome;
use crate::SimError;
use ballast_dynamics::{gravity, Data};
use nalgebra::Vector3;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// `scenarios/paper-arm.toml`.
pub const ARM_SCENARIO: &str = include_str!("../../../scenarios/paper-arm.toml");
/// `scenarios/paper-hexacopter.toml`.
pub const HEXA_SCENARIO: &str = include_str!("../../../scenarios/paper-hexacopter.toml");

/// The paper's printed end point B of the arm, m.
pub const POINT_B: [f64; 3] = [0.5, 0.4, 1.2];

/// Paper values for the table.
pub mod reported {
    /// Arm end-effector error, mm (Section 5.1).
    pub const ARM_EE_ERROR_MM: f64 = 0.0015;
    /// Hexacopter regulation error, mm (Section 5.2).
    pub const HEXA_POSITION_ERROR_MM: f64 = 24.0;
    /// Hover speed, rpm.
    pub const HOVER_RPM: f64 = 2830.0;
    /// Rotor band, rpm.
    pub const RPM_BAND: [f64; 2] = [2700.0, 2970.0];
}

/// Finds the repository root (the directory holding `models/` and `scenarios/`): the current
/// directory or one of its parents, else the source tree this binary was built from.
pub fn repo_root() -> PathBuf {
    if let Ok(mut d) = std::env::current_dir() {
        loop {
            if d.join("models").join("paper_arm.urdf").exists() && d.join("scenarios").exists() {
                return d;
            }
            if !d.pop() {
                break;
            }
        }
    }
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("..")
}

/// Parses one of the embedded paper scenarios with `overrides`, paths relative to
/// `<root>/scenarios`.
pub fn paper_scenario(
    text: &str,
    name: &str,
    root: &Path,
    overrides: &[String],
) -> Result<Scenario, SimError> {
    let base = root.join("scenarios");
    let mut s = Scenario::parse_str(text, &format!("scenarios/{name}.toml"), &base, overrides)?;
    s.name = name.to_string();
    Ok(s)
}

/// The arm results of the JSON (`arm`, `arm_no_gc`). Every key is always present; null where
/// unknown.
#[derive(Debug, Clone, Serialize)]
pub struct ArmResult {
    /// |tip(q(t_f)) − tip(q_des)|, mm.
    pub ee_error_mm: Option<f64>,
    /// |tip(q(t_f)) − B| with B = (0.5, 0.4, 1.2) m as printed, mm.
    pub ee_error_to_point_mm: Option<f64>,
    /// q(t_f) − q_des, rad.
    pub final_joint_error_rad: Option<Vec<f64>>,
    /// Applied torque at t_f, N m.
    pub final_torque: Option<Vec<f64>>,
    /// g(q_des), N m (the torque that holds the arm at the target).
    pub gravity_at_target: Option<Vec<f64>>,
    /// max over the run of |τ_i|, N m.
    pub peak_torque: Option<Vec<f64>>,
    /// Simulated time reached, s.
    pub final_time_s: Option<f64>,
    /// Wall time of the simulation, s.
    pub wall_s: Option<f64>,
    /// Why the run could not proceed, null on success.
    pub failure: Option<String>,
    /// When, s.
    pub failure_time_s: Option<f64>,
}

/// The hexacopter results of the JSON (`hexacopter`, `hexacopter_no_gc`).
#[derive(Debug, Clone, Serialize)]
pub struct HexaResult {
    /// |ξ1(t_f) − ξ1,des|, mm.
    pub position_error_mm: Option<f64>,
    /// Final attitude error [φ, θ, ψ] − des, rad.
    pub attitude_error_rad: Option<Vec<f64>>,
    /// Smallest commanded rotor speed after saturation over all rotors and control steps, rpm.
    pub rotor_rpm_min: Option<f64>,
    /// Largest, rpm.
    pub rotor_rpm_max: Option<f64>,
    /// Level-hover speed from the parameters, rpm.
    pub hover_rpm: Option<f64>,
    /// The six rotor speeds at t_f, rpm.
    pub final_rotor_rpm: Option<Vec<f64>>,
    /// Control steps with a rotor at a bound.
    pub saturated_steps: Option<usize>,
    /// Control steps in all (the paper's 48 moves plus the hold at t_f).
    pub control_steps: Option<usize>,
    /// First time eq. 43 asked for a negative ω², s (null if never).
    pub negative_omega_sq_time_s: Option<f64>,
    /// Rotors (1-based) with negative ω² then.
    pub negative_omega_sq_rotors: Vec<usize>,
    /// Control steps with a negative ω².
    pub negative_omega_sq_steps: Option<usize>,
    /// Altitude at t_f, m.
    pub final_z_m: Option<f64>,
    /// Lowest altitude over the run, m.
    pub min_z_m: Option<f64>,
    /// Simulated time reached, s.
    pub final_time_s: Option<f64>,
    /// Wall time, s.
    pub wall_s: Option<f64>,
    /// What went wrong, null on success (without gravity compensation: the infeasible eq. 43
    /// and what followed).
    pub failure: Option<String>,
    /// When, s.
    pub failure_time_s: Option<f64>,
}

/// Outcome of one paper run with its pieces (for figures).
pub struct PaperRun<T> {
    /// The JSON record.
    pub result: T,
    /// The run's summary.
    pub summary: Option<RunSummary>,
    /// Setup and outcome (absent when the setup failed).
    pub run: Option<(Setup, SimOutcome)>,
}

impl<T> PaperRun<T> {
    /// A run that could not be built or started: only the record (with its `failure`).
    fn failed(result: T) -> Self {
        PaperRun {
            result,
            summary: None,
            run: None,
        }
    }
}

/// Builds and runs the paper scenario `text` as `name`, with gravity compensation `gc` and extra
/// overrides; a scenario or setup error is returned as its message.
fn start(
    text: &str,
    name: &str,
    root: &Path,
    gc: bool,
    overrides: &[String],
) -> Result<(Setup, SimOutcome, RunSummary), String> {
    let mut ov = vec![format!("controller.gravity_compensation={gc}")];
    ov.extend_from_slice(overrides);
    paper_scenario(text, name, root, &ov)
        .and_then(|s| run_scenario(&s))
        .map_err(|e| e.to_string())
}

fn arm_empty(failure: String) -> ArmResult {
    ArmResult {
        ee_error_mm: None,
        ee_error_to_point_mm: None,
        final_joint_error_rad: None,
        final_torque: None,
        gravity_at_target: None,
        peak_torque: None,
        final_time_s: None,
        wall_s: None,
        failure: Some(failure),
        failure_time_s: None,
    }
}

/// Runs the paper arm (gravity compensation on or off) with extra overrides.
pub fn run_arm(root: &Path, gc: bool, overrides: &[String]) -> PaperRun<ArmResult> {
    let name = if gc { "arm" } else { "arm_no_gc" };
    let (setup, out, sum) = match start(ARM_SCENARIO, name, root, gc, overrides) {
        Ok(r) => r,
        Err(e) => return PaperRun::failed(arm_empty(e)),
    };
    let PlantInfo::Arm { model, tip, .. } = &setup.info else {
        return PaperRun::failed(arm_empty("not an arm".into()));
    };
    let nq = setup.x0.len() / 2;
    let q_des: Vec<f64> = setup.x_des.iter().take(nq).copied().collect();
    let mut d = Data::new(model);
    let g_des = gravity(model, &mut d, &q_des)
        .ok()
        .map(|g| g.iter().copied().collect());
    let qf: Vec<f64> = out.final_x.iter().take(nq).copied().collect();
    let to_b = if qf.iter().all(|v| v.is_finite()) {
        tip_position(model, *tip, &qf)
            .ok()
            .map(|p| (p - Vector3::new(POINT_B[0], POINT_B[1], POINT_B[2])).norm() * 1e3)
    } else {
        None
    };
    let finite = out.failure.is_none();
    let result = ArmResult {
        ee_error_mm: sum.final_tip_error_mm,
        ee_error_to_point_mm: to_b,
        final_joint_error_rad: Some(sum.final_joint_error_rad.clone()),
        final_torque: finite.then(|| sum.final_input.clone()),
        gravity_at_target: g_des,
        peak_torque: Some(sum.peak_input.clone()),
        final_time_s: Some(sum.final_time_s),
        wall_s: Some(sum.wall_s),
        failure: sum.failure.clone(),
        failure_time_s: sum.failure_time_s,
    };
    PaperRun {
        result,
        summary: Some(sum),
        run: Some((setup, out)),
    }
}

fn hexa_empty(failure: String) -> HexaResult {
    HexaResult {
        position_error_mm: None,
        attitude_error_rad: None,
        rotor_rpm_min: None,
        rotor_rpm_max: None,
        hover_rpm: None,
        final_rotor_rpm: None,
        saturated_steps: None,
        control_steps: None,
        negative_omega_sq_time_s: None,
        negative_omega_sq_rotors: Vec::new(),
        negative_omega_sq_steps: None,
        final_z_m: None,
        min_z_m: None,
        final_time_s: None,
        wall_s: None,
        failure: Some(failure),
        failure_time_s: None,
    }
}

/// Runs the paper hexacopter (gravity compensation on or off) with extra overrides.
pub fn run_hexa(root: &Path, gc: bool, overrides: &[String]) -> PaperRun<HexaResult> {
    let name = if gc { "hexacopter" } else { "hexacopter_no_gc" };
    run_hexa_as(root, name, gc, overrides)
}

/// The overrides of the paper's own simulation as Fig. 12 reads (`hexacopter_unrotated`): the
/// hover/SDC model flown by the commanded wrench, rotor speeds from the command by eq. 43 with
/// the world force fed to the mixer unrotated (`ballast_multirotor::MixerForceInput`).
pub const UNROTATED_OVERRIDES: [&str; 2] = [
    "plant.dynamics=\"hover\"",
    "plant.mixer_force=\"world_unrotated\"",
];

/// Runs the gravity-compensated paper hexacopter as the paper simulated it (see
/// [`UNROTATED_OVERRIDES`]), as `hexacopter_unrotated`; `overrides` come after (a `--set` of
/// `plant.dynamics` or `plant.mixer_force` wins).
pub fn run_hexa_unrotated(root: &Path, overrides: &[String]) -> PaperRun<HexaResult> {
    let mut ov: Vec<String> = UNROTATED_OVERRIDES.iter().map(|s| s.to_string()).collect();
    ov.extend_from_slice(overrides);
    run_hexa_as(root, "hexacopter_unrotated", true, &ov)
}

/// Runs the paper hexacopter under `name`.
fn run_hexa_as(root: &Path, name: &str, gc: bool, overrides: &[String]) -> PaperRun<HexaResult> {
    let (setup, out, sum) = match start(HEXA_SCENARIO, name, root, gc, overrides) {
        Ok(r) => r,
        Err(e) => return PaperRun::failed(hexa_empty(e)),
    };
    let rot = sum.rotors.clone();
    let z = out.record.column_by_name("z");
    let min_z = z
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::INFINITY, f64::min);
    let xf = &out.final_x;
    let att = (3..6).map(|i| xf[i] - setup.x_des[i]).collect();
    let mut failure = sum.failure.clone();
    let mut failure_time = sum.failure_time_s;
    if let Some(r) = &rot {
        if failure.is_none() {
            if let Some(t) = r.first_negative_omega_sq_s {
                failure = Some(format!(
                    "eq. 43 infeasible: negative omega^2 requested at t = {t:.4} s on rotors {:?} \
                     ({} of {} control steps); clipped to omega_min, the vehicle then reaches \
                     z = {:.3} m at t = {:.1} s (target z = {}), position error {:.0} mm",
                    r.first_negative_rotors,
                    r.negative_omega_sq_steps,
                    sum.control_steps,
                    xf[2],
                    sum.final_time_s,
                    setup.x_des[2],
                    sum.position_error_mm.unwrap_or(f64::NAN),
                ));
                failure_time = Some(t);
            }
        }
    }
    let result = HexaResult {
        position_error_mm: sum.position_error_mm,
        attitude_error_rad: Some(att),
        rotor_rpm_min: rot.as_ref().and_then(|r| r.rotor_rpm_min),
        rotor_rpm_max: rot.as_ref().and_then(|r| r.rotor_rpm_max),
        hover_rpm: rot.as_ref().map(|r| r.hover_rpm),
        final_rotor_rpm: rot.as_ref().map(|r| r.final_rotor_rpm.clone()),
        saturated_steps: Some(sum.saturated_steps),
        control_steps: Some(sum.control_steps),
        negative_omega_sq_time_s: rot.as_ref().and_then(|r| r.first_negative_omega_sq_s),
        negative_omega_sq_rotors: rot
            .as_ref()
            .map(|r| r.first_negative_rotors.clone())
            .unwrap_or_default(),
        negative_omega_sq_steps: rot.as_ref().map(|r| r.negative_omega_sq_steps),
        final_z_m: xf[2].is_finite().then_some(xf[2]),
        min_z_m: min_z.is_finite().then_some(min_z),
        final_time_s: Some(sum.final_time_s),
        wall_s: Some(sum.wall_s),
        failure,
        failure_time_s: failure_time,
    };
    PaperRun {
        result,
        summary: Some(sum),
        run: Some((setup, out)),
    }
}
