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
use crate::scenario::{ControllerKind, ControllerSpec};
use crate::sim::Actuator;
use crate::SimError;
use ballast_control::arm::ArmPlant;
use ballast_control::Plant;
use ballast_dynamics::{InertialSpec, JointSpec, JointType, LinkSpec, Model, ModelBuilder};
use nalgebra::{DMatrix, DVector};
use std::collections::BTreeMap;
use toml::{Table, Value};

/// Width of the smooth Coulomb sign, rad/s (or m/s).
pub const COULOMB_EPS: f64 = 0.01;

/// A factor for every link, or per named link.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkScale {
    /// The same factor for every link.
    All(f64),
    /// Link name → factor (others 1).
    Links(BTreeMap<String, f64>),
}

impl LinkScale {
    fn factor(&self, link: &str) -> f64 {
        match self {
            LinkScale::All(s) => *s,
            LinkScale::Links(m) => m.get(link).copied().unwrap_or(1.0),
        }
    }
}

/// A payload welded to a frame of the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Payload {
    /// kg (> 0).
    pub mass: f64,
    /// Link or joint frame it is welded to (`None`: the scenario's tip).
    pub frame: Option<String>,
    /// CoM in that frame, m.
    pub com: [f64; 3],
    /// [ixx, ixy, ixz, iyy, iyz, izz] about the CoM, kg m².
    pub inertia: [f64; 6],
}

/// `[truth]`: the simulated plant's own parameters (see the module docs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TruthSpec {
    /// Arms: payload.
    pub payload: Option<Payload>,
    /// Arms: link mass factors.
    pub link_mass_scale: Option<LinkScale>,
    /// Arms: link inertia factors.
    pub link_inertia_scale: Option<LinkScale>,
    /// Arms: added viscous damping (`damping`), per joint (len 1 = all joints).
    pub damping: Option<Vec<f64>>,
    /// Arms: added viscous friction (`viscous`), per joint.
    pub viscous: Option<Vec<f64>>,
    /// Arms: Coulomb friction, per joint.
    pub coulomb: Option<Vec<f64>>,
    /// Arms: input gain, per joint.
    pub input_gain: Option<Vec<f64>>,
    /// Arms: input delay, s.
    pub input_delay: Option<f64>,
    /// Vehicles: mass factor.
    pub mass_scale: Option<f64>,
    /// Vehicles: inertia factor.
    pub inertia_scale: Option<f64>,
    /// Vehicles: lift-constant factor.
    pub thrust_coefficient_scale: Option<f64>,
    /// Vehicles: reaction-torque-constant factor.
    pub drag_coefficient_scale: Option<f64>,
    /// Vehicles: per rotor efficiency.
    pub rotor_efficiency: Option<Vec<f64>>,
}

/// Keys of `[truth]` for arms and for vehicles.
pub const ARM_KEYS: [&str; 8] = [
    "payload",
    "link_mass_scale",
    "link_inertia_scale",
    "damping",
    "viscous",
    "coulomb",
    "input_gain",
    "input_delay",
];
/// Vehicle keys of `[truth]`.
pub const VEHICLE_KEYS: [&str; 5] = [
    "mass_scale",
    "inertia_scale",
    "thrust_coefficient_scale",
    "drag_coefficient_scale",
    "rotor_efficiency",
];

fn err(file: &str, key: &str, reason: impl Into<String>) -> SimError {
    SimError::Scenario {
        file: file.into(),
        key: format!("truth.{key}"),
        reason: reason.into(),
    }
}

fn number(file: &str, key: &str, v: &Value) -> Result<f64, SimError> {
    let x = match v {
        Value::Float(f) => *f,
        Value::Integer(i) => *i as f64,
        other => {
            return Err(err(
                file,
                key,
                format!("expected a number, got {}", other.type_str()),
            ))
        }
    };
    if !x.is_finite() {
        return Err(err(file, key, format!("must be finite, got {x}")));
    }
    Ok(x)
}

fn nonneg(file: &str, key: &str, x: f64) -> Result<f64, SimError> {
    if x < 0.0 {
        return Err(err(file, key, format!("must be >= 0, got {x}")));
    }
    Ok(x)
}

fn positive(file: &str, key: &str, x: f64) -> Result<f64, SimError> {
    if x <= 0.0 {
        return Err(err(file, key, format!("must be > 0, got {x}")));
    }
    Ok(x)
}

/// A number or an array of numbers, each checked by `check`.
fn numbers(
    file: &str,
    key: &str,
    v: &Value,
    check: fn(&str, &str, f64) -> Result<f64, SimError>,
) -> Result<Vec<f64>, SimError> {
    match v {
        Value::Array(a) if a.is_empty() => Err(err(file, key, "empty array")),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, x)| {
                let k = format!("{key}[{i}]");
                number(file, &k, x).and_then(|x| check(file, &k, x))
            })
            .collect(),
        other => Ok(vec![check(file, key, number(file, key, other)?)?]),
    }
}

fn link_scale(file: &str, key: &str, v: &Value) -> Result<LinkScale, SimError> {
    match v {
        Value::Table(t) => {
            let mut m = BTreeMap::new();
            for (link, x) in t {
                let k = format!("{key}.{link}");
                m.insert(link.clone(), positive(file, &k, number(file, &k, x)?)?);
            }
            Ok(LinkScale::Links(m))
        }
        other => Ok(LinkScale::All(positive(
            file,
            key,
            number(file, key, other)?,
        )?)),
    }
}

impl TruthSpec {
    /// Parses the `[truth]` table; `vehicle` selects the allowed keys. Unknown keys, wrong
    /// types, negative or non-finite values are errors naming `truth.<key>`.
    pub fn parse(file: &str, t: &Table, vehicle: bool) -> Result<TruthSpec, SimError> {
        let (mine, other, kind) = if vehicle {
            (&VEHICLE_KEYS[..], &ARM_KEYS[..], "vehicle")
        } else {
            (&ARM_KEYS[..], &VEHICLE_KEYS[..], "arm")
        };
        for k in t.keys() {
            if !mine.contains(&k.as_str()) {
                let why = if other.contains(&k.as_str()) {
                    format!("not valid for an {kind} (valid: {})", mine.join(", "))
                } else {
                    format!("unknown key (valid for an {kind}: {})", mine.join(", "))
                };
                return Err(err(file, k, why));
            }
        }
        let mut s = TruthSpec::default();
        if let Some(v) = t.get("payload") {
            let Value::Table(p) = v else {
                return Err(err(
                    file,
                    "payload",
                    "expected a table {mass, frame, com, inertia}",
                ));
            };
            for k in p.keys() {
                if !["mass", "frame", "com", "inertia"].contains(&k.as_str()) {
                    return Err(err(
                        file,
                        &format!("payload.{k}"),
                        "unknown key (valid: mass, frame, com, inertia)",
                    ));
                }
            }
            let mass = p
                .get("mass")
                .ok_or_else(|| err(file, "payload.mass", "missing"))?;
            let mass = positive(file, "payload.mass", number(file, "payload.mass", mass)?)?;
            let frame = match p.get("frame") {
                None => None,
                Some(Value::String(f)) => Some(f.clone()),
                Some(o) => {
                    return Err(err(
                        file,
                        "payload.frame",
                        format!("expected a frame name, got {}", o.type_str()),
                    ))
                }
            };
            let com = match p.get("com") {
                None => [0.0; 3],
                Some(v) => {
                    let c = numbers(file, "payload.com", v, |_, _, x| Ok(x))?;
                    if c.len() != 3 {
                        return Err(err(file, "payload.com", "expected [x, y, z] in m"));
                    }
                    [c[0], c[1], c[2]]
                }
            };
            let inertia = match p.get("inertia") {
                None => [0.0; 6],
                Some(v) => {
                    let c = numbers(file, "payload.inertia", v, |_, _, x| Ok(x))?;
                    let i = match c.len() {
                        3 => [c[0], 0.0, 0.0, c[1], 0.0, c[2]],
                        6 => [c[0], c[1], c[2], c[3], c[4], c[5]],
                        _ => {
                            return Err(err(
                                file,
                                "payload.inertia",
                                "expected [ixx, iyy, izz] or [ixx, ixy, ixz, iyy, iyz, izz]",
                            ))
                        }
                    };
                    let m = nalgebra::Matrix3::new(
                        i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5],
                    );
                    let e = m.symmetric_eigenvalues();
                    let mut e = [e[0], e[1], e[2]];
                    e.sort_by(|a, b| a.total_cmp(b));
                    let tol = 1e-12 * e[2].abs().max(1e-300);
                    if e[0] < -tol || e[0] + e[1] < e[2] - tol {
                        return Err(err(
                            file,
                            "payload.inertia",
                            format!(
                                "not a rigid body's inertia (principal moments {e:?} must be >= 0 \
                                 and satisfy the triangle inequality)"
                            ),
                        ));
                    }
                    i
                }
            };
            s.payload = Some(Payload {
                mass,
                frame,
                com,
                inertia,
            });
        }
        if let Some(v) = t.get("link_mass_scale") {
            s.link_mass_scale = Some(link_scale(file, "link_mass_scale", v)?);
        }
        if let Some(v) = t.get("link_inertia_scale") {
            s.link_inertia_scale = Some(link_scale(file, "link_inertia_scale", v)?);
        }
        for (k, slot) in [
            ("damping", &mut s.damping),
            ("viscous", &mut s.viscous),
            ("coulomb", &mut s.coulomb),
        ] {
            if let Some(v) = t.get(k) {
                *slot = Some(numbers(file, k, v, nonneg)?);
            }
        }
        if let Some(v) = t.get("input_gain") {
            s.input_gain = Some(numbers(file, "input_gain", v, positive)?);
        }
        if let Some(v) = t.get("input_delay") {
            s.input_delay = Some(nonneg(
                file,
                "input_delay",
                number(file, "input_delay", v)?,
            )?);
        }
        for (k, slot) in [
            ("mass_scale", &mut s.mass_scale),
            ("inertia_scale", &mut s.inertia_scale),
            ("thrust_coefficient_scale", &mut s.thrust_coefficient_scale),
            ("drag_coefficient_scale", &mut s.drag_coefficient_scale),
        ] {
            if let Some(v) = t.get(k) {
                *slot = Some(positive(file, k, number(file, k, v)?)?);
            }
        }
        if let Some(v) = t.get("rotor_efficiency") {
            s.rotor_efficiency = Some(numbers(file, "rotor_efficiency", v, nonneg)?);
        }
        Ok(s)
    }

    /// True when the arm's URDF itself changes (payload or link scales).
    pub fn changes_urdf(&self) -> bool {
        self.payload.is_some()
            || self.link_mass_scale.is_some()
            || self.link_inertia_scale.is_some()
    }

    /// A per-joint vector (scalar broadcast) of `n`, or `default`.
    pub fn per_joint(
        file: &str,
        key: &str,
        v: &Option<Vec<f64>>,
        n: usize,
        default: f64,
    ) -> Result<DVector<f64>, SimError> {
        match v {
            None => Ok(DVector::from_element(n, default)),
            Some(v) if v.len() == 1 => Ok(DVector::from_element(n, v[0])),
            Some(v) if v.len() == n => Ok(DVector::from_column_slice(v)),
            Some(v) => Err(err(
                file,
                key,
                format!(
                    "expected a number or {n} values (one per joint), got {}",
                    v.len()
                ),
            )),
        }
    }
}

/// The truth arm's spec: the nominal URDF's `spec` with the link scales and the payload
/// applied (a link `ballast_truth_payload` welded by a fixed joint to the payload frame, appended
/// after the URDF's links and joints, as a URDF author would write it). `tip` is the default
/// payload frame. Errors name the `truth.*` key (an unknown link or frame).
pub fn truth_builder(
    file: &str,
    spec: &ModelBuilder,
    truth: &TruthSpec,
    tip: &str,
) -> Result<ModelBuilder, SimError> {
    let has_link = |name: &str| spec.links.iter().any(|l| l.name == name);
    for (key, sc) in [
        ("link_mass_scale", &truth.link_mass_scale),
        ("link_inertia_scale", &truth.link_inertia_scale),
    ] {
        if let Some(LinkScale::Links(m)) = sc {
            if let Some(bad) = m.keys().find(|l| !has_link(l)) {
                return Err(err(
                    file,
                    &format!("{key}.{bad}"),
                    format!("no link named {bad:?} in the URDF"),
                ));
            }
        }
    }
    let mut b = spec.clone();
    for l in b.links.iter_mut() {
        let ms = truth
            .link_mass_scale
            .as_ref()
            .map_or(1.0, |s| s.factor(&l.name));
        let is = truth
            .link_inertia_scale
            .as_ref()
            .map_or(1.0, |s| s.factor(&l.name));
        if let Some(i) = l.inertial.as_mut() {
            i.mass *= ms;
            for v in i.inertia.iter_mut() {
                *v *= is;
            }
        }
    }
    if let Some(p) = &truth.payload {
        let frame = p.frame.clone().unwrap_or_else(|| tip.to_string());
        let parent = if has_link(&frame) {
            frame.clone()
        } else {
            // A joint frame coincides with its child link's frame.
            spec.joints
                .iter()
                .find(|j| j.name == frame)
                .map(|j| j.child.clone())
                .ok_or_else(|| {
                    err(
                        file,
                        "payload.frame",
                        format!("no link or joint named {frame:?} in the URDF"),
                    )
                })?
        };
        let mut name = "ballast_truth_payload".to_string();
        while has_link(&name) {
            name.push('_');
        }
        b.links.push(LinkSpec {
            name: name.clone(),
            inertial: Some(InertialSpec {
                mass: p.mass,
                xyz: p.com,
                rpy: [0.0; 3],
                inertia: p.inertia,
            }),
        });
        b.joints.push(JointSpec::new(
            &format!("{name}_joint"),
            JointType::Fixed,
            &parent,
            &name,
        ));
    }
    Ok(b)
}

/// Between the controller and the truth arm: the nominal saturation, then input gain, delay and
/// added friction, then the truth arm's dynamics. Allocation-free after construction (the delay
/// line is a preallocated ring).
pub struct ArmTruthActuator {
    inner: Box<dyn Actuator + Send>,
    truth: ArmPlant,
    gain: DVector<f64>,
    viscous: DVector<f64>,
    coulomb: DVector<f64>,
    delay: f64,
    ring_t: Vec<f64>,
    ring_u: Vec<DVector<f64>>,
    head: usize,
    len: usize,
    tau: DVector<f64>,
    tau_eff: DVector<f64>,
}

impl ArmTruthActuator {
    /// Wraps `inner` (the nominal saturation) around the truth arm. `max_latches` bounds the
    /// commands that can be pending within one delay (the ring's size).
    pub fn new(
        inner: Box<dyn Actuator + Send>,
        truth: ArmPlant,
        gain: DVector<f64>,
        viscous: DVector<f64>,
        coulomb: DVector<f64>,
        delay: f64,
        max_latches: usize,
    ) -> Self {
        let n = truth.nv();
        let cap = if delay > 0.0 { max_latches.max(2) } else { 0 };
        ArmTruthActuator {
            inner,
            truth,
            gain,
            viscous,
            coulomb,
            delay,
            ring_t: vec![f64::NEG_INFINITY; cap],
            ring_u: vec![DVector::zeros(n); cap],
            head: 0,
            len: 0,
            tau: DVector::zeros(n),
            tau_eff: DVector::zeros(n),
        }
    }

    /// The truth arm's model.
    pub fn model(&self) -> &std::sync::Arc<Model> {
        self.truth.model()
    }
}

impl Actuator for ArmTruthActuator {
    fn latch(&mut self, t: f64, x: &DVector<f64>, u: &DVector<f64>) -> Result<usize, SimError> {
        let sat = self.inner.latch(t, x, u)?;
        let applied = self.inner.applied();
        if self.delay > 0.0 {
            let cap = self.ring_t.len();
            // Push (t, applied); when full the oldest pending command is dropped.
            let slot = (self.head + self.len) % cap;
            self.ring_t[slot] = t;
            self.ring_u[slot].copy_from(applied);
            if self.len < cap {
                self.len += 1;
            } else {
                self.head = (self.head + 1) % cap;
            }
            // The command in force: the newest with t_j <= t - delay (+ rounding).
            let due = t - self.delay + 1e-9 * self.delay.max(1e-3);
            while self.len >= 2 && self.ring_t[(self.head + 1) % cap] <= due {
                self.head = (self.head + 1) % cap;
                self.len -= 1;
            }
            if self.ring_t[self.head] <= due {
                self.tau.copy_from(&self.ring_u[self.head]);
            } else {
                self.tau.fill(0.0);
            }
        } else {
            self.tau.copy_from(applied);
        }
        self.tau.component_mul_assign(&self.gain);
        Ok(sat)
    }

    fn dynamics(
        &mut self,
        _plant: &mut dyn Plant,
        x: &DVector<f64>,
        xdot: &mut DVector<f64>,
    ) -> Result<(), SimError> {
        let n = self.tau.len();
        // τ_eff = k ∘ u(t − delay) − D_add q̇ − c tanh(q̇/ε).
        for i in 0..n {
            let qd = x[n + i];
            self.tau_eff[i] =
                self.tau[i] - self.viscous[i] * qd - self.coulomb[i] * (qd / COULOMB_EPS).tanh();
        }
        self.truth
            .dynamics(x, &self.tau_eff, xdot)
            .map_err(|e| SimError::Control {
                time: f64::NAN,
                source: e,
            })
    }

    fn applied(&self) -> &DVector<f64> {
        self.inner.applied()
    }

    fn holds_commands(&self) -> bool {
        self.inner.holds_commands()
    }

    fn extra_names(&self) -> Vec<String> {
        self.inner.extra_names()
    }

    fn extras(&self, out: &mut [f64]) {
        self.inner.extras(out)
    }
}

/// The gain K_q (m × nv, position block) of the law at the target, for the predicted offset.
/// `None` when it cannot be formed (e.g. the Riccati solve fails).
pub fn target_position_gain(
    spec: &ControllerSpec,
    plant: &mut dyn Plant,
    x_des: &DVector<f64>,
    q: Option<&DMatrix<f64>>,
    r: Option<&DMatrix<f64>>,
) -> Option<DMatrix<f64>> {
    let n = plant.state_dim();
    let m = plant.input_dim();
    let nv = n / 2;
    match spec.kind {
        ControllerKind::PdGravity | ControllerKind::ComputedTorque => {
            let kp = match &spec.kp {
                None => DVector::from_element(
                    nv,
                    if spec.kind == ControllerKind::ComputedTorque {
                        100.0
                    } else {
                        50.0
                    },
                ),
                Some(crate::scenario::MatrixSpec::Scalar(s)) => DVector::from_element(nv, *s),
                Some(crate::scenario::MatrixSpec::Diag(v)) if v.len() == nv => {
                    DVector::from_column_slice(v)
                }
                _ => return None,
            };
            let k = DMatrix::from_diagonal(&kp);
            if spec.kind == ControllerKind::ComputedTorque {
                // u = M(q)(−kp e − kd ė) + h: at rest K_q = M(q_des) kp; M from the SDC's B block.
                let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
                plant.sdc(x_des, &mut a, &mut b).ok()?;
                let minv = b.view((nv, 0), (nv, m)).into_owned();
                Some(minv.try_inverse()? * k)
            } else {
                Some(k)
            }
        }
        _ => {
            let (q, r) = (q?, r?);
            let (mut a, mut b) = (DMatrix::zeros(n, n), DMatrix::zeros(n, m));
            plant.sdc(x_des, &mut a, &mut b).ok()?;
            let gain = match spec.kind {
                ControllerKind::Dlqr | ControllerKind::Dsdre => {
                    let ts = spec.sample_time.or_else(|| {
                        spec.horizon
                            .zip(spec.steps)
                            .map(|(h, s)| h / s.max(1) as f64)
                    })?;
                    let (ad, bd) = ballast_riccati::zoh(&a, &b, ts).ok()?;
                    ballast_riccati::dare(&ad, &bd, q, r, None).ok()?.gain
                }
                _ => ballast_riccati::care(&a, &b, q, r, None).ok()?.gain,
            };
            Some(gain.columns(0, nv).into_owned())
        }
    }
}

/// The predicted rest offset e (rad) of the module docs: gravity mismatch at the target through
/// the linearised loop. `g_m`, `g_t`: nominal and truth gravity torques; central differences
/// (step 1e-6 rad) for their Jacobians.
pub fn predicted_offset(
    k_q: &DMatrix<f64>,
    gain: &DVector<f64>,
    g_m: &mut dyn FnMut(&[f64]) -> Option<DVector<f64>>,
    g_t: &mut dyn FnMut(&[f64]) -> Option<DVector<f64>>,
    q_des: &[f64],
) -> Option<Vec<f64>> {
    let nv = q_des.len();
    let gm0 = g_m(q_des)?;
    let gt0 = g_t(q_des)?;
    let h = 1e-6;
    let mut jac = DMatrix::zeros(nv, nv);
    let mut q = q_des.to_vec();
    for j in 0..nv {
        q[j] = q_des[j] + h;
        let (mp, tp) = (g_m(&q)?, g_t(&q)?);
        q[j] = q_des[j] - h;
        let (mm, tm) = (g_m(&q)?, g_t(&q)?);
        q[j] = q_des[j];
        for i in 0..nv {
            let dgm = (mp[i] - mm[i]) / (2.0 * h);
            let dgt = (tp[i] - tm[i]) / (2.0 * h);
            jac[(i, j)] = gain[i] * k_q[(i, j)] + dgt - gain[i] * dgm;
        }
    }
    let rhs = DVector::from_fn(nv, |i, _| gain[i] * gm0[i] - gt0[i]);
    let e = jac.lu().solve(&rhs)?;
    Some(e.iter().copied().collect())
}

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

/// The predicted rest offset of an arm run (module docs), with the truth's gravity and input
/// gain when there is a `[truth]`, else the model's own (then nonzero only without gravity
/// compensation). `None` when the target gain cannot be formed.
pub fn arm_predicted_offset(
    file: &str,
    spec: &ControllerSpec,
    plant: &mut ArmPlant,
    x_des: &DVector<f64>,
    truth: Option<(&mut ArmPlant, &DVector<f64>)>,
) -> Option<Vec<f64>> {
    let n = plant.state_dim();
    let nv = n / 2;
    let m = plant.input_dim();
    let q = spec
        .q
        .as_ref()
        .and_then(|s| s.to_matrix(file, "controller.Q", n).ok());
    let r = spec
        .r
        .as_ref()
        .and_then(|s| s.to_matrix(file, "controller.R", m).ok());
    let k_q = target_position_gain(spec, plant, x_des, q.as_ref(), r.as_ref())?;
    let q_des: Vec<f64> = x_des.iter().take(nv).copied().collect();
    let gc = spec.gravity_compensation;
    let grav = |p: &mut ArmPlant, q: &[f64]| -> Option<DVector<f64>> {
        let mut x = DVector::zeros(2 * nv);
        x.rows_mut(0, nv).copy_from_slice(q);
        let mut g = DVector::zeros(nv);
        p.gravity(&x, &mut g).ok()?;
        Some(g)
    };
    let ones = DVector::from_element(nv, 1.0);
    match truth {
        Some((tp, gain)) => {
            let mut gm = |q: &[f64]| {
                if gc {
                    grav(plant, q)
                } else {
                    Some(DVector::zeros(nv))
                }
            };
            let mut gt = |q: &[f64]| grav(tp, q);
            predicted_offset(&k_q, gain, &mut gm, &mut gt, &q_des)
        }
        None => {
            let mut tp = plant.clone();
            let mut gm = |q: &[f64]| {
                if gc {
                    grav(plant, q)
                } else {
                    Some(DVector::zeros(nv))
                }
            };
            let mut gt = |q: &[f64]| grav(&mut tp, q);
            predicted_offset(&k_q, &ones, &mut gm, &mut gt, &q_des)
        }
    }
}
