//! The `[truth]` table: what differs between the simulated plant and the controller's model
//! (payload, link scales, added friction, input gain and delay for arms; mass, inertia, rotor
//! constants and efficiencies for vehicles), parsed and bounded (factors > 0, frictions ≥ 0).

use crate::SimError;
use nalgebra::DVector;
use std::collections::BTreeMap;
use toml::{Table, Value};

/// A factor for every link, or per named link.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkScale {
    /// The same factor for every link.
    All(f64),
    /// Link name → factor (others 1).
    Links(BTreeMap<String, f64>),
}

impl LinkScale {
    pub(super) fn factor(&self, link: &str) -> f64 {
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

pub(super) fn err(file: &str, key: &str, reason: impl Into<String>) -> SimError {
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
