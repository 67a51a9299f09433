//! `cargo bench -p ballast-dynamics`: rnea (also batched, 64 samples per call), crba, gravity, coriolis_matrix and aba on the
//! 7-DoF Panda (fingers locked) and the paper's 3-DoF arm. See docs/performance/dynamics.md.
use std::hint::black_box;

use ballast_dynamics::*;
use criterion::{criterion_group, criterion_main, Criterion};

fn load(path: &str, lock: &[&str]) -> Model {
    let root = ballast_testkit::repo_root();
    let opts = LoadOptions {
        lock: lock.iter().map(|j| (j.to_string(), 0.0)).collect(),
        ..Default::default()
    };
    Model::from_urdf_file(root.join(path), &opts).unwrap().model
}

fn bench_model(c: &mut Criterion, name: &str, m: &Model) {
    let n = m.nv();
    let q: Vec<f64> = (0..n).map(|i| 0.3 - 0.17 * i as f64).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.5 + 0.11 * i as f64).collect();
    let qdd: Vec<f64> = (0..n).map(|i| -0.2 + 0.07 * i as f64).collect();
    let mut d = Data::new(m);
    let mut g = c.benchmark_group(name);
    g.bench_function("rnea", |b| {
        b.iter(|| {
            rnea(m, &mut d, black_box(&q), black_box(&qd), black_box(&qdd)).unwrap();
        })
    });
    // 64 samples per call (the Python binding's task size); the throughput is samples/s
    let batch = 64;
    let rows = |x: &[f64]| -> Vec<f64> {
        (0..batch)
            .flat_map(|k| x.iter().map(move |v| v + 1e-3 * k as f64))
            .collect()
    };
    let (bq, bqd, bqdd) = (rows(&q), rows(&qd), rows(&qdd));
    let mut tau = vec![0.0; batch * n];
    let mut ws = RneaBatch::new(m);
    g.throughput(criterion::Throughput::Elements(batch as u64));
    g.bench_function("rnea_batch_64", |b| {
        b.iter(|| {
            rnea_batch(m, &mut ws, black_box(&bq), &bqd, &bqdd, &mut tau).unwrap();
        })
    });
    g.throughput(criterion::Throughput::Elements(1));
    g.bench_function("crba", |b| {
        b.iter(|| {
            crba(m, &mut d, black_box(&q)).unwrap();
        })
    });
    g.bench_function("gravity", |b| {
        b.iter(|| {
            gravity(m, &mut d, black_box(&q)).unwrap();
        })
    });
    g.bench_function("coriolis_matrix", |b| {
        b.iter(|| {
            coriolis_matrix(m, &mut d, black_box(&q), black_box(&qd)).unwrap();
        })
    });
    g.bench_function("aba", |b| {
        b.iter(|| {
            aba(m, &mut d, black_box(&q), black_box(&qd), black_box(&qdd)).unwrap();
        })
    });
    g.bench_function("nonlinear_effects", |b| {
        b.iter(|| {
            nonlinear_effects(m, &mut d, black_box(&q), black_box(&qd)).unwrap();
        })
    });
    g.bench_function("mass_matrix_inverse", |b| {
        b.iter(|| {
            mass_matrix_inverse(m, &mut d, black_box(&q)).unwrap();
        })
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    let panda = load(
        "tests/data/dynamics/panda.urdf",
        &["panda_finger_joint1", "panda_finger_joint2"],
    );
    bench_model(c, "panda7", &panda);
    let arm = load("models/paper_arm.urdf", &[]);
    bench_model(c, "paper_arm", &arm);
}

criterion_group! {
    name = group;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(group);
