"""Side-by-side timing of scipy and SLICOT (slycot) on the random_* reference inputs.

Usage: taskset -c 1 /work/venv-ric/bin/python crates/ballast-riccati/benches/peers.py
Prints per case: median wall time per solve (us) over batches and the relative error
||X - X_ref||_F / ||X_ref||_F. SB02MD gets the folded data (Ar, G = B R^-1 B^T, Qr) prepared
outside the timed call (that favours it).
"""
import json, os, time, sys
import numpy as np
import scipy.linalg as sla
import slycot

os.environ.setdefault("OMP_NUM_THREADS", "1")
DATA = os.path.join(os.path.dirname(__file__), "../../../tests/data/riccati")
CARE = ["random_care_n6_m3_S_s7001", "random_care_n12_m6_S_s13001", "random_care_n14_m7_S_s15001",
        "random_care_n24_m12_S_s25001", "random_care_n50_m25_S_s51001", "random_care_n100_m10_S_s101001"]
DARE = ["random_dare_n6_m1_S_s7011", "random_dare_n12_m1_S_s13011", "random_dare_n14_m1_S_s15011",
        "random_dare_n24_m1_S_s25011", "random_dare_n50_m1_S_s51011", "random_dare_n100_m3_S_s101011"]


def timeit(f, budget=0.4, batches=5):
    f()
    t0 = time.perf_counter(); f(); one = time.perf_counter() - t0
    reps = max(1, int(budget / batches / max(one, 1e-7)))
    res = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(reps):
            f()
        res.append((time.perf_counter() - t0) / reps)
    return float(np.median(res)) * 1e6


def rel(x, xr):
    return np.linalg.norm(x - xr) / np.linalg.norm(xr)


def run(names, dico):
    for name in names:
        d = json.load(open(os.path.join(DATA, name + ".json")))
        A, B, Q, R, S, Xr = (np.array(d[k], dtype=float) for k in ["A", "B", "Q", "R", "S", "X"])
        n, m = B.shape
        row = {}
        if dico == "C":
            f = lambda: sla.solve_continuous_are(A, B, Q, R, s=S)
        else:
            f = lambda: sla.solve_discrete_are(A, B, Q, R, s=S)
        row["scipy"] = (timeit(f), rel(f(), Xr))
        g = lambda: slycot.sb02od(n, m, A, B, Q, R, dico, L=S, fact="N")[0]
        row["sb02od"] = (timeit(g), rel(g(), Xr))
        Ri = np.linalg.inv(R)
        Ar = A - B @ Ri @ S.T
        G = B @ Ri @ B.T
        Qr = Q - S @ Ri @ S.T
        if dico == "C":
            h = lambda: slycot.sb02md(n, Ar.copy(), G.copy(), Qr.copy(), "C")[0]
            row["sb02md"] = (timeit(h), rel(h(), Xr))
        print(f"{'care' if dico == 'C' else 'dare'} n={n:3d} m={m:2d} " +
              " ".join(f"{k}: {t:10.1f} us (err {e:.1e})" for k, (t, e) in row.items()), flush=True)


print("numpy", np.__version__, "scipy", __import__("scipy").__version__, "slycot", slycot.__version__)
run(CARE, "C")
run(DARE, "D")
