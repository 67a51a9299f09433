//! The `[truth]` table: the simulated plant's own parameters ([`crate::truth::TruthSpec`]),
//! read by the schema of the plant's family.
//!
//! Contract: [`RawArmTruth`] (`payload`, `link_mass_scale`, `link_inertia_scale`, `damping`,
//! `viscous`, `coulomb`, `input_gain`, `input_delay`) and [`RawVehicleTruth`] (`mass_scale`,
//! `inertia_scale`, `thrust_coefficient_scale`, `drag_coefficient_scale`, `rotor_efficiency`)
//! are `#[serde(deny_unknown_fields)]` schemas; [`read`] reads the table with the family's one
//! ([`RawTruth`]), so the first key it does not declare (in key order) is refused before any
//! value is read: `not valid for an arm (valid: …)` for a key of the other family, `unknown
//! key (valid for an arm: …)` otherwise. The values (each [`Lazy`]) are then read in
//! declaration order and bounded: every number finite, factors > 0, frictions, the delay and
//! the efficiencies ≥ 0; a per-joint or per-rotor value is a number or a non-empty array, a
//! link scale a number or a table link → number, `payload = { mass, frame, com, inertia }`
//! (`mass` required; `com` [x, y, z]; `inertia` [ixx, iyy, izz] or all six, a rigid body's).
//! Every message names `truth.<key>` (`truth.payload.mass`, `truth.damping[1]`,
//! `truth.link_mass_scale.<link>`). Lengths against the joints are checked when the truth
//! is built (`crate::truth::TruthSpec::per_joint`).

use super::value::{
    self, below, fields, from_value, is_datetime, join, type_error, type_name, Lazy,
};
use crate::truth::{LinkScale, Payload, TruthSpec};
use crate::SimError;
use serde::de::{self, DeserializeOwned, Deserializer};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::marker::PhantomData;
use toml::{Table, Value};

/// `[truth]` read with the schema of the plant's family.
#[derive(Debug, Clone)]
pub(super) enum RawTruth {
    /// The table of an arm.
    Arm(RawArmTruth),
    /// The table of a vehicle.
    Vehicle(RawVehicleTruth),
}

/// Schema of `[truth]` on an arm.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawArmTruth {
    pub payload: Option<Lazy<PayloadTable>>,
    pub link_mass_scale: Option<Lazy<RawScale>>,
    pub link_inertia_scale: Option<Lazy<RawScale>>,
    pub damping: Option<Lazy<Numbers<NonNegative>>>,
    pub viscous: Option<Lazy<Numbers<NonNegative>>>,
    pub coulomb: Option<Lazy<Numbers<NonNegative>>>,
    pub input_gain: Option<Lazy<Numbers<Positive>>>,
    pub input_delay: Option<Lazy<Number<NonNegative>>>,
}

/// Schema of `[truth]` on a vehicle.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawVehicleTruth {
    pub mass_scale: Option<Lazy<Number<Positive>>>,
    pub inertia_scale: Option<Lazy<Number<Positive>>>,
    pub thrust_coefficient_scale: Option<Lazy<Number<Positive>>>,
    pub drag_coefficient_scale: Option<Lazy<Number<Positive>>>,
    pub rotor_efficiency: Option<Lazy<Numbers<NonNegative>>>,
}

/// Schema of `truth.payload`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPayload {
    pub mass: Option<Lazy<Number<Positive>>>,
    pub frame: Option<Lazy<FrameName>>,
    pub com: Option<Lazy<Com>>,
    pub inertia: Option<Lazy<Inertia>>,
}

/// Every key of `[truth]`: the arm's, then the vehicle's, in declaration order.
pub(super) fn keys() -> Vec<&'static str> {
    let (arm, vehicle) = (fields::<RawArmTruth>(), fields::<RawVehicleTruth>());
    arm.iter().chain(vehicle).copied().collect()
}

/// The `truth.<key>` error.
fn err(file: &str, key: &str, reason: impl Into<String>) -> SimError {
    SimError::Scenario {
        file: file.into(),
        key: format!("truth.{key}"),
        reason: reason.into(),
    }
}

/// The value of `truth.<key>`, read now.
fn get<T: DeserializeOwned>(
    file: &str,
    key: &str,
    v: Option<Lazy<T>>,
) -> Result<Option<T>, SimError> {
    v.map(|v| v.get(file, &format!("truth.{key}"))).transpose()
}

/// `table` (at `truth.<key>`, `""` for `[truth]` itself) read as the schema `T`: when `T`
/// refuses it, the refused key is the first of the table (in key order) that `T` does not
/// declare, and `unknown(that key, T's keys)` words the error.
fn schema<T: DeserializeOwned>(
    file: &str,
    key: &str,
    table: Table,
    unknown: impl Fn(&str, &[&str]) -> String,
) -> Result<T, SimError> {
    let known = fields::<T>();
    from_value::<T>(Value::Table(table.clone())).map_err(|(rel, reason)| {
        let at = |k: &str| match key {
            "" => k.to_string(),
            _ => format!("{key}.{k}"),
        };
        match table.keys().find(|k| !known.contains(&k.as_str())) {
            Some(k) => err(file, &at(k), unknown(k, known)),
            None => err(file, &join(key, &rel), reason),
        }
    })
}

/// The checked `[truth]` of `raw` (a table, checked by the caller) for an arm or a `vehicle`.
pub(super) fn read(file: &str, raw: Lazy<RawTruth>, vehicle: bool) -> Result<TruthSpec, SimError> {
    let table = match raw.into_value() {
        Value::Table(t) => t,
        v => {
            return Err(SimError::Scenario {
                file: file.into(),
                key: "truth".into(),
                reason: type_error("a table", &v),
            })
        }
    };
    let (kind, other) = if vehicle {
        ("vehicle", fields::<RawArmTruth>())
    } else {
        ("arm", fields::<RawVehicleTruth>())
    };
    let unknown = |k: &str, mine: &[&str]| {
        if other.contains(&k) {
            format!("not valid for an {kind} (valid: {})", mine.join(", "))
        } else {
            format!("unknown key (valid for an {kind}: {})", mine.join(", "))
        }
    };
    let raw = if vehicle {
        RawTruth::Vehicle(schema(file, "", table, unknown)?)
    } else {
        RawTruth::Arm(schema(file, "", table, unknown)?)
    };
    // Struct expressions are evaluated as written: the keys are checked in declaration order.
    Ok(match raw {
        RawTruth::Arm(a) => TruthSpec {
            payload: a.payload.map(|p| payload(file, p)).transpose()?,
            link_mass_scale: scale(file, "link_mass_scale", a.link_mass_scale)?,
            link_inertia_scale: scale(file, "link_inertia_scale", a.link_inertia_scale)?,
            damping: get(file, "damping", a.damping)?.map(|v| v.0),
            viscous: get(file, "viscous", a.viscous)?.map(|v| v.0),
            coulomb: get(file, "coulomb", a.coulomb)?.map(|v| v.0),
            input_gain: get(file, "input_gain", a.input_gain)?.map(|v| v.0),
            input_delay: get(file, "input_delay", a.input_delay)?.map(|v| v.0),
            ..TruthSpec::default()
        },
        RawTruth::Vehicle(v) => TruthSpec {
            mass_scale: get(file, "mass_scale", v.mass_scale)?.map(|v| v.0),
            inertia_scale: get(file, "inertia_scale", v.inertia_scale)?.map(|v| v.0),
            thrust_coefficient_scale: get(
                file,
                "thrust_coefficient_scale",
                v.thrust_coefficient_scale,
            )?
            .map(|v| v.0),
            drag_coefficient_scale: get(file, "drag_coefficient_scale", v.drag_coefficient_scale)?
                .map(|v| v.0),
            rotor_efficiency: get(file, "rotor_efficiency", v.rotor_efficiency)?.map(|v| v.0),
            ..TruthSpec::default()
        },
    })
}

/// The checked `truth.payload`: its keys, then `mass` (required), `frame`, `com`, `inertia`.
fn payload(file: &str, raw: Lazy<PayloadTable>) -> Result<Payload, SimError> {
    let table = raw.get(file, "truth.payload")?.0;
    let p: RawPayload = schema(file, "payload", table, |_, known| {
        format!("unknown key (valid: {})", known.join(", "))
    })?;
    let mass = p.mass.ok_or_else(|| err(file, "payload.mass", "missing"))?;
    Ok(Payload {
        mass: mass.get(file, "truth.payload.mass")?.0,
        frame: get(file, "payload.frame", p.frame)?.map(|f| f.0),
        com: get(file, "payload.com", p.com)?.map_or([0.0; 3], |c| c.0),
        inertia: get(file, "payload.inertia", p.inertia)?.map_or([0.0; 6], |i| i.0),
    })
}

/// The checked link scale `truth.<key>`: one factor, or one per link named
/// (`truth.<key>.<link>`, checked in key order).
fn scale(
    file: &str,
    key: &str,
    raw: Option<Lazy<RawScale>>,
) -> Result<Option<LinkScale>, SimError> {
    Ok(match get(file, key, raw)? {
        None => None,
        Some(RawScale::All(s)) => Some(LinkScale::All(s)),
        Some(RawScale::Links(links)) => {
            let mut m = BTreeMap::new();
            for (link, s) in links {
                m.insert(link.clone(), s.get(file, &format!("truth.{key}.{link}"))?.0);
            }
            Some(LinkScale::Links(m))
        }
    })
}

/// A bound on a number of `[truth]`.
pub(super) trait Bound {
    /// `x` if within the bound, else the reason.
    fn check(x: f64) -> Result<f64, String>;
}

/// Any finite number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Finite;
/// A number > 0 (a factor, a mass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Positive;
/// A number ≥ 0 (a friction, a delay, an efficiency).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct NonNegative;

impl Bound for Finite {
    fn check(x: f64) -> Result<f64, String> {
        Ok(x)
    }
}

impl Bound for Positive {
    fn check(x: f64) -> Result<f64, String> {
        if x <= 0.0 {
            return Err(format!("must be > 0, got {x}"));
        }
        Ok(x)
    }
}

impl Bound for NonNegative {
    fn check(x: f64) -> Result<f64, String> {
        if x < 0.0 {
            return Err(format!("must be >= 0, got {x}"));
        }
        Ok(x)
    }
}

/// A finite TOML integer or float within `B` (`expected a number, got …`, `must be finite,
/// got …`, then `B`'s reason).
fn number<B: Bound>(v: &Value) -> Result<f64, String> {
    let x = value::number(v)?;
    if !x.is_finite() {
        return Err(format!("must be finite, got {x}"));
    }
    B::check(x)
}

/// A number within `B`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Number<B>(pub f64, PhantomData<B>);

impl<'de, B: Bound> Deserialize<'de> for Number<B> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        number::<B>(&Value::deserialize(d)?)
            .map(|x| Number(x, PhantomData))
            .map_err(de::Error::custom)
    }
}

/// One number (for every joint or rotor) or a non-empty array of numbers within `B`; an
/// entry's error names `[i]`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Numbers<B>(pub Vec<f64>, PhantomData<B>);

impl<'de, B: Bound> Deserialize<'de> for Numbers<B> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = match Value::deserialize(d)? {
            Value::Array(a) if a.is_empty() => return Err(de::Error::custom("empty array")),
            Value::Array(a) => a
                .iter()
                .enumerate()
                .map(|(i, x)| number::<B>(x).map_err(|r| below(&format!("[{i}]"), r)))
                .collect::<Result<_, D::Error>>()?,
            other => vec![number::<B>(&other).map_err(de::Error::custom)?],
        };
        Ok(Numbers(v, PhantomData))
    }
}

/// `link_mass_scale`, `link_inertia_scale`: a factor for every link, or a table link →
/// factor (each read when the scale is checked).
#[derive(Debug, Clone, PartialEq)]
pub(super) enum RawScale {
    /// The factor of every link.
    All(f64),
    /// Link name → its factor.
    Links(BTreeMap<String, Lazy<Number<Positive>>>),
}

impl<'de> Deserialize<'de> for RawScale {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        if v.is_table() && !is_datetime(&v) {
            return from_value(v)
                .map(RawScale::Links)
                .map_err(|(key, reason)| below(&key, reason));
        }
        number::<Positive>(&v)
            .map(RawScale::All)
            .map_err(de::Error::custom)
    }
}

const PAYLOAD_NOT_A_TABLE: &str = "expected a table {mass, frame, com, inertia}";

/// `truth.payload` as written: a table (`expected a table {mass, frame, com, inertia}`
/// otherwise), read as [`RawPayload`] by `payload`.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PayloadTable(Table);

impl<'de> Deserialize<'de> for PayloadTable {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            v if is_datetime(&v) => Err(de::Error::custom(PAYLOAD_NOT_A_TABLE)),
            Value::Table(t) => Ok(PayloadTable(t)),
            _ => Err(de::Error::custom(PAYLOAD_NOT_A_TABLE)),
        }
    }
}

/// `truth.payload.frame`: a link or joint frame's name.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct FrameName(pub String);

impl<'de> Deserialize<'de> for FrameName {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::String(s) => Ok(FrameName(s)),
            v => Err(de::Error::custom(format!(
                "expected a frame name, got {}",
                type_name(&v)
            ))),
        }
    }
}

/// `truth.payload.com`: [x, y, z] in m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Com(pub [f64; 3]);

impl<'de> Deserialize<'de> for Com {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match Numbers::<Finite>::deserialize(d)?.0[..] {
            [x, y, z] => Ok(Com([x, y, z])),
            _ => Err(de::Error::custom("expected [x, y, z] in m")),
        }
    }
}

/// `truth.payload.inertia` about the CoM: `[ixx, iyy, izz]` or `[ixx, ixy, ixz, iyy, iyz,
/// izz]` (kg m²), stored as the six; the principal moments are ≥ 0 and satisfy the triangle
/// inequality (to 1e-12 of the largest).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Inertia(pub [f64; 6]);

impl<'de> Deserialize<'de> for Inertia {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let i = match Numbers::<Finite>::deserialize(d)?.0[..] {
            [xx, yy, zz] => [xx, 0.0, 0.0, yy, 0.0, zz],
            [xx, xy, xz, yy, yz, zz] => [xx, xy, xz, yy, yz, zz],
            _ => {
                return Err(de::Error::custom(
                    "expected [ixx, iyy, izz] or [ixx, ixy, ixz, iyy, iyz, izz]",
                ))
            }
        };
        let m = nalgebra::Matrix3::new(i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5]);
        let e = m.symmetric_eigenvalues();
        let mut e = [e[0], e[1], e[2]];
        e.sort_by(|a, b| a.total_cmp(b));
        let tol = 1e-12 * e[2].abs().max(1e-300);
        if e[0] < -tol || e[0] + e[1] < e[2] - tol {
            return Err(de::Error::custom(format!(
                "not a rigid body's inertia (principal moments {e:?} must be >= 0 and satisfy \
                 the triangle inequality)"
            )));
        }
        Ok(Inertia(i))
    }
}
