//! The stepping loop allocates nothing after setup: the number of heap allocations of a whole
//! `simulate` call does not depend on how many steps it takes (setup, the recorder's buffer and
//! the final outcome allocate a fixed amount).
use ballast_sim::scenario::Scenario;
use ballast_sim::setup::build;
use ballast_sim::sim::simulate;
use ballast_testkit::{allocations as allocs, CountingAllocator};
use std::path::PathBuf;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocs_of(file: &str, overrides: &[&str]) -> usize {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(file);
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let s = Scenario::from_file(&p, &ov).unwrap();
    let mut st = build(&s).unwrap();
    let before = allocs();
    let out = simulate(
        st.plant.as_mut(),
        st.controller.as_mut(),
        st.actuator.as_mut(),
        &st.x0,
        &st.state_names,
        &st.settings,
    )
    .unwrap();
    let n = allocs() - before;
    assert!(out.failure.is_none(), "{:?}", out.failure);
    n
}

#[test]
fn arm_loop_does_not_allocate_per_step() {
    // Constant-gain LQR on the paper arm, RK4, control every step, recording every 10 ms:
    // 200 and 400 steps must allocate exactly the same.
    let base = ["controller.kind=\"lqr\"", "sim.record_period=0.01"];
    let a = allocs_of(
        "paper-arm.toml",
        &[&base[..], &["sim.duration=0.2"]].concat(),
    );
    let b = allocs_of(
        "paper-arm.toml",
        &[&base[..], &["sim.duration=0.4"]].concat(),
    );
    assert_eq!(
        a, b,
        "allocations grow with the number of steps: {a} vs {b}"
    );
}

#[test]
fn hexacopter_loop_does_not_allocate_per_step() {
    // Rotor-speed actuator (mixer + rigid body) with a constant-gain LQR: 1 s vs 2 s.
    let base = ["controller.kind=\"lqr\"", "sim.record_period=0.05"];
    let a = allocs_of(
        "paper-hexacopter.toml",
        &[&base[..], &["sim.duration=1.0"]].concat(),
    );
    let b = allocs_of(
        "paper-hexacopter.toml",
        &[&base[..], &["sim.duration=2.0"]].concat(),
    );
    assert_eq!(
        a, b,
        "allocations grow with the number of steps: {a} vs {b}"
    );
}

#[test]
fn implicit_integrator_does_not_allocate_per_step() {
    // ROS2 on the damped xArm7 (the plant's damping Jacobian, `auto` resolving to implicit)
    // and on the hexacopter (forward-difference Jacobian): 0.2 s vs 0.4 s / 1 s vs 2 s.
    for (file, base, d) in [
        (
            "xarm7.toml",
            ["controller.kind=\"lqr\"", "sim.record_period=0.01"],
            [0.2, 0.4],
        ),
        (
            "paper-hexacopter.toml",
            ["controller.kind=\"lqr\"", "sim.integrator=\"implicit\""],
            [1.0, 2.0],
        ),
    ] {
        let a = allocs_of(
            file,
            &[&base[..], &[&format!("sim.duration={}", d[0])]].concat(),
        );
        let b = allocs_of(
            file,
            &[&base[..], &[&format!("sim.duration={}", d[1])]].concat(),
        );
        assert_eq!(
            a, b,
            "{file}: allocations grow with the number of steps: {a} vs {b}"
        );
    }
}
