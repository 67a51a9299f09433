//! Load the paper's 3-DoF arm from its URDF and evaluate the terms of
//! `M(q) q̈ + C(q, q̇) q̇ + g(q) = τ` and the tip placement at one state; check that
//! `aba` inverts `rnea`.
//!
//! `cargo run --release -p ballast-dynamics --example paper_arm`
use ballast_dynamics::{
    aba, coriolis_matrix, crba, frame_placement, gravity, rnea, Data, LoadOptions, Model,
};

fn main() -> Result<(), ballast_dynamics::DynamicsError> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/paper_arm.urdf");
    let loaded = Model::from_urdf_file(path, &LoadOptions::default())?;
    for w in &loaded.warnings {
        println!("warning: {w}");
    }
    let m = loaded.model;
    let mut d = Data::new(&m);
    let (q, qd, qdd) = ([0.6747, -0.9529, 0.4510], [0.1, 0.2, 0.3], [0.5, -0.4, 0.2]);

    println!(
        "{}: nq = {}, joints {:?}",
        m.name(),
        m.nq(),
        m.joint_names()
    );
    println!("g(q)  = {:.6}", gravity(&m, &mut d, &q)?.transpose());
    println!("M(q)  = {:.6}", crba(&m, &mut d, &q)?);
    println!("C(q, q̇) = {:.6}", coriolis_matrix(&m, &mut d, &q, &qd)?);
    let tip = frame_placement(&m, &mut d, &q, m.frame("tip")?)?;
    println!("tip   = {:.4} m", tip.translation.transpose());

    let tau = rnea(&m, &mut d, &q, &qd, &qdd)?.clone();
    let back = aba(&m, &mut d, &q, &qd, tau.as_slice())?;
    let err = back
        .iter()
        .zip(&qdd)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("|aba(rnea(q̈)) − q̈|∞ = {err:.1e}");
    assert!(err < 1e-12);
    Ok(())
}
