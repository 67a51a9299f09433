//! The walked tree → [`Model`]: subtree ends (`subtree_end[i]`, DFS order makes every subtree
//! contiguous), massless-subtree warnings, the mimic coupling of
//! [`LoadOptions::enforce_mimic`] (`q_i = multiplier q_source + offset`, `G = ∂q_body/∂q`),
//! the damping option, the per-coordinate vectors without the coupled joints, and the pivot
//! tolerance `1e-13 Σ (m + tr I)` below which ABA and Cholesky report a singular mass matrix.
use std::collections::HashMap;

use nalgebra::DVector;

use crate::error::{DynamicsError, Warning};
use crate::joint::Coupling;
use crate::model::{Body, Frame, Loaded, Model, ROOT_JOINT};
use crate::spatial::Inertia;
use crate::spec::{CoupledMimic, Damping, JointType, LoadOptions, Mimic, ModelBuilder};

#[allow(clippy::too_many_arguments)]
pub(super) fn finish(
    b: &ModelBuilder,
    name: &str,
    opts: &LoadOptions,
    mut warnings: Vec<Warning>,
    mut bodies: Vec<Body>,
    jnames: Vec<String>,
    jtypes: Vec<JointType>,
    damping: Vec<f64>,
    friction: Vec<f64>,
    effort: Vec<f64>,
    velocity: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    mimic: Vec<Option<Mimic>>,
    link_frames: Vec<Frame>,
    joint_frames: Vec<Frame>,
    leaves: Vec<String>,
    base: Option<Inertia>,
) -> Result<Loaded, DynamicsError> {
    let n = bodies.len();
    for b in bodies.iter_mut() {
        (b.com, b.icom) = b.inertia.com_form();
    }
    // subtree ends (DFS order: a body's subtree is contiguous)
    let mut subtree_end: Vec<usize> = (1..=n).collect();
    for i in (0..n).rev() {
        if let Some(p) = bodies[i].parent {
            subtree_end[p] = subtree_end[p].max(subtree_end[i]);
        }
    }
    // massless subtrees (M singular at every q)
    let mut sub_mass: Vec<f64> = bodies
        .iter()
        .map(|b| b.inertia.m + b.inertia.i.trace())
        .collect();
    for i in (0..n).rev() {
        if let Some(p) = bodies[i].parent {
            sub_mass[p] += sub_mass[i];
        }
    }
    let coupling = if opts.enforce_mimic {
        couple(b, &jnames, &mimic)?
    } else {
        for (i, m) in mimic.iter().enumerate() {
            if let Some(mm) = m {
                warnings.push(Warning::MimicIndependent {
                    joint: jnames[i].clone(),
                    mimicked: mm.joint.clone(),
                });
            }
        }
        None
    };
    // per-coordinate vectors: drop the coupled bodies
    let keep = |i: usize| coupling.as_ref().is_none_or(|c| c.source[i].is_none());
    // a massless coupled body moves with its source: only coordinates make M singular
    for i in 0..n {
        if sub_mass[i] == 0.0 && keep(i) {
            warnings.push(Warning::MasslessSubtree {
                joint: jnames[i].clone(),
            });
        }
    }
    fn filter<T: Clone>(v: Vec<T>, keep: &dyn Fn(usize) -> bool) -> Vec<T> {
        v.into_iter()
            .enumerate()
            .filter(|(i, _)| keep(*i))
            .map(|(_, x)| x)
            .collect()
    }
    let jnames = filter(jnames, &keep);
    let jtypes = filter(jtypes, &keep);
    let damping = filter(damping, &keep);
    let damping = match &opts.damping {
        Damping::Urdf => damping,
        Damping::None => vec![0.0; damping.len()],
        Damping::Values(v) => {
            if v.len() != damping.len() {
                return Err(DynamicsError::InvalidOption {
                    option: "damping",
                    reason: format!(
                        "expected {} values (one per moving joint: {}), got {}",
                        damping.len(),
                        jnames.join(", "),
                        v.len()
                    ),
                });
            }
            if let Some(i) = v.iter().position(|d| !(d.is_finite() && *d >= 0.0)) {
                return Err(DynamicsError::InvalidOption {
                    option: "damping",
                    reason: format!(
                        "joint '{}': damping {} must be finite and >= 0",
                        jnames[i], v[i]
                    ),
                });
            }
            v.clone()
        }
    };
    let friction = filter(friction, &keep);
    let effort = filter(effort, &keep);
    let velocity = filter(velocity, &keep);
    let lower = filter(lower, &keep);
    let upper = filter(upper, &keep);
    let mimic = filter(mimic, &keep);
    let nj = jnames.len();
    let base_scale = base.map_or(0.0, |b| b.m + b.i.trace());
    if base.is_some()
        && base_scale
            + sub_mass
                .iter()
                .zip(&bodies)
                .filter(|(_, b)| b.parent.is_none())
                .map(|(s, _)| s)
                .sum::<f64>()
            == 0.0
    {
        warnings.push(Warning::MasslessSubtree {
            joint: ROOT_JOINT.into(),
        });
    }
    let scale: f64 = bodies
        .iter()
        .map(|b| b.inertia.m + b.inertia.i.trace())
        .sum::<f64>()
        + base_scale;
    let pivot_tol = 1e-13 * scale.max(f64::MIN_POSITIVE);
    let mut frames = link_frames;
    frames.extend(joint_frames);
    let mut frame_index = HashMap::with_capacity(frames.len());
    for (i, f) in frames.iter().enumerate() {
        frame_index.entry(f.name.clone()).or_insert(i);
    }
    Ok(Loaded {
        model: Model {
            bodies,
            nj,
            base,
            coupling,
            subtree_end,
            joint_names: jnames,
            joint_types: jtypes,
            frames,
            frame_index,
            damping: DVector::from_vec(damping),
            friction: DVector::from_vec(friction),
            effort: DVector::from_vec(effort),
            velocity: DVector::from_vec(velocity),
            lower: DVector::from_vec(lower),
            upper: DVector::from_vec(upper),
            gravity: opts.gravity,
            leaves,
            chain_tip: opts.chain.as_ref().map(|c| c.1.clone()),
            mimic,
            name: name.into(),
            pivot_tol,
        },
        warnings,
    })
}

/// The mimic couplings of `LoadOptions::enforce_mimic`: every moving body with a `<mimic>`
/// follows the body of its mimicked joint, `q_i = multiplier q_source + offset`.
fn couple(
    b: &ModelBuilder,
    jnames: &[String],
    mimic: &[Option<Mimic>],
) -> Result<Option<Coupling>, DynamicsError> {
    if mimic.iter().all(|m| m.is_none()) {
        return Ok(None);
    }
    let n = jnames.len();
    let body_of: HashMap<&str, usize> = jnames
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let mut source = vec![None; n];
    for i in 0..n {
        let Some(Mimic {
            joint: src,
            multiplier: mult,
            offset: off,
        }) = &mimic[i]
        else {
            continue;
        };
        let reason = |r: String| DynamicsError::InvalidMimic {
            joint: jnames[i].clone(),
            reason: r,
        };
        let Some(&k) = body_of.get(src.as_str()) else {
            let fixed = b
                .joints
                .iter()
                .any(|j| j.name == *src && j.joint_type == JointType::Fixed);
            return Err(reason(if fixed {
                format!("it mimics '{src}', a fixed joint")
            } else {
                format!("it mimics '{src}', which is not a moving joint of the model")
            }));
        };
        if k == i {
            return Err(reason("it mimics itself".into()));
        }
        if mimic[k].is_some() {
            return Err(reason(format!(
                "it mimics '{src}', itself a mimic joint (chains of mimic joints are not \
                 supported)"
            )));
        }
        source[i] = Some((k, *mult, *off));
    }
    let mut coord = vec![0; n];
    let mut c = 0;
    for i in 0..n {
        if source[i].is_none() {
            coord[i] = c;
            c += 1;
        }
    }
    let (mut mult, mut offset) = (vec![1.0; n], vec![0.0; n]);
    let mut joints = Vec::new();
    for i in 0..n {
        if let Some((k, mu, off)) = source[i] {
            coord[i] = coord[k];
            mult[i] = mu;
            offset[i] = off;
            joints.push(CoupledMimic {
                joint: jnames[i].clone(),
                mimic: Mimic {
                    joint: jnames[k].clone(),
                    multiplier: mu,
                    offset: off,
                },
            });
        }
    }
    Ok(Some(Coupling {
        coord,
        mult,
        offset,
        source: source.iter().map(|s| s.map(|x| x.0)).collect(),
        joints,
    }))
}
