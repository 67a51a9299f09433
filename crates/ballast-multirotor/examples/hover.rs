//! Allocation of the paper's tilted hexacopter (Table 1): the rotor speeds of level hover
//! (`6 k ω² cos α cos β = m g`), and what the rotor band leaves unallocated for a lateral
//! force.
//!
//! `cargo run --release -p ballast-multirotor --example hover`
use ballast_multirotor::{rad_s_to_rpm, AllocationStrategy, Mixer, VehicleParams};
use nalgebra::Vector6;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = VehicleParams::default();
    let mut mixer = Mixer::new(&p, AllocationStrategy::BoundedLeastSquares)?;
    let mg = p.mass * p.gravity;
    for wrench in [
        Vector6::new(0.0, 0.0, mg, 0.0, 0.0, 0.0),
        Vector6::new(1.0, 0.0, mg, 0.0, 0.0, 0.0),
    ] {
        let r = mixer.allocate(&wrench)?;
        let rpm: Vec<String> = r
            .omega
            .iter()
            .map(|w| format!("{:.1}", rad_s_to_rpm(*w)))
            .collect();
        println!(
            "wrench {:?}: rpm [{}], saturated {}, unallocated {:.3e}",
            wrench.as_slice(),
            rpm.join(", "),
            r.saturated(),
            r.unallocated.norm()
        );
    }
    Ok(())
}
