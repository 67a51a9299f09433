//! The immutable [`Model`], its programmatic [`ModelBuilder`] and the loading options.
use std::collections::HashMap;

use nalgebra::{DVector, Vector3};

use crate::error::{DynamicsError, Warning};
use crate::spatial::{axis_angle, sin_cos, Inertia, Pose, M3, V3};

/// Options of the loader. `Default`: nothing locked, whole tree, not strict,
/// gravity (0, 0, −9.81) m/s², mimic joints independent.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadOptions {
    /// Joints to lock (treated as fixed) at the given coordinate (rad or m).
    pub lock: Vec<(String, f64)>,
    /// Keep only the chain `(base_link, tip_link)`: `base_link` is welded to the world, links
    /// that are not below it are dropped, moving joints below it that are off the path to
    /// `tip_link` are locked at 0 (or at their `lock` value) so their mass stays.
    pub chain: Option<(String, String)>,
    /// Turn physically questionable data (triangle inequality of the principal moments)
    /// into errors instead of warnings.
    pub strict: bool,
    /// World gravity, m/s².
    pub gravity: Vector3<f64>,
    /// Enforce `<mimic>` couplings: a moving joint with `<mimic joint="j" multiplier="a"
    /// offset="b"/>` follows `q = a q_j + b` and is not a coordinate of the model (nv is
    /// reduced; the algorithms give the reduced terms `Gᵀ M G`, `Gᵀ τ`, ... with the constant
    /// Jacobian `G = ∂q_full/∂q`). Mimicking a fixed joint or another mimic joint is an
    /// `InvalidMimic` error; a mimic joint whose mimicked joint is locked at `v` is locked
    /// at `a v + b`. `<mimic>` on fixed joints has no effect. Default `false` (independent
    /// joints with a `MimicIndependent` warning, as Pinocchio's default).
    pub enforce_mimic: bool,
    /// Put a free-flyer joint (Pinocchio's `JointModelFreeFlyer`) between the world and the
    /// URDF root link (or the chain's base link): `q = [x, y, z, qx, qy, qz, qw, joints…]`
    /// (base position in the world, unit quaternion world-from-base), `v = [linear, angular,
    /// joint rates…]` with the base twist in the base frame; `nq = nv + 1`. The root link and
    /// the links welded to it form the base body. Default `false` (fixed base).
    pub floating_base: bool,
    /// Viscous joint damping the model carries ([`Model::damping`]): the URDF's
    /// `<dynamics damping>` (default), none, or one value per moving joint (after locking and
    /// mimic coupling, in the model's joint order; N m s/rad or N s/m, finite, ≥ 0). The
    /// rigid-body algorithms never apply it (Pinocchio's `aba` ignores URDF damping too); the
    /// control crate's arm plant adds −D q̇.
    pub damping: Damping,
}

/// Joint damping choice of [`LoadOptions::damping`].
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Damping {
    /// The URDF's `<dynamics damping>` values (0 where absent).
    #[default]
    Urdf,
    /// No damping (zeros), e.g. to compare with Pinocchio's `aba`.
    None,
    /// One value per moving joint, in the model's order.
    Values(Vec<f64>),
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            lock: Vec::new(),
            chain: None,
            strict: false,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            enforce_mimic: false,
            floating_base: false,
            damping: Damping::Urdf,
        }
    }
}

/// A loaded model and the loader's warnings.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub model: Model,
    pub warnings: Vec<Warning>,
}

/// URDF joint types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointType {
    Revolute,
    /// Revolute without limits; its coordinate is an angle (not a (cos, sin) pair).
    Continuous,
    Prismatic,
    Fixed,
    /// Rejected by the builder (fixed base only).
    Floating,
    /// Rejected by the builder.
    Planar,
    /// Rejected by the builder.
    Spherical,
}

impl JointType {
    pub fn as_str(&self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
            JointType::Fixed => "fixed",
            JointType::Floating => "floating",
            JointType::Planar => "planar",
            JointType::Spherical => "spherical",
        }
    }
}

/// Inertial data of a link as in URDF `<inertial>`: mass (kg), CoM position and the
/// orientation (rpy) of the frame in which `inertia` (about the CoM, kg m²) is written.
#[derive(Clone, Debug, PartialEq)]
pub struct InertialSpec {
    pub mass: f64,
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
    /// `[ixx, ixy, ixz, iyy, iyz, izz]`
    pub inertia: [f64; 6],
}

/// A link for the [`ModelBuilder`].
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    pub name: String,
    pub inertial: Option<InertialSpec>,
}

/// A joint for the [`ModelBuilder`], as in URDF `<joint>`.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    pub name: String,
    pub joint_type: JointType,
    pub parent: String,
    pub child: String,
    /// Origin of the joint (= child link) frame in the parent link frame.
    pub xyz: [f64; 3],
    pub rpy: [f64; 3],
    /// Joint axis in the joint frame (normalised by the builder).
    pub axis: [f64; 3],
    pub lower: f64,
    pub upper: f64,
    pub effort: f64,
    pub velocity: f64,
    pub damping: f64,
    pub friction: f64,
    /// `(mimicked joint, multiplier, offset)`
    pub mimic: Option<(String, f64, f64)>,
}

impl JointSpec {
    /// A joint with zero origin, axis x, no limits and no damping.
    pub fn new(name: &str, joint_type: JointType, parent: &str, child: &str) -> JointSpec {
        JointSpec {
            name: name.into(),
            joint_type,
            parent: parent.into(),
            child: child.into(),
            xyz: [0.0; 3],
            rpy: [0.0; 3],
            axis: [1.0, 0.0, 0.0],
            lower: 0.0,
            upper: 0.0,
            effort: 0.0,
            velocity: 0.0,
            damping: 0.0,
            friction: 0.0,
            mimic: None,
        }
    }
    pub fn origin(mut self, xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        self.xyz = xyz;
        self.rpy = rpy;
        self
    }
    pub fn axis(mut self, axis: [f64; 3]) -> Self {
        self.axis = axis;
        self
    }
    pub fn limits(mut self, lower: f64, upper: f64, effort: f64, velocity: f64) -> Self {
        self.lower = lower;
        self.upper = upper;
        self.effort = effort;
        self.velocity = velocity;
        self
    }
    pub fn dynamics(mut self, damping: f64, friction: f64) -> Self {
        self.damping = damping;
        self.friction = friction;
        self
    }
}

/// Programmatic construction of a [`Model`] (the URDF loader goes through it too).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelBuilder {
    pub links: Vec<LinkSpec>,
    pub joints: Vec<JointSpec>,
}

/// Index of a frame (link or joint) in a [`Model`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FrameId(pub(crate) usize);

impl FrameId {
    pub fn index(&self) -> usize {
        self.0
    }
}

/// What a frame stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    Link,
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

/// Moving-joint kind after loading.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Revolute,
    Prismatic,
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
    /// Inertia of the body (all merged links) in the body (joint) frame.
    pub inertia: Inertia,
    /// The same as CoM `c` (body frame; 0 if massless) and rotational inertia about the CoM,
    /// for the cheaper world-frame transform of CRBA and the Coriolis matrix.
    pub com: V3,
    pub icom: M3,
}

/// Mimic couplings of a model loaded with `enforce_mimic` (per body).
#[derive(Clone, Debug)]
pub(crate) struct Coupling {
    /// Coordinate of each body (a coupled body shares its source's coordinate).
    pub coord: Vec<usize>,
    /// `q_body = mult q[coord] + offset`.
    pub mult: Vec<f64>,
    pub offset: Vec<f64>,
    /// Source body of a coupled body.
    pub source: Vec<Option<usize>>,
    /// (joint, mimicked joint, multiplier, offset) of every coupled joint.
    pub joints: Vec<(String, String, f64, f64)>,
}

impl Coupling {
    /// Body coordinates from model coordinates (`with_offset` for positions).
    #[inline]
    pub fn expand(&self, x: &[f64], out: &mut [f64], with_offset: bool) {
        for i in 0..out.len() {
            out[i] =
                self.mult[i] * x[self.coord[i]] + if with_offset { self.offset[i] } else { 0.0 };
        }
    }
    /// `out = Gᵀ x` for a body-indexed `x`.
    #[inline]
    pub fn contract(&self, x: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for i in 0..x.len() {
            out[self.coord[i]] += self.mult[i] * x[i];
        }
    }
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
    pub(crate) mimic: Vec<Option<(String, f64, f64)>>,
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
    /// Whether the model has a free-flyer base ([`LoadOptions::floating_base`]).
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
    /// Mimic joints coupled by `enforce_mimic`: `(joint, mimicked joint, multiplier,
    /// offset)`, `q_joint = multiplier q_mimicked + offset`. Empty otherwise.
    pub fn coupled_mimic_joints(&self) -> &[(String, String, f64, f64)] {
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
    /// Mimic relation `(mimicked, multiplier, offset)` of each joint, informative only.
    pub fn mimic(&self) -> &[Option<(String, f64, f64)>] {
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

    /// Load from a URDF file.
    pub fn from_urdf_file(
        path: impl AsRef<std::path::Path>,
        opts: &LoadOptions,
    ) -> Result<Loaded, DynamicsError> {
        let p = path.as_ref();
        let text = std::fs::read_to_string(p).map_err(|e| DynamicsError::Io {
            path: p.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf_str(&text, opts)
    }

    /// Load from URDF text.
    pub fn from_urdf_str(xml: &str, opts: &LoadOptions) -> Result<Loaded, DynamicsError> {
        let (name, builder) = crate::urdf::parse(xml)?;
        builder.build_named(&name, opts)
    }
}

/// Name of the free-flyer joint in error messages (Pinocchio's name for it).
pub(crate) const ROOT_JOINT: &str = "root_joint";

/// Non-finite check helper.
pub(crate) fn finite(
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

impl ModelBuilder {
    pub fn new() -> Self {
        Self::default()
    }
    /// Add a link (without inertial data: massless frame).
    pub fn link(&mut self, name: &str) -> &mut Self {
        self.links.push(LinkSpec {
            name: name.into(),
            inertial: None,
        });
        self
    }
    /// Add a link with mass, CoM and inertia about the CoM (link frame axes).
    pub fn link_with_inertia(
        &mut self,
        name: &str,
        mass: f64,
        com: [f64; 3],
        inertia: [f64; 6],
    ) -> &mut Self {
        self.links.push(LinkSpec {
            name: name.into(),
            inertial: Some(InertialSpec {
                mass,
                xyz: com,
                rpy: [0.0; 3],
                inertia,
            }),
        });
        self
    }
    pub fn joint(&mut self, j: JointSpec) -> &mut Self {
        self.joints.push(j);
        self
    }

    /// Validate and build.
    pub fn build(&self, opts: &LoadOptions) -> Result<Loaded, DynamicsError> {
        self.build_named("model", opts)
    }

    pub(crate) fn build_named(
        &self,
        name: &str,
        opts: &LoadOptions,
    ) -> Result<Loaded, DynamicsError> {
        crate::build::build(self, name, opts)
    }
}

/// `tree ∘ X_J(q)`: placement of the body in its parent body.
#[inline(always)]
pub(crate) fn body_placement(tree: &Pose, kind: Kind, axis: &V3, q: f64) -> Pose {
    match kind {
        Kind::Revolute => {
            // axis-aligned joints (the common case): multiply by the elementary rotation
            // column by column instead of forming it
            let r = &tree.r;
            let (c0, c1, c2) = (r.column(0), r.column(1), r.column(2));
            let m = if axis.x == 0.0 && axis.y == 0.0 {
                let (s, c) = sin_cos(q * axis.z);
                Some(M3::from_columns(&[
                    c0 * c + c1 * s,
                    c1 * c - c0 * s,
                    c2.into_owned(),
                ]))
            } else if axis.x == 0.0 && axis.z == 0.0 {
                let (s, c) = sin_cos(q * axis.y);
                Some(M3::from_columns(&[
                    c0 * c - c2 * s,
                    c1.into_owned(),
                    c0 * s + c2 * c,
                ]))
            } else if axis.y == 0.0 && axis.z == 0.0 {
                let (s, c) = sin_cos(q * axis.x);
                Some(M3::from_columns(&[
                    c0.into_owned(),
                    c1 * c + c2 * s,
                    c2 * c - c1 * s,
                ]))
            } else {
                None
            };
            match m {
                Some(m) => Pose { r: m, p: tree.p },
                None => Pose {
                    r: tree.r * axis_angle(axis, q),
                    p: tree.p,
                },
            }
        }
        Kind::Prismatic => Pose {
            r: tree.r,
            p: tree.p + tree.r * (axis * q),
        },
    }
}

/// The joint's motion `X_J(q)` for a moving joint.
#[inline(always)]
pub(crate) fn joint_pose(kind: Kind, axis: &V3, q: f64) -> Pose {
    match kind {
        Kind::Revolute => Pose {
            r: axis_angle(axis, q),
            p: V3::zeros(),
        },
        Kind::Prismatic => Pose {
            r: M3::identity(),
            p: axis * q,
        },
    }
}

pub(crate) use finite as check_finite;
