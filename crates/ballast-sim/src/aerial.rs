//! The aerial manipulator in a run: a multibody vehicle file (`urdf = "…"` with `[[rotor]]`
//! entries, `ballast_multirotor::aerial`) named by `plant.vehicle`, flown under rotor-speed and
//! joint-effort saturation, with its summary facts and figures.
//!
//! State x = [x, y, z, φ, θ, ψ, q0…, ẋ, ẏ, ż, φ̇, θ̇, ψ̇, q̇0…] (world position m, ZYX Euler angles
//! rad, joint angles; their time derivatives); input u = [F_B; τ_η; τ_joints]. At each control
//! update the wrench part is allocated once (mixer with saturation, rotor speeds held until the
//! next update: zero-order hold on ω) and the joint torques are clipped at the URDF effort
//! limits and held; between updates the articulated-body dynamics fly under M_X ω² and the held
//! joint torques. A control update counts as saturated when a rotor or a joint is at a bound.
//!
//! `body_peak_deviation_mm` = max over the recorded t ≥ t_move of ‖p(t) − p_des‖, where t_move is
//! the first recorded instant at which an arm joint rate is non-zero (|q̇_j| > 1e-9 rad/s).

use crate::actuator::{rotor_extra_names, write_rotor_extras};
use crate::plot::{line_chart, path_3d, LineFigure, Path3dFigure, Series};
use crate::report::RotorSummary;
use crate::scenario::{check_len, Scenario, TargetSpec, VehicleDynamics};
use crate::setup::controller::build_controller;
use crate::setup::pieces::{scen_err, PlantInfo, Setup};
use crate::sim::{Actuator, SimOutcome, SimSettings};
use crate::SimError;
use ballast_control::Plant;
use ballast_dynamics::{frame_placement, Data, FrameId, Model};
use ballast_multirotor::{rad_s_to_rpm, AerialManipulator, AllocationStrategy, MixerForceInput};
use nalgebra::{DVector, Vector3};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// True when the vehicle file at `path` is a multibody vehicle (a top-level `urdf` key).
pub fn is_aerial_file(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .map(|t| ballast_multirotor::aerial::is_multibody_vehicle(&t))
        .unwrap_or(false)
}

/// What the summary and the figures need of an aerial manipulator.
pub struct AerialInfo {
    /// The floating-base model.
    pub model: Arc<Model>,
    /// Rotor centres in the base frame, m.
    pub rotor_positions: Vec<[f64; 3]>,
    /// Per-rotor band, rpm.
    pub rotor_band_rpm: Vec<(f64, f64)>,
    /// Speed of every rotor at hover with the arm at the target (unconstrained allocation of
    /// g(x_des)), rpm (mean over rotors).
    pub hover_rpm: f64,
    /// Frame drawn as the arm's end (the model's default tip), if it has one.
    pub tip: Option<FrameId>,
    /// Number of arm joints.
    pub joints: usize,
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

fn ctl(e: ballast_control::ControlError) -> SimError {
    SimError::Multirotor(e.to_string())
}

impl Actuator for AerialActuator {
    fn latch(&mut self, t: f64, x: &DVector<f64>, u: &DVector<f64>) -> Result<usize, SimError> {
        let rep = self.plant.allocate(x, u).map_err(ctl)?;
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
        _plant: &mut dyn Plant,
        x: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), SimError> {
        self.plant
            .dynamics_with_rotor_speeds(x, &self.omega_sq, &self.tau_j, xdot)
            .map_err(ctl)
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
    let mut vf = ballast_multirotor::MultibodyVehicleFile::from_toml_file(path)
        .map_err(|e| scen_err(file, "plant.vehicle", e.to_string()))?;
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

/// Position error at the end (mm), `body_peak_deviation_mm`, and the rotor facts of a run.
pub fn summary(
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
    let rotors = setup
        .actuator
        .as_any()
        .and_then(|a| a.downcast_ref::<AerialActuator>())
        .map(|a| {
            let ok = a.rpm_range.0.is_finite();
            RotorSummary {
                rotor_rpm_min: ok.then_some(a.rpm_range.0),
                rotor_rpm_max: ok.then_some(a.rpm_range.1),
                hover_rpm: info.hover_rpm,
                final_rotor_rpm: a.rpm().to_vec(),
                first_negative_omega_sq_s: a.first_negative_time,
                first_negative_rotors: a.first_negative_rotors.clone(),
                negative_omega_sq_steps: a.negative_steps,
            }
        });
    (pos, peak, rotors)
}

/// The points drawn for the body (a closed polygon through the rotor centres) and the arm
/// (base origin, every joint frame, the tip) at state row `q` = [p; η; joints] (world, m).
pub fn snapshot(info: &AerialInfo, q: &[f64]) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let r = ballast_multirotor::geometry::r_zyx(q[3], q[4], q[5]);
    let p = Vector3::new(q[0], q[1], q[2]);
    let mut body: Vec<[f64; 3]> = info
        .rotor_positions
        .iter()
        .map(|c| {
            let w = p + r * Vector3::new(c[0], c[1], c[2]);
            [w.x, w.y, w.z]
        })
        .collect();
    if let Some(f) = body.first().copied() {
        body.push(f);
    }
    let model = &info.model;
    let quat = nalgebra::UnitQuaternion::from_euler_angles(q[3], q[4], q[5]);
    let c = quat.as_ref().coords;
    let mut qp = vec![q[0], q[1], q[2], c[0], c[1], c[2], c[3]];
    qp.extend_from_slice(&q[6..]);
    let mut d = Data::new(model);
    let mut arm = vec![[p.x, p.y, p.z]];
    let mut push = |f: FrameId, arm: &mut Vec<[f64; 3]>| {
        if let Ok(pl) = frame_placement(model, &mut d, &qp, f) {
            let v = pl.translation;
            arm.push([v.x, v.y, v.z]);
        }
    };
    for j in model.joint_names() {
        if let Some(f) = model.frame_id(j) {
            push(f, &mut arm);
        }
    }
    if let Some(t) = info.tip {
        push(t, &mut arm);
    }
    (body, arm)
}

/// The figures of an aerial run: `body_path` (3-D), `body_error` (‖p − p_des‖ in mm), `joints`
/// (angles with targets), `rotors` (rpm with the band), `joint_torques` (applied), `snapshot`
/// (3-D body and arm at five instants).
pub fn figures(
    dir: &Path,
    prefix: &str,
    title: &str,
    setup: &Setup,
    info: &AerialInfo,
    out: &SimOutcome,
) -> Result<Vec<PathBuf>, SimError> {
    let col = |n: &str| out.record.column_by_name(n);
    let stem = |f: &str| dir.join(format!("{prefix}_{f}"));
    let t = col("t");
    let mut files = Vec::new();
    let (x, y, z) = (col("x"), col("y"), col("z"));
    let path: Vec<[f64; 3]> = (0..x.len()).map(|i| [x[i], y[i], z[i]]).collect();
    let target = [setup.x_des[0], setup.x_des[1], setup.x_des[2]];
    files.extend(path_3d(
        &stem("body_path"),
        &Path3dFigure {
            title: format!("{title}: body path (base origin)"),
            paths: vec![("body path".into(), path)],
            bodies: vec![],
            points: vec![
                ("start".into(), [setup.x0[0], setup.x0[1], setup.x0[2]]),
                ("target".into(), target),
            ],
        },
    )?);
    let err: Vec<f64> = (0..x.len())
        .map(|i| {
            ((x[i] - target[0]).powi(2) + (y[i] - target[1]).powi(2) + (z[i] - target[2]).powi(2))
                .sqrt()
                * 1e3
        })
        .collect();
    let mut fig = LineFigure {
        title: format!("{title}: body position error"),
        xlabel: "t [s]".into(),
        ylabel: "|p - p_des| [mm]".into(),
        series: vec![Series::new("|p - p_des|", t.clone(), err)],
        ..Default::default()
    };
    for (k, n) in ["phi", "theta", "psi"].iter().enumerate() {
        let a: Vec<f64> = col(n)
            .iter()
            .map(|v| (v - setup.x_des[3 + k]) * 1e3)
            .collect();
        fig.series
            .push(Series::new(format!("{n} - des [mrad]"), t.clone(), a));
    }
    files.extend(line_chart(&stem("body_error"), &fig)?);
    let names = info.model.joint_names();
    let mut fig = LineFigure {
        title: format!("{title}: arm joints"),
        xlabel: "t [s]".into(),
        ylabel: "q [rad]".into(),
        ..Default::default()
    };
    for (j, name) in names.iter().enumerate().take(info.joints) {
        fig.series.push(Series::new(
            format!("q{j} {name}"),
            t.clone(),
            col(&format!("q{j}")),
        ));
        fig.series.push(Series::dashed(
            format!("q{j} target"),
            t.clone(),
            vec![setup.x_des[6 + j]; t.len()],
        ));
    }
    files.extend(line_chart(&stem("joints"), &fig)?);
    let mut fig = LineFigure {
        title: format!("{title}: rotor speeds (commanded, after saturation)"),
        xlabel: "t [s]".into(),
        ylabel: "omega [rpm]".into(),
        ..Default::default()
    };
    for i in 1..=info.rotor_positions.len() {
        fig.series.push(Series::new(
            format!("rotor {i}"),
            t.clone(),
            col(&format!("rotor{i}_rpm")),
        ));
    }
    let lo = info
        .rotor_band_rpm
        .iter()
        .map(|b| b.0)
        .fold(f64::INFINITY, f64::min);
    let hi = info.rotor_band_rpm.iter().map(|b| b.1).fold(0.0, f64::max);
    if hi < 1e5 {
        fig.hlines.push((format!("band {lo:.0}-{hi:.0} rpm"), lo));
        fig.hlines.push((String::new(), hi));
    }
    files.extend(line_chart(&stem("rotors"), &fig)?);
    let (elo, ehi) = {
        let p = &info.model;
        let e = p.effort_limits();
        (e.len() - info.joints, e.clone())
    };
    let mut fig = LineFigure {
        title: format!("{title}: joint torques (applied)"),
        xlabel: "t [s]".into(),
        ylabel: "tau [N m]".into(),
        ..Default::default()
    };
    for (j, name) in names.iter().enumerate().take(info.joints) {
        fig.series.push(Series::new(
            format!("tau{j} {name}"),
            t.clone(),
            col(&format!("u{}", 6 + j)),
        ));
    }
    let emax = (0..info.joints)
        .map(|j| ehi[elo + j])
        .filter(|v| v.is_finite())
        .fold(f64::NAN, f64::min);
    if emax.is_finite() {
        fig.hlines
            .push((format!("smallest effort limit +-{emax}"), emax));
        fig.hlines.push((String::new(), -emax));
    }
    files.extend(line_chart(&stem("joint_torques"), &fig)?);
    // Snapshots while the arm moves: t = 0, 0.1, 0.25, 0.5 and 1 × t_settle (the last recorded
    // instant at which an arm joint is more than 2 % of its initial error away from its
    // target), and the end.
    let nv = 6 + info.joints;
    let rows = out.record.rows();
    let qcols: Vec<usize> = setup.state_names[..nv]
        .iter()
        .filter_map(|n| out.record.index(n))
        .collect();
    let mut snap = Path3dFigure {
        title: format!("{title}: body and arm while the arm moves"),
        ..Default::default()
    };
    if qcols.len() == nv && rows > 0 {
        let tcol = out.record.index("t");
        let time = |i: usize| tcol.map_or(0.0, |c| out.record.row(i)[c]);
        let jerr = |i: usize| {
            let row = out.record.row(i);
            (6..nv).fold(0.0f64, |a, k| a.max((row[qcols[k]] - setup.x_des[k]).abs()))
        };
        let e0 = jerr(0);
        let settle = (0..rows).rev().find(|&i| jerr(i) > 0.02 * e0).unwrap_or(0);
        let ts = time(settle);
        let mut picks: Vec<usize> = [0.0, 0.1, 0.25, 0.5, 1.0]
            .iter()
            .map(|f| (0..rows).find(|&i| time(i) >= f * ts).unwrap_or(rows - 1))
            .collect();
        picks.push(rows - 1);
        picks.dedup();
        for i in picks {
            let row = out.record.row(i);
            let q: Vec<f64> = qcols.iter().map(|&c| row[c]).collect();
            let (mut line, arm) = snapshot(info, &q);
            // One polyline per instant (one colour): rotor polygon, back to the base origin,
            // then down the arm.
            line.extend(arm);
            snap.bodies.push((format!("t = {:.2} s", time(i)), line));
        }
        snap.points.push(("body target".into(), target));
    }
    files.extend(path_3d(&stem("snapshot"), &snap)?);
    Ok(files)
}
