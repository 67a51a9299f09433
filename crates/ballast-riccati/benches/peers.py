"""Side-by-side timing of scipy and SLICOT (slycot) on the random_* reference inputs.

Usage: OPENBLAS_NUM_THREADS=1 taskset -c 1 /work/venv/bin/python crates/ballast-riccati/benches/peers.py [care] [dare] [dare_large]
(no argument: care and dare). Prints per case: median wall time per solve (us) over batches and
the relative error ||X - X_ref||_F / ||X_ref||_F. SB02MD (CARE, and the DARE with DICO='D') gets
the folded data (Ar, G = B R^-1 B^T, Qr, i.e. SB02MT's output) prepared outside the timed call
(that favours it). `dare_large`: the generated n = 500, 1000 DAREs of `large_dare` (same
generator as the `dare_large` group of benches/riccati.rs; sizes from PEERS_LARGE_N, default
500,1000), one call each, with the relative residual.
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
        else:
            # discrete: the symplectic matrix (HINV='D') with its unstable eigenvalues first or
            # its inverse (HINV='I') with the stable ones first (both give the stabilizing X;
            # 'D' with SORT='S' gives the anti-stabilizing one); the faster is reported
            for hinv, sort in (("D", "U"), ("I", "S")):
                h = lambda: slycot.sb02md(n, Ar.copy(), G.copy(), Qr.copy(), "D", hinv=hinv,
                                          sort=sort)[0]
                row["sb02md_" + hinv] = (timeit(h), rel(h(), Xr))
        print(f"{'care' if dico == 'C' else 'dare'} n={n:3d} m={m:2d} " +
              " ".join(f"{k}: {t:10.1f} us (err {e:.1e})" for k, (t, e) in row.items()), flush=True)


def lcg_uniform(count, seed):
    """`count` numbers in [-1, 1) from the 64-bit LCG of benches/riccati.rs (`lcg_fill`)."""
    out = np.empty(count)
    mask = (1 << 64) - 1
    for i in range(count):
        seed = (seed * 6364136223846793005 + 1442695040888963407) & mask
        out[i] = ((seed >> 11) / float(1 << 53)) * 2.0 - 1.0
    return out, seed


def large_dare(n, m):
    """A = 1.8/sqrt(n) U (U uniform in [-1, 1), column-major fill; spectral radius about 1.04,
    a few unstable modes), B uniform, Q = I, R = I, S = 0 (benches/riccati.rs `large_dare`)."""
    a, seed = lcg_uniform(n * n, 1000 + n)
    b, _ = lcg_uniform(n * m, seed)
    A = a.reshape((n, n), order="F") * (1.8 / np.sqrt(n))
    B = b.reshape((n, m), order="F")
    return A, B, np.eye(n), np.eye(m)


def run_large(sizes, m=10):
    """One timed call per routine (PEERS_LARGE_OD=0 skips SB02OD, 5x slower than SB02MD at
    n = 500); `res` = ||A'XA - X - A'XB (R + B'XB)^-1 B'XA + Q||_F / ||X||_F."""
    with_od = os.environ.get("PEERS_LARGE_OD", "1") != "0"
    for n in sizes:
        A, B, Q, R = large_dare(n, m)
        S = np.zeros((n, m))
        res = lambda X: np.linalg.norm(A.T @ X @ A - X - A.T @ X @ B @ np.linalg.solve(
            R + B.T @ X @ B, B.T @ X @ A) + Q) / np.linalg.norm(X)
        G = B @ B.T
        for hinv, sort in (("D", "U"), ("I", "S")):
            h = lambda: slycot.sb02md(n, A.copy(), G.copy(), Q.copy(), "D", hinv=hinv, sort=sort)[0]
            t0 = time.perf_counter(); Xm = h(); t_md = time.perf_counter() - t0
            print(f"dare_large n={n:4d} m={m}: sb02md_{hinv} {t_md*1e3:10.1f} ms (res {res(Xm):.1e})",
                  flush=True)
        if with_od:
            g = lambda: slycot.sb02od(n, m, A, B, Q, R, "D", L=S, fact="N")[0]
            t0 = time.perf_counter(); Xr = g(); t_od = time.perf_counter() - t0
            print(f"dare_large n={n:4d} m={m}: sb02od {t_od*1e3:10.1f} ms (res {res(Xr):.1e}, "
                  f"sb02md_I err vs sb02od {rel(Xm, Xr):.1e})", flush=True)


print("numpy", np.__version__, "scipy", __import__("scipy").__version__, "slycot", slycot.__version__)
groups = sys.argv[1:] or ["care", "dare"]
if "care" in groups:
    run(CARE, "C")
if "dare" in groups:
    run(DARE, "D")
if "dare_large" in groups:
    run_large([int(v) for v in os.environ.get("PEERS_LARGE_N", "500,1000").split(",")])
