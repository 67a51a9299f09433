//! The crate's error type.
use thiserror::Error;

/// Every error of `ballast-dynamics`. `Display` is `"<Variant>: <what, naming the joint/link>"`,
/// so that a command-line front end can print `error: {err}` as one line.
#[derive(Debug, Clone, PartialEq, Error, strum::IntoStaticStr)]
#[non_exhaustive]
pub enum DynamicsError {
    /// The file could not be read.
    #[error("Io: cannot read '{path}': {message}")]
    Io {
        /// The file, as given.
        path: String,
        /// What went wrong, in words.
        message: String,
    },
    /// The text is not well-formed XML (or nests deeper than the loader accepts).
    #[error("MalformedXml: {message}")]
    MalformedXml {
        /// What went wrong, in words.
        message: String,
    },
    /// Well-formed XML that is not a valid URDF (missing attribute, bad number, wrong element).
    #[error("MalformedUrdf: {what}: {message}")]
    MalformedUrdf {
        /// The element at fault (document, joint or link).
        what: String,
        /// What went wrong, in words.
        message: String,
    },
    /// A joint names a parent or child link that does not exist.
    #[error("MissingLink: joint '{joint}' refers to {role} link '{link}', which is not defined")]
    MissingLink {
        /// Name of the joint at fault.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// Name of the link at fault.
        link: String,
    },
    /// Two links share a name.
    #[error("DuplicateLink: link '{link}' is defined more than once")]
    DuplicateLink {
        /// Name of the link at fault.
        link: String,
    },
    /// Two joints share a name.
    #[error("DuplicateJoint: joint '{joint}' is defined more than once")]
    DuplicateJoint {
        /// Name of the joint at fault.
        joint: String,
    },
    /// A link is the child of more than one joint.
    #[error("MultipleParents: link '{link}' is the child of joints '{first}' and '{second}'")]
    MultipleParents {
        /// Name of the link at fault.
        link: String,
        /// The first joint naming the link as its child.
        first: String,
        /// The second joint naming the link as its child.
        second: String,
    },
    /// The joints form a closed loop.
    #[error("Cycle: the kinematic graph has a cycle through link '{link}' (joint '{joint}')")]
    Cycle {
        /// Name of the link at fault.
        link: String,
        /// Name of the joint at fault.
        joint: String,
    },
    /// More than one link has no parent joint.
    #[error("MultipleRoots: links {roots:?} have no parent joint (a URDF has exactly one root)")]
    MultipleRoots {
        /// Names of the parentless links.
        roots: Vec<String>,
    },
    /// No link at all, or every link has a parent.
    #[error("NoRoot: {message}")]
    NoRoot {
        /// What went wrong, in words.
        message: String,
    },
    /// A joint type that URDF does not define.
    #[error("UnknownJointType: joint '{joint}' has unknown type '{joint_type}'")]
    UnknownJointType {
        /// Name of the joint at fault.
        joint: String,
        /// The `type` attribute as written.
        joint_type: String,
    },
    /// A URDF joint type this crate does not support (fixed base only).
    #[error(
        "UnsupportedJointType: joint '{joint}' is of type '{joint_type}'; only revolute, \
         continuous, prismatic and fixed joints are supported (a free-flyer root comes from \
         the floating-base option; a floating or planar joint can be cut off with a chain \
         from a link below it)"
    )]
    UnsupportedJointType {
        /// Name of the joint at fault.
        joint: String,
        /// The `type` attribute as written.
        joint_type: String,
    },
    /// A moving joint whose axis has zero length.
    #[error("ZeroAxis: joint '{joint}' has a zero-length axis {axis:?}")]
    ZeroAxis {
        /// Name of the joint at fault.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },
    /// A negative link mass.
    #[error("NegativeMass: link '{link}' has mass {mass}")]
    NegativeMass {
        /// Name of the link at fault.
        link: String,
        /// The mass, kg.
        mass: f64,
    },
    /// An inertia tensor that is not positive semi-definite.
    #[error(
        "InvalidInertia: link '{link}' has an inertia tensor with negative eigenvalue \
         {min_eigenvalue:e}"
    )]
    InvalidInertia {
        /// Name of the link at fault.
        link: String,
        /// Smallest eigenvalue of the inertia tensor, kg m².
        min_eigenvalue: f64,
    },
    /// Principal moments violating `I1 + I2 >= I3` (an error only in strict mode).
    #[error(
        "TriangleInequality: link '{link}' has principal moments {moments:?} violating \
         I_a + I_b >= I_c"
    )]
    TriangleInequality {
        /// Name of the link at fault.
        link: String,
        /// Principal moments of inertia, kg m², ascending.
        moments: [f64; 3],
    },
    /// A NaN or infinite number in the model description.
    #[error("NonFinite: {element} has a non-finite {field}")]
    NonFinite {
        /// The element at fault (e.g. `link 'arm'`).
        element: String,
        /// The field holding the non-finite value.
        field: String,
    },
    /// A `<mimic>` of a joint that does not exist.
    #[error("MimicMissingJoint: joint '{joint}' mimics joint '{mimicked}', which does not exist")]
    MimicMissingJoint {
        /// Name of the joint at fault.
        joint: String,
        /// Name of the mimicked joint.
        mimicked: String,
    },
    /// A mimic relation that cannot be enforced (chain of mimics, mimicked joint locked, ...).
    #[error("InvalidMimic: joint '{joint}': {reason}")]
    InvalidMimic {
        /// Name of the joint at fault.
        joint: String,
        /// Why, in words.
        reason: String,
    },
    /// A joint to lock that does not exist or does not move.
    #[error("UnknownJoint: joint '{joint}' ({reason})")]
    UnknownJoint {
        /// Name of the joint at fault.
        joint: String,
        /// Why, in words.
        reason: String,
    },
    /// A link named in an option (chain) that does not exist.
    #[error("UnknownLink: link '{link}' is not in the model")]
    UnknownLink {
        /// Name of the link at fault.
        link: String,
    },
    /// The tip link of a chain is not below its base link.
    #[error("NoChain: link '{tip}' is not a descendant of link '{base}'")]
    NoChain {
        /// Base link of the chain.
        base: String,
        /// Tip link of the chain.
        tip: String,
    },
    /// A frame name that is not in the model.
    #[error("UnknownFrame: no link or joint frame named '{frame}'")]
    UnknownFrame {
        /// Name of the frame.
        frame: String,
    },
    /// A frame id from another model.
    #[error("InvalidFrameId: frame id {id} is out of range (model has {count} frames)")]
    InvalidFrameId {
        /// The frame index given.
        id: usize,
        /// Number of frames of the model.
        count: usize,
    },
    /// The model is a tree: the tip frame must be chosen.
    #[error("AmbiguousTip: the model is a tree; choose the tip frame among the leaves {leaves:?}")]
    AmbiguousTip {
        /// Names of the leaf links.
        leaves: Vec<String>,
    },
    /// An argument vector of the wrong length.
    #[error("DimensionMismatch: {argument} has length {got}, expected {expected}")]
    DimensionMismatch {
        /// Name of the argument (`q`, `qd`, `qdd`, `tau`, ...).
        argument: &'static str,
        /// Expected length.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A NaN or infinite entry of an argument vector.
    #[error("NonFiniteInput: {argument}[{index}] (joint '{joint}') is not finite")]
    NonFiniteInput {
        /// Name of the argument (`q`, `qd`, `qdd`, `tau`, ...).
        argument: &'static str,
        /// Index of the entry.
        index: usize,
        /// Name of the joint at fault.
        joint: String,
    },
    /// The quaternion `q[3..7]` of a floating base is not of unit norm (within 1e-6).
    #[error(
        "InvalidQuaternion: {argument}[3..7] (the floating base's quaternion qx, qy, qz, qw) \
         has norm {norm}, not 1 within 1e-6"
    )]
    InvalidQuaternion {
        /// Name of the argument (`q`, `qd`, `qdd`, `tau`, ...).
        argument: &'static str,
        /// Euclidean norm of the quaternion.
        norm: f64,
    },
    /// The mass matrix is not positive definite (e.g. a moving body without mass).
    #[error(
        "SingularMassMatrix: the mass matrix is not positive definite at joint '{joint}' \
         (pivot {pivot:e})"
    )]
    SingularMassMatrix {
        /// Name of the joint at fault.
        joint: String,
        /// The Cholesky pivot (or ABA divisor) found.
        pivot: f64,
    },
    /// Inverse kinematics did not reach the target.
    #[error(
        "Unreachable: frame '{frame}' cannot reach the target within tolerance: \
         remaining distance {distance:e} m after {iterations} iterations"
    )]
    Unreachable {
        /// Name of the frame.
        frame: String,
        /// Remaining distance to the target, m.
        distance: f64,
        /// Iterations made.
        iterations: usize,
    },
    /// An invalid option value.
    #[error("InvalidOption: {option}: {reason}")]
    InvalidOption {
        /// Name of the option.
        option: &'static str,
        /// Why, in words.
        reason: String,
    },
}

impl DynamicsError {
    /// The variant's name, e.g. `"MissingLink"` (the first word of `Display`).
    pub fn variant_name(&self) -> &'static str {
        self.into()
    }
}

/// A non-fatal finding of the loader.
#[derive(Debug, Clone, PartialEq)]
pub enum Warning {
    /// A mimic joint kept as an independent coordinate.
    MimicIndependent {
        /// Name of the joint at fault.
        joint: String,
        /// Name of the mimicked joint.
        mimicked: String,
    },
    /// Principal moments violating the triangle inequality (physically impossible rigid body).
    TriangleInequality {
        /// Name of the link at fault.
        link: String,
        /// Principal moments of inertia, kg m², ascending.
        moments: [f64; 3],
    },
    /// A link welded to the world (the root link, or a link attached to it through fixed or
    /// locked joints only) with an indefinite inertia tensor. Its inertia never enters the
    /// dynamics, so it is ignored (an `InvalidInertia` error in strict mode; on a moving
    /// body it is always an error). TIAGo's `base_antenna_left_link` is one.
    IgnoredInvalidInertia {
        /// Name of the link at fault.
        link: String,
        /// Smallest eigenvalue of the inertia tensor, kg m².
        min_eigenvalue: f64,
    },
    /// A moving joint that carries no mass at all (M would be singular).
    MasslessSubtree {
        /// Name of the joint at fault.
        joint: String,
    },
    /// Anything else worth knowing.
    Other(String),
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::MimicIndependent { joint, mimicked } => write!(
                f,
                "MimicIndependent: joint '{joint}' mimics '{mimicked}' but is treated as an \
                 independent joint"
            ),
            Warning::TriangleInequality { link, moments } => write!(
                f,
                "TriangleInequality: link '{link}' has principal moments {moments:?} violating \
                 I_a + I_b >= I_c (not a physical rigid body)"
            ),
            Warning::IgnoredInvalidInertia {
                link,
                min_eigenvalue,
            } => write!(
                f,
                "IgnoredInvalidInertia: link '{link}' has an inertia tensor with negative \
                 eigenvalue {min_eigenvalue:e}; it is welded to the world, so its inertia is \
                 ignored"
            ),
            Warning::MasslessSubtree { joint } => write!(
                f,
                "MasslessSubtree: joint '{joint}' moves no mass; the mass matrix is singular"
            ),
            Warning::Other(s) => write!(f, "{s}"),
        }
    }
}
