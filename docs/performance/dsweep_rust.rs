//! Rust side of docs/performance/dsweep_numpy.py: `DiscreteRiccatiSweep::sweep_constant` (48
//! steps, 12 states, 6 inputs) and `Zoh::discretize` + sweep, mean of 2000 calls per round. A
//! timing harness, not a test (kept out of the test suite); run it with
//! `cp docs/performance/dsweep_rust.rs crates/ballast-riccati/tests/ &&
//!  taskset -c 1 cargo test --release -p ballast-riccati --test dsweep_rust -- --nocapture`
//! (then remove the copy); see the "Discrete sweep vs NumPy" section of
//! docs/performance/riccati.md. `DSWEEP_REPS` / `DSWEEP_ROUNDS` (default 2000 / 5) shorten it for
//! callgrind (`DSWEEP_REPS=200 DSWEEP_ROUNDS=1`).
use ballast_riccati::{DiscreteRiccatiSweep, Zoh};
use nalgebra::DMatrix;
use std::time::Instant;
#[test]
fn sweep_timing() {
    let (n, m) = (12, 6);
    let mut a = DMatrix::zeros(n, n);
    for i in 0..6 { a[(i, i + 6)] = 1.0; }
    let mut b = DMatrix::zeros(n, m);
    for i in 0..6 { b[(i + 6, i)] = 1.0; }
    let q = DMatrix::identity(n, n); let r = DMatrix::identity(m, m); let f = &q * 10.0;
    let mut z = Zoh::new(n, m);
    let (ad, bd) = { let (x, y) = z.discretize(&a, &b, 10.0 / 48.0).unwrap(); (x.clone(), y.clone()) };
    let mut sw = DiscreteRiccatiSweep::new(n, m, 48);
    let env = |k: &str, d: usize| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
    let (reps, rounds) = (env("DSWEEP_REPS", 2000), env("DSWEEP_ROUNDS", 5));
    for round in 0..rounds {
        let t0 = Instant::now();
        for _ in 0..reps { sw.sweep_constant(&ad, &bd, &q, &r, None, &f).unwrap(); }
        let ts = t0.elapsed().as_secs_f64() / reps as f64 * 1e6;
        let t0 = Instant::now();
        for _ in 0..reps { let _ = z.discretize(&a, &b, 10.0 / 48.0).unwrap(); sw.sweep_constant(&ad, &bd, &q, &r, None, &f).unwrap(); }
        let tz = t0.elapsed().as_secs_f64() / reps as f64 * 1e6;
        // the discrete SDRE's pattern: sample k sweeps the N − k remaining steps, per call with
        // the weights checked again (`sweep_constant_remaining`) or kept (`..._kept`)
        let t0 = Instant::now();
        for _ in 0..reps / 10 { for k in 0..48 { sw.sweep_constant_remaining(k, &ad, &bd, &q, &r, None, &f).unwrap(); } }
        let tr = t0.elapsed().as_secs_f64() / (reps / 10).max(1) as f64 * 1e6;
        sw.set_weights(&q, &r, None, &f).unwrap();
        let t0 = Instant::now();
        for _ in 0..reps / 10 { for k in 0..48 { sw.sweep_constant_remaining_kept(k, &ad, &bd).unwrap(); } }
        let tk = t0.elapsed().as_secs_f64() / (reps / 10).max(1) as f64 * 1e6;
        println!("round {round}: full 48-step sweep {ts:.1} us; ZOH + sweep {tz:.1} us; 48 remaining sweeps (SDRE run) {tr:.1} us, weights kept {tk:.1} us");
    }
}
