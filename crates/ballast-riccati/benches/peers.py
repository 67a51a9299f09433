"""Side-by-side timing of scipy and SLICOT (slycot) on the random_* reference inputs.

Usage: OPENBLAS_NUM_THREADS=1 taskset -c 1 /work/venv/bin/python crates/ballast-riccati/benches/peers.py [care] [dare] [dare_large] [care_large]
(no argument: care and dare). Prints per case: median wall time per solve (us) over batches and
the relative error ||X - X_ref||_F / ||X_ref||_F. SB02MD (CARE, and the DARE with DICO='D') gets
the folded data (Ar, G = B R^-1 B^T, Qr, i.e. SB02MT's output) prepared outside the timed call
(that favours it). `dare_large`: the generated n = 500, 1000 DAREs of `large_dare` (same
generator as the `dare_large` group of benches/riccati.rs; sizes from PEERS_LARGE_N, default
500,1000), one call each, with the relative residual.
`care_large [--n 500,1000] [--reps 3] [--x-dir DIR] [--sb02od]`: SB02MD (and SB02OD) on the
generated CARE of the Rust bench's `large_case` (same xorshift64 data: A_ij = u/sqrt(n), B_ij = u,
m = n/10, Q = I, R = I), plain timed solves (min and median); with --x-dir,
||X_ours - X_sb02md||_F/||X_sb02md||_F against the X written by
`RIC_BENCH=care_large RIC_LARGE_OUT=DIR` (benches/riccati.rs).
"""
import json, os, time, sys
import numpy as np
import scipy.linalg as sla
import slycot

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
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
    """One timed call per routine (wall, and CPU time of the process; PEERS_LARGE_OD=0 skips
    SB02OD, 5x slower than SB02MD at n = 500); `res` = ||A'XA - X - A'XB (R + B'XB)^-1 B'XA + Q||_F / ||X||_F."""
    with_od = os.environ.get("PEERS_LARGE_OD", "1") != "0"
    for n in sizes:
        A, B, Q, R = large_dare(n, m)
        S = np.zeros((n, m))
        res = lambda X: np.linalg.norm(A.T @ X @ A - X - A.T @ X @ B @ np.linalg.solve(
            R + B.T @ X @ B, B.T @ X @ A) + Q) / np.linalg.norm(X)
        G = B @ B.T
        for hinv, sort in (("D", "U"), ("I", "S")):
            h = lambda: slycot.sb02md(n, A.copy(), G.copy(), Q.copy(), "D", hinv=hinv, sort=sort)[0]
            t0, c0 = time.perf_counter(), time.process_time()
            Xm = h()
            t_md, c_md = time.perf_counter() - t0, time.process_time() - c0
            print(f"dare_large n={n:4d} m={m}: sb02md_{hinv} {t_md*1e3:10.1f} ms "
                  f"(cpu {c_md*1e3:.1f} ms, res {res(Xm):.1e})", flush=True)
        if with_od:
            g = lambda: slycot.sb02od(n, m, A, B, Q, R, "D", L=S, fact="N")[0]
            t0 = time.perf_counter(); Xr = g(); t_od = time.perf_counter() - t0
            print(f"dare_large n={n:4d} m={m}: sb02od {t_od*1e3:10.1f} ms (res {res(Xr):.1e}, "
                  f"sb02md_I err vs sb02od {rel(Xm, Xr):.1e})", flush=True)


MASK = (1 << 64) - 1


def large_case(n):
    """The Rust bench's `large_case`: xorshift64 from 1000003 n + 7, A (column major) then B."""
    m = max(1, n // 10)
    s = (1000003 * n + 7) & MASK
    vals = np.empty(n * n + n * m)
    for i in range(vals.size):
        s ^= (s << 13) & MASK
        s ^= s >> 7
        s ^= (s << 17) & MASK
        vals[i] = (s >> 11) / float(1 << 53) * 2.0 - 1.0
    A = vals[: n * n].reshape((n, n), order="F") / np.sqrt(n)
    B = vals[n * n:].reshape((n, m), order="F")
    return A, B


def care_rel_residual(A, B, Q, R, X):
    """||A^T X + X A - X B R^-1 B^T X + Q||_F / (2||A^T X|| + ||X B R^-1 B^T X|| + ||Q||)."""
    AX = A.T @ X
    XG = X @ B @ np.linalg.solve(R, B.T @ X)
    res = AX + AX.T - XG + Q
    return np.linalg.norm(res) / (2 * np.linalg.norm(AX) + np.linalg.norm(XG) + np.linalg.norm(Q))


def run_care_large(sizes, reps, xdir):
    for n in sizes:
        A, B = large_case(n)
        m = B.shape[1]
        Q, R = np.eye(n), np.eye(m)
        G = B @ np.linalg.solve(R, B.T)
        rows = []
        solvers = [("sb02md", lambda: slycot.sb02md(n, A.copy(), G.copy(), Q.copy(), "C")[0])]
        if "--sb02od" in sys.argv:  # 8x SB02MD's time at n = 500
            solvers.append(("sb02od", lambda: slycot.sb02od(n, m, A, B, Q, R, "C")[0]))
        for name, f in solvers:
            ts, cs = [], []
            for _ in range(reps):
                t0, c0 = time.perf_counter(), time.process_time()
                X = f()
                ts.append(time.perf_counter() - t0)
                cs.append(time.process_time() - c0)
            ts.sort()
            cs.sort()
            extra = ""
            path = os.path.join(xdir, f"care_x_n{n}.f64") if xdir else None
            if path and os.path.exists(path):
                xo = np.fromfile(path, dtype="<f8").reshape((n, n), order="F")
                extra = f" ||X_ours - X||/||X|| {rel(xo, X):.1e} (ours rel_residual {care_rel_residual(A, B, Q, R, xo):.1e})"
            rows.append(f"{name}: wall min {ts[0]:.3f} s median {ts[len(ts) // 2]:.3f} s, "
                        f"cpu min {cs[0]:.2f} s median {cs[len(cs) // 2]:.2f} s "
                        f"rel_residual {care_rel_residual(A, B, Q, R, X):.1e}{extra}")
        print(f"care_large n={n} m={m} ({reps} solves) " + " | ".join(rows), flush=True)


print("numpy", np.__version__, "scipy", __import__("scipy").__version__, "slycot", slycot.__version__)
groups = [g for g in sys.argv[1:] if not g.startswith("--") and g[0].isalpha()] or ["care", "dare"]
if "care" in groups:
    run(CARE, "C")
if "dare" in groups:
    run(DARE, "D")
if "dare_large" in groups:
    run_large([int(v) for v in os.environ.get("PEERS_LARGE_N", "500,1000").split(",")])
if "care_large" in groups:
    arg = lambda k, d: sys.argv[sys.argv.index(k) + 1] if k in sys.argv else d
    run_care_large([int(v) for v in arg("--n", "500,1000").split(",")], int(arg("--reps", "3")),
                   arg("--x-dir", None))
