//! One allocation (with saturation) and one model evaluation.
use ballast_multirotor::model::{SdcA, SdcB};
use ballast_multirotor::{
    ActuatedVehicle, AllocationStrategy, HoverModel, Mixer, RigidBodyModel, State, VehicleParams,
};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let p = VehicleParams::default();
    // A wrench beyond the band: 4 of 6 rotors saturate under clipping (hover at the paper's target
    // attitude, x_des, plus a small torque).
    let w = Vector6::new(-0.5884, 1.1738, 11.6986, 0.01, -0.01, 0.005);
    let hover_w = Vector6::new(0.0, 0.0, 11.772, 0.0, 0.0, 0.0);
    let mut clip = Mixer::new(&p, AllocationStrategy::Clip).unwrap();
    let mut bls = Mixer::new(&p, AllocationStrategy::BoundedLeastSquares).unwrap();
    let nclip = clip.allocate(&w).unwrap().saturated_count;
    let (nbls, iters) = {
        let r = bls.allocate(&w).unwrap();
        println!("BLS omega (rad/s) {:?}", r.omega.as_slice());
        (r.saturated_count, r.iterations)
    };
    println!(
        "saturated wrench: clip saturates {nclip}, BLS saturates {nbls} in {iters} iterations"
    );
    c.bench_function("allocate/clip/saturated", |b| {
        b.iter(|| black_box(clip.allocate(black_box(&w)).unwrap().omega[0]))
    });
    c.bench_function("allocate/bls/saturated", |b| {
        b.iter(|| black_box(bls.allocate(black_box(&w)).unwrap().omega[0]))
    });
    c.bench_function("allocate/bls/in_band", |b| {
        b.iter(|| black_box(bls.allocate(black_box(&hover_w)).unwrap().omega[0]))
    });

    let rb = RigidBodyModel::new(&p).unwrap();
    let hover = HoverModel::new(&p).unwrap();
    let mut vehicle = ActuatedVehicle::new(&p, AllocationStrategy::BoundedLeastSquares).unwrap();
    let mut x = State::zeros();
    for (i, v) in x.iter_mut().enumerate() {
        *v = 0.03 * (i as f64 + 1.0).cos();
    }
    let u = Vector6::new(0.5, -0.3, 12.0, 0.01, 0.02, -0.01);
    let mut xd = State::zeros();
    let (mut a, mut bm) = (SdcA::zeros(), SdcB::zeros());
    c.bench_function("model/rigid_body", |b| {
        b.iter(|| {
            rb.derivative(black_box(&x), black_box(&u), &mut xd)
                .unwrap()
        })
    });
    c.bench_function("model/hover_eq38", |b| {
        b.iter(|| {
            hover
                .derivative(black_box(&x), black_box(&u), &mut xd)
                .unwrap()
        })
    });
    c.bench_function("model/hover_sdc_eq39", |b| {
        b.iter(|| hover.sdc(black_box(&x), &mut a, &mut bm).unwrap())
    });
    c.bench_function("model/actuated_vehicle_bls", |b| {
        b.iter(|| {
            vehicle
                .derivative(black_box(&x), black_box(&u), &mut xd)
                .unwrap()
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
