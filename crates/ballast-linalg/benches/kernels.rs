//! Own kernels against faer's (issue 13 item 2: "use faer where it wins"), one thread, on
//! random column-major data: `gemm` (n x n x n), LU with partial pivoting plus a solve with
//! `2n` right-hand sides (the doubling step's shape), and the eigenvalues of a general matrix
//! (Hessenberg + Francis QR; the Newton step's Schur form is the same work plus vectors).
//! Both sides get preallocated workspaces (faer's `MemBuffer`), so no allocation is timed on
//! our side and only faer's own internal ones on its side.
//! `schur` (opt-in: `KERNEL_BENCH=schur`): the Hessenberg reduction with `Q` alone
//! (`hess_blocked`: scratch of `hessenberg_scratch(n)`, the panel kernel from
//! `HESS_BLOCKED_MIN`; `hess_unblocked`: scratch of n, one reflector at a time) and the full real
//! Schur form with vectors (`schur_blocked`, `schur_unblocked`: the same reductions, then
//! `schur_hqr` with Z), the Newton step's factorization.
//! `KERNEL_N=6,14,24,50,100,200` chooses the sizes, `KERNEL_BENCH=gemm,lu,eig` the groups.
//! Run: `taskset -c 1 cargo bench -p ballast-linalg --bench kernels`. `KERNEL_COUNT=iters`
//! replaces criterion by plain call loops for callgrind (see [`count_mode`]).
use ballast_linalg::{
    gemm, hessenberg, hessenberg_scratch, lu_factor, lu_solve, schur_hqr, Eigenvalues,
};
use criterion::{criterion_group, BenchmarkId, Criterion};
use dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor as faer_lu, solve as faer_solve};
use faer::{Accum, Mat, Par};
use std::hint::black_box;

fn data(n: usize, m: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n * m)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect()
}

fn sizes() -> Vec<usize> {
    std::env::var("KERNEL_N")
        .ok()
        .map(|v| v.split(',').filter_map(|s| s.parse().ok()).collect())
        .unwrap_or_else(|| vec![6, 14, 24, 50, 100, 200])
}

fn enabled(group: &str) -> bool {
    std::env::var("KERNEL_BENCH")
        .map(|v| v.split(',').any(|g| g == group))
        .unwrap_or(true)
}

fn to_faer(n: usize, m: usize, v: &[f64]) -> Mat<f64> {
    Mat::from_fn(n, m, |i, j| v[i + j * n])
}

fn benches(c: &mut Criterion) {
    if enabled("gemm") {
        let mut g = c.benchmark_group("gemm");
        for n in sizes() {
            let (a, b) = (data(n, n, 1), data(n, n, 2));
            let mut cc = vec![0.0; n * n];
            g.bench_with_input(BenchmarkId::new("ours", n), &n, |bch, _| {
                bch.iter(|| {
                    gemm(n, n, n, 1.0, &a, n, &b, n, 0.0, &mut cc, n);
                    black_box(cc[0])
                })
            });
            let (fa, fb) = (to_faer(n, n, &a), to_faer(n, n, &b));
            let mut fc = Mat::<f64>::zeros(n, n);
            g.bench_with_input(BenchmarkId::new("faer", n), &n, |bch, _| {
                bch.iter(|| {
                    faer::linalg::matmul::matmul(
                        fc.as_mut(),
                        Accum::Replace,
                        fa.as_ref(),
                        fb.as_ref(),
                        1.0,
                        Par::Seq,
                    );
                    black_box(fc[(0, 0)])
                })
            });
        }
        g.finish();
    }
    if enabled("lu") {
        // factor an n x n matrix, solve for 2n right-hand sides (one doubling step's LU work)
        let mut g = c.benchmark_group("lu_2n");
        for n in sizes() {
            let mut a = data(n, n, 3);
            for i in 0..n {
                a[i + i * n] += n as f64; // well conditioned
            }
            let b = data(n, 2 * n, 4);
            let (mut lu, mut x, mut piv) = (a.clone(), b.clone(), vec![0usize; n]);
            g.bench_with_input(BenchmarkId::new("ours", n), &n, |bch, _| {
                bch.iter(|| {
                    lu.copy_from_slice(&a);
                    x.copy_from_slice(&b);
                    lu_factor(n, &mut lu, &mut piv);
                    lu_solve(n, &lu, &piv, &mut x, 2 * n);
                    black_box(x[0])
                })
            });
            let (fa, fb) = (to_faer(n, n, &a), to_faer(n, 2 * n, &b));
            let (mut flu, mut fx) = (fa.clone(), fb.clone());
            let (mut perm, mut perm_inv) = (vec![0usize; n], vec![0usize; n]);
            let req = faer_lu::lu_in_place_scratch::<usize, f64>(n, n, Par::Seq, default()).or(
                faer_solve::solve_in_place_scratch::<usize, f64>(n, 2 * n, Par::Seq),
            );
            let mut mem = MemBuffer::new(req);
            g.bench_with_input(BenchmarkId::new("faer", n), &n, |bch, _| {
                bch.iter(|| {
                    flu.copy_from(&fa);
                    fx.copy_from(&fb);
                    let stack = MemStack::new(&mut mem);
                    let (_, p) = faer_lu::lu_in_place(
                        flu.as_mut(),
                        &mut perm,
                        &mut perm_inv,
                        Par::Seq,
                        stack,
                        default(),
                    );
                    let stack = MemStack::new(&mut mem);
                    faer_solve::solve_in_place(
                        flu.as_ref(),
                        flu.as_ref(),
                        p,
                        fx.as_mut(),
                        Par::Seq,
                        stack,
                    );
                    black_box(fx[(0, 0)])
                })
            });
        }
        g.finish();
    }
    if enabled("eig") {
        let mut g = c.benchmark_group("eigenvalues");
        g.sample_size(10);
        for n in sizes() {
            let a = data(n, n, 5);
            let mut e = Eigenvalues::new(n);
            g.bench_with_input(BenchmarkId::new("ours", n), &n, |bch, _| {
                bch.iter(|| black_box(e.compute_slice(&a)))
            });
            let fa = to_faer(n, n, &a);
            g.bench_with_input(BenchmarkId::new("faer", n), &n, |bch, _| {
                bch.iter(|| black_box(fa.eigenvalues().map(|v| v.len()).unwrap_or(0)))
            });
        }
        g.finish();
    }
    if std::env::var("KERNEL_BENCH").is_ok_and(|v| v.split(',').any(|g| g == "schur")) {
        let mut g = c.benchmark_group("schur");
        g.sample_size(10);
        for n in sizes() {
            let a = data(n, n, 7);
            let (mut h, mut q) = (vec![0.0; n * n], vec![0.0; n * n]);
            let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
            for (name, len) in [("blocked", hessenberg_scratch(n)), ("unblocked", n)] {
                let (mut v, mut w) = (vec![0.0; len], vec![0.0; len]);
                g.bench_with_input(BenchmarkId::new(format!("hess_{name}"), n), &n, |bch, _| {
                    bch.iter(|| {
                        h.copy_from_slice(&a);
                        hessenberg(n, &mut h, Some(&mut q), &mut v, &mut w);
                        black_box(h[n])
                    })
                });
                g.bench_with_input(
                    BenchmarkId::new(format!("schur_{name}"), n),
                    &n,
                    |bch, _| {
                        bch.iter(|| {
                            h.copy_from_slice(&a);
                            hessenberg(n, &mut h, Some(&mut q), &mut v, &mut w);
                            black_box(schur_hqr(n, &mut h, Some(&mut q), &mut wr, &mut wi))
                        })
                    },
                );
            }
        }
        g.finish();
    }
}

fn default<T: Default>() -> T {
    T::default()
}

/// `KERNEL_COUNT=iters`: no criterion; `iters` calls of the real Schur form with vectors
/// (Hessenberg + QR, n-long scratch as in the Riccati solvers) and of [`Eigenvalues`] per size,
/// each inside its own non-inlined function, for instruction counts:
/// `valgrind --tool=callgrind --toggle-collect='kernels::count_*' target/release/deps/kernels-*`.
fn count_mode(iters: usize) {
    for n in sizes() {
        let a = data(n, n, 7);
        let (mut h, mut q) = (vec![0.0; n * n], vec![0.0; n * n]);
        let (mut wr, mut wi) = (vec![0.0; n], vec![0.0; n]);
        let (mut v, mut w) = (vec![0.0; n], vec![0.0; n]);
        let ok = count_schur(
            iters, n, &a, &mut h, &mut q, &mut v, &mut w, &mut wr, &mut wi,
        );
        let mut e = Eigenvalues::new(n);
        let ok2 = count_eig(iters, &a, &mut e);
        println!("n={n}: {iters} Schur forms with vectors ({ok}), {iters} eigenvalue sets ({ok2})");
    }
}

#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn count_schur(
    iters: usize,
    n: usize,
    a: &[f64],
    h: &mut [f64],
    q: &mut [f64],
    v: &mut [f64],
    w: &mut [f64],
    wr: &mut [f64],
    wi: &mut [f64],
) -> bool {
    let mut ok = true;
    for _ in 0..iters {
        h.copy_from_slice(a);
        hessenberg(n, h, Some(q), v, w);
        ok &= schur_hqr(n, h, Some(q), wr, wi);
        black_box(&h);
    }
    ok
}

#[inline(never)]
fn count_eig(iters: usize, a: &[f64], e: &mut Eigenvalues) -> bool {
    let mut ok = true;
    for _ in 0..iters {
        ok &= black_box(e.compute_slice(a));
    }
    ok
}

criterion_group!(kernels, benches);

fn main() {
    if let Some(iters) = std::env::var("KERNEL_COUNT")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        count_mode(iters);
        return;
    }
    kernels();
    Criterion::default().configure_from_args().final_summary();
}
