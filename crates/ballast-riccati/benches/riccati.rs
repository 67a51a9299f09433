//! Cold solves on the `random_*` reference inputs (repo copy), n = 6, 12, 14, 24, 50, 100.
//! The achieved relative error against the reference (and relative residual) is printed next
//! to each benchmark id. Run single-threaded, e.g. `taskset -c 1 cargo bench -p ballast-riccati`.
//! `care_warm`: one warm-started step of an SDRE-like sequence (n = 6, 14).
//! `dare_warm`: the same for the DARE, interleaved per size with the cold solve of the same step
//! (n = 6, 12, 14, 24, 50, 100). `dare_large` (not in the default set): one cold DARE of the
//! generated n = 500, 1000 problems of `peers.py dare_large`, timed with `Instant`
//! (`RIC_LARGE_REPS` repetitions, default 1; min printed).
//! `RIC_BENCH=care,dare` restricts the groups.
//! `RIC_BENCH=care_large` (opt-in only): cold CARE at `RIC_LARGE_N` (default `500,1000`) on the
//! generated problem of [`large_case`] (the same generator as `peers.py --large`), timed by
//! `RIC_LARGE_REPS` (default 3) plain solves (min and median printed; too slow for criterion);
//! `RIC_LARGE_OUT=dir` writes X as raw little-endian f64 (`dir/care_x_n{n}.f64`, column major)
//! for `peers.py --large` to compare against SB02MD.
use ballast_riccati::*;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::DMatrix;
use serde_json::Value;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

fn load(file: &str) -> Value {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/riccati")
        .join(file);
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn mat(v: &Value) -> DMatrix<f64> {
    let rows = v.as_array().unwrap();
    let nc = rows[0].as_array().unwrap().len();
    DMatrix::from_fn(rows.len(), nc, |i, j| rows[i][j].as_f64().unwrap())
}

const CARE: [(usize, &str); 6] = [
    (6, "random_care_n6_m3_S_s7001.json"),
    (12, "random_care_n12_m6_S_s13001.json"),
    (14, "random_care_n14_m7_S_s15001.json"),
    (24, "random_care_n24_m12_S_s25001.json"),
    (50, "random_care_n50_m25_S_s51001.json"),
    (100, "random_care_n100_m10_S_s101001.json"),
];
const DARE: [(usize, &str); 6] = [
    (6, "random_dare_n6_m1_S_s7011.json"),
    (12, "random_dare_n12_m1_S_s13011.json"),
    (14, "random_dare_n14_m1_S_s15011.json"),
    (24, "random_dare_n24_m1_S_s25011.json"),
    (50, "random_dare_n50_m1_S_s51011.json"),
    (100, "random_dare_n100_m3_S_s101011.json"),
];

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

fn enabled(group: &str) -> bool {
    std::env::var("RIC_BENCH")
        .map(|v| v.split(',').any(|g| g == group))
        .unwrap_or(true)
}

/// Generated CARE of size n (m = n/10 inputs): `A_ij = u/√n`, `B_ij = u`, `Q = I`, `R = I`,
/// `u` uniform in [−1, 1) from xorshift64 (seed `1000003 n + 7`, A then B, column major).
/// About half of A's eigenvalues are unstable (circular law, radius ≈ 0.58).
fn large_case(n: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let m = (n / 10).max(1);
    let mut s = 1_000_003u64 * n as u64 + 7;
    let mut u = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let sq = (n as f64).sqrt();
    let mut a = DMatrix::zeros(n, n);
    for v in a.as_mut_slice() {
        *v = u() / sq;
    }
    let mut b = DMatrix::zeros(n, m);
    for v in b.as_mut_slice() {
        *v = u();
    }
    (a, b)
}

/// User + system CPU seconds of this process (`/proc/self/stat`, clock ticks of 1/100 s; NaN
/// where unavailable): on a shared machine the CPU time of a one-thread solve is the fairer
/// measure (wall time includes the waits for the core).
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let rest = s.rsplit(')').next()?.split_whitespace().collect::<Vec<_>>();
            // fields after the command name: state is field 3, utime 14, stime 15
            let u: f64 = rest.get(11)?.parse().ok()?;
            let k: f64 = rest.get(12)?.parse().ok()?;
            Some((u + k) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

fn large() {
    let sizes: Vec<usize> = std::env::var("RIC_LARGE_N")
        .ok()
        .map(|v| v.split(',').filter_map(|s| s.parse().ok()).collect())
        .unwrap_or_else(|| vec![500, 1000]);
    let reps: usize = std::env::var("RIC_LARGE_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    for n in sizes {
        let (a, b) = large_case(n);
        let m = b.ncols();
        let (q, r) = (DMatrix::identity(n, n), DMatrix::identity(m, m));
        let mut solver = Care::new(n, m);
        let mut times = Vec::new();
        let mut cpu = Vec::new();
        for _ in 0..reps.max(1) {
            let (t0, c0) = (std::time::Instant::now(), cpu_seconds());
            let sol = solver.solve(&a, &b, &q, &r, None).unwrap();
            times.push(t0.elapsed().as_secs_f64());
            cpu.push(cpu_seconds() - c0);
            black_box(sol.rel_residual);
        }
        cpu.sort_by(|x, y| x.partial_cmp(y).unwrap());
        let sol = solver.solve(&a, &b, &q, &r, None).unwrap();
        times.sort_by(|x, y| x.partial_cmp(y).unwrap());
        println!(
            "care_large n={n} m={m}: wall min {:.3} s median {:.3} s, cpu min {:.2} s median {:.2} s over {} solves; rel_residual {:.2e} iterations {} max Re(closed loop) {:.3e}",
            times[0],
            times[times.len() / 2],
            cpu[0],
            cpu[cpu.len() / 2],
            times.len(),
            sol.rel_residual,
            sol.iterations,
            sol.closed_loop_max_real_part
        );
        if let Ok(dir) = std::env::var("RIC_LARGE_OUT") {
            let bytes: Vec<u8> = sol.x.iter().flat_map(|v| v.to_le_bytes()).collect();
            std::fs::write(PathBuf::from(dir).join(format!("care_x_n{n}.f64")), bytes).unwrap();
        }
    }
}

fn benches(c: &mut Criterion) {
    if std::env::var("RIC_BENCH").is_ok_and(|v| v.split(',').any(|g| g == "care_large")) {
        large();
    }
    if enabled("care") {
        let mut g = c.benchmark_group("care");
        for (n, file) in CARE {
            let d = load(file);
            let (a, b, q, r, s, xr) = (
                mat(&d["A"]),
                mat(&d["B"]),
                mat(&d["Q"]),
                mat(&d["R"]),
                mat(&d["S"]),
                mat(&d["X"]),
            );
            let mut solver = Care::new(n, b.ncols());
            let sol = solver.solve(&a, &b, &q, &r, Some(&s)).unwrap();
            println!(
                "care n={n} m={}: rel_error {:.2e} rel_residual {:.2e} iterations {}",
                b.ncols(),
                rel(&sol.x, &xr),
                sol.rel_residual,
                sol.iterations
            );
            g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, _| {
                bch.iter(|| black_box(solver.solve(&a, &b, &q, &r, Some(&s)).unwrap().rel_residual))
            });
        }
        g.finish();
    }
    if enabled("care_warm") {
        // SDRE-like sequence: A_k = A + k·1e-3·‖A‖/n·P (P a fixed smooth pattern), each step
        // warm-started from the solution of the previous step (precomputed cold solutions, so
        // every timed iteration is exactly one warm step).
        let mut g = c.benchmark_group("care_warm");
        for (n, file) in CARE.iter().filter(|(n, _)| *n == 6 || *n == 14) {
            let n = *n;
            let d = load(file);
            let (a, b, q, r, s) = (
                mat(&d["A"]),
                mat(&d["B"]),
                mat(&d["Q"]),
                mat(&d["R"]),
                mat(&d["S"]),
            );
            let p = DMatrix::from_fn(n, n, |i, j| ((3 * i + 7 * j) as f64 * 0.37).sin());
            let step = 1e-3 * a.norm() / n as f64;
            const K: usize = 32;
            let mut cold = Care::new(n, b.ncols());
            let seq: Vec<DMatrix<f64>> = (0..=K).map(|k| &a + &p * (step * k as f64)).collect();
            let xs: Vec<DMatrix<f64>> = seq
                .iter()
                .map(|ak| cold.solve(ak, &b, &q, &r, Some(&s)).unwrap().x.clone())
                .collect();
            let mut solver = Care::new(n, b.ncols());
            let mut worst = 0.0f64;
            let mut iters = 0;
            for k in 1..=K {
                let w = solver
                    .solve_warm(&seq[k], &b, &q, &r, Some(&s), &xs[k - 1])
                    .unwrap();
                worst = worst.max(rel(&w.x, &xs[k]));
                iters = iters.max(w.iterations);
            }
            println!(
                "care_warm n={n} m={}: max rel diff to cold {worst:.2e}, max iterations {iters}",
                b.ncols()
            );
            let mut k = 0;
            g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, _| {
                bch.iter(|| {
                    k = k % K + 1;
                    let w = solver.solve_warm(&seq[k], &b, &q, &r, Some(&s), &xs[k - 1]);
                    black_box(w.unwrap().rel_residual)
                })
            });
        }
        g.finish();
    }
    if enabled("dare") {
        let mut g = c.benchmark_group("dare");
        for (n, file) in DARE {
            let d = load(file);
            let (a, b, q, r, s, xr) = (
                mat(&d["A"]),
                mat(&d["B"]),
                mat(&d["Q"]),
                mat(&d["R"]),
                mat(&d["S"]),
                mat(&d["X"]),
            );
            let mut solver = Dare::new(n, b.ncols());
            let sol = solver.solve(&a, &b, &q, &r, Some(&s)).unwrap();
            println!(
                "dare n={n} m={}: rel_error {:.2e} rel_residual {:.2e} iterations {}",
                b.ncols(),
                rel(&sol.x, &xr),
                sol.rel_residual,
                sol.iterations
            );
            g.bench_with_input(BenchmarkId::from_parameter(n), &n, |bch, _| {
                bch.iter(|| black_box(solver.solve(&a, &b, &q, &r, Some(&s)).unwrap().rel_residual))
            });
        }
        g.finish();
    }
    if enabled("dare_warm") {
        dare_warm(c);
    }
    if std::env::var("RIC_BENCH").is_ok_and(|v| v.split(',').any(|g| g == "dare_large")) {
        dare_large();
    }
    if enabled("lyap") || enabled("expm") || enabled("dre") {
        for (n, file) in CARE {
            let d = load(file);
            let (a, b, q, r, s) = (
                mat(&d["A"]),
                mat(&d["B"]),
                mat(&d["Q"]),
                mat(&d["R"]),
                mat(&d["S"]),
            );
            let m = b.ncols();
            // closed loop of the reference solution: a stable A for the Lyapunov equation
            let xr = mat(&d["X"]);
            let gain = r
                .clone()
                .lu()
                .solve(&(b.transpose() * &xr + s.transpose()))
                .unwrap();
            let acl = &a - &b * gain;
            if enabled("lyap") {
                let mut l = Lyap::new(n);
                let res = l.solve(&acl, &q).unwrap().rel_residual;
                println!("lyap n={n}: rel_residual {res:.2e}");
                c.bench_with_input(BenchmarkId::new("lyap", n), &n, |bch, _| {
                    bch.iter(|| black_box(l.solve(&acl, &q).unwrap().rel_residual))
                });
            }
            if enabled("expm") {
                let mut e = Expm::new(n);
                c.bench_with_input(BenchmarkId::new("expm", n), &n, |bch, _| {
                    bch.iter(|| black_box(e.compute(&a).unwrap()[(0, 0)]))
                });
            }
            if enabled("dre") {
                let f = DMatrix::identity(n, n);
                let mut fh = FiniteHorizonCare::new(n, m);
                let k1 = fh
                    .closed_form(&a, &b, &q, &r, Some(&s), &f, 1.0)
                    .unwrap()
                    .clone();
                let k2 = fh
                    .integrate(&a, &b, &q, &r, Some(&s), &f, 1.0, 1e-10)
                    .unwrap()
                    .clone();
                println!("dre n={n}: closed form vs integration (rtol 1e-10) at tau = 1: rel diff {:.2e}", rel(&k1, &k2));
                c.bench_with_input(BenchmarkId::new("dre_closed_form", n), &n, |bch, _| {
                    bch.iter(|| {
                        black_box(
                            fh.closed_form(&a, &b, &q, &r, Some(&s), &f, 1.0).unwrap()[(0, 0)],
                        )
                    })
                });
                if n <= 24 {
                    c.bench_with_input(
                        BenchmarkId::new("dre_integrate_rtol1e-10", n),
                        &n,
                        |bch, _| {
                            bch.iter(|| {
                                black_box(
                                    fh.integrate(&a, &b, &q, &r, Some(&s), &f, 1.0, 1e-10)
                                        .unwrap()[(0, 0)],
                                )
                            })
                        },
                    );
                }
            }
        }
    }
}

/// `dare_warm` group: per size, `cold/n` is `Dare::solve` of `A_k = A + k·δ·P` (`δ = 1e-3‖A‖/n`,
/// `P_ij = sin(0.37(3i + 7j))`, k = 1..32, the `care_warm` sequence), `warm/n` is
/// `Dare::solve_warm` of the same `A_k` from the cold solution of `A_{k−1}` (anchor refactored
/// per solve), `warm_kept/n` the same with `set_closed_loop_eigenvalues(false)` (anchor kept
/// across solves); each timed iteration is one step, the three run back to back per size.
fn dare_warm(c: &mut Criterion) {
    let mut g = c.benchmark_group("dare_warm");
    for (n, file) in DARE {
        let d = load(file);
        let (a, b, q, r, s) = (
            mat(&d["A"]),
            mat(&d["B"]),
            mat(&d["Q"]),
            mat(&d["R"]),
            mat(&d["S"]),
        );
        let p = DMatrix::from_fn(n, n, |i, j| ((3 * i + 7 * j) as f64 * 0.37).sin());
        let step = 1e-3 * a.norm() / n as f64;
        const K: usize = 32;
        let mut cold = Dare::new(n, b.ncols());
        let seq: Vec<DMatrix<f64>> = (0..=K).map(|k| &a + &p * (step * k as f64)).collect();
        let xs: Vec<DMatrix<f64>> = seq
            .iter()
            .map(|ak| cold.solve(ak, &b, &q, &r, Some(&s)).unwrap().x.clone())
            .collect();
        let mut warm = Dare::new(n, b.ncols());
        let mut kept = Dare::new(n, b.ncols());
        kept.set_closed_loop_eigenvalues(false);
        for (label, solver) in [("warm", &mut warm), ("warm_kept", &mut kept)] {
            let (mut worst, mut iters, mut taken) = (0.0f64, 0, 0);
            for k in 1..=K {
                let w = solver
                    .solve_warm(&seq[k], &b, &q, &r, Some(&s), &xs[k - 1])
                    .unwrap();
                worst = worst.max(rel(&w.x, &xs[k]));
                iters = iters.max(w.iterations);
                taken += usize::from(solver.last_solve_warm());
            }
            println!(
                "dare_{label} n={n} m={}: max rel diff to cold {worst:.2e}, max iterations \
                 {iters}, warm path {taken}/{K}",
                b.ncols()
            );
        }
        let mut k = 0;
        g.bench_with_input(BenchmarkId::new("cold", n), &n, |bch, _| {
            bch.iter(|| {
                k = k % K + 1;
                black_box(
                    cold.solve(&seq[k], &b, &q, &r, Some(&s))
                        .unwrap()
                        .rel_residual,
                )
            })
        });
        for (label, solver) in [("warm", &mut warm), ("warm_kept", &mut kept)] {
            let mut k = 0;
            g.bench_with_input(BenchmarkId::new(label, n), &n, |bch, _| {
                bch.iter(|| {
                    k = k % K + 1;
                    let w = solver.solve_warm(&seq[k], &b, &q, &r, Some(&s), &xs[k - 1]);
                    black_box(w.unwrap().rel_residual)
                })
            });
        }
    }
    g.finish();
}

/// `n` numbers in [-1, 1) from a 64-bit LCG (the generator of `peers.py`'s `lcg_uniform`).
fn lcg_fill(out: &mut [f64], seed: &mut u64) {
    for v in out.iter_mut() {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        *v = ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0;
    }
}

/// The generated large DARE of `peers.py` (`large_dare`): `A = 1.8/√n U`, `B` uniform, `Q = I`,
/// `R = I`.
fn large_dare(n: usize, m: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut seed = 1000 + n as u64;
    let mut a = DMatrix::zeros(n, n);
    lcg_fill(a.as_mut_slice(), &mut seed);
    a *= 1.8 / (n as f64).sqrt();
    let mut b = DMatrix::zeros(n, m);
    lcg_fill(b.as_mut_slice(), &mut seed);
    (a, b)
}

/// `dare_large`: cold `Dare::solve` at n = 500 and 1000 (m = 10), min over `RIC_LARGE_REPS`.
fn dare_large() {
    let reps: usize = std::env::var("RIC_LARGE_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let sizes: Vec<usize> = std::env::var("RIC_LARGE_N")
        .ok()
        .map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![500, 1000]);
    for n in sizes {
        let m = 10;
        let (a, b) = large_dare(n, m);
        let (q, r) = (DMatrix::identity(n, n), DMatrix::identity(m, m));
        let mut d = Dare::new(n, m);
        let mut best = f64::INFINITY;
        for _ in 0..reps.max(1) {
            let t0 = std::time::Instant::now();
            let sol = d.solve(&a, &b, &q, &r, None).unwrap();
            let t = t0.elapsed().as_secs_f64();
            best = best.min(t);
            println!(
                "dare_large n={n} m={m}: {:.1} ms, rel_residual {:.2e}, iterations {}, rho {:.6}",
                t * 1e3,
                sol.rel_residual,
                sol.iterations,
                sol.closed_loop_spectral_radius
            );
        }
        println!("dare_large n={n} m={m}: min {:.1} ms", best * 1e3);
    }
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1))
}

criterion_group! { name = group; config = config(); targets = benches }
criterion_main!(group);
