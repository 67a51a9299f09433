//! What a model is built from: the loading options ([`LoadOptions`]), the description of
//! links and joints ([`LinkSpec`], [`JointSpec`], [`InertialSpec`], [`Mimic`]) and the
//! programmatic [`ModelBuilder`] that collects them.
//!
//! Contract: a spec is plain data as written in a URDF (SI units; `xyz` in m, `rpy` in rad as
//! URDF's fixed-axis roll–pitch–yaw, inertia about the CoM in kg m²); nothing here validates.
//! [`ModelBuilder::build`] (in `build.rs`) checks every field and turns the spec into a
//! [`Model`](crate::Model); the URDF reader (`urdf.rs`) only fills a builder.
use nalgebra::Vector3;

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
    /// Viscous joint damping the model carries ([`Model::damping`](crate::Model::damping)):
    /// the URDF's `<dynamics damping>` (default), none, or one value per moving joint (after
    /// locking and mimic coupling, in the model's joint order; N m s/rad or N s/m, finite,
    /// ≥ 0). The rigid-body algorithms never apply it (Pinocchio's `aba` ignores URDF damping
    /// too); the control crate's arm plant adds −D q̇.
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

/// URDF joint types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointType {
    /// Rotation about the axis within `[lower, upper]`, rad.
    Revolute,
    /// Revolute without limits; its coordinate is an angle (not a (cos, sin) pair).
    Continuous,
    /// Translation along the axis within `[lower, upper]`, m.
    Prismatic,
    /// No motion: the child link is welded to the parent (merged into its body).
    Fixed,
    /// Rejected by the builder (fixed base only).
    Floating,
    /// Rejected by the builder.
    Planar,
    /// Rejected by the builder.
    Spherical,
}

impl JointType {
    /// The URDF `type` attribute of this joint type (`"revolute"`, `"fixed"`, ...).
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
    /// Mass, kg (≥ 0).
    pub mass: f64,
    /// CoM position in the link frame, m (URDF `<origin xyz>`).
    pub xyz: [f64; 3],
    /// Orientation of the inertia frame in the link frame, rad (URDF `<origin rpy>`).
    pub rpy: [f64; 3],
    /// `[ixx, ixy, ixz, iyy, iyz, izz]` about the CoM in the inertia frame, kg m².
    pub inertia: [f64; 6],
}

/// A link for the [`ModelBuilder`].
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    /// Link name (unique in the model).
    pub name: String,
    /// Mass properties; `None` is a massless frame.
    pub inertial: Option<InertialSpec>,
}

/// A `<mimic joint="j" multiplier="a" offset="b"/>` relation: this joint follows
/// `q = multiplier · q_j + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mimic {
    /// Name of the mimicked joint `j`.
    pub joint: String,
    /// Multiplier `a` (URDF default 1).
    pub multiplier: f64,
    /// Offset `b`, rad or m (URDF default 0).
    pub offset: f64,
}

/// A mimic joint coupled to its mimicked joint by [`LoadOptions::enforce_mimic`]
/// ([`Model::coupled_mimic_joints`](crate::Model::coupled_mimic_joints)).
#[derive(Clone, Debug, PartialEq)]
pub struct CoupledMimic {
    /// The mimic joint (not a coordinate of the model).
    pub joint: String,
    /// What it follows: `q_joint = multiplier · q_mimic.joint + offset`.
    pub mimic: Mimic,
}

/// A joint for the [`ModelBuilder`], as in URDF `<joint>`.
#[derive(Clone, Debug, PartialEq)]
pub struct JointSpec {
    /// Joint name (unique in the model).
    pub name: String,
    /// URDF joint type.
    pub joint_type: JointType,
    /// Name of the parent link.
    pub parent: String,
    /// Name of the child link.
    pub child: String,
    /// Origin of the joint (= child link) frame in the parent link frame, m.
    pub xyz: [f64; 3],
    /// Orientation of the joint frame in the parent link frame (URDF rpy), rad.
    pub rpy: [f64; 3],
    /// Joint axis in the joint frame (normalised by the builder).
    pub axis: [f64; 3],
    /// Lower position limit (rad or m); `lower >= upper` means none.
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Effort limit (N m or N); 0 means none.
    pub effort: f64,
    /// Velocity limit (rad/s or m/s); 0 means none.
    pub velocity: f64,
    /// Viscous damping (N m s/rad or N s/m), URDF `<dynamics damping>`.
    pub damping: f64,
    /// Coulomb friction (N m or N), URDF `<dynamics friction>`.
    pub friction: f64,
    /// The `<mimic>` relation, if any.
    pub mimic: Option<Mimic>,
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
    /// Sets the origin: position (m) and rpy (rad) of the joint frame in the parent link.
    pub fn origin(mut self, xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        self.xyz = xyz;
        self.rpy = rpy;
        self
    }
    /// Sets the axis (joint frame; normalised by the builder).
    pub fn axis(mut self, axis: [f64; 3]) -> Self {
        self.axis = axis;
        self
    }
    /// Sets the limits: position `[lower, upper]`, effort and velocity (0 = none).
    pub fn limits(mut self, lower: f64, upper: f64, effort: f64, velocity: f64) -> Self {
        self.lower = lower;
        self.upper = upper;
        self.effort = effort;
        self.velocity = velocity;
        self
    }
    /// Sets viscous damping and Coulomb friction.
    pub fn dynamics(mut self, damping: f64, friction: f64) -> Self {
        self.damping = damping;
        self.friction = friction;
        self
    }
}

/// Programmatic construction of a [`Model`](crate::Model), and the parsed form of a URDF:
/// [`ModelBuilder::from_urdf_str`] / [`ModelBuilder::from_urdf_file`] parse a document once,
/// and [`ModelBuilder::build`] validates and builds a model from it as often as needed, each
/// time with its own [`LoadOptions`] (locks, base→tip chain, mimic coupling, floating base,
/// gravity, damping are all applied at build, none at parse). A builder may be edited between
/// builds (e.g. scaled link inertials, an added payload link): its fields are plain data.
///
/// ```
/// use ballast_dynamics::{LoadOptions, ModelBuilder};
/// let spec = ModelBuilder::from_urdf_str(r#"<robot name="r"><link name="a"/>
///   <link name="b"><inertial><mass value="1"/>
///   <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link>
///   <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
///   <limit lower="-1" upper="1" effort="5" velocity="1"/></joint></robot>"#)?;
/// let free = spec.build(&LoadOptions::default())?.model;
/// let locked = spec.build(&LoadOptions { lock: vec![("j".into(), 0.5)], ..LoadOptions::default() })?.model;
/// assert_eq!((free.nv(), locked.nv(), free.name()), (1, 0, "r"));
/// # Ok::<(), ballast_dynamics::DynamicsError>(())
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelBuilder {
    /// Name of the built model: the URDF's `<robot name>` when parsed; `""` (the default)
    /// builds a model named `"model"`.
    pub name: String,
    /// The links, in any order.
    pub links: Vec<LinkSpec>,
    /// The joints, in any order (the builder orders the bodies depth-first).
    pub joints: Vec<JointSpec>,
}

impl ModelBuilder {
    /// An empty builder.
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
    /// Add a joint.
    pub fn joint(&mut self, j: JointSpec) -> &mut Self {
        self.joints.push(j);
        self
    }
}
