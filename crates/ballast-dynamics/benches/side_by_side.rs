//! `cargo bench -p ballast-dynamics --bench side_by_side`: the same robots, inputs and timing
//! method as the Pinocchio C++ harness `benches/pinocchio/bench.cpp` (minimum over 31 batches of
//! ~2 ms, n calibrated on 1000 calls), for the side-by-side tables of
//! docs/performance.md. Fixed base: Panda 7 (fingers locked), paper arm; floating base
//! (free-flyer): Panda 7, TALOS reduced (38 DoF tree), solo12.
use std::hint::black_box;
use std::time::Instant;

use ballast_dynamics::*;

fn load(path: &str, lock: &[&str], floating_base: bool) -> Model {
    let root = ballast_testkit::repo_root();
    let opts = LoadOptions {
        lock: lock.iter().map(|j| (j.to_string(), 0.0)).collect(),
        floating_base,
        ..Default::default()
    };
    Model::from_urdf_file(root.join(path), &opts).unwrap().model
}

/// Minimum over 31 batches of ~2 ms (n calibrated on 1000 calls): on a loaded machine the
/// least disturbed batch; `ALG=name` times only that algorithm (for profiling), others 0.
fn time_us(alg: &str, mut f: impl FnMut()) -> f64 {
    if std::env::var("ALG").is_ok_and(|a| a != alg) {
        return 0.0;
    }
    let t0 = Instant::now();
    for _ in 0..1000 {
        f();
    }
    let us = t0.elapsed().as_secs_f64() * 1e6 / 1000.0;
    let n = ((2000.0 / us) as usize).max(200);
    let reps = std::env::var("REPS").map_or(31, |r| r.parse().unwrap_or(31));
    let r: Vec<f64> = (0..reps)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..n {
                f();
            }
            t0.elapsed().as_secs_f64() * 1e6 / n as f64
        })
        .collect();
    r.iter().copied().fold(f64::INFINITY, f64::min)
}

fn bench(name: &str, m: &Model) {
    let (nq, nv, o) = (m.nq(), m.nv(), m.v_offset());
    let mut q = vec![0.0; nq];
    if m.is_floating() {
        let n = (0.01f64 + 0.04 + 0.09 + 0.81).sqrt();
        q[..7].copy_from_slice(&[0.1, -0.2, 0.3, 0.1 / n, 0.2 / n, 0.3 / n, 0.9 / n]);
    }
    for k in 0..nv - o {
        q[m.q_offset() + k] = 0.3 - 0.17 * k as f64;
    }
    let v: Vec<f64> = (0..nv).map(|i| 0.5 + 0.11 * i as f64).collect();
    let a: Vec<f64> = (0..nv).map(|i| -0.2 + 0.07 * i as f64).collect();
    let mut d = Data::new(m);
    let t_rnea = time_us("rnea", || {
        rnea(m, &mut d, black_box(&q), black_box(&v), black_box(&a)).unwrap();
    });
    let t_crba = time_us("crba", || {
        crba(m, &mut d, black_box(&q)).unwrap();
    });
    let t_g = time_us("gravity", || {
        gravity(m, &mut d, black_box(&q)).unwrap();
    });
    let t_c = time_us("coriolis", || {
        coriolis_matrix(m, &mut d, black_box(&q), black_box(&v)).unwrap();
    });
    let t_aba = time_us("aba", || {
        aba(m, &mut d, black_box(&q), black_box(&v), black_box(&a)).unwrap();
    });
    let t_nle = time_us("nle", || {
        nonlinear_effects(m, &mut d, black_box(&q), black_box(&v)).unwrap();
    });
    let t_minv = time_us("minv", || {
        mass_matrix_inverse(m, &mut d, black_box(&q)).unwrap();
    });
    println!(
        "{name} nv={nv} rnea {t_rnea:.3} crba {t_crba:.3} gravity {t_g:.3} coriolis {t_c:.3} \
         aba {t_aba:.3} nle {t_nle:.3} minv {t_minv:.3} (us/call, min of 31 batches)"
    );
}

fn main() {
    // `cargo bench` passes --bench; a filter argument picks robots by name
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let lock = ["panda_finger_joint1", "panda_finger_joint2"];
    let cases: [(&str, &str, &[&str], bool); 5] = [
        ("panda7", "tests/data/dynamics/panda.urdf", &lock, false),
        ("paper_arm", "models/paper_arm.urdf", &[], false),
        (
            "panda7_floating",
            "tests/data/dynamics/panda.urdf",
            &lock,
            true,
        ),
        (
            "talos_floating",
            "tests/data/dynamics-floating/talos_reduced.urdf",
            &[],
            true,
        ),
        (
            "solo12_floating",
            "tests/data/dynamics-floating/solo12.urdf",
            &[],
            true,
        ),
    ];
    for (name, path, lock, floating) in cases {
        if filter.is_empty() || filter.iter().any(|f| name.contains(f.as_str())) {
            bench(name, &load(path, lock, floating));
        }
    }
}
