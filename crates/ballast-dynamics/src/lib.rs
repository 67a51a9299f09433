//! # ballast-dynamics
//!
//! Rigid-body dynamics of fixed- and floating-base multibody systems (trees of revolute,
//! continuous and prismatic joints, optionally on a free-flyer base) loaded from URDF, with
//! Featherstone's spatial-vector algorithms: [`rnea`], [`crba`], [`gravity`],
//! [`nonlinear_effects`], [`coriolis_matrix`], [`aba`], [`mass_matrix_inverse`],
//! [`frame_placement`], [`frame_jacobian`], [`inverse_kinematics`], and the
//! configuration-space operations [`integrate`] and [`difference`].
//!
//! Floating base ([`LoadOptions::floating_base`], Pinocchio's `JointModelFreeFlyer`):
//! `q = [x, y, z, qx, qy, qz, qw, joints…]` (nq = nv + 1), `v = [linear, angular (base
//! frame), joint rates…]`; τ[0..6] is the base wrench `[force; moment]` in the base frame.
//!
//! Conventions (as Pinocchio): `M(q) q̈ + C(q, q̇) q̇ + g(q) = τ`, with `g` on the left-hand
//! side (the torque that holds the robot; Drake's `τ_g(q)` on the right-hand side is `−g`).
//! Rigid-body terms only: URDF joint damping and friction are exposed
//! ([`Model::damping`], [`Model::friction`]) for the plant to add. Units SI. Continuous joints
//! take an angle. Jacobians are 6 × nv, `[linear; angular]`, in the LOCAL_WORLD_ALIGNED frame.
//!
//! A [`Model`] is immutable (`Send + Sync`); a [`Data`] is the preallocated workspace: after
//! `Data::new`, no algorithm allocates.
//!
//! Loading ([`LoadOptions`]): joints can be locked, a base→tip chain kept (which also cuts off
//! a floating or planar base above the chain's base), and `<mimic>` joints either kept as
//! independent coordinates (default, as Pinocchio's default) or coupled
//! (`enforce_mimic`, as Pinocchio's `mimic=True`; `nv` shrinks). Validated against Pinocchio
//! 4.1 on the shared references and on 27 cases from example-robot-data
//! (`tests/data/dynamics-extra/`).
//!
//! ```
//! use ballast_dynamics::{gravity, crba, Data, LoadOptions, Model};
//! let urdf = r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <link name="arm">
//!     <inertial><origin xyz="0 0 -0.5"/><mass value="2"/>
//!       <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
//!   </link>
//!   <joint name="hinge" type="continuous">
//!     <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
//!   </joint>
//! </robot>"#;
//! let loaded = Model::from_urdf_str(urdf, &LoadOptions::default())?;
//! let model = loaded.model;
//! let mut data = Data::new(&model);
//! let q = [0.3];
//! // point mass 2 kg at 0.5 m: g(q) = m g l sin q, M = m l^2
//! let g = gravity(&model, &mut data, &q)?[0];
//! assert!((g - 2.0 * 9.81 * 0.5 * 0.3f64.sin()).abs() < 1e-12);
//! let m = crba(&model, &mut data, &q)?[(0, 0)];
//! assert!((m - 2.0 * 0.25).abs() < 1e-12);
//! # Ok::<(), ballast_dynamics::DynamicsError>(())
//! ```
// one `unsafe` call in the crate: the AVX2 dispatch of `rnea_batch` (see its SAFETY note)
#![deny(unsafe_code)]

mod algorithms;
mod build;
mod data;
mod error;
mod ik;
mod joint;
mod liegroup;
mod model;
mod quaternion;
mod spatial;
mod spec;
mod urdf;

pub use algorithms::{
    aba, coriolis_matrix, crba, forward_kinematics, frame_jacobian, frame_placement, gravity,
    mass_matrix_inverse, mass_matrix_solve, nonlinear_effects, rnea, rnea_batch, Placement,
    RneaBatch,
};
pub use data::Data;
pub use error::{DynamicsError, Warning};
pub use ik::{inverse_kinematics, IkOptions};
pub use liegroup::{difference, integrate};
pub use model::{FrameId, FrameKind, Loaded, Model};
pub use quaternion::QUATERNION_NORM_TOLERANCE;
pub use spec::{
    CoupledMimic, Damping, InertialSpec, JointSpec, JointType, LinkSpec, LoadOptions, Mimic,
    ModelBuilder,
};

#[cfg(test)]
mod send_sync {
    fn assert_send_sync<T: Send + Sync>() {}
    #[test]
    fn model_is_send_sync() {
        assert_send_sync::<crate::Model>();
        assert_send_sync::<crate::Data>();
    }
}
