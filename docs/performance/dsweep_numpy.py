"""NumPy peer of the discrete finite-horizon sweep (paper eq. 33): 12-state chain of double
integrators, N_d = 49 (48 steps), ZOH by scipy's expm of the block matrix; prints the best of
300 repetitions per round. Run with one BLAS thread:
OPENBLAS_NUM_THREADS=1 taskset -c 1 /work/venv/bin/python docs/performance/dsweep_numpy.py
Rust side: docs/performance/dsweep_rust.rs (same system and loop)."""
import time, numpy as np, scipy.linalg as sla
A = np.zeros((12, 12)); A[:6, 6:] = np.eye(6)
B = np.zeros((12, 6)); B[6:, :] = np.eye(6)
Q = np.eye(12); R = np.eye(6); F = 10 * Q; ts = 10.0 / 48
def zoh(A, B, ts):
    n, m = B.shape
    blk = np.zeros((n + m, n + m)); blk[:n, :n] = A; blk[:n, n:] = B
    E = sla.expm(blk * ts)
    return E[:n, :n], E[:n, n:]
def sweep(Ad, Bd):
    K = F.copy(); L = None
    for _ in range(48):
        X = Bd.T @ K @ Bd + R
        L = np.linalg.solve(X, Bd.T @ K @ Ad)
        K = Ad.T @ K @ Ad + Q - (Ad.T @ K @ Bd) @ L
    return L
Ad, Bd = zoh(A, B, ts)
for rnd in range(3):
    reps = 300
    t0 = time.perf_counter()
    for _ in range(reps): sweep(Ad, Bd)
    t1 = (time.perf_counter() - t0) / reps * 1e6
    t0 = time.perf_counter()
    for _ in range(reps): Ad2, Bd2 = zoh(A, B, ts); sweep(Ad2, Bd2)
    t2 = (time.perf_counter() - t0) / reps * 1e6
    print(f"round {rnd}: numpy full 48-step sweep {t1:.1f} us; ZOH + sweep {t2:.1f} us")
