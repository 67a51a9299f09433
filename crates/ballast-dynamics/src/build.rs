//! Validation of a [`ModelBuilder`] and construction of the [`Model`]. Everything here is
//! iterative (no recursion), so that deep chains load in linear time.
use std::collections::HashMap;

use nalgebra::DVector;

use crate::error::{DynamicsError, Warning};
use crate::model::{
    check_finite, joint_pose, sym_eigenvalues, Body, Coupling, Frame, FrameKind, JointType, Kind,
    LoadOptions, Loaded, Model, ModelBuilder,
};
use crate::spatial::{rpy_matrix, Inertia, Pose, V3};

/// Relative tolerance of the inertia checks (eigenvalues, triangle inequality).
const INERTIA_RTOL: f64 = 1e-9;
/// Absolute tolerance of the eigenvalue check, kg m²: far below any physical part (1 g of
/// 1 mm is 1e-9 kg m²), it accepts round-off garbage such as iCub's point-mass links whose
/// only non-zero entry is `ixz = 1.4e-20` or `2.4e-35`.
const INERTIA_ATOL: f64 = 1e-15;

/// (link, parent body, placement in the parent body, joint it hangs from, moving?)
type StackEntry = (usize, Option<usize>, Pose, Option<usize>, bool);

pub(crate) fn build(
    b: &ModelBuilder,
    name: &str,
    opts: &LoadOptions,
) -> Result<Loaded, DynamicsError> {
    let mut warnings = Vec::new();
    check_finite(opts.gravity.as_slice(), || "option gravity".into(), "value")?;

    // --- names, numbers -------------------------------------------------------------------
    let mut link_index: HashMap<&str, usize> = HashMap::with_capacity(b.links.len());
    for (i, l) in b.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(DynamicsError::DuplicateLink {
                link: l.name.clone(),
            });
        }
        if let Some(inr) = &l.inertial {
            let el = || format!("link '{}'", l.name);
            check_finite(&[inr.mass], el, "mass")?;
            check_finite(&inr.xyz, el, "inertial origin xyz")?;
            check_finite(&inr.rpy, el, "inertial origin rpy")?;
            check_finite(&inr.inertia, el, "inertia")?;
        }
    }
    let mut joint_index: HashMap<&str, usize> = HashMap::with_capacity(b.joints.len());
    for (i, j) in b.joints.iter().enumerate() {
        if joint_index.insert(j.name.as_str(), i).is_some() {
            return Err(DynamicsError::DuplicateJoint {
                joint: j.name.clone(),
            });
        }
    }
    for j in &b.joints {
        let el = || format!("joint '{}'", j.name);
        check_finite(&j.xyz, el, "origin xyz")?;
        check_finite(&j.rpy, el, "origin rpy")?;
        check_finite(&j.axis, el, "axis")?;
        // limits may be +-inf (URDF 1.2 "no limit"), never NaN
        for (v, f) in [
            (j.lower, "limit lower"),
            (j.upper, "limit upper"),
            (j.effort, "limit effort"),
        ] {
            if v.is_nan() {
                return Err(DynamicsError::NonFinite {
                    element: el(),
                    field: f.into(),
                });
            }
        }
        check_finite(&[j.damping], el, "dynamics damping")?;
        check_finite(&[j.friction], el, "dynamics friction")?;
        if matches!(
            j.joint_type,
            JointType::Revolute | JointType::Continuous | JointType::Prismatic
        ) {
            let n = (j.axis[0] * j.axis[0] + j.axis[1] * j.axis[1] + j.axis[2] * j.axis[2]).sqrt();
            if n < 1e-12 {
                return Err(DynamicsError::ZeroAxis {
                    joint: j.name.clone(),
                    axis: j.axis,
                });
            }
        }
        if let Some((m, mult, off)) = &j.mimic {
            check_finite(&[*mult, *off], el, "mimic multiplier/offset")?;
            if !joint_index.contains_key(m.as_str()) {
                return Err(DynamicsError::MimicMissingJoint {
                    joint: j.name.clone(),
                    mimicked: m.clone(),
                });
            }
        }
    }

    // --- topology -------------------------------------------------------------------------
    let nl = b.links.len();
    if nl == 0 {
        return Err(DynamicsError::NoRoot {
            message: "the model has no links".into(),
        });
    }
    let mut parent_joint: Vec<Option<usize>> = vec![None; nl];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); nl];
    for (ji, j) in b.joints.iter().enumerate() {
        let p = *link_index
            .get(j.parent.as_str())
            .ok_or_else(|| DynamicsError::MissingLink {
                joint: j.name.clone(),
                role: "parent",
                link: j.parent.clone(),
            })?;
        let c = *link_index
            .get(j.child.as_str())
            .ok_or_else(|| DynamicsError::MissingLink {
                joint: j.name.clone(),
                role: "child",
                link: j.child.clone(),
            })?;
        if p == c {
            return Err(DynamicsError::Cycle {
                link: j.child.clone(),
                joint: j.name.clone(),
            });
        }
        if let Some(prev) = parent_joint[c] {
            return Err(DynamicsError::MultipleParents {
                link: j.child.clone(),
                first: b.joints[prev].name.clone(),
                second: j.name.clone(),
            });
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    // urdfdom (and so Pinocchio) visits child joints in name order
    for ch in children.iter_mut() {
        ch.sort_by(|&a, &c| b.joints[a].name.as_bytes().cmp(b.joints[c].name.as_bytes()));
    }
    let roots: Vec<usize> = (0..nl).filter(|&l| parent_joint[l].is_none()).collect();
    if roots.is_empty() {
        // every link has a parent: follow parents from link 0 until a repeat
        let mut seen = vec![false; nl];
        let mut l = 0;
        while !seen[l] {
            seen[l] = true;
            l = link_index[b.joints[parent_joint[l].unwrap_or(0)].parent.as_str()];
        }
        let j = parent_joint[l]
            .map(|j| b.joints[j].name.clone())
            .unwrap_or_default();
        return Err(DynamicsError::Cycle {
            link: b.links[l].name.clone(),
            joint: j,
        });
    }
    if roots.len() > 1 {
        // a link in a cycle has a parent, so it is never a root: check cycles first so that
        // a cycle is reported as such even when it also disconnects the graph
        if let Some(e) = find_cycle(b, &link_index, &parent_joint, &roots) {
            return Err(e);
        }
        return Err(DynamicsError::MultipleRoots {
            roots: roots.iter().map(|&l| b.links[l].name.clone()).collect(),
        });
    }
    let urdf_root = roots[0];
    if let Some(e) = find_cycle(b, &link_index, &parent_joint, &roots) {
        return Err(e);
    }

    // --- inertias ---------------------------------------------------------------------------
    let mut link_inertia: Vec<Inertia> = Vec::with_capacity(nl);
    // (link, smallest eigenvalue) of the indefinite inertias
    let mut bad_inertia: Vec<(usize, f64)> = Vec::new();
    for l in &b.links {
        let Some(inr) = &l.inertial else {
            link_inertia.push(Inertia::ZERO);
            continue;
        };
        if inr.mass < 0.0 {
            return Err(DynamicsError::NegativeMass {
                link: l.name.clone(),
                mass: inr.mass,
            });
        }
        let [ixx, ixy, ixz, iyy, iyz, izz] = inr.inertia;
        let ic = crate::spatial::M3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let ev = sym_eigenvalues(&ic);
        let scale = ev[2].abs().max(ev[0].abs());
        if !(ev[0] >= -(INERTIA_RTOL * scale + INERTIA_ATOL)) {
            // reported when the link is placed: an error on a moving body, a warning on a
            // link welded to the world (its inertia never enters the dynamics)
            bad_inertia.push((link_inertia.len(), ev[0]));
        } else if ev[0] + ev[1] < ev[2] - INERTIA_RTOL * scale {
            if opts.strict {
                return Err(DynamicsError::TriangleInequality {
                    link: l.name.clone(),
                    moments: ev,
                });
            }
            warnings.push(Warning::TriangleInequality {
                link: l.name.clone(),
                moments: ev,
            });
        }
        let r = rpy_matrix(inr.rpy);
        let ic_link = r * ic * r.transpose();
        link_inertia.push(Inertia::from_com(
            inr.mass,
            V3::new(inr.xyz[0], inr.xyz[1], inr.xyz[2]),
            ic_link,
        ));
    }

    // --- locking and chain ------------------------------------------------------------------
    let mut locked: Vec<Option<f64>> = vec![None; b.joints.len()];
    for (jn, v) in &opts.lock {
        let Some(&ji) = joint_index.get(jn.as_str()) else {
            return Err(DynamicsError::UnknownJoint {
                joint: jn.clone(),
                reason: "cannot lock a joint that is not in the model".into(),
            });
        };
        if b.joints[ji].joint_type == JointType::Fixed {
            return Err(DynamicsError::UnknownJoint {
                joint: jn.clone(),
                reason: "cannot lock a fixed joint".into(),
            });
        }
        if !v.is_finite() {
            return Err(DynamicsError::NonFinite {
                element: format!("lock of joint '{jn}'"),
                field: "value".into(),
            });
        }
        locked[ji] = Some(*v);
    }
    let mut root = urdf_root;
    if let Some((base, tip)) = &opts.chain {
        let bl = *link_index
            .get(base.as_str())
            .ok_or_else(|| DynamicsError::UnknownLink { link: base.clone() })?;
        let tl = *link_index
            .get(tip.as_str())
            .ok_or_else(|| DynamicsError::UnknownLink { link: tip.clone() })?;
        let mut on_path = vec![false; b.joints.len()];
        let mut l = tl;
        while l != bl {
            let Some(pj) = parent_joint[l] else {
                return Err(DynamicsError::NoChain {
                    base: base.clone(),
                    tip: tip.clone(),
                });
            };
            on_path[pj] = true;
            l = link_index[b.joints[pj].parent.as_str()];
        }
        for (ji, j) in b.joints.iter().enumerate() {
            // a coupled mimic joint is not a coordinate: it follows its mimicked joint (or is
            // locked with it, below)
            let coupled = opts.enforce_mimic && j.mimic.is_some();
            if !on_path[ji] && j.joint_type != JointType::Fixed && locked[ji].is_none() && !coupled
            {
                locked[ji] = Some(0.0);
            }
        }
        root = bl;
    }

    // a coupled mimic joint whose mimicked joint is locked at v is locked at mult v + offset
    if opts.enforce_mimic {
        for (ji, j) in b.joints.iter().enumerate() {
            if j.joint_type == JointType::Fixed || locked[ji].is_some() {
                continue;
            }
            if let Some((src, mult, off)) = &j.mimic {
                if let Some(v) = joint_index.get(src.as_str()).and_then(|&si| locked[si]) {
                    locked[ji] = Some(mult * v + off);
                }
            }
        }
    }

    // --- depth-first construction -----------------------------------------------------------
    let mut bodies: Vec<Body> = Vec::new();
    let mut jnames = Vec::new();
    let mut jtypes = Vec::new();
    let (mut damping, mut friction, mut effort, mut velocity, mut lower, mut upper) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    let mut mimic = Vec::new();
    let mut link_frames: Vec<Frame> = Vec::new();
    let mut joint_frames: Vec<Frame> = Vec::new();
    let mut leaves = Vec::new();
    // (link, parent body, placement in the parent body, joint it hangs from, moving?)
    let mut stack: Vec<StackEntry> = vec![(root, None, Pose::IDENTITY, None, false)];
    // root link and links welded to it: the floating base body (unused for a fixed base)
    let mut base_inertia = Inertia::ZERO;
    while let Some((l, parent_body, x, via, moving)) = stack.pop() {
        let (body, x) = if moving {
            let ji = via.unwrap_or(0);
            let j = &b.joints[ji];
            let bi = bodies.len();
            bodies.push(Body {
                parent: parent_body,
                kind: if j.joint_type == JointType::Prismatic {
                    Kind::Prismatic
                } else {
                    Kind::Revolute
                },
                axis: unit_axis(j.axis),
                tree: x,
                tree_rot_identity: x.r == crate::spatial::M3::identity(),
                inertia: Inertia::ZERO,
                com: V3::zeros(),
                icom: crate::spatial::M3::zeros(),
            });
            push_joint_data(
                j,
                &mut jnames,
                &mut jtypes,
                &mut damping,
                &mut friction,
                &mut effort,
                &mut velocity,
                &mut lower,
                &mut upper,
                &mut mimic,
            );
            (Some(bi), Pose::IDENTITY)
        } else {
            (parent_body, x)
        };
        if let Some(ji) = via {
            joint_frames.push(Frame {
                name: b.joints[ji].name.clone(),
                kind: FrameKind::Joint,
                body,
                placement: x,
            });
        }
        link_frames.push(Frame {
            name: b.links[l].name.clone(),
            kind: FrameKind::Link,
            body,
            placement: x,
        });
        if let Some(&(_, min_eigenvalue)) = bad_inertia.iter().find(|(bl, _)| *bl == l) {
            // on a floating base every link moves
            if body.is_some() || opts.strict || opts.floating_base {
                return Err(DynamicsError::InvalidInertia {
                    link: b.links[l].name.clone(),
                    min_eigenvalue,
                });
            }
            warnings.push(Warning::IgnoredInvalidInertia {
                link: b.links[l].name.clone(),
                min_eigenvalue,
            });
        }
        let li = link_inertia[l].transformed(&x);
        match body {
            Some(bi) => bodies[bi].inertia.add_assign(&li),
            None => base_inertia.add_assign(&li),
        }
        if children[l].is_empty() {
            leaves.push(b.links[l].name.clone());
        }
        for &ji in children[l].iter().rev() {
            let j = &b.joints[ji];
            let c = link_index[j.child.as_str()];
            let origin = x.compose(&Pose::from_xyz_rpy(j.xyz, j.rpy));
            let kind = match j.joint_type {
                JointType::Prismatic => Some(Kind::Prismatic),
                JointType::Revolute | JointType::Continuous => Some(Kind::Revolute),
                JointType::Fixed => None,
                // fixed base only; such a joint above a chain's base is never visited
                JointType::Floating | JointType::Planar | JointType::Spherical => {
                    return Err(DynamicsError::UnsupportedJointType {
                        joint: j.name.clone(),
                        joint_type: j.joint_type.as_str().into(),
                    })
                }
            };
            match (kind, locked[ji]) {
                (Some(_), None) => stack.push((c, body, origin, Some(ji), true)),
                (Some(kind), Some(v)) => {
                    let xc = origin.compose(&joint_pose(kind, &unit_axis(j.axis), v));
                    stack.push((c, body, xc, Some(ji), false));
                }
                (None, _) => stack.push((c, body, origin, Some(ji), false)),
            }
        }
    }
    finish(
        b,
        name,
        opts,
        warnings,
        bodies,
        jnames,
        jtypes,
        damping,
        friction,
        effort,
        velocity,
        lower,
        upper,
        mimic,
        link_frames,
        joint_frames,
        leaves,
        opts.floating_base.then_some(base_inertia),
    )
}

fn unit_axis(a: [f64; 3]) -> V3 {
    let v = V3::new(a[0], a[1], a[2]);
    let n = v.norm();
    if n > 0.0 {
        v / n
    } else {
        V3::new(1.0, 0.0, 0.0)
    }
}

#[allow(clippy::too_many_arguments)]
fn push_joint_data(
    j: &crate::model::JointSpec,
    jnames: &mut Vec<String>,
    jtypes: &mut Vec<JointType>,
    damping: &mut Vec<f64>,
    friction: &mut Vec<f64>,
    effort: &mut Vec<f64>,
    velocity: &mut Vec<f64>,
    lower: &mut Vec<f64>,
    upper: &mut Vec<f64>,
    mimic: &mut Vec<Option<(String, f64, f64)>>,
) {
    jnames.push(j.name.clone());
    jtypes.push(j.joint_type);
    damping.push(j.damping);
    friction.push(j.friction);
    effort.push(if j.effort > 0.0 {
        j.effort
    } else {
        f64::INFINITY
    });
    velocity.push(if j.velocity > 0.0 {
        j.velocity
    } else {
        f64::INFINITY
    });
    if j.joint_type == JointType::Continuous || !(j.lower < j.upper) {
        lower.push(f64::NEG_INFINITY);
        upper.push(f64::INFINITY);
    } else {
        lower.push(j.lower);
        upper.push(j.upper);
    }
    mimic.push(j.mimic.clone());
}

/// The mimic couplings of `LoadOptions::enforce_mimic`: every moving body with a `<mimic>`
/// follows the body of its mimicked joint, `q_i = multiplier q_source + offset`.
fn couple(
    b: &ModelBuilder,
    jnames: &[String],
    mimic: &[Option<(String, f64, f64)>],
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
        let Some((src, mult, off)) = &mimic[i] else {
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
            joints.push((jnames[i].clone(), jnames[k].clone(), mu, off));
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

fn find_cycle(
    b: &ModelBuilder,
    link_index: &HashMap<&str, usize>,
    parent_joint: &[Option<usize>],
    roots: &[usize],
) -> Option<DynamicsError> {
    // every link has at most one parent; a link not reachable from a root lies on or below a
    // cycle. Walk up from it until a link repeats.
    let nl = b.links.len();
    let mut state = vec![0u8; nl]; // 0 unknown, 1 reaches a root, 2 on current walk
    for &r in roots {
        state[r] = 1;
    }
    let mut walk = Vec::new();
    for start in 0..nl {
        if state[start] != 0 {
            continue;
        }
        walk.clear();
        let mut l = start;
        loop {
            match state[l] {
                1 => break,
                2 => {
                    let j = parent_joint[l]
                        .map(|j| b.joints[j].name.clone())
                        .unwrap_or_default();
                    return Some(DynamicsError::Cycle {
                        link: b.links[l].name.clone(),
                        joint: j,
                    });
                }
                _ => {
                    state[l] = 2;
                    walk.push(l);
                    match parent_joint[l] {
                        Some(pj) => l = link_index[b.joints[pj].parent.as_str()],
                        None => break,
                    }
                }
            }
        }
        for &w in &walk {
            state[w] = 1;
        }
    }
    None
}

#[allow(clippy::too_many_arguments)]
fn finish(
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
    mimic: Vec<Option<(String, f64, f64)>>,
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
            if let Some((mm, _, _)) = m {
                warnings.push(Warning::MimicIndependent {
                    joint: jnames[i].clone(),
                    mimicked: mm.clone(),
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
        crate::model::Damping::Urdf => damping,
        crate::model::Damping::None => vec![0.0; damping.len()],
        crate::model::Damping::Values(v) => {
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
            joint: crate::model::ROOT_JOINT.into(),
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
