//! No heap allocation per control step after construction, for every controller (counting
//! global allocator). One #[test] so that no other test thread allocates concurrently.

use ballast_testkit::{allocations as allocs, CountingAllocator};
use std::sync::Arc;

use ballast_control::arm::ArmPlant;
use ballast_control::{
    ComputedTorque, Controller, DiscreteSdre, DiscreteSdreConfig, Dlqr, DlqrConfig, HorizonSpec,
    LinearPlant, Lqr, LqrConfig, PdConfig, PdGravity, Pendulum, Plant, Sddre, SddreConfig,
    SddreRoute, Sdre, SdreConfig,
};
use ballast_dynamics::{LoadOptions, Model};
use nalgebra::{DMatrix, DVector};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Run `steps` control steps along a moving state (so warm starts and sweeps really work) and
/// return the number of allocations, after one warm-up step.
fn count(
    ctrl: &mut dyn Controller,
    plant: &mut dyn Plant,
    x0: &DVector<f64>,
    steps: usize,
) -> usize {
    let mut u = DVector::zeros(plant.input_dim());
    let mut x = x0.clone();
    let mut xdot = DVector::zeros(plant.state_dim());
    ctrl.control(0.0, &x, plant, &mut u).expect("warm-up step");
    let before = allocs();
    for k in 1..=steps {
        let t = k as f64 * 0.01;
        ctrl.control(t, &x, plant, &mut u).expect("step");
        ctrl.held_output(t + 0.005, &x, plant, &mut u)
            .expect("held");
        plant.dynamics(&x, &u, &mut xdot).expect("dynamics");
        x.axpy(0.01, &xdot, 1.0);
    }
    allocs() - before
}

fn all_controllers(
    plant: &mut dyn Plant,
    x0: &DVector<f64>,
    label: &str,
    failures: &mut Vec<String>,
) {
    let n = plant.state_dim();
    let m = plant.input_dim();
    let nq = plant.dof();
    // Few steps on the big plants: the test profile is only lightly optimized.
    let steps = if plant.state_dim() > 6 { 3 } else { 20 };
    let q = DMatrix::<f64>::identity(n, n);
    let r = DMatrix::<f64>::identity(m, m) * 0.1;
    let f = &q * 2.0;
    let x_des = DVector::from_element(n, 0.0);
    let mut list: Vec<Box<dyn Controller>> = Vec::new();
    let mut push =
        |name: &str, c: Result<Box<dyn Controller>, ballast_control::ControlError>| match c {
            Ok(c) => list.push(c),
            Err(e) => failures.push(format!("{label}/{name}: construction failed: {e}")),
        };
    push(
        "lqr",
        Lqr::new(LqrConfig::new(q.clone(), r.clone(), x_des.clone()), plant)
            .map(|c| Box::new(c) as _),
    );
    push(
        "dlqr",
        Dlqr::new(
            DlqrConfig::new(q.clone(), r.clone(), x_des.clone(), 0.01),
            plant,
        )
        .map(|c| Box::new(c) as _),
    );
    push(
        "sdre",
        Sdre::new(SdreConfig::new(q.clone(), r.clone(), x_des.clone()), plant)
            .map(|c| Box::new(c) as _),
    );
    push(
        "sddre",
        Sddre::new(
            SddreConfig::new(q.clone(), r.clone(), f.clone(), 10.0, x_des.clone()),
            plant,
        )
        .map(|c| Box::new(c) as _),
    );
    let mut int = SddreConfig::new(q.clone(), r.clone(), f.clone(), 10.0, x_des.clone());
    int.route = SddreRoute::Integration { rtol: 1e-8 };
    int.dre_residual = true;
    push(
        "sddre-int",
        Sddre::new(int, plant).map(|c| Box::new(c) as _),
    );
    let spec = HorizonSpec {
        horizon: Some(1.0),
        sample_time: None,
        points: Some(49),
    };
    push(
        "dsdre",
        DiscreteSdre::new(
            DiscreteSdreConfig::new(q.clone(), r.clone(), f.clone(), spec, x_des.clone()),
            plant,
        )
        .map(|c| Box::new(c) as _),
    );
    let kp = DVector::from_element(nq, 10.0);
    let kd = DVector::from_element(nq, 2.0);
    push(
        "pd",
        PdGravity::new(PdConfig::new(kp.clone(), kd.clone(), x_des.clone()), plant)
            .map(|c| Box::new(c) as _),
    );
    if plant
        .mechanical(x0, &mut DMatrix::zeros(nq, nq), &mut DVector::zeros(nq))
        .unwrap_or(false)
    {
        push(
            "ct",
            ComputedTorque::new(PdConfig::new(kp, kd, x_des.clone()), plant)
                .map(|c| Box::new(c) as _),
        );
    }
    for c in list.iter_mut() {
        let name = c.name().to_string();
        // Catch errors of unimplemented upstream pieces without panicking the whole test.
        let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            count(c.as_mut(), plant, x0, steps)
        }));
        match res {
            Ok(0) => {}
            Ok(k) => failures.push(format!("{label}/{name}: {k} allocations in {steps} steps")),
            Err(_) => failures.push(format!("{label}/{name}: step failed")),
        }
    }
}

#[test]
fn no_allocation_per_control_step() {
    let mut failures = Vec::new();
    let mut chain = LinearPlant::double_integrator_chain(3);
    all_controllers(
        &mut chain,
        &DVector::from_element(6, 0.3),
        "chain3",
        &mut failures,
    );
    let mut pend = Pendulum {
        mass: 1.0,
        length: 0.5,
        damping: 0.1,
        g0: 9.81,
    };
    all_controllers(
        &mut pend,
        &DVector::from_vec(vec![0.5, 0.0]),
        "pendulum",
        &mut failures,
    );
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/paper_arm.urdf");
    let loaded = Model::from_urdf_file(path, &LoadOptions::default()).expect("paper arm");
    let mut arm = ArmPlant::new(Arc::new(loaded.model)).unwrap();
    let x0 = DVector::from_vec(vec![
        -std::f64::consts::FRAC_PI_2,
        0.2419,
        2.1235,
        0.0,
        0.0,
        0.0,
    ]);
    all_controllers(&mut arm, &x0, "paper_arm", &mut failures);
    // The Panda (n = 14, m = 7): products with all dimensions >= 5, where nalgebra's gemm would
    // call matrixmultiply (which allocates).
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/panda.urdf");
    let opts = LoadOptions {
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
        ..LoadOptions::default()
    };
    let loaded = Model::from_urdf_file(path, &opts).expect("panda");
    let mut panda = ArmPlant::new(Arc::new(loaded.model)).unwrap();
    let mut xp = DVector::zeros(14);
    for (i, v) in [0.0, -0.78, 0.0, -2.35, 0.0, 1.57, 0.78].iter().enumerate() {
        xp[i] = *v;
    }
    all_controllers(&mut panda, &xp, "panda", &mut failures);
    let mut chain6 = LinearPlant::double_integrator_chain(6);
    all_controllers(
        &mut chain6,
        &DVector::from_element(12, 0.3),
        "chain6",
        &mut failures,
    );
    // The plant evaluations alone.
    let (mut a, mut b) = (DMatrix::zeros(6, 6), DMatrix::zeros(6, 3));
    let (mut g, u, mut xd) = (
        DVector::zeros(3),
        DVector::from_element(3, 1.0),
        DVector::zeros(6),
    );
    let (mut mm, mut bias) = (DMatrix::zeros(3, 3), DVector::zeros(3));
    arm.sdc(&x0, &mut a, &mut b).unwrap();
    let before = allocs();
    for _ in 0..10 {
        arm.sdc(&x0, &mut a, &mut b).unwrap();
        arm.gravity(&x0, &mut g).unwrap();
        arm.dynamics(&x0, &u, &mut xd).unwrap();
        arm.mechanical(&x0, &mut mm, &mut bias).unwrap();
    }
    let k = allocs() - before;
    if k != 0 {
        failures.push(format!(
            "ArmPlant evaluations: {k} allocations in 10 rounds"
        ));
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
