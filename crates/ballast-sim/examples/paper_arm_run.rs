//! One closed-loop run from a scenario file, as `ballast run` does it: parse, build plant,
//! controller and actuator, simulate, and print the summary numbers (here 2 s of the shipped
//! paper-arm scenario under a constant-gain LQR, to stay quick).
//!
//! `cargo run --release -p ballast-sim --example paper_arm_run`
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::build;
use ballast_sim::sim::simulate;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/paper-arm.toml"
    );
    let overrides = [
        "controller.kind=\"lqr\"".to_string(),
        "sim.duration=2.0".to_string(),
    ];
    let scenario = Scenario::from_file(std::path::Path::new(path), &overrides)?;
    let mut st = build(&scenario)?;
    let out = simulate(
        st.plant.as_mut(),
        st.controller.as_mut(),
        st.actuator.as_mut(),
        &st.x0,
        &st.state_names,
        &st.settings,
    )?;
    println!(
        "t = {:.2} s, {} control steps ({} saturated), failure: {:?}",
        out.final_t, out.control_steps, out.saturated_steps, out.failure
    );
    println!("x(t) = {:.5}", out.final_x.transpose());
    println!("peak |u| = {:.3}", out.peak_input.transpose());
    Ok(())
}
