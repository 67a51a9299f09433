//! No heap allocation per allocation call or model evaluation (counting global allocator).

use ballast_control::Plant;
use ballast_multirotor::model::{SdcA, SdcB};
use ballast_multirotor::{
    ActuatedVehicle, AllocationStrategy, HoverModel, Mixer, RigidBodyModel, State, VehicleParams,
};
use ballast_testkit::{allocations as allocs, CountingAllocator};
use nalgebra::{DMatrix, DVector, Vector6};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// The aerial manipulator of `models/aerial-manipulator.toml` (its URDF on a floating base and
/// six rotors at the URDF's rotor frames, the file's constants), built without reading the
/// vehicle file (that is `ballast-sim`'s).
fn aerial_manipulator() -> ballast_multirotor::AerialManipulator {
    use ballast_multirotor::aerial::resolve_rotors;
    use ballast_multirotor::{AerialManipulator, RotorSpec, Spin};
    let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../models/aerial-manipulator.urdf");
    let opts = ballast_dynamics::LoadOptions {
        floating_base: true,
        gravity: nalgebra::Vector3::new(0.0, 0.0, -9.81),
        ..Default::default()
    };
    let model = std::sync::Arc::new(
        ballast_dynamics::Model::from_urdf_file(&urdf, &opts)
            .unwrap()
            .model,
    );
    let specs: Vec<RotorSpec> = (1..=6)
        .map(|i| RotorSpec {
            frame: Some(format!("rotor_{i}")),
            position: None,
            axis: None,
            spin: if i % 2 == 1 { Spin::Cw } else { Spin::Ccw },
            lift_k: 2.98e-5,
            drag_k: 1.14e-6,
            omega_min: 209.43951023931953,
            omega_max: 418.87902047863906,
        })
        .collect();
    let rotors = resolve_rotors(&model, &specs).unwrap();
    AerialManipulator::new(model, rotors, AllocationStrategy::BoundedLeastSquares, 9.81).unwrap()
}

fn count<F: FnMut()>(mut f: F) -> usize {
    let before = allocs();
    f();
    allocs() - before
}

// One test function only: the counter is global and tests run on parallel threads.
#[test]
fn hot_paths_do_not_allocate() {
    let p = VehicleParams::default();
    let mut clip = Mixer::new(&p, AllocationStrategy::Clip).unwrap();
    let mut bls = Mixer::new(&p, AllocationStrategy::BoundedLeastSquares).unwrap();
    let wrenches = [
        Vector6::new(0.0, 0.0, 11.772, 0.0, 0.0, 0.0),
        Vector6::new(1.5, -1.0, 14.0, 0.1, -0.05, 0.03), // saturates
        Vector6::new(0.3, -0.2, -1.0, 0.01, -0.02, 0.005), // negative ω²
    ];
    for w in &wrenches {
        let mut om = 0.0;
        assert_eq!(count(|| om = clip.allocate(w).unwrap().omega[0]), 0);
        assert!(om > 0.0);
        let mut it = 0;
        assert_eq!(count(|| it = bls.allocate(w).unwrap().iterations), 0);
    }
    assert!(bls.report().saturated());

    let rb = RigidBodyModel::new(&p).unwrap();
    let mut hover = HoverModel::new(&p).unwrap();
    let mut vehicle = ActuatedVehicle::new(&p, AllocationStrategy::BoundedLeastSquares).unwrap();
    let mut x = State::zeros();
    for (i, v) in x.iter_mut().enumerate() {
        *v = 0.03 * (i as f64 + 1.0).cos();
    }
    let mut xd = State::zeros();
    let (mut a, mut b) = (SdcA::zeros(), SdcB::zeros());
    let u = Vector6::new(0.5, -0.3, 12.0, 0.01, 0.02, -0.01);
    assert_eq!(count(|| rb.derivative(&x, &u, &mut xd).unwrap()), 0);
    assert_eq!(count(|| hover.derivative(&x, &u, &mut xd).unwrap()), 0);
    assert_eq!(count(|| hover.sdc(&x, &mut a, &mut b).unwrap()), 0);
    let mut g = Vector6::zeros();
    assert_eq!(count(|| g = hover.gravity_input(&x).unwrap()), 0);
    assert!(g[2] > 0.0);
    assert_eq!(count(|| vehicle.derivative(&x, &u, &mut xd).unwrap()), 0);
    let omega_sq = vehicle.last_allocation().omega_sq.clone();
    assert_eq!(
        count(|| vehicle
            .dynamics_with_rotor_speeds(&x, omega_sq.as_slice(), &mut xd)
            .unwrap()),
        0
    );

    // Through the Plant trait with DVector/DMatrix buffers allocated up front.
    let xv = DVector::from_column_slice(x.as_slice());
    let uv = DVector::from_column_slice(u.as_slice());
    let (mut ad, mut bd) = (DMatrix::zeros(12, 12), DMatrix::zeros(12, 6));
    let (mut gd, mut xdd) = (DVector::zeros(6), DVector::zeros(12));
    assert_eq!(
        count(|| Plant::sdc(&mut hover, &xv, &mut ad, &mut bd).unwrap()),
        0
    );
    assert_eq!(
        count(|| Plant::gravity(&mut vehicle, &xv, &mut gd).unwrap()),
        0
    );
    assert_eq!(
        count(|| Plant::dynamics(&mut hover, &xv, &uv, &mut xdd).unwrap()),
        0
    );
    assert_eq!(
        count(|| Plant::dynamics(&mut vehicle, &xv, &uv, &mut xdd).unwrap()),
        0
    );
    // The aerial manipulator (models/aerial-manipulator.toml): SDC, gravity, allocation, the
    // true dynamics with held rotor speeds, and the Plant's mixer-and-clip dynamics.
    let mut am = aerial_manipulator();
    let nv = 9;
    let mut xa = DVector::zeros(2 * nv);
    for (i, v) in xa.iter_mut().enumerate() {
        *v = 0.1 * (i as f64 + 1.0).sin();
    }
    let (mut aa, mut ba) = (DMatrix::zeros(2 * nv, 2 * nv), DMatrix::zeros(2 * nv, nv));
    let (mut ga, mut xda) = (DVector::zeros(nv), DVector::zeros(2 * nv));
    Plant::sdc(&mut am, &xa, &mut aa, &mut ba).unwrap();
    assert_eq!(
        count(|| Plant::sdc(&mut am, &xa, &mut aa, &mut ba).unwrap()),
        0
    );
    assert_eq!(count(|| Plant::gravity(&mut am, &xa, &mut ga).unwrap()), 0);
    let ua = ga.clone();
    let mut sat = 0;
    assert_eq!(
        count(|| sat = am.allocate(&xa, &ua).unwrap().saturated_count),
        0
    );
    assert!(sat <= 6);
    let wsq: Vec<f64> = am.mixer().report().omega_sq.iter().copied().collect();
    let tj = [0.1, -0.05, 0.02];
    assert_eq!(
        count(|| am
            .dynamics_with_rotor_speeds(&xa, &wsq, &tj, &mut xda)
            .unwrap()),
        0
    );
    assert_eq!(
        count(|| Plant::dynamics(&mut am, &xa, &ua, &mut xda).unwrap()),
        0
    );
    assert_eq!(count(|| am.ideal_dynamics(&xa, &ua, &mut xda).unwrap()), 0);
    assert!(xda.iter().all(|v| v.is_finite()));

    // The counter works: an allocation is seen.
    assert!(count(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0);
}
