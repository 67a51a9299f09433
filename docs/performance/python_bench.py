"""Side-by-side timings of the Python binding against scipy, python-control and Pinocchio, from
Python, same process, same inputs (docs/performance/python.md has the results and the commands).

    OPENBLAS_NUM_THREADS=1 taskset -c 1 python docs/performance/python_bench.py [--quick]

Each number is the best of 7 rounds of a timed loop (per-call mean within a round; the 10 000-sample
batch and the Python loop: best of 21 single runs), so that other load on the machine inflates it
as little as possible. Not a test: nothing here asserts.
"""
import pathlib
import sys
import time

import numpy as np
import scipy.linalg as sl

import ballast

try:
    import control
except ImportError:  # pragma: no cover
    control = None
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parents[2]
QUICK = "--quick" in sys.argv
ROUNDS = 3 if QUICK else 7


def best(f, calls, rounds=None):
    out = []
    for _ in range(rounds or ROUNDS):
        t = time.perf_counter()
        for _ in range(calls):
            f()
        out.append((time.perf_counter() - t) / calls)
    return min(out)


def problem(n, m, seed):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((n, n))
    Q = C @ C.T + np.eye(n)
    R = np.eye(m)
    return A, B, Q, R


def us(s):
    return f"{1e6 * s:.2f}" if s < 1e-4 else f"{1e6 * s:.0f}"


rows = []
print("| case | ballast | peer | peer / ballast | agreement |")
print("|---|---|---|---|---|")
for n, m, calls_b, calls_s in [(2, 1, 20000, 2000), (6, 3, 5000, 1000), (12, 4, 2000, 500), (50, 10, 100, 30)]:
    if QUICK:
        calls_b, calls_s = max(calls_b // 10, 5), max(calls_s // 10, 3)
    A, B, Q, R = problem(n, m, 100 + n)
    tb = best(lambda: ballast.care(A, B, Q, R), calls_b)
    ts = best(lambda: sl.solve_continuous_are(A, B, Q, R), calls_s)
    X = ballast.care(A, B, Q, R)[0]
    Xs = sl.solve_continuous_are(A, B, Q, R)
    err = np.linalg.norm(X - Xs) / np.linalg.norm(Xs)
    print(f"| care n={n} m={m} vs scipy.linalg.solve_continuous_are | {us(tb)} µs | {us(ts)} µs | {ts / tb:.1f}× | {err:.1e} |")
    if control is not None:
        tc = best(lambda: control.care(A, B, Q, R), calls_s)
        Xc = control.care(A, B, Q, R)[0]
        print(f"| care n={n} m={m} vs control.care (slycot) | {us(tb)} µs | {us(tc)} µs | {tc / tb:.1f}× | {np.linalg.norm(X - Xc) / np.linalg.norm(Xc):.1e} |")
    if n == 2:
        inner = ballast._ballast._bench_care(A, B, Q, R, 20000 if not QUICK else 2000)
        print(f"| care n=2 solve inside Rust (same call, no Python) | {us(inner)} µs | | | |")
        print(f"| **care n=2 Python call overhead** (call − solve) | {us(tb - inner)} µs | | | |")

# dynamics
panda = ROOT / "models" / "panda.urdf"
pm_full = pin.buildModelFromUrdf(str(panda))
lock_ids = [pm_full.getJointId(j) for j in ("panda_finger_joint1", "panda_finger_joint2")]
pm = pin.buildReducedModel(pm_full, lock_ids, pin.neutral(pm_full))
pd = pm.createData()
bm = ballast.Model.from_urdf(panda, lock={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0})
nv = bm.nv
i = np.arange(nv)
q, v, a = 0.3 - 0.17 * i, 0.5 + 0.11 * i, -0.2 + 0.07 * i
calls = 20000 if not QUICK else 2000
tb = best(lambda: bm.rnea(q, v, a), calls)
tp = best(lambda: pin.rnea(pm, pd, q, v, a), calls)
err = np.abs(bm.rnea(q, v, a) - pin.rnea(pm, pd, q, v, a)).max()
print(f"| Panda 7-DoF rnea, one call | {us(tb)} µs | {us(tp)} µs (pin.rnea) | {tp / tb:.2f}× | {err:.1e} |")
tb = best(lambda: bm.crba(q), calls)
tp = best(lambda: pin.crba(pm, pd, q), calls)
print(f"| Panda 7-DoF crba, one call | {us(tb)} µs | {us(tp)} µs (pin.crba) | {tp / tb:.2f}× | |")
N = 10000
rng = np.random.default_rng(1)
Qb, Vb, Ab = (rng.uniform(-1, 1, (N, nv)) for _ in range(3))


def pin_loop():
    out = np.empty((N, nv))
    for k in range(N):
        out[k] = pin.rnea(pm, pd, Qb[k], Vb[k], Ab[k])
    return out


tb = best(lambda: bm.rnea(Qb, Vb, Ab), 1, 3 * ROUNDS)
tp = best(pin_loop, 1, 3 * ROUNDS)
err = np.abs(bm.rnea(Qb, Vb, Ab) - pin_loop()).max()
print(f"| Panda rnea, batch of {N} (one call vs a Python loop over pin.rnea) | {1e3 * tb:.2f} ms | {1e3 * tp:.1f} ms | {tp / tb:.0f}× | {err:.1e} |")
