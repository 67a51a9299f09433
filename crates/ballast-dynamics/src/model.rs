//! The built, immutable [`Model`]: bodies in depth-first order (`parent[i] < i`), each with its
//! joint (kind, axis, placement `X_tree` in the parent at q = 0) and its spatial inertia in the
//! body frame; frames (links and joints) attached to bodies; per-joint limits, damping and
//! friction; the optional floating base and mimic coupling. Contract: a `Model` is only made by
//! the builder (`build.rs`), which has validated everything; after that it never changes
//! (`Send + Sync`), and the algorithms read it together with a [`Data`](crate::Data) workspace.
//! Loading (URDF text → spec → `Model`) lives in `urdf.rs` and `build.rs`.
use std::collections::HashMap;

use nalgebra::{DVector, Vector3};

use crate::error::{DynamicsError, Warning};
use crate::joint::{Coupling, Kind};
use crate::spatial::{Inertia, Pose, M3, V3};
use crate::spec::{CoupledMimic, JointType, Mimic};

/// A loaded model and the loader's warnings.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The model.
    pub model: Model,
    /// What the loader found questionable but accepted (see [`Warning`]).
    pub warnings: Vec<Warning>,
}

/// Index of a frame (link or joint) in a [`Model`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FrameId(pub(crate) usize);

impl FrameId {
    /// The index (links first, then joints, as in [`Model::frame_names`]).
    pub fn index(&self) -> usize {
        self.0
    }
}

/// What a frame stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// A link frame (also of links merged into a body through fixed or locked joints).
    Link,
    /// A joint frame (= the frame of the joint's child link).
    Joint,
}

#[derive(Clone, Debug)]
pub(crate) struct Frame {
    pub name: String,
    pub kind: FrameKind,
    /// Body the frame is attached to; `None` = world (root link and what is welded to it).
    pub body: Option<usize>,
    pub placement: Pose,
}

/// One moving body (= one moving joint and the links merged into its child).
#[derive(Clone, Debug)]
pub(crate) struct Body {
    pub parent: Option<usize>,
    pub kind: Kind,
    pub axis: V3,
    /// Placement of the joint frame in the parent body frame at q = 0.
    pub tree: Pose,
    /// `tree.r` is exactly the identity (forward kinematics then skips a 3 × 3 product).
    pub tree_rot_identity: bool,
    /// `Some(k)` for a revolute joint about `±e_k` ([`crate::joint::principal_axis`]).
    pub principal: Option<usize>,
    /// Inertia of the body (all merged links) in the body (joint) frame.
    pub inertia: Inertia,
    /// The same as CoM `c` (body frame; 0 if massless) and rotational inertia about the CoM,
    /// for the cheaper world-frame transform of CRBA and the Coriolis matrix.
    pub com: V3,
    pub icom: M3,
}

/// Immutable multibody model (fixed or floating base). Bodies are numbered in depth-first
/// order of the kinematic tree (every joint after its parent), which is the order of all joint
/// vectors; a body whose `parent` is `None` hangs from the world (fixed base) or from the
/// floating base body.
#[derive(Clone, Debug)]
pub struct Model {
    pub(crate) bodies: Vec<Body>,
    /// Number of joint coordinates (= bodies unless mimic joints are coupled); the floating
    /// base's 6 (velocity) or 7 (position) coordinates come first and are not counted here.
    pub(crate) nj: usize,
    /// Inertia of the floating base (root link and the links welded to it) in the base frame;
    /// `None` for a fixed base.
    pub(crate) base: Option<Inertia>,
    pub(crate) coupling: Option<Coupling>,
    /// One past the last body of the subtree rooted at each body (subtrees are contiguous).
    pub(crate) subtree_end: Vec<usize>,
    pub(crate) joint_names: Vec<String>,
    pub(crate) joint_types: Vec<JointType>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) frame_index: HashMap<String, usize>,
    pub(crate) damping: DVector<f64>,
    pub(crate) friction: DVector<f64>,
    pub(crate) effort: DVector<f64>,
    pub(crate) velocity: DVector<f64>,
    pub(crate) lower: DVector<f64>,
    pub(crate) upper: DVector<f64>,
    pub(crate) gravity: V3,
    /// Leaf links (no child links at all), for `default_tip_frame`.
    pub(crate) leaves: Vec<String>,
    /// Tip link of `LoadOptions::chain`, for `default_tip_frame`.
    pub(crate) chain_tip: Option<String>,
    pub(crate) mimic: Vec<Option<Mimic>>,
    pub(crate) name: String,
    /// Pivot below which ABA / Cholesky report a singular mass matrix.
    pub(crate) pivot_tol: f64,
}

impl Model {
    /// Number of velocity coordinates: one per joint, plus 6 for a floating base (first).
    pub fn nv(&self) -> usize {
        self.nj + self.v_offset()
    }
    /// Number of position coordinates: one per joint (continuous joints take an angle), plus
    /// 7 for a floating base (position, then quaternion `qx, qy, qz, qw`): `nv + 1` then.
    pub fn nq(&self) -> usize {
        self.nj + self.q_offset()
    }
    /// Whether the model has a free-flyer base ([`LoadOptions::floating_base`](crate::LoadOptions::floating_base)).
    pub fn is_floating(&self) -> bool {
        self.base.is_some()
    }
    /// Index of the first joint coordinate in `v` (6 for a floating base, else 0).
    pub fn v_offset(&self) -> usize {
        if self.base.is_some() {
            6
        } else {
            0
        }
    }
    /// Index of the first joint coordinate in `q` (7 for a floating base, else 0).
    pub fn q_offset(&self) -> usize {
        if self.base.is_some() {
            7
        } else {
            0
        }
    }
    /// Name of velocity coordinate `i`: the floating base's are `root_joint` (Pinocchio's
    /// name of the free-flyer), the others the joint names.
    pub fn coordinate_name(&self, i: usize) -> &str {
        let o = self.v_offset();
        if i < o {
            ROOT_JOINT
        } else {
            self.joint_names.get(i - o).map_or("?", |s| s.as_str())
        }
    }
    /// The neutral configuration (length nq): joints at 0, a floating base at the origin with
    /// the identity quaternion `(0, 0, 0, 1)`.
    pub fn neutral_configuration(&self) -> DVector<f64> {
        let mut q = DVector::zeros(self.nq());
        if self.base.is_some() {
            q[6] = 1.0;
        }
        q
    }
    /// Mass of the floating base body (root link and links welded to it), kg; 0 if fixed.
    pub fn base_mass(&self) -> f64 {
        self.base.map_or(0.0, |b| b.m)
    }
    /// Number of moving bodies (= `nv`, plus the coupled mimic joints with `enforce_mimic`).
    pub fn n_bodies(&self) -> usize {
        self.bodies.len()
    }
    /// Mimic joints coupled by `enforce_mimic`, `q_joint = multiplier q_mimicked + offset`.
    /// Empty otherwise.
    pub fn coupled_mimic_joints(&self) -> &[CoupledMimic] {
        self.coupling.as_ref().map_or(&[], |c| &c.joints)
    }
    /// `<robot name>` (or the builder's name).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Names of the moving joints, in vector order (parents first). A floating base is not
    /// listed (its coordinates come first in `q` and `v`).
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    /// URDF type of each moving joint (revolute, continuous or prismatic).
    pub fn joint_types(&self) -> &[JointType] {
        &self.joint_types
    }
    /// Index of the parent moving joint of each joint (`None` = world).
    /// With coupled mimic joints: the coordinate of the parent body (for a coupled parent,
    /// that of the joint it mimics).
    pub fn parents(&self) -> Vec<Option<usize>> {
        match &self.coupling {
            None => self.bodies.iter().map(|b| b.parent).collect(),
            Some(c) => (0..self.bodies.len())
                .filter(|&i| c.source[i].is_none())
                .map(|i| self.bodies[i].parent.map(|p| c.coord[p]))
                .collect(),
        }
    }
    /// Viscous damping per joint from URDF `<dynamics damping>` (N m s/rad or N s/m).
    /// Not used by the algorithms: the plant adds `D q̇` itself.
    pub fn damping(&self) -> &DVector<f64> {
        &self.damping
    }
    /// Coulomb friction per joint from URDF `<dynamics friction>`; not used by the algorithms.
    pub fn friction(&self) -> &DVector<f64> {
        &self.friction
    }
    /// Effort limit per joint, `|τ| <= limit`; `f64::INFINITY` where absent or 0.
    pub fn effort_limits(&self) -> &DVector<f64> {
        &self.effort
    }
    /// Velocity limit per joint; `f64::INFINITY` where absent or 0.
    pub fn velocity_limits(&self) -> &DVector<f64> {
        &self.velocity
    }
    /// Lower position limit per joint; `-inf` where none (continuous joints, or URDF
    /// placeholders `lower >= upper`).
    pub fn lower_limits(&self) -> &DVector<f64> {
        &self.lower
    }
    /// Upper position limit per joint; `+inf` where none.
    pub fn upper_limits(&self) -> &DVector<f64> {
        &self.upper
    }
    /// World gravity vector (m/s²).
    pub fn gravity_vector(&self) -> Vector3<f64> {
        self.gravity
    }
    /// The `<mimic>` relation of each joint (informative only unless coupled by
    /// `enforce_mimic`).
    pub fn mimic(&self) -> &[Option<Mimic>] {
        &self.mimic
    }
    /// Total mass of the moving bodies (kg), the floating base included.
    pub fn moving_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.m).sum::<f64>() + self.base_mass()
    }
    /// A frame by name: any link (also links merged through fixed or locked joints) or joint.
    /// Link names take precedence over joint names.
    pub fn frame_id(&self, name: &str) -> Option<FrameId> {
        self.frame_index.get(name).map(|&i| FrameId(i))
    }
    /// A frame by name and kind (a link and a joint may share a name, as in SO-100's
    /// `gripper`).
    pub fn frame_id_of_kind(&self, name: &str, kind: FrameKind) -> Option<FrameId> {
        self.frames
            .iter()
            .position(|f| f.kind == kind && f.name == name)
            .map(FrameId)
    }
    /// Like [`Model::frame_id`], with an `UnknownFrame` error.
    pub fn frame(&self, name: &str) -> Result<FrameId, DynamicsError> {
        self.frame_id(name)
            .ok_or_else(|| DynamicsError::UnknownFrame { frame: name.into() })
    }
    /// Names of all frames (links first, then joints).
    pub fn frame_names(&self) -> Vec<&str> {
        self.frames.iter().map(|f| f.name.as_str()).collect()
    }
    /// Name of a frame.
    pub fn frame_name(&self, f: FrameId) -> Option<&str> {
        self.frames.get(f.0).map(|fr| fr.name.as_str())
    }
    /// Kind of a frame.
    pub fn frame_kind(&self, f: FrameId) -> Option<FrameKind> {
        self.frames.get(f.0).map(|fr| fr.kind)
    }
    /// Leaf links of the kinematic tree.
    pub fn leaf_links(&self) -> &[String] {
        &self.leaves
    }
    /// The default tip frame, a link:
    /// 1. with `LoadOptions::chain`, the chain's tip link;
    /// 2. the only leaf link, or the only leaf link on a moving body (leaves welded to the
    ///    world, such as UR's `base`, do not count);
    /// 3. for a serial model (every moving joint has at most one moving child) whose last
    ///    moving body carries several leaves through fixed joints (UR's `ee_link` and
    ///    `tool0`), the child link of the last moving joint (UR's `wrist_3_link`).
    ///
    /// Otherwise (a tree) `AmbiguousTip`, listing the leaves.
    pub fn default_tip_frame(&self) -> Result<FrameId, DynamicsError> {
        if let Some(t) = &self.chain_tip {
            if let Some(f) = self.frame_id_of_kind(t, FrameKind::Link) {
                return Ok(f);
            }
        }
        if self.leaves.len() == 1 {
            return self.frame(&self.leaves[0]);
        }
        let body_of = |name: &str| {
            self.frame_id_of_kind(name, FrameKind::Link)
                .and_then(|f| self.frames[f.0].body)
        };
        let moving: Vec<&String> = self
            .leaves
            .iter()
            .filter(|l| body_of(l).is_some())
            .collect();
        if moving.len() == 1 {
            return self.frame(moving[0]);
        }
        let n = self.bodies.len();
        // depth-first numbering: a serial model has parent(i) = i - 1
        let serial = n > 0
            && self.bodies[0].parent.is_none()
            && (1..n).all(|i| self.bodies[i].parent == Some(i - 1));
        if serial {
            let last = n - 1;
            let on_last: Vec<&&String> =
                moving.iter().filter(|l| body_of(l) == Some(last)).collect();
            if on_last.len() == 1 {
                return self.frame(on_last[0]);
            }
            // the first link frame of a body is the child link of its joint
            if let Some(i) = self
                .frames
                .iter()
                .position(|f| f.kind == FrameKind::Link && f.body == Some(last))
            {
                return Ok(FrameId(i));
            }
        }
        Err(DynamicsError::AmbiguousTip {
            leaves: self.leaves.clone(),
        })
    }

    pub(crate) fn check_frame(&self, f: FrameId) -> Result<&Frame, DynamicsError> {
        self.frames.get(f.0).ok_or(DynamicsError::InvalidFrameId {
            id: f.0,
            count: self.frames.len(),
        })
    }
}

/// Name of the free-flyer joint in error messages (Pinocchio's name for it).
pub(crate) const ROOT_JOINT: &str = "root_joint";
