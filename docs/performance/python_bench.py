"""Side-by-side timings of the Python binding against scipy, python-control and Pinocchio, from
Python, same process, same inputs (docs/performance/python.md has the results and the commands).

    OPENBLAS_NUM_THREADS=1 python docs/performance/python_bench.py [--quick]

Every case is timed with ``timeit.repeat`` (R repeats of a loop of `number` calls); the table
gives the per-call **min** and **median** over the repeats, in wall time. Because the machine
this was written on is shared, the batch section also gives CPU time (``time.process_time``:
all threads of the process; a preempted thread does not count), which is what the work costs.
The n = 2 ``care`` call overhead is the Python call minus the same solve repeated inside Rust
(``ballast._ballast._bench_care``), both in wall and in thread CPU time. Not a test: nothing here
asserts.
"""
import os
import pathlib
import sys
import time
import timeit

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
REPEAT = 3 if QUICK else 9


def per_call(f, number, repeat=None):
    """(min, median) seconds per call over the repeats."""
    t = np.array(timeit.repeat(f, number=number, repeat=repeat or REPEAT)) / number
    return t.min(), float(np.median(t))


def cpu_per_call(f, number, repeat=None, clock=time.thread_time):
    out = []
    for _ in range(repeat or REPEAT):
        t = clock()
        for _ in range(number):
            f()
        out.append((clock() - t) / number)
    return min(out), float(np.median(out))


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


def mm(t, unit=us):
    return f"{unit(t[0])} / {unit(t[1])}"


print(f"load average {os.getloadavg()[0]:.1f} (1 min), rayon threads: {os.environ.get('RAYON_NUM_THREADS', 'all cores')}")
print()
print("| case | ballast min / median | peer min / median | peer / ballast (min; median) | agreement |")
print("|---|---|---|---|---|")
care = ballast.care
for n, m, calls_b, calls_s in [(2, 1, 20000, 2000), (6, 3, 5000, 1000), (12, 4, 2000, 500), (50, 10, 100, 20)]:
    if QUICK:
        calls_b, calls_s = max(calls_b // 10, 5), max(calls_s // 10, 3)
    A, B, Q, R = problem(n, m, 100 + n)
    tb = per_call(lambda: care(A, B, Q, R), calls_b)
    ts = per_call(lambda: sl.solve_continuous_are(A, B, Q, R), calls_s)
    X = care(A, B, Q, R)[0]
    Xs = sl.solve_continuous_are(A, B, Q, R)
    err = np.linalg.norm(X - Xs) / np.linalg.norm(Xs)
    print(f"| care n={n} m={m} vs scipy.linalg.solve_continuous_are | {mm(tb)} µs | {mm(ts)} µs | {ts[0] / tb[0]:.1f}×; {ts[1] / tb[1]:.1f}× | {err:.1e} |")
    if control is not None:
        tc = per_call(lambda: control.care(A, B, Q, R), calls_s)
        Xc = control.care(A, B, Q, R)[0]
        print(f"| care n={n} m={m} vs control.care (slycot) | {mm(tb)} µs | {mm(tc)} µs | {tc[0] / tb[0]:.1f}×; {tc[1] / tb[1]:.1f}× | {np.linalg.norm(X - Xc) / np.linalg.norm(Xc):.1e} |")
    if n == 2:
        reps = 20000 if not QUICK else 2000
        inner = [ballast._ballast._bench_care(A, B, Q, R, reps) for _ in range(REPEAT)]
        ti = (min(inner), float(np.median(inner)))
        print(f"| care n=2 solve inside Rust (same solve, no Python), wall | {mm(ti)} µs | | | |")
        print(f"| **care n=2 Python call overhead**, wall (call − solve) | {us(tb[0] - ti[0])} / {us(tb[1] - ti[1])} µs | | | |")
        cc = cpu_per_call(lambda: care(A, B, Q, R), reps)
        ci = cpu_per_call(lambda: ballast._ballast._bench_care(A, B, Q, R, reps), 1)
        ci = (ci[0] / reps, ci[1] / reps)
        print(f"| care n=2 call / solve inside Rust, thread CPU time | {mm(cc)} µs / {mm(ci)} µs | | | |")
        print(f"| **care n=2 Python call overhead**, thread CPU time | {us(cc[0] - ci[0])} / {us(cc[1] - ci[1])} µs | | | |")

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
tb = per_call(lambda: bm.rnea(q, v, a), calls)
tp = per_call(lambda: pin.rnea(pm, pd, q, v, a), calls)
err = np.abs(bm.rnea(q, v, a) - pin.rnea(pm, pd, q, v, a)).max()
print(f"| Panda 7-DoF rnea, one call | {mm(tb)} µs | {mm(tp)} µs (pin.rnea) | {tp[0] / tb[0]:.2f}×; {tp[1] / tb[1]:.2f}× | {err:.1e} |")
tb = per_call(lambda: bm.crba(q), calls)
tp = per_call(lambda: pin.crba(pm, pd, q), calls)
print(f"| Panda 7-DoF crba, one call | {mm(tb)} µs | {mm(tp)} µs (pin.crba) | {tp[0] / tb[0]:.2f}×; {tp[1] / tb[1]:.2f}× | |")

N = 10000
rng = np.random.default_rng(1)
Qb, Vb, Ab = (rng.uniform(-1, 1, (N, nv)) for _ in range(3))


def pin_loop():
    # the peer of the acceptance: exactly this loop
    for k in range(N):
        pin.rnea(pm, pd, Qb[k], Vb[k], Ab[k])


def ms(s):
    return f"{1e3 * s:.2f}"


out = bm.rnea(Qb, Vb, Ab)
err = max(np.abs(out[k] - pin.rnea(pm, pd, Qb[k], Vb[k], Ab[k])).max() for k in range(N))
rep = 3 * REPEAT
tb = per_call(lambda: bm.rnea(Qb, Vb, Ab), 1, rep)
tp = per_call(pin_loop, 1, rep)
print(f"| Panda rnea, batch of {N}: one call vs `for i in range(N): pin.rnea(model, data, q[i], v[i], a[i])`, wall | {mm(tb, ms)} ms | {mm(tp, ms)} ms | **{tp[0] / tb[0]:.1f}×**; {tp[1] / tb[1]:.1f}× | {err:.1e} |")
cb = cpu_per_call(lambda: bm.rnea(Qb, Vb, Ab), 1, rep, time.process_time)
cp = cpu_per_call(pin_loop, 1, rep, time.process_time)
print(f"| same, CPU time of all threads | {mm(cb, ms)} ms | {mm(cp, ms)} ms | {cp[0] / cb[0]:.1f}×; {cp[1] / cb[1]:.1f}× | |")
print(f"| per sample: batch CPU / loop iteration CPU | {1e6 * cb[0] / N:.3f} µs | {1e6 * cp[0] / N:.3f} µs | | |")
