//! The `[initial]` and `[target]` tables: where the run starts and where it should end up.
//!
//! Contract: `initial.q` is required, `initial.qd` defaults to zeros; the target is either
//! `target.q` (with optional `qd`) or `target.tip_position` (x, y, z in m, world frame; solved
//! by inverse kinematics from `ik_seed`, default `initial.q`), never both. Lengths are checked
//! against the plant once it is loaded ([`check_len`]); [`check_divergence`] refuses a state
//! the run would count as diverged at t = 0.

use super::value::Vector;
use crate::SimError;
use serde::Deserialize;

/// Where the run ends up.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetSpec {
    /// Joint (generalized-coordinate) target and optional velocity.
    Joints {
        /// Target coordinates.
        q: Vec<f64>,
        /// Target velocities (default zeros).
        qd: Option<Vec<f64>>,
    },
    /// Tip position in the world frame, m; solved by inverse kinematics from `seed` (default:
    /// `initial.q`).
    Tip {
        /// Target point.
        position: [f64; 3],
        /// IK seed.
        seed: Option<Vec<f64>>,
    },
}

/// Schema of `[initial]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawInitial {
    pub q: Vector,
    pub qd: Option<Vector>,
}

/// Schema of `[target]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTarget {
    pub q: Option<Vector>,
    pub qd: Option<Vector>,
    pub tip_position: Option<Vector>,
    pub ik_seed: Option<Vector>,
}

/// Checks a vector's length against the plant, naming the key.
pub fn check_len(file: &str, key: &str, v: &[f64], n: usize, what: &str) -> Result<(), SimError> {
    if v.len() != n {
        return Err(SimError::Scenario {
            file: file.to_string(),
            key: key.to_string(),
            reason: format!("expected {n} values ({what}), got {}", v.len()),
        });
    }
    Ok(())
}

/// The checked target of `raw`.
pub(super) fn target(file: &str, raw: RawTarget) -> Result<TargetSpec, SimError> {
    let err = |k: &str, reason: &str| SimError::Scenario {
        file: file.to_string(),
        key: format!("target.{k}"),
        reason: reason.into(),
    };
    let v = |x: Option<Vector>| x.map(|x| x.0);
    let (tqd, seed) = (v(raw.qd), v(raw.ik_seed));
    match (v(raw.q), v(raw.tip_position)) {
        (Some(_), Some(_)) => Err(err(
            "tip_position",
            "give either `q` or `tip_position`, not both",
        )),
        (None, None) => Err(err("q", "missing: give `q` or `tip_position`")),
        (Some(q), None) => {
            if seed.is_some() {
                return Err(err("ik_seed", "only valid with `tip_position`"));
            }
            Ok(TargetSpec::Joints { q, qd: tqd })
        }
        (None, Some(p)) => {
            check_len(file, "target.tip_position", &p, 3, "x, y, z in m")?;
            if tqd.is_some() {
                return Err(err("qd", "only valid with `q`"));
            }
            Ok(TargetSpec::Tip {
                position: [p[0], p[1], p[2]],
                seed,
            })
        }
    }
}

/// Refuses an initial or target entry at or beyond `divergence_limit` (the run would end at
/// t = 0 as "Diverged").
pub(super) fn check_divergence(
    file: &str,
    initial_q: &[f64],
    initial_qd: Option<&[f64]>,
    target: &TargetSpec,
    divergence_limit: f64,
) -> Result<(), SimError> {
    let (tq, tqd) = match target {
        TargetSpec::Joints { q, qd } => (Some(q.as_slice()), qd.as_deref()),
        TargetSpec::Tip { .. } => (None, None),
    };
    let vecs = [
        ("initial.q", Some(initial_q)),
        ("initial.qd", initial_qd),
        ("target.q", tq),
        ("target.qd", tqd),
    ];
    for (key, v) in vecs {
        if let Some((i, x)) = v.and_then(|v| {
            v.iter()
                .enumerate()
                .find(|(_, x)| x.abs() >= divergence_limit)
        }) {
            return Err(SimError::Scenario {
                file: file.to_string(),
                key: format!("{key}[{i}]"),
                reason: format!(
                    "{x:e} is beyond sim.divergence_limit = {divergence_limit:e} (the run \
                     would count as diverged at t = 0)"
                ),
            });
        }
    }
    Ok(())
}
