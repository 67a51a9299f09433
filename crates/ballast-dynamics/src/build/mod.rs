//! Spec → [`Model`]: validation of a [`ModelBuilder`] and construction of the model.
//!
//! Contract: every field of the spec is checked before use (finite numbers, unique names,
//! existing links, one root, no cycle, mass ≥ 0, inertia positive semi-definite about the
//! CoM, non-zero axes, valid options), each failure a [`DynamicsError`] naming the link,
//! joint or option; bodies are numbered depth-first (`parent[i] < i`), links welded by fixed
//! or locked joints are merged into their body (`I_body = Σ X*ᵀ I_link X`), and each body's
//! inertia is stored in its joint frame. Everything here is iterative (no recursion), so deep
//! chains load in linear time. `assemble.rs` turns the walked tree into the [`Model`]
//! (subtree ends, mimic coupling, damping option, singular-pivot tolerance).
use std::collections::HashMap;

use crate::error::{DynamicsError, Warning};
use crate::joint::{joint_pose, Kind};
use crate::model::{Body, Frame, FrameKind, Loaded};
use crate::spatial::{rpy_matrix, Inertia, Pose, M3, V3};
use crate::spec::{JointSpec, JointType, LoadOptions, Mimic, ModelBuilder};

mod assemble;

use assemble::finish;

impl ModelBuilder {
    /// Validate and build with `opts`; the model is named [`ModelBuilder::name`] (`"model"`
    /// when that is empty). The builder is not changed: build it again with other options.
    pub fn build(&self, opts: &LoadOptions) -> Result<Loaded, DynamicsError> {
        let name = if self.name.is_empty() {
            "model"
        } else {
            &self.name
        };
        build(self, name, opts)
    }
}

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
        if let Some(m) = &j.mimic {
            check_finite(&[m.multiplier, m.offset], el, "mimic multiplier/offset")?;
            if !joint_index.contains_key(m.joint.as_str()) {
                return Err(DynamicsError::MimicMissingJoint {
                    joint: j.name.clone(),
                    mimicked: m.joint.clone(),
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
            if let Some(m) = &j.mimic {
                if let Some(v) = joint_index.get(m.joint.as_str()).and_then(|&si| locked[si]) {
                    locked[ji] = Some(m.multiplier * v + m.offset);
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
            let kind = if j.joint_type == JointType::Prismatic {
                Kind::Prismatic
            } else {
                Kind::Revolute
            };
            let axis = unit_axis(j.axis);
            bodies.push(Body {
                parent: parent_body,
                kind,
                axis,
                tree: x,
                tree_rot_identity: x.r == crate::spatial::M3::identity(),
                principal: crate::joint::principal_axis(kind, &axis),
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
    j: &JointSpec,
    jnames: &mut Vec<String>,
    jtypes: &mut Vec<JointType>,
    damping: &mut Vec<f64>,
    friction: &mut Vec<f64>,
    effort: &mut Vec<f64>,
    velocity: &mut Vec<f64>,
    lower: &mut Vec<f64>,
    upper: &mut Vec<f64>,
    mimic: &mut Vec<Option<Mimic>>,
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

/// `NonFinite { element, field }` unless every value is finite.
pub(crate) fn check_finite(
    vals: &[f64],
    element: impl Fn() -> String,
    field: &str,
) -> Result<(), DynamicsError> {
    if vals.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(DynamicsError::NonFinite {
            element: element(),
            field: field.into(),
        })
    }
}

/// Eigenvalues of a symmetric 3×3 matrix, ascending.
/// The matrix is scaled to unit max-norm first (no overflow for huge finite entries) and
/// the iteration is bounded; `[NaN; 3]` if it does not converge.
pub(crate) fn sym_eigenvalues(m: &M3) -> [f64; 3] {
    let s = m.amax();
    if s == 0.0 {
        return [0.0; 3];
    }
    let Some(eig) = nalgebra::SymmetricEigen::try_new(*m / s, f64::EPSILON, 10_000) else {
        return [f64::NAN; 3];
    };
    let e = eig.eigenvalues * s;
    let mut v = [e[0], e[1], e[2]];
    v.sort_by(|a, b| a.total_cmp(b));
    v
}
