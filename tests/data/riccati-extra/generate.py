#!/usr/bin/env python3
"""Generate the extra Riccati reference cases of tests/data/riccati-extra/.

Run with a Python that has numpy, scipy, slycot, control and mpmath (NOT run by CI):

    python tests/data/riccati-extra/generate.py            # writes all cases + manifest.json

The format is exactly the one of tests/data/riccati/ (see its README.md): same fields, same
tolerance policy (never tighter than 10x the best peer; defaults 1e-12/1e-11 for n <= 24,
1e-11/1e-10 above), same error categories. The CAREX/DAREX examples are re-implemented here
from the definitions of SLICOT BB01AD/BB02AD (Abels/Benner 1999, CAREX/DAREX 2.0).

References (CARE/DARE): start from the closed form when the benchmark has one, else the best
stabilizing peer; then mixed-precision Newton steps (X and the residual in 40-digit mpmath
arithmetic, each correction by scipy's double-precision Lyapunov/Stein solver) until the
high-precision residual stops decreasing; rounded to double.
"""
import json
import math
import os
import sys
import time

import numpy as np
import scipy.linalg as sla
import mpmath as mp

try:
    import slycot
except ImportError:  # pragma: no cover
    slycot = None
try:
    import control
except ImportError:  # pragma: no cover
    control = None

GEN = "riccati-extra/generate.py 1.0"
HERE = os.path.dirname(os.path.abspath(__file__))
mp.mp.dps = 40


# ----------------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------------
def jnum(x):
    x = float(x)
    if math.isnan(x):
        return "NaN"
    if math.isinf(x):
        return "Infinity" if x > 0 else "-Infinity"
    return x


def jmat(M):
    M = np.atleast_2d(np.asarray(M, dtype=float))
    return [[jnum(v) for v in row] for row in M]


def sig(x, d=6):
    return float(f"{float(x):.{d}g}")


def to_mp(M):
    M = np.asarray(M, dtype=float)
    out = np.empty(M.shape, dtype=object)
    for idx, v in np.ndenumerate(M):
        out[idx] = mp.mpf(float(v))
    return out


def mp_inv(M):
    k = M.shape[0]
    Mi = mp.inverse(mp.matrix(M.tolist()))
    out = np.empty((k, k), dtype=object)
    for i in range(k):
        for j in range(k):
            out[i, j] = Mi[i, j]
    return out


def mp_fro(M):
    return mp.sqrt(sum(v * v for v in M.flat))


def to_f(M):
    return np.array([[float(v) for v in row] for row in M], dtype=float)


def fro(M):
    return float(np.linalg.norm(M, "fro"))


def care_terms(A, B, Q, R, S, X):
    XB = X @ B + S
    K = np.linalg.solve(R, XB.T)
    t = [A.T @ X, X @ A, XB @ K, Q]
    return t[0] + t[1] - t[2] + t[3], t


def care_rel_res(A, B, Q, R, S, X):
    res, t = care_terms(A, B, Q, R, S, X)
    den = sum(fro(x) for x in t)
    return fro(res) / den if den > 0 else 0.0


def dare_rel_res(A, B, Q, R, S, X):
    AXB = A.T @ X @ B + S
    M = B.T @ X @ B + R
    K = np.linalg.solve(M, AXB.T)
    t = [A.T @ X @ A, X, AXB @ K, Q]
    res = t[0] - t[1] - t[2] + t[3]
    den = sum(fro(x) for x in t)
    return fro(res) / den if den > 0 else 0.0


def rel_err(X, Xr):
    d = fro(Xr)
    return fro(X - Xr) / d if d > 0 else fro(X)


def gain(kind, A, B, R, S, X):
    if kind == "care":
        return np.linalg.solve(R, B.T @ X + S.T)
    return np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A + S.T)


def closed_loop(kind, A, B, R, S, X):
    return A - B @ gain(kind, A, B, R, S, X)


def stable_margin(kind, Ac):
    ev = np.linalg.eigvals(Ac)
    if kind == "care":
        return -float(np.max(ev.real)), ev
    return 1.0 - float(np.max(np.abs(ev))), ev


def mp_residual(kind, A, B, Q, R, S, Xm):
    """Residual of the exact (double) data at the multiprecision X, in mpmath."""
    Am, Bm, Qm, Rm, Sm = (to_mp(M) for M in (A, B, Q, R, S))
    if kind == "care":
        XB = Xm @ Bm + Sm
        res = Am.T @ Xm + Xm @ Am - XB @ mp_inv(Rm) @ XB.T + Qm
    else:
        AXB = Am.T @ Xm @ Bm + Sm
        Mm = Bm.T @ Xm @ Bm + Rm
        res = Am.T @ Xm @ Am - Xm - AXB @ mp_inv(Mm) @ AXB.T + Qm
    return (res + res.T) / 2


def newton_refine(kind, A, B, Q, R, S, X0, max_steps=12):
    """Mixed-precision Newton: X, residual in mpmath; correction by a double Lyapunov/Stein."""
    Xm = to_mp((X0 + X0.T) / 2)
    res = mp_residual(kind, A, B, Q, R, S, Xm)
    rn = mp_fro(res)
    steps = 0
    for _ in range(max_steps):
        Xd = to_f(Xm)
        Ac = closed_loop(kind, A, B, R, S, Xd)
        Rd = to_f(res)
        if kind == "care":
            dX = sla.solve_continuous_lyapunov(Ac.T, -Rd)
        else:
            dX = sla.solve_discrete_lyapunov(Ac.T, Rd)
        dX = (dX + dX.T) / 2
        Xn = Xm + to_mp(dX)
        resn = mp_residual(kind, A, B, Q, R, S, Xn)
        rnn = mp_fro(resn)
        if not (rnn < rn * mp.mpf("0.5")) and steps > 0:
            if rnn < rn:
                Xm, res, rn = Xn, resn, rnn
                steps += 1
            break
        if not (rnn < rn):
            break
        Xm, res, rn = Xn, resn, rnn
        steps += 1
    scale = mp_fro(Xm)
    return Xm, steps, float(rn / (scale if scale > 0 else 1))


def est_rel_error(kind, A, B, Q, R, S, X):
    Xm = to_mp(X)
    res = to_f(mp_residual(kind, A, B, Q, R, S, Xm))
    Ac = closed_loop(kind, A, B, R, S, X)
    if kind == "care":
        dX = sla.solve_continuous_lyapunov(Ac.T, -res)
    else:
        dX = sla.solve_discrete_lyapunov(Ac.T, res)
    nx = fro(X)
    return max(1.11022e-16, fro(dX) / nx if nx > 0 else fro(dX))


def mp_rel_res(kind, A, B, Q, R, S, X):
    """Relative residual of the double X, evaluated in 40-digit arithmetic."""
    Xm = to_mp(X)
    res = mp_residual(kind, A, B, Q, R, S, Xm)
    if kind == "care":
        _, t = care_terms(A, B, Q, R, S, X)
    else:
        AXB = A.T @ X @ B + S
        t = [A.T @ X @ A, X, AXB @ np.linalg.solve(B.T @ X @ B + R, AXB.T), Q]
    den = sum(fro(x) for x in t)
    return float(mp_fro(res)) / den if den > 0 else 0.0


def run_peers(kind, A, B, Q, R, S, Xref=None):
    n, m = B.shape
    out = {}

    def rec(name, fn):
        t0 = time.perf_counter()
        try:
            X = np.asarray(fn(), dtype=float)
            dt = time.perf_counter() - t0
            if not np.all(np.isfinite(X)):
                raise ValueError("non-finite result")
            r = (care_rel_res if kind == "care" else dare_rel_res)(A, B, Q, R, S, X)
            e = {"ok": True, "seconds": sig(dt), "rel_residual": sig(r),
                 "asymmetry": sig(fro(X - X.T) / max(fro(X), 1e-300))}
            if Xref is not None:
                e["rel_error_X"] = sig(rel_err(X, Xref))
            e["_X"] = X
        except Exception as ex:  # noqa: BLE001
            e = {"ok": False, "message": f"{type(ex).__name__}: {ex}"[:300]}
        out[name] = e

    if kind == "care":
        rec("scipy", lambda: sla.solve_continuous_are(A, B, Q, R, s=S))
    else:
        rec("scipy", lambda: sla.solve_discrete_are(A, B, Q, R, s=S))
    if slycot is not None:
        rec("slycot_sb02od",
            lambda: slycot.sb02od(n, m, A.copy(), B.copy(), Q.copy(), R.copy(),
                                  "C" if kind == "care" else "D", L=S.copy())[0])
    if control is not None:
        if kind == "care":
            rec("control", lambda: control.care(A, B, Q, R, S=S)[0])
        else:
            rec("control", lambda: control.dare(A, B, Q, R, S=S)[0])
    return out


def strip_peers(p):
    return {k: {kk: vv for kk, vv in v.items() if kk != "_X"} for k, v in p.items()}


def default_tol(n):
    return (1e-12, 1e-11) if n <= 24 else (1e-11, 1e-10)


def round_up(x):
    """Round a tolerance up to 2 significant digits."""
    if x <= 0:
        return x
    e = math.floor(math.log10(x))
    m = math.ceil(x / 10 ** (e - 1) - 1e-9)
    return float(f"{m}e{e - 1}")


CASES = []


def clean(v):
    """Non-finite metadata numbers become null (matrices carry them as strings already)."""
    if isinstance(v, dict):
        return {k: clean(x) for k, x in v.items()}
    if isinstance(v, list):
        return [clean(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def write_case(d):
    d = clean(d)
    path = os.path.join(HERE, d["name"] + ".json")
    with open(path, "w") as f:
        json.dump(d, f, separators=(",", ":"), allow_nan=False)
        f.write("\n")
    CASES.append({"file": d["name"] + ".json", "kind": d["kind"], "group": d["group"],
                  "expect": d["expect"], "hard": d["hard"], "n": d.get("n"),
                  "m": d.get("m"), "bytes": os.path.getsize(path)})
    tag = d.get("tolerance", d.get("error_category"))
    print(f"  {d['name']:44s} {tag}", flush=True)


def hamiltonian_margin(kind, A, B, Q, R, S):
    n = A.shape[0]
    Ri = np.linalg.inv(R)
    if kind == "care":
        Ar = A - B @ Ri @ S.T
        G = B @ Ri @ B.T
        Qr = Q - S @ Ri @ S.T
        H = np.block([[Ar, -G], [-Qr, -Ar.T]])
        return float(np.min(np.abs(np.linalg.eigvals(H).real)))
    return None


def riccati_case(name, kind, group, A, B, Q, R, S=None, *, X_exact=None, source=None,
                 parameters=None, seed=None, notes=None, hard=None, exact_how=None,
                 consistent_check=True):
    """Build, reference and write one CARE/DARE solution case. Returns False if skipped."""
    A = np.array(A, dtype=float)
    B = np.array(B, dtype=float).reshape(A.shape[0], -1)
    n, m = B.shape
    Q = np.array(Q, dtype=float)
    R = np.array(R, dtype=float).reshape(m, m)
    S = np.zeros((n, m)) if S is None else np.array(S, dtype=float).reshape(n, m)
    Q = (Q + Q.T) / 2
    R = (R + R.T) / 2
    notes = list(notes or [])
    peers = run_peers(kind, A, B, Q, R, S)
    # starting point
    start, X0 = None, None
    if X_exact is not None:
        Xe = np.array(X_exact, dtype=float)
        mg, _ = stable_margin(kind, closed_loop(kind, A, B, R, S, Xe))
        if mg > 0:
            start, X0 = "the exact formula", Xe
    if X0 is None:
        best = None
        for k, v in peers.items():
            if v.get("ok"):
                Xp = (v["_X"] + v["_X"].T) / 2
                try:
                    mg, _ = stable_margin(kind, closed_loop(kind, A, B, R, S, Xp))
                except np.linalg.LinAlgError:
                    continue
                if mg > 0 and (best is None or v["rel_residual"] < best[0]):
                    best = (v["rel_residual"], k, Xp)
        if best is None:
            print(f"  SKIP {name}: no stabilizing start", flush=True)
            return False
        start, X0 = best[1], best[2]
    Xm, steps, hp_res = newton_refine(kind, A, B, Q, R, S, X0)
    X = to_f(Xm)
    X = (X + X.T) / 2
    mg, ev = stable_margin(kind, closed_loop(kind, A, B, R, S, X))
    if not mg > 0:
        print(f"  SKIP {name}: refined X not stabilizing", flush=True)
        return False
    ref_res = mp_rel_res(kind, A, B, Q, R, S, X)
    est = est_rel_error(kind, A, B, Q, R, S, X)
    for v in peers.values():
        if v.get("ok"):
            v["rel_error_X"] = sig(rel_err(v["_X"], X))
    okp = [v for v in peers.values() if v.get("ok")]
    tr0, te0 = default_tol(n)
    best_r = min([v["rel_residual"] for v in okp], default=1.0)
    best_e = min([v["rel_error_X"] for v in okp], default=1.0)
    tol = {"rel_residual": min(1e-2, max(tr0, round_up(10 * best_r))),
           "rel_error_X": min(1e-2, max(te0, round_up(10 * best_e)))}
    stretch = {"rel_residual": max(tr0 / 10, round_up(100 * ref_res)),
               "rel_error_X": max(te0 / 10, round_up(100 * est))}
    # conditioning (normwise, first order; operator inverse norm from the Kronecker form)
    Ac = closed_loop(kind, A, B, R, S, X)
    cond = {}
    if kind == "care":
        cond["closed_loop_max_real_part"] = sig(float(np.max(ev.real)))
        cond["closed_loop_min_abs_real_part"] = sig(float(np.min(np.abs(ev.real))))
    else:
        cond["closed_loop_spectral_radius"] = sig(float(np.max(np.abs(ev))))
    cond["norm_X_F"] = sig(fro(X))
    if n <= 30:
        I = np.eye(n)
        if kind == "care":
            Om = np.kron(I, Ac.T) + np.kron(Ac.T, I)
        else:
            Om = np.kron(Ac.T, Ac.T) - np.eye(n * n)
        smin = np.linalg.svd(Om, compute_uv=False)[-1]
        ninv = 1.0 / smin if smin > 0 else float("inf")
        cond["norm_inv_lyap_op" if kind == "care" else "norm_inv_stein_op"] = sig(ninv)
        try:
            G = B @ np.linalg.solve(R, B.T)
            nx = max(fro(X), 1e-300)
            cond["cond_est"] = sig(ninv * (fro(Q) + 2 * fro(A) * nx + fro(G) * nx * nx) / nx)
        except np.linalg.LinAlgError:
            pass
    try:
        cond["cond_R_2"] = sig(np.linalg.cond(R))
    except np.linalg.LinAlgError:
        pass
    if kind == "care":
        cond["hamiltonian_min_abs_real_part"] = sig(hamiltonian_margin(kind, A, B, Q, R, S))
    if hard is None:
        hard = False
    if cond.get("cond_est", 0) > 1e8:
        hard = True
    for v in peers.values():
        if not v.get("ok") or v.get("rel_error_X", 0) > 1e-8:
            hard = True
    d = {"name": name, "kind": kind, "group": group, "expect": "solution", "hard": bool(hard)}
    if source:
        d["source"] = source
    d["n"], d["m"] = n, m
    if parameters is not None:
        d["parameters"] = parameters
    if seed is not None:
        d["seed"] = seed
    d.update({"A": jmat(A), "B": jmat(B), "Q": jmat(Q), "R": jmat(R), "S": jmat(S), "X": jmat(X)})
    d["reference_method"] = (
        f"start: {start}; then {steps} mixed-precision Newton step(s): X and residual in "
        f"40-digit arithmetic (mpmath), correction by scipy Lyapunov/Stein solve; "
        f"high-precision rel. residual before rounding X to double: {hp_res:.1e}")
    d["reference_rel_residual"] = sig(ref_res)
    d["reference_est_rel_error"] = sig(est)
    spreads = [v["rel_error_X"] for v in okp]
    d["reference_peer_spread"] = sig(min(spreads)) if spreads else None
    if X_exact is not None:
        Xe = np.array(X_exact, dtype=float)
        r_e = (care_rel_res if kind == "care" else dare_rel_res)(A, B, Q, R, S, Xe)
        diff = rel_err(Xe, X)
        cons = bool(diff < 1e-6 or r_e < 1e-10)
        d["exact_formula"] = {"how": exact_how or "exact formula from the benchmark definition",
                              "rel_diff_to_reference": sig(diff), "rel_residual": sig(r_e),
                              "consistent": cons}
        if not cons:
            d["X_published"] = jmat(Xe)
    d["tolerance"] = tol
    d["stretch"] = stretch
    d["conditioning"] = cond
    d["closed_loop_eigenvalues"] = [[float(z.real), float(z.imag)] for z in ev]
    d["peers"] = strip_peers(peers)
    d["notes"] = notes
    d["generator"] = GEN
    write_case(d)
    return True


def error_case(name, kind, why, category, A, B=None, Q=None, R=None, S=None, notes=None,
               hard=False):
    A = np.array(A, dtype=float)
    d = {"name": name, "kind": kind, "group": "edge", "expect": "error", "hard": hard,
         "why": why, "error_category": category, "n": int(A.shape[0])}
    if B is not None:
        B = np.array(B, dtype=float)
        d["m"] = int(B.shape[1]) if B.ndim == 2 else 1
    d["A"] = jmat(A)
    if B is not None:
        d["B"] = jmat(B)
    if Q is not None:
        d["Q"] = jmat(Q)
    if R is not None:
        d["R"] = jmat(R)
    if S is not None:
        d["S"] = jmat(S)
    peers = {}
    if kind in ("care", "dare"):
        try:
            pp = run_peers(kind, A, np.array(B, float), np.array(Q, float), np.array(R, float),
                           np.array(S, float))
        except Exception as ex:  # noqa: BLE001
            pp = {"scipy": {"ok": False, "message": str(ex)[:200]}}
        for k, v in pp.items():
            if v.get("ok"):
                e = {"raised": False, "returned_solution": True,
                     "rel_residual_of_returned": v["rel_residual"],
                     "norm_X_F_returned": sig(fro(v["_X"]))}
                try:
                    mg, _ = stable_margin(kind, closed_loop(kind, A, np.array(B, float),
                                                            np.array(R, float),
                                                            np.array(S, float), v["_X"]))
                    e["returned_closed_loop_margin"] = sig(mg)
                except Exception:  # noqa: BLE001
                    pass
            else:
                e = {"raised": True, "message": v.get("message", "")}
            peers[k] = e
    elif kind in ("lyap_c", "lyap_d"):
        try:
            Af, Qf = np.array(A, float), np.array(Q, float)
            if kind == "lyap_c":
                Xs = sla.solve_continuous_lyapunov(Af, -Qf)
            else:
                Xs = sla.solve_discrete_lyapunov(Af, Qf)
            peers["scipy"] = {"raised": False, "returned_solution": True,
                              "norm_X_F_returned": sig(fro(Xs))}
        except Exception as ex:  # noqa: BLE001
            peers["scipy"] = {"raised": True, "message": f"{type(ex).__name__}: {ex}"[:200]}
    d["peers"] = peers
    bad = [k for k, v in peers.items() if not v.get("raised")]
    d["notes"] = list(notes or []) + (
        [f"peer(s) returning a matrix instead of raising: {', '.join(bad)}"] if bad else [])
    d["generator"] = GEN
    write_case(d)


# ----------------------------------------------------------------------------------------------
# CAREX (BB01AD definitions; Abels/Benner 1999)
# ----------------------------------------------------------------------------------------------
CAREX_SRC = "CAREX (Benner/Laub/Mehrmann 1995; Abels/Benner 1999), SLICOT BB01AD example "


def V3():
    return np.eye(3) - (2.0 / 3.0) * np.ones((3, 3))


def carex(no, par=None):
    """Return dict(A, B, R, Q, X or None, note) of CAREX example `no` (string "2.3" etc.)."""
    if no == "1.2":
        A = np.array([[4.0, 3.0], [-4.5, -3.5]])
        B = np.array([[1.0], [-1.0]])
        Q = np.array([[9.0, 6.0], [6.0, 4.0]])
        t = 1 + math.sqrt(2)
        X = np.array([[9 * t, 6 * t], [6 * t, 4 * t]])
        return A, B, np.eye(1), Q, X, "Laub 1979, Ex.2: uncontrollable-unobservable data"
    if no == "2.1":
        e = par
        A = np.diag([1.0, -2.0])
        B = np.array([[e], [0.0]])
        C = np.array([[1.0, 1.0]])
        t = math.hypot(1, e)
        x11 = (1 + t) / e / e
        x12 = 1 / (2 + t)
        tt = e * x12
        X = np.array([[x11, x12], [x12, (1 - tt) * (1 + tt) / 4]])
        return A, B, np.eye(1), C.T @ C, X, "Arnold/Laub 1984, Ex.1: (A,B) unstabilizable as eps -> 0"
    if no == "2.2":
        e = par
        A = np.diag([-0.1, -0.02])
        B = np.array([[0.1, 0.0], [0.001, 0.01]])
        R = np.array([[1.0 + e, 1.0], [1.0, 1.0]])
        C = np.array([[10.0, 100.0]])
        return A, B, R, C.T @ C, None, "Arnold/Laub 1984, Ex.3: R singular as eps -> 0"
    if no == "2.3":
        e = par
        A = np.array([[0.0, e], [0.0, 0.0]])
        B = np.array([[0.0], [1.0]])
        t = math.sqrt(1 + 2 * e)
        X = np.array([[t / e, 1.0], [1.0, t]])
        return A, B, np.eye(1), np.eye(2), X, "Kenney/Laub/Wette 1989, Ex.2: ill conditioned for eps -> oo"
    if no == "2.4":
        e = par
        t = e + 1
        A = np.array([[t, 1.0], [1.0, t]])
        Q = np.diag([e * e, e * e])
        x11 = (2 * t + math.sqrt(2) * (math.sqrt(t * t + 1) + e)) / 2
        x12 = x11 / (x11 - t)
        X = np.array([[x11, x12], [x12, x11]])
        return A, np.eye(2), np.eye(2), Q, X, "Bai/Qian 1994: ill-conditioned Hamiltonian for eps -> 0"
    if no == "2.5":
        e = par
        A = np.array([[3 - e, 1.0], [4.0, 2 - e]])
        B = np.ones((2, 1))
        Q = np.array([[4 * e - 11, 2 * e - 5], [2 * e - 5, 2 * e - 2]])
        X = np.array([[2.0, 1.0], [1.0, 1.0]])
        return A, B, np.eye(1), Q, X, "Laub 1992: H-infinity type problem, eigenvalues +/- eps +/- i"
    if no == "2.6":
        e = par
        V = V3()
        A = V @ np.diag([e, 2 * e, 3 * e]) @ V
        R = np.diag([e, e, e])
        Q = V @ np.diag([1 / e, 1.0, e]) @ V
        t = e * e
        xd = [t + math.sqrt(t * t + 1), 2 * t + math.sqrt(4 * t * t + e),
              3 * t + e * math.sqrt(9 * t + 1)]
        X = V @ np.diag(xd) @ V
        return A, np.eye(3), R, Q, X, "Petkov et al. 1987: increasingly badly scaled Hamiltonian as eps -> oo"
    if no == "2.7":
        e = par
        A = np.zeros((4, 4))
        A[0, 1] = 0.4
        A[1, 2] = 0.345
        A[2, 1] = -0.524 / e
        A[2, 2] = -0.465 / e
        A[2, 3] = 0.262 / e
        A[3, 3] = -1 / e
        B = np.zeros((4, 1))
        B[3, 0] = 1 / e
        C = np.zeros((2, 4))
        C[0, 0] = 1
        C[1, 2] = 1
        return A, B, np.eye(1), C.T @ C, None, "Chow/Kokotovic 1976: magnetic tape control system"
    if no == "2.8":
        e = par
        A = np.array([[-e, 1, 0, 0], [-1, -e, 0, 0], [0, 0, e, 1], [0, 0, -1, e]], dtype=float)
        B = np.ones((4, 1))
        C = np.ones((1, 4))
        return A, B, np.eye(1), C.T @ C, None, "Arnold/Laub 1984, Ex.2: poor separation of closed-loop spectrum as eps -> 0"
    if no == "3.1":
        l = par
        n = 2 * l - 1
        A = np.zeros((n, n))
        B = np.zeros((n, l))
        C = np.zeros((l - 1, n))
        for i in range(1, n + 1):
            if i % 2 == 1:
                A[i - 1, i - 1] = -1
                B[i - 1, (i + 1) // 2 - 1] = 1
            else:
                A[i - 1, i - 2] = 1
                A[i - 1, i] = -1
                C[i // 2 - 1, i - 1] = 1
        Q = C.T @ (10.0 * np.eye(l - 1)) @ C
        return A, B, np.eye(l), Q, None, "Laub 1979, Ex.4: string of high speed vehicles"
    if no == "3.2":
        n = par
        A = -2 * np.eye(n)
        for i in range(n - 1):
            A[i, i + 1] = A[i + 1, i] = 1
        A[0, n - 1] = A[n - 1, 0] = 1
        tmp = 2 * math.pi / n
        c = np.array([math.cos(tmp * i) for i in range(n)])
        lam = -2 + 2 * c + np.sqrt(5 + 4 * c * (c - 2))
        col = np.array([sum(lam[i] * math.cos(tmp * i * j) for i in range(n)) / n
                        for j in range(n)])
        X = np.array([[col[(i - j) % n] for j in range(n)] for i in range(n)])
        X = (X + X.T) / 2
        return A, np.eye(n), np.eye(n), np.eye(n), X, "Laub 1979, Ex.5: circulant matrices"
    if no == "4.1":
        n, q, r = par
        A = np.diag(np.ones(n - 1), 1)
        B = np.zeros((n, 1))
        B[n - 1, 0] = 1
        Q = np.zeros((n, n))
        Q[0, 0] = q
        return A, B, np.array([[r]]), Q, None, "Laub 1979, Ex.6: ill-conditioned Riccati equation"
    if no == "4.2":
        n, mu = par
        bb, cc, be, ga = 1.0, 1.0, (0.2, 0.3), (0.2, 0.3)
        ap = n + 1.0
        t = -mu * ap
        K = np.diag(np.full(n, 2 * t)) + np.diag(np.full(n - 1, -t), 1) + np.diag(np.full(n - 1, -t), -1)
        t = 1 / (6 * ap)
        M = np.diag(np.full(n, 4 * t)) + np.diag(np.full(n - 1, t), 1) + np.diag(np.full(n - 1, t), -1)
        A = np.linalg.solve(M, K)

        def hat(lo, hi, i):
            b1 = max((i - 1) / ap, lo)
            b2 = min((i + 1) / ap, hi)
            if b1 >= b2:
                return 0.0
            v = b2 - b1
            tt = min(b2, i / ap)
            if b1 < tt:
                v += ap * (tt ** 2 - b1 ** 2) / 2
                v += i * (b1 - tt)
            tt = max(b1, i / ap)
            if tt < b2:
                v -= ap * (b2 ** 2 - tt ** 2) / 2
                v -= i * (tt - b2)
            return v

        Bv = np.array([hat(be[0], be[1], i) for i in range(1, n + 1)]) * bb
        Cv = np.array([hat(ga[0], ga[1], i) for i in range(1, n + 1)]) * cc
        B = np.linalg.solve(M, Bv).reshape(n, 1)
        C = Cv.reshape(1, n)
        return A, B, np.eye(1), C.T @ C, None, "Rosen/Wang 1992: LQ control of 1-dimensional heat flow"
    if no == "4.3":
        l, mu, delta, kappa = par
        n = 2 * l
        A = np.zeros((n, n))
        A[:l, l:] = np.eye(l)
        t = kappa / mu
        A[l, 0] = -t
        A[l, 1] = t
        A[n - 1, l - 2] = t
        A[n - 1, l - 1] = -t
        for i in range(2, l):
            A[l + i - 1, i - 1] = -2 * t
            A[l + i - 1, i] = t
            A[l + i - 1, i - 2] = t
        A[l:, l:] = -delta / mu * np.eye(l)
        B = np.zeros((n, 2))
        B[l, 0] = 1 / mu
        B[n - 1, 1] = -1 / mu
        return A, B, np.eye(2), np.eye(n), None, "Hench et al. 1995: coupled springs, dashpots and masses"
    raise ValueError(no)


def gen_carex():
    print("CAREX")
    sweeps = [
        ("1.2", None, "carex_1_2", None),
        ("2.1", 1.0, "carex_2_1_eps1", {"epsilon": 1.0}),
        ("2.1", 1e-3, "carex_2_1_eps0.001", {"epsilon": 1e-3}),
        ("2.1", 1e-6, "carex_2_1_eps1e-06", {"epsilon": 1e-6}),
        ("2.2", 1e-2, "carex_2_2_eps0.01", {"epsilon": 1e-2}),
        ("2.2", 1e-5, "carex_2_2_eps1e-05", {"epsilon": 1e-5}),
        ("2.3", 1.0, "carex_2_3_eps1", {"epsilon": 1.0}),
        ("2.3", 1e3, "carex_2_3_eps1000", {"epsilon": 1e3}),
        ("2.3", 1e6, "carex_2_3_eps1e+06", {"epsilon": 1e6}),
        ("2.4", 1.0, "carex_2_4_eps1", {"epsilon": 1.0}),
        ("2.4", 1e-3, "carex_2_4_eps0.001", {"epsilon": 1e-3}),
        ("2.4", 1e-7, "carex_2_4_eps1e-07", {"epsilon": 1e-7}),
        ("2.4", 1e-8, "carex_2_4_eps1e-08", {"epsilon": 1e-8}),
        ("2.5", 1.0, "carex_2_5_eps1", {"epsilon": 1.0}),
        ("2.5", 1e-4, "carex_2_5_eps0.0001", {"epsilon": 1e-4}),
        ("2.5", 1e-7, "carex_2_5_eps1e-07", {"epsilon": 1e-7}),
        ("2.6", 1.0, "carex_2_6_eps1", {"epsilon": 1.0}),
        ("2.6", 1e3, "carex_2_6_eps1000", {"epsilon": 1e3}),
        ("2.6", 1e6, "carex_2_6_eps1e+06", {"epsilon": 1e6}),
        ("2.7", 1e-1, "carex_2_7_eps0.1", {"epsilon": 1e-1}),
        ("2.7", 1e-3, "carex_2_7_eps0.001", {"epsilon": 1e-3}),
        ("2.7", 1e-6, "carex_2_7_eps1e-06", {"epsilon": 1e-6}),
        ("2.8", 1e-1, "carex_2_8_eps0.1", {"epsilon": 1e-1}),
        ("2.8", 1e-3, "carex_2_8_eps0.001", {"epsilon": 1e-3}),
        ("2.8", 1e-5, "carex_2_8_eps1e-05", {"epsilon": 1e-5}),
        # eps = 1e-7 is left out: the closed-loop pair -eps^2/2 +/- i = -4.9e-15 +/- i is
        # 1.1 eps_mach ||Acl|| from the axis, indistinguishable from an eigenvalue on it in
        # double precision (an error is as good an answer as a matrix there)
        ("3.1", 5, "carex_3_1_l5", {"l": 5}),
        ("3.1", 10, "carex_3_1_l10", {"l": 10}),
        ("3.2", 10, "carex_3_2_n10", {"n": 10}),
        ("3.2", 21, "carex_3_2_n21", {"n": 21}),
        ("3.2", 64, "carex_3_2_n64", {"n": 64}),
        ("4.1", (5, 1.0, 1.0), "carex_4_1_n5", {"n": 5, "q": 1.0, "r": 1.0}),
        ("4.1", (12, 1.0, 1.0), "carex_4_1_n12", {"n": 12, "q": 1.0, "r": 1.0}),
        ("4.1", (21, 1.0, 1.0), "carex_4_1_n21", {"n": 21, "q": 1.0, "r": 1.0}),
        ("4.1", (8, 100.0, 0.01), "carex_4_1_n8_q100_r0.01", {"n": 8, "q": 100.0, "r": 0.01}),
        ("4.2", (20, 0.01), "carex_4_2_n20", {"n": 20, "mu": 0.01, "b": 1.0, "c": 1.0,
                                              "beta": [0.2, 0.3], "gamma": [0.2, 0.3]}),
        ("4.2", (50, 0.01), "carex_4_2_n50", {"n": 50, "mu": 0.01, "b": 1.0, "c": 1.0,
                                              "beta": [0.2, 0.3], "gamma": [0.2, 0.3]}),
        ("4.3", (5, 4.0, 4.0, 1.0), "carex_4_3_l5", {"l": 5, "mu": 4.0, "delta": 4.0, "kappa": 1.0}),
        ("4.3", (15, 4.0, 4.0, 1.0), "carex_4_3_l15", {"l": 15, "mu": 4.0, "delta": 4.0, "kappa": 1.0}),
        ("4.3", (30, 4.0, 4.0, 1.0), "carex_4_3_l30", {"l": 30, "mu": 4.0, "delta": 4.0, "kappa": 1.0}),
    ]
    hard_ex = {"2.1", "2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "4.1"}
    for no, par, name, params in sweeps:
        if ONLY and not any(o in name for o in ONLY):
            continue
        A, B, R, Q, X, note = carex(no, par)
        riccati_case(name, "care", "carex", A, B, Q, R, X_exact=X, source=CAREX_SRC + f"{no} ({note})",
                     parameters=params, hard=(no in hard_ex and par is not None and name not in
                                              ("carex_2_1_eps1", "carex_2_3_eps1", "carex_2_4_eps1",
                                               "carex_2_5_eps1", "carex_2_6_eps1", "carex_2_7_eps0.1",
                                               "carex_2_8_eps0.1")))


# ----------------------------------------------------------------------------------------------
# DAREX (BB02AD definitions)
# ----------------------------------------------------------------------------------------------
DAREX_SRC = "DAREX (Benner/Laub/Mehrmann 1995; Abels/Benner 1999), SLICOT BB02AD example "


def darex(no, par=None):
    """Return A, B, Q, R, S, X or None, note."""
    if no == "1.3":
        A = np.array([[0.0, 1.0], [0.0, 0.0]])
        B = np.array([[0.0], [1.0]])
        Q = np.array([[1.0, 2.0], [2.0, 4.0]])
        X = np.array([[1.0, 2.0], [2.0, 2 + math.sqrt(5)]])
        return A, B, Q, np.eye(1), None, X, "Jonckheere 1981: (A,B) controllable, no solution X <= 0"
    if no == "1.4":
        A = np.zeros((3, 3))
        A[0, 1] = 0.1
        A[1, 2] = 0.01
        B = np.zeros((3, 2))
        B[0, 0] = 1
        B[2, 1] = 1
        R = np.diag([0.0, 1.0])
        Q = np.diag([1e5, 1e3, -10.0])
        X = np.diag([1e5, 1e3, 0.0])
        return A, B, Q, R, None, X, "Sun 1998: R singular, Q non-definite"
    if no == "1.9":
        A = np.zeros((6, 6))
        for i, j in ((0, 1), (1, 2), (3, 4), (4, 5)):
            A[i, j] = 1
        B = np.zeros((6, 2))
        B[2, 0] = 1
        B[5, 1] = 1
        C = np.zeros((2, 6))
        C[0, 0] = C[0, 1] = 1
        C[1, 3] = 1
        C[1, 4] = -1
        R = np.diag([3.0, 1.0])
        S = np.zeros((6, 2))
        S[0, 0] = S[1, 0] = S[3, 0] = 1
        S[4, 0] = -1
        return A, B, C.T @ C, R, S, None, "Davison/Wang 1974: nonzero S matrix"
    if no == "1.12":
        n = 13
        A = np.zeros((n, n))
        for i in range(10):
            A[i, i + 1] = 1
        A[5, 6] = 0
        A[7, 8] = 0
        A[11, 11] = A[12, 12] = 1
        A[11, 0] = -3.318
        A[12, 0] = -1.5484
        A[5, 5] = 0.7788
        A[7, 6] = -0.4724
        A[12, 6] = 0.3981
        A[7, 7] = 1.3746
        A[12, 7] = 0.5113
        A[12, 8] = 5.7865
        A[10, 10] = 0.8071
        B = np.zeros((n, 2))
        B[5, 0] = 1
        B[7, 1] = 1
        C = np.zeros((4, n))
        C[0, 0] = 3.318
        C[1, 0] = 1.5484
        C[1, 6] = -0.3981
        C[1, 7] = -0.5113
        C[1, 8] = -5.7865
        C[2, 11] = 1
        C[3, 12] = 1
        W = np.diag([0.5, 5.0, 0.5, 5.0])
        R = np.diag([400.0, 700.0])
        return A, B, C.T @ W @ C, R, None, None, "Sima 1996, Ex. 2.6: paper machine model with disturbances"
    if no == "2.1":
        r = par
        A = np.array([[4.0, 3.0], [-4.5, -3.5]])
        B = np.array([[1.0], [-1.0]])
        Q = np.array([[9.0, 6.0], [6.0, 4.0]])
        t = (1 + math.sqrt(1 + 4 * r)) / 2
        return A, B, Q, np.array([[r]]), None, t * Q, "Laub 1979, Ex. 2: uncontrollable-unobservable data"
    if no == "2.2":
        e = par
        A = np.diag([0.9512, 0.9048])
        B = np.array([[4.877, 4.877], [-1.1895, 3.569]])
        R = np.diag([1 / (3 * e), 3 * e])
        Q = np.diag([0.005, 0.02])
        return A, B, Q, R, None, None, "Laub 1979, Ex. 3: increasingly ill-conditioned R-matrix"
    if no == "2.3":
        e = par
        A = np.array([[0.0, e], [0.0, 0.0]])
        B = np.array([[0.0], [1.0]])
        X = np.diag([1.0, 1 + e * e])
        return A, B, np.eye(2), np.eye(1), None, X, "increasingly badly scaled system as eps -> oo"
    if no == "2.4":
        e = par
        V = V3()
        A = V @ np.diag([0.0, 1.0, 3.0]) @ V
        R = e * np.eye(3)
        Q = V @ (e * np.eye(3)) @ V
        X = V @ np.diag([e, e * (1 + math.sqrt(5)) / 2, e * (9 + math.sqrt(85)) / 2]) @ V
        return A, np.eye(3), Q, R, None, X, "Petkov et al. 1989: increasingly bad scaling as eps -> oo"
    if no == "2.5":
        tau, D, K, r = par
        t = D / tau
        beta = K * t
        alpha = 1 - t
        A = np.zeros((4, 4))
        A[0, 0] = alpha
        A[1, 0] = A[2, 1] = A[3, 2] = 1
        B = np.zeros((4, 1))
        B[0, 0] = beta
        C = np.zeros((1, 4))
        C[0, 3] = 1
        X = np.eye(4)
        b2 = beta * beta
        tt = r * (alpha + 1) * (alpha - 1) + b2
        X[0, 0] = (tt + math.sqrt(tt * tt + 4 * b2 * r)) / 2 / b2
        return A, B, C.T @ C, np.array([[r]]), None, X, "Pappas et al. 1980: process control of paper machine"
    if no == "4.1":
        n, r = par
        A = np.diag(np.ones(n - 1), 1)
        B = np.zeros((n, 1))
        B[n - 1, 0] = 1
        X = np.diag(np.arange(1, n + 1, dtype=float))
        return A, B, np.eye(n), np.array([[r]]), None, X, "Pappas et al. 1980, Ex. 3"
    raise ValueError(no)


def gen_darex():
    print("DAREX")
    sweeps = [
        ("1.3", None, "darex_1_3", None, False),
        ("1.4", None, "darex_1_4", None, True),
        ("1.9", None, "darex_1_9", None, False),
        ("1.12", None, "darex_1_12", None, False),
        ("2.1", 1e-2, "darex_2_1_r0.01", {"r": 1e-2}, False),
        ("2.1", 1e2, "darex_2_1_r100", {"r": 1e2}, False),
        ("2.1", 1e6, "darex_2_1_r1e+06", {"r": 1e6}, True),
        ("2.2", 1.0, "darex_2_2_eps1", {"epsilon": 1.0}, False),
        ("2.2", 1e3, "darex_2_2_eps1000", {"epsilon": 1e3}, True),
        ("2.2", 1e-3, "darex_2_2_eps0.001", {"epsilon": 1e-3}, True),
        ("2.3", 1.0, "darex_2_3_eps1", {"epsilon": 1.0}, False),
        ("2.3", 1e3, "darex_2_3_eps1000", {"epsilon": 1e3}, True),
        ("2.3", 1e6, "darex_2_3_eps1e+06", {"epsilon": 1e6}, True),
        ("2.4", 1.0, "darex_2_4_eps1", {"epsilon": 1.0}, False),
        ("2.4", 1e3, "darex_2_4_eps1000", {"epsilon": 1e3}, True),
        ("2.4", 1e6, "darex_2_4_eps1e+06", {"epsilon": 1e6}, True),
        ("2.5", (1e2, 1.0, 1.0, 0.25), "darex_2_5_tau100", {"tau": 1e2, "D": 1.0, "K": 1.0, "r": 0.25}, False),
        ("2.5", (1e5, 1.0, 1.0, 0.25), "darex_2_5_tau1e+05", {"tau": 1e5, "D": 1.0, "K": 1.0, "r": 0.25}, True),
        ("2.5", (1e8, 1.0, 1.0, 0.25), "darex_2_5_tau1e+08", {"tau": 1e8, "D": 1.0, "K": 1.0, "r": 0.25}, True),
        ("2.5", (1e9, 1.0, 1.0, 0.25), "darex_2_5_tau1e+09", {"tau": 1e9, "D": 1.0, "K": 1.0, "r": 0.25}, True),
        ("2.5", (1e10, 1.0, 1.0, 0.25), "darex_2_5_tau1e+10", {"tau": 1e10, "D": 1.0, "K": 1.0, "r": 0.25}, True),
        ("4.1", (10, 1.0), "darex_4_1_n10", {"n": 10, "r": 1.0}, False),
        ("4.1", (40, 1.0), "darex_4_1_n40", {"n": 40, "r": 1.0}, False),
        ("4.1", (100, 1.0), "darex_4_1_n100", {"n": 100, "r": 1.0}, False),
    ]
    for no, par, name, params, hard in sweeps:
        if ONLY and not any(o in name for o in ONLY):
            continue
        A, B, Q, R, S, X, note = darex(no, par)
        riccati_case(name, "dare", "darex", A, B, Q, R, S, X_exact=X, source=DAREX_SRC + f"{no} ({note})",
                     parameters=params, hard=hard)


# ----------------------------------------------------------------------------------------------
# random systems
# ----------------------------------------------------------------------------------------------
def rand_system(rng, n, m, kind, with_S, unstable=2, short=False):
    A = rng.standard_normal((n, n))
    ev = np.linalg.eigvals(A)
    if kind == "care":
        # shift so that `unstable` eigenvalues stay in the right half plane
        re = np.sort(ev.real)[::-1]
        k = min(unstable, n)
        shift = (re[k - 1] + re[k]) / 2 if k < n else re[-1] - 1
        A = A - shift * np.eye(n)
    else:
        rad = np.sort(np.abs(ev))[::-1]
        k = min(unstable, n)
        s = (rad[k - 1] + rad[k]) / 2 if k < n else rad[-1] / 1.2
        A = A / s
    B = rng.standard_normal((n, m))
    Cq = rng.standard_normal((n, n))
    Q = Cq @ Cq.T / n
    Cr = rng.standard_normal((m, m))
    R = Cr @ Cr.T / m + 0.5 * np.eye(m)
    if with_S:
        # [[Q, S], [S^T, R]] positive semidefinite: S = Q^(1/2) W R^(1/2) with ||W|| < 1
        W = rng.standard_normal((n, m))
        W = 0.5 * W / np.linalg.norm(W, 2)
        S = sla.sqrtm(Q).real @ W @ sla.sqrtm(R).real
    else:
        S = np.zeros((n, m))
    if short:
        A = np.vectorize(lambda v: sig(v, 6))(A)
        B = np.vectorize(lambda v: sig(v, 4))(B)
        Q = np.round(Cq @ Cq.T)
        Q = Q + np.eye(n)
        R = np.round(R * 4) + np.eye(m)
        S = np.round(S) if with_S else S
    return A, B, (Q + Q.T) / 2, (R + R.T) / 2, S


def gen_random():
    print("random")
    specs = []
    for n, ms in ((3, (1, 2)), (5, (1, 2)), (8, (1, 4)), (10, (2, 5)), (16, (1, 8)), (20, (3, 10)),
                  (30, (1, 15)), (40, (4, 20)), (64, (2, 32))):
        for kind in ("care", "dare"):
            for j, m in enumerate(ms):
                with_S = (j == 1) if kind == "care" else (j == 0)
                seed = 90000 + 100 * n + (10 if kind == "dare" else 0) + j
                specs.append((n, m, kind, with_S, seed))
    for n, m, kind, with_S, seed in specs:
        name = f"random_{kind}_n{n}_m{m}_{'S' if with_S else 'noS'}_s{seed}"
        if ONLY and not any(o in name for o in ONLY):
            continue
        rng = np.random.default_rng(seed)
        A, B, Q, R, S = rand_system(rng, n, m, kind, with_S, unstable=max(1, n // 5), short=n >= 40)
        riccati_case(name, kind, "random", A, B, Q, R, S, seed=seed,
                     notes=["rounded short-decimal inputs" if n >= 40 else "seeded normal entries"])


def gen_special():
    """Random systems with particular difficulties (all still have a stabilizing solution)."""
    print("special")

    def want(name):
        return not ONLY or any(o in name for o in ONLY)

    # indefinite Q (check solvability: stabilizing solution must exist)
    for kind, n, m, seed in (("care", 4, 2, 91001), ("care", 8, 3, 91002), ("dare", 4, 2, 91011),
                             ("dare", 8, 3, 91012)):
        name = f"special_{kind}_indefQ_n{n}"
        if not want(name):
            continue
        # not every indefinite Q admits a stabilizing solution: try a few seeds
        for s2 in range(seed, seed + 5000, 1000):
            rng = np.random.default_rng(s2)
            A, B, Q, R, S = rand_system(rng, n, m, kind, False)
            D = np.diag(np.r_[-0.3, rng.uniform(-0.3, 1.0, n - 2), 1.0])
            U, _ = np.linalg.qr(rng.standard_normal((n, n)))
            Q = U @ D @ U.T
            Q = (Q + Q.T) / 2
            if riccati_case(f"special_{kind}_indefQ_n{n}_s{s2}", kind, "special", A, B, Q, R, S,
                            seed=s2, notes=["Q indefinite (eigenvalues in [-0.3, 1])"]):
                break
    # badly scaled: state scaling D = diag(10^k), k in [-3, 3] -> entries from 1e-6 to 1e6
    for kind, n, m, seed, with_S in (("care", 4, 2, 92001, False), ("care", 6, 2, 92002, True),
                                     ("care", 10, 3, 92003, False), ("dare", 4, 2, 92011, False),
                                     ("dare", 6, 2, 92012, True), ("dare", 10, 3, 92013, False)):
        name = f"special_{kind}_badscale_n{n}_{'S' if with_S else 'noS'}_s{seed}"
        if not want(name):
            continue
        rng = np.random.default_rng(seed)
        A, B, Q, R, S = rand_system(rng, n, m, kind, with_S)
        d = 10.0 ** np.linspace(-3, 3, n)
        rng.shuffle(d)
        Dm, Di = np.diag(d), np.diag(1 / d)
        ru = 10.0 ** rng.uniform(-2, 2, m)
        Ru = np.diag(ru)
        A2 = Dm @ A @ Di
        B2 = Dm @ B @ Ru
        Q2 = Di @ Q @ Di
        R2 = Ru @ R @ Ru
        S2 = Di @ S @ Ru
        riccati_case(name, kind, "special", A2, B2, Q2, R2, S2, seed=seed,
                     notes=["state scaled by diag(10^k), k in [-3, 3], inputs by 10^[-2,2]: "
                            "entries from about 1e-6 to 1e6"])
    # near-uncontrollable unstable mode: coupling delta
    # (DARE with delta = 1e-5, cond_est 2e19, is left out: SB02OD reaches X to 6e-10 there while
    # a double-precision residual only pins X to about 1e-6; see docs/riccati.md)
    for kind, delta, seed in (("care", 1e-3, 93001), ("care", 1e-5, 93002), ("dare", 1e-3, 93011),
                              ("dare", 1e-4, 93013)):
        name = f"special_{kind}_nearuncontrollable_d{delta:g}_s{seed}"
        if not want(name):
            continue
        rng = np.random.default_rng(seed)
        n, m = 5, 2
        A, B, Q, R, S = rand_system(rng, n, m, kind, False, unstable=1)
        # put one unstable mode in a block reached only through B scaled by delta
        lam = 0.5 if kind == "care" else 1.3
        T = rng.standard_normal((n, n)) + 2 * np.eye(n)
        Ad = np.diag(np.r_[lam, np.linspace(-1, -3, n - 1) if kind == "care" else np.linspace(0.2, 0.8, n - 1)])
        Ad[0, 1:] = 0
        Ad[1:, 0] = rng.standard_normal(n - 1) * 0.3
        Bd = rng.standard_normal((n, m))
        Bd[0, :] *= delta
        A = T @ Ad @ np.linalg.inv(T)
        B = T @ Bd
        riccati_case(name, kind, "special", A, B, Q, R, S, seed=seed,
                     notes=[f"unstable mode reachable only through a coupling of size {delta:g}"])
    # eigenvalues near the imaginary axis / unit circle: lightly observed undamped oscillators
    for kind, eps, seed in (("care", 1e-4, 94001), ("care", 1e-6, 94002), ("dare", 1e-4, 94011),
                            ("dare", 1e-6, 94012)):
        name = f"special_{kind}_nearaxis_q{eps:g}_s{seed}"
        if not want(name):
            continue
        rng = np.random.default_rng(seed)
        n, m = 4, 1
        if kind == "care":
            A = np.zeros((4, 4))
            A[0, 1], A[1, 0] = 1.0, -1.0
            A[2, 3], A[3, 2] = 2.0, -2.0
        else:
            c1, s1 = math.cos(0.3), math.sin(0.3)
            c2, s2 = math.cos(0.9), math.sin(0.9)
            A = np.zeros((4, 4))
            A[:2, :2] = [[c1, -s1], [s1, c1]]
            A[2:, 2:] = [[c2, -s2], [s2, c2]]
        U, _ = np.linalg.qr(rng.standard_normal((4, 4)))
        A = U @ A @ U.T
        B = rng.standard_normal((4, 1))
        Q = eps * np.eye(4)
        R = np.eye(1)
        riccati_case(name, kind, "special", A, B, Q, R, None, seed=seed,
                     notes=[f"undamped (unit-modulus) modes observed through Q = {eps:g} I: "
                            "closed-loop eigenvalues close to the stability boundary"])
    # Q = 0 and stable A: X = 0 (undetectable but stable)
    for kind in ("care", "dare"):
        name = f"special_{kind}_Q0_stable_n4"
        if not want(name):
            continue
        rng = np.random.default_rng(95000)
        A = rng.standard_normal((4, 4))
        ev = np.linalg.eigvals(A)
        if kind == "care":
            A = A - (np.max(ev.real) + 0.5) * np.eye(4)
        else:
            A = A / (np.max(np.abs(ev)) * 1.25)
        B = rng.standard_normal((4, 2))
        riccati_case(name, kind, "special", A, B, np.zeros((4, 4)), np.eye(2), None, seed=95000,
                     X_exact=np.zeros((4, 4)), notes=["Q = 0 and A stable: X = 0"])
    # found by a randomized stress run against scipy/SLICOT: state scaled by 10^[-7, 7]
    # (entries up to 1e14 apart) and a DARE with a tiny Q (X ~ 1e-12) whose doubling result was
    # a non-stabilizing solution; same construction as that run (seeded)
    for kind, n, m, seed, how in (("care", 7, 4, 970264672, "scale"), ("care", 21, 6, 496873435, "scale"),
                                  ("dare", 22, 11, 322163309, "scale"), ("dare", 24, 11, 605056253, "scale"),
                                  ("dare", 32, 12, 411092986, "tinyQ"),
                                  ("care", 28, 10, 322289097, "tinyQ"),
                                  ("dare", 23, 5, 114616129, "tinyQ"),
                                  ("dare", 23, 6, 114616129, "tinyQ"),
                                  ("care", 28, 21, 700521797, "tinyQ"),
                                  ("care", 21, 21, 511245600, "scale")):
        # (the two DAREs with seed 114616129: residual 1e-14 but X off by 5e-6 / 4e-7 before the
        # DARE's double-double polish; SB02OD 3e-9 / 1.5e-10; the CARE with seed 700521797 (stress
        # seed 21) converged to the solution with the pair +1.5e-6 ± i unreflected: the sign
        # function's projector misplaced it, the eigenvector basis does not; the CARE with seed
        # 511245600 (stress seed 21) was accepted at residual 4e-9 with error 1.5e-5 before the
        # rescaled re-solve of suspicious residuals)
        # (m in the name where one seed gives several cases; earlier names kept)
        mtag = f"_m{m}" if seed == 114616129 else ""
        name = f"special_{kind}_{'extremescale' if how == 'scale' else 'tinyQ'}_n{n}{mtag}_s{seed}"
        if not want(name):
            continue
        rng = np.random.default_rng(seed)
        A, B, Q, R, S = rand_system(rng, n, m, kind, False, unstable=int(rng.integers(0, n + 1)))
        if how == "scale":
            d = 10.0 ** rng.uniform(-7, 7, n)
            A = np.diag(d) @ A @ np.diag(1 / d)
            B = np.diag(d) @ B
            Q = np.diag(1 / d) @ Q @ np.diag(1 / d)
            note = "state scaled by diag(10^u), u uniform in [-7, 7]"
        else:
            Q = Q * 10.0 ** rng.uniform(-14, -6)
            note = "Q scaled by 10^u, u uniform in [-14, -6]: X tiny, closed loop near the circle"
        riccati_case(name, kind, "special", A, B, (Q + Q.T) / 2, R, S, seed=seed, notes=[note])
    # singular R in the DARE with B^T X B + R nonsingular, with a cross term
    name = "special_dare_Rsingular_S_n5"
    if want(name):
        rng = np.random.default_rng(96000)
        A, B, Q, R, S = rand_system(rng, 5, 2, "dare", False)
        R = np.diag([1.0, 0.0])
        S = np.zeros((5, 2))
        S[:, 0] = 0.1 * rng.standard_normal(5)
        Q = Q + 5 * np.eye(5)
        riccati_case(name, "dare", "special", A, B, Q, R, S, seed=96000,
                     notes=["R singular (diag(1, 0)) with a cross term on the first input"])


def gen_edges():
    print("edge")

    def want(name):
        return not ONLY or any(o in name for o in ONLY)

    rng = np.random.default_rng(97000)
    n, m = 4, 2
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    Q = np.eye(n)
    R = np.eye(m)
    S = np.zeros((n, m))
    # unstabilizable, larger, with cross term: unstable mode not reachable
    for kind in ("care", "dare"):
        name = f"edge_{kind}_unstabilizable_S_n6"
        if want(name):
            r = np.random.default_rng(97001)
            lam = 0.7 if kind == "care" else 1.5
            Ad = np.diag([lam, -1.0, -2.0, -0.5, -1.5, -3.0] if kind == "care"
                         else [lam, 0.1, 0.2, 0.5, -0.3, 0.6])
            Ad[1:, 0] = 0.3 * r.standard_normal(5)
            Bd = r.standard_normal((6, 2))
            Bd[0, :] = 0
            T = r.standard_normal((6, 6)) + 3 * np.eye(6)
            Ti = np.linalg.inv(T)
            A6 = T @ Ad @ Ti
            B6 = T @ Bd
            # round so the unreachable mode stays exactly unreachable up to rounding of the data
            Q6 = np.eye(6)
            R6 = np.eye(2)
            S6 = 0.1 * r.standard_normal((6, 2))
            error_case(name, kind, "an unstable mode is not reachable from B (exact in the "
                       "rotated coordinates, rounding of T leaves it uncontrollable to about 1e-16)",
                       "no_stabilizing_solution", A6, B6, Q6, R6, S6)
    # eigenvalues exactly on the boundary: uncontrollable undamped oscillator
    name = "edge_care_uncontrollable_oscillator"
    if want(name):
        A4 = np.zeros((4, 4))
        A4[0, 1], A4[1, 0] = 2.0, -2.0
        A4[2, 2], A4[3, 3] = -1.0, 1.0
        B4 = np.array([[0.0], [0.0], [1.0], [1.0]])
        error_case(name, "care", "modes +/- 2i are uncontrollable: no stabilizing solution",
                   "no_stabilizing_solution", A4, B4, np.eye(4), np.eye(1), np.zeros((4, 1)))
    name = "edge_dare_uncontrollable_rotation"
    if want(name):
        c, s = math.cos(0.7), math.sin(0.7)
        A4 = np.zeros((4, 4))
        A4[:2, :2] = [[c, -s], [s, c]]
        A4[2, 2], A4[3, 3] = 0.5, 1.2
        B4 = np.array([[0.0], [0.0], [1.0], [1.0]])
        error_case(name, "dare", "rotation modes on the unit circle are uncontrollable",
                   "no_stabilizing_solution", A4, B4, np.eye(4), np.eye(1), np.zeros((4, 1)))
    name = "edge_care_integrator_unobservable"
    if want(name):
        A2 = np.zeros((2, 2))
        B2 = np.array([[1.0], [0.0]])
        error_case(name, "care", "double eigenvalue 0: the second integrator is neither reachable "
                   "nor damped (B = e1), Hamiltonian eigenvalue 0 on the axis",
                   "no_stabilizing_solution", A2, B2, np.diag([1.0, 0.0]), np.eye(1),
                   np.zeros((2, 1)))
    name = "edge_dare_unobservable_unit_circle"
    if want(name):
        A2 = np.array([[-1.0, 0.0], [0.0, 0.5]])
        B2 = np.array([[1.0], [1.0]])
        error_case(name, "dare", "eigenvalue -1 of A is unobserved by Q = diag(0, 1): symplectic "
                   "eigenvalue on the unit circle", "no_stabilizing_solution", A2, B2,
                   np.diag([0.0, 1.0]), np.eye(1), np.zeros((2, 1)))
    # invalid R
    if want("edge_care_R_zero"):
        error_case("edge_care_R_zero", "care", "R = 0 (CARE needs R positive definite)",
                   "invalid_R", A, B, Q, np.zeros((m, m)), S)
    if want("edge_care_R_psd_singular"):
        error_case("edge_care_R_psd_singular", "care", "R = diag(1, 0) is singular",
                   "invalid_R", A, B, Q, np.diag([1.0, 0.0]), S)
    if want("edge_care_R_negdef"):
        error_case("edge_care_R_negdef", "care", "R = -I", "invalid_R", A, B, Q, -np.eye(m), S)
    if want("edge_dare_R_negdef"):
        error_case("edge_dare_R_negdef", "dare", "R = -I (DARE needs R positive semidefinite)",
                   "invalid_R", A / 3, B, Q, -np.eye(m), S)
    # (a DARE whose solution makes B^T X B + R singular, e.g. A stable, Q = 0, R = 0 with X = 0,
    # is not included: whether that is invalid_R or no solution depends on the solution)
    # invalid input
    if want("edge_care_R_nonsymmetric"):
        error_case("edge_care_R_nonsymmetric", "care", "R not symmetric", "invalid_input", A, B, Q,
                   np.array([[1.0, 0.5], [0.0, 1.0]]), S)
    if want("edge_dare_R_nonsymmetric"):
        error_case("edge_dare_R_nonsymmetric", "dare", "R not symmetric", "invalid_input", A / 3, B,
                   Q, np.array([[2.0, 0.0], [0.3, 1.0]]), S)
    Qn = np.eye(n)
    Qn[0, 3] = 1e-3
    if want("edge_care_Q_nonsymmetric_small"):
        error_case("edge_care_Q_nonsymmetric_small", "care", "Q[0][3] = 1e-3 but Q[3][0] = 0",
                   "invalid_input", A, B, Qn, R, S)
    if want("edge_lyap_c_Q_nonsymmetric"):
        error_case("edge_lyap_c_Q_nonsymmetric", "lyap_c", "Q not symmetric", "invalid_input",
                   -np.eye(n) + 0.1 * A, None, Qn)
    if want("edge_lyap_d_Q_nonsymmetric"):
        error_case("edge_lyap_d_Q_nonsymmetric", "lyap_d", "Q not symmetric", "invalid_input",
                   0.1 * A, None, Qn)
    # non-finite
    Bn = B.copy()
    Bn[1, 0] = np.inf
    if want("edge_care_inf_in_B"):
        error_case("edge_care_inf_in_B", "care", "B has an Infinity entry", "non_finite", A, Bn, Q,
                   R, S)
    Rn = R.copy()
    Rn[1, 1] = np.nan
    if want("edge_dare_nan_in_R"):
        error_case("edge_dare_nan_in_R", "dare", "R has a NaN entry", "non_finite", A, B, Q, Rn, S)
    Sn = S.copy()
    Sn[2, 1] = -np.inf
    if want("edge_care_neginf_in_S"):
        error_case("edge_care_neginf_in_S", "care", "S has a -Infinity entry", "non_finite", A, B,
                   Q, R, Sn)
    An = -np.eye(n)
    An[0, 1] = np.nan
    if want("edge_lyap_c_nan_in_A"):
        error_case("edge_lyap_c_nan_in_A", "lyap_c", "A has a NaN entry", "non_finite", An, None,
                   np.eye(n))
    Qinf = np.eye(n)
    Qinf[2, 2] = np.inf
    if want("edge_lyap_d_inf_in_Q"):
        error_case("edge_lyap_d_inf_in_Q", "lyap_d", "Q has an Infinity entry", "non_finite",
                   0.5 * np.eye(n), None, Qinf)
    # dimension mismatch
    if want("edge_care_dim_mismatch_Q"):
        error_case("edge_care_dim_mismatch_Q", "care", "Q is 3x3 but A is 4x4",
                   "dimension_mismatch", A, B, np.eye(3), R, S)
    if want("edge_care_dim_mismatch_R"):
        error_case("edge_care_dim_mismatch_R", "care", "R is 3x3 but B has 2 columns",
                   "dimension_mismatch", A, B, Q, np.eye(3), S)
    if want("edge_dare_dim_mismatch_S"):
        error_case("edge_dare_dim_mismatch_S", "dare", "S is 4x1 but B is 4x2",
                   "dimension_mismatch", A, B, Q, R, np.zeros((n, 1)))
    if want("edge_dare_dim_mismatch_B_rows"):
        error_case("edge_dare_dim_mismatch_B_rows", "dare", "B has 3 rows but A is 4x4",
                   "dimension_mismatch", A, B[:3], Q, R, S)
    if want("edge_care_A_not_square"):
        error_case("edge_care_A_not_square", "care", "A is 4x3", "dimension_mismatch", A[:, :3], B,
                   Q, R, S)
    if want("edge_lyap_c_dim_mismatch"):
        error_case("edge_lyap_c_dim_mismatch", "lyap_c", "Q is 3x3 but A is 4x4",
                   "dimension_mismatch", -np.eye(n), None, np.eye(3))
    if want("edge_lyap_d_dim_mismatch"):
        error_case("edge_lyap_d_dim_mismatch", "lyap_d", "A is 3x4", "dimension_mismatch",
                   0.5 * np.ones((3, 4)), None, np.eye(3))
    # singular operators
    if want("edge_lyap_c_singular_imag_pair"):
        Ao = np.array([[0.0, 3.0, 0.0], [-3.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
        error_case("edge_lyap_c_singular_imag_pair", "lyap_c",
                   "A has eigenvalues +/- 3i: lambda_i + lambda_j = 0", "singular_operator", Ao,
                   None, np.eye(3))
    if want("edge_lyap_c_singular_zero_eig"):
        Az = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.5], [0.0, 0.0, -2.0]])
        error_case("edge_lyap_c_singular_zero_eig", "lyap_c", "A has eigenvalue 0",
                   "singular_operator", Az, None, np.eye(3))
    if want("edge_lyap_d_singular_reciprocal"):
        Ar = np.array([[2.0, 1.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.3, 0.1]])
        error_case("edge_lyap_d_singular_reciprocal", "lyap_d",
                   "A has eigenvalues 2 and 1/2: lambda_i lambda_j = 1", "singular_operator", Ar,
                   None, np.eye(3))
    if want("edge_lyap_d_singular_minus_one"):
        Am1 = np.array([[-1.0, 0.2], [0.0, 0.3]])
        error_case("edge_lyap_d_singular_minus_one", "lyap_d", "A has eigenvalue -1",
                   "singular_operator", Am1, None, np.eye(2))


# ----------------------------------------------------------------------------------------------
# Lyapunov, expm, finite horizon
# ----------------------------------------------------------------------------------------------
def lyap_ref(kind, A, Q, steps=3):
    if kind == "lyap_c":
        X = sla.solve_continuous_lyapunov(A, -Q)
    else:
        X = sla.solve_discrete_lyapunov(A, Q)
    X = (X + X.T) / 2
    Am, Qm = to_mp(A), to_mp(Q)
    Xm = to_mp(X)
    k = 0
    prev = None
    for _ in range(steps):
        if kind == "lyap_c":
            res = Am @ Xm + Xm @ Am.T + Qm
        else:
            res = Am @ Xm @ Am.T - Xm + Qm
        rn = mp_fro(res)
        if prev is not None and not rn < prev * mp.mpf("0.5"):
            break
        prev = rn
        Rd = to_f(res)
        if kind == "lyap_c":
            dX = sla.solve_continuous_lyapunov(A, -Rd)
        else:
            dX = sla.solve_discrete_lyapunov(A, Rd)
        Xm = Xm + to_mp((dX + dX.T) / 2)
        k += 1
    return to_f(Xm), k, X


def lyap_rel_res(kind, A, Q, X, hp=False):
    if hp:
        Am, Qm, Xm = to_mp(A), to_mp(Q), to_mp(X)
        if kind == "lyap_c":
            res = float(mp_fro(Am @ Xm + Xm @ Am.T + Qm))
        else:
            res = float(mp_fro(Am @ Xm @ Am.T - Xm + Qm))
    if kind == "lyap_c":
        t = [A @ X, X @ A.T, Q]
        r = t[0] + t[1] + t[2]
    else:
        t = [A @ X @ A.T, X, Q]
        r = t[0] - t[1] + t[2]
    den = sum(fro(x) for x in t)
    return (res if hp else fro(r)) / den


def gen_lyap():
    print("lyapunov")
    specs = [("lyap_c", 2, 98001, "random"), ("lyap_c", 12, 98002, "random"),
             ("lyap_c", 40, 98003, "random"), ("lyap_c", 8, 98004, "stiff"),
             ("lyap_c", 6, 98005, "nearsingular"),
             ("lyap_d", 2, 98011, "random"), ("lyap_d", 12, 98012, "random"),
             ("lyap_d", 40, 98013, "random"), ("lyap_d", 8, 98014, "nearsingular"),
             ("lyap_d", 6, 98015, "nonnormal")]
    for kind, n, seed, flavour in specs:
        name = f"{kind}_{flavour}_n{n}_s{seed}"
        if ONLY and not any(o in name for o in ONLY):
            continue
        rng = np.random.default_rng(seed)
        A = rng.standard_normal((n, n))
        note = ""
        if kind == "lyap_c":
            if flavour == "stiff":
                T = rng.standard_normal((n, n)) + 2 * np.eye(n)
                A = T @ np.diag(-np.logspace(-2, 4, n)) @ np.linalg.inv(T)
                note = "eigenvalues -1e-2 .. -1e4 (stiff)"
            elif flavour == "nearsingular":
                A = A - (np.max(np.linalg.eigvals(A).real) + 1e-5) * np.eye(n)
                note = "rightmost eigenvalue at -1e-5 (operator close to singular)"
            else:
                A = A - (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
                note = "random stable A"
        else:
            rad = np.max(np.abs(np.linalg.eigvals(A)))
            if flavour == "nearsingular":
                A = A / rad * (1 - 1e-5)
                note = "spectral radius 1 - 1e-5"
            elif flavour == "nonnormal":
                A = np.diag(np.full(n, 0.5)) + np.diag(np.full(n - 1, 3.0), 1)
                note = "Jordan-like, strongly non-normal, spectral radius 0.5"
            else:
                A = A / rad * 0.8
                note = "random, spectral radius 0.8"
        C = rng.standard_normal((n, n))
        Q = C @ C.T / n
        Q = (Q + Q.T) / 2
        X, k, Xs = lyap_ref(kind, A, Q)
        X = (X + X.T) / 2
        rr = lyap_rel_res(kind, A, Q, X, hp=True)
        sres = lyap_rel_res(kind, A, Q, Xs)
        serr = rel_err(Xs, X)
        tr0, te0 = default_tol(n)
        if kind == "lyap_c":
            Om = np.kron(np.eye(n), A) + np.kron(A, np.eye(n))
        else:
            Om = np.kron(A, A) - np.eye(n * n)
        smin = np.linalg.svd(Om, compute_uv=False)[-1] if n <= 30 else None
        cond = {}
        if smin is not None:
            cond["norm_inv_lyap_op"] = sig(1 / smin)
            cond["cond_est"] = sig((2 * fro(A) * fro(X) + fro(Q)) / smin / fro(X))
        hard = bool(cond.get("cond_est", 0) > 1e8 or flavour in ("nearsingular", "stiff", "nonnormal"))
        tol = {"rel_residual": max(tr0, round_up(10 * sres)),
               "rel_error_X": max(te0, round_up(10 * serr))}
        d = {"name": name, "kind": kind, "group": "lyapunov", "expect": "solution", "hard": hard,
             "equation": "A X + X A^T + Q = 0" if kind == "lyap_c" else "A X A^T - X + Q = 0",
             "n": n, "seed": seed, "A": jmat(A), "Q": jmat(Q), "X": jmat(X),
             "reference_method": f"scipy.linalg.solve_{'continuous' if kind == 'lyap_c' else 'discrete'}"
                                 f"_lyapunov, then {k} refinement step(s) with 40-digit (mpmath) residual",
             "reference_rel_residual": sig(rr), "reference_est_rel_error": 1.11022e-16,
             "tolerance": tol,
             "stretch": {"rel_residual": max(tr0 / 10, round_up(100 * rr)), "rel_error_X": te0 / 10},
             "conditioning": cond,
             "peers": {"scipy": {"ok": True, "rel_residual": sig(sres), "rel_error_X": sig(serr)}},
             "notes": [note], "generator": GEN}
        write_case(d)


def gen_expm():
    print("expm")
    mp.mp.dps = 60
    specs = [("expm_scalar_n1", np.array([[-3.7]])),
             ("expm_rotation_large_n2", np.array([[0.0, 150.0], [-150.0, 0.0]])),
             ("expm_stiff_n5", None), ("expm_random_n12", None), ("expm_positive_growth_n4", None),
             ("expm_zero_n3", np.zeros((3, 3))), ("expm_tiny_norm_n4", None)]
    for name, A in specs:
        if ONLY and not any(o in name for o in ONLY):
            continue
        rng = np.random.default_rng(abs(hash(name)) % 1000 + 99000)
        seed = None
        if A is None:
            seed = int(sum(map(ord, name))) + 99000
            rng = np.random.default_rng(seed)
            if name == "expm_stiff_n5":
                T = rng.standard_normal((5, 5)) + 2 * np.eye(5)
                A = T @ np.diag([-1e-2, -1.0, -30.0, -400.0, -2000.0]) @ np.linalg.inv(T)
            elif name == "expm_random_n12":
                A = rng.standard_normal((12, 12))
            elif name == "expm_positive_growth_n4":
                A = rng.standard_normal((4, 4)) + 8 * np.eye(4)
            elif name == "expm_tiny_norm_n4":
                A = 1e-9 * rng.standard_normal((4, 4))
        n = A.shape[0]
        E = mp.expm(mp.matrix(A.tolist()), method="taylor")
        E2 = mp.expm(mp.matrix(A.tolist()), method="pade")
        Ef = np.array([[float(E[i, j]) for j in range(n)] for i in range(n)])
        E2f = np.array([[float(E2[i, j]) for j in range(n)] for i in range(n)])
        diff = rel_err(E2f, Ef)
        Es = sla.expm(A)
        serr = rel_err(Es, Ef)
        tol = max(1e-12, round_up(10 * serr))
        d = {"name": name, "kind": "expm", "group": "expm", "expect": "solution",
             "hard": bool(serr > 1e-13 or np.abs(A).max() > 100), "n": n}
        if seed is not None:
            d["seed"] = seed
        d.update({"A": jmat(A), "expA": jmat(Ef),
                  "reference_method": f"mpmath.expm at 60 digits (Taylor), cross-checked with Pade "
                                      f"(rel. diff {diff:.1e})",
                  "tolerance": {"rel_error_F": tol},
                  "stretch": {"rel_error_F": max(1e-13, tol / 10)},
                  "peers": {"scipy": {"ok": True, "rel_error_F": sig(serr)}},
                  "norm_A_1": sig(np.abs(A).sum(axis=0).max()), "notes": [], "generator": GEN})
        write_case(d)
    mp.mp.dps = 40


def dre_c_ref(A, B, Q, R, S, F, tf, times):
    n = A.shape[0]
    Ri = np.linalg.inv(R)
    Ar = A - B @ Ri @ S.T
    G = B @ Ri @ B.T
    Qr = Q - S @ Ri @ S.T
    H = np.block([[-Ar, G], [Qr, Ar.T]])
    lam = float(np.max(np.abs(np.linalg.eigvals(H))))
    digits = int(40 + lam * tf / math.log(10) * 2)
    old = mp.mp.dps
    mp.mp.dps = digits
    # exact data: recompute Ar, G, Qr in mp from the double inputs
    Am, Bm, Qm, Rm, Sm = (mp.matrix(M.tolist()) for M in (A, B, Q, R, S))
    Rim = mp.inverse(Rm)
    Arm = Am - Bm * Rim * Sm.T
    Gm = Bm * Rim * Bm.T
    Qrm = Qm - Sm * Rim * Sm.T
    Hm = mp.zeros(2 * n, 2 * n)
    for i in range(n):
        for j in range(n):
            Hm[i, j] = -Arm[i, j]
            Hm[i, n + j] = Gm[i, j]
            Hm[n + i, j] = Qrm[i, j]
            Hm[n + i, n + j] = Arm[j, i]
    IF = mp.zeros(2 * n, n)
    for i in range(n):
        IF[i, i] = 1
        for j in range(n):
            IF[n + i, j] = F[i, j]
    Ks = []
    for t in times:
        E = mp.expm(Hm * mp.mpf(tf - t))
        UV = E * IF
        U = UV[:n, :]
        V = UV[n:, :]
        K = V * mp.inverse(U)
        Kf = np.array([[float(K[i, j]) for j in range(n)] for i in range(n)])
        Ks.append((Kf + Kf.T) / 2)
    mp.mp.dps = old
    return Ks, digits


def gen_dre():
    print("finite horizon")
    from scipy.integrate import solve_ivp
    specs = [("dre_c_random_n8_S", 8, 3, 3.0, True, 99101, "random"),
             ("dre_c_unstable_n5", 5, 2, 2.0, False, 99102, "unstable"),
             ("dre_c_very_stiff_n4", 4, 1, 1.0, False, 99103, "stiff"),
             ("dre_c_long_horizon_n6_S", 6, 2, 20.0, True, 99104, "random")]
    for name, n, m, tf, with_S, seed, flav in specs:
        if ONLY and not any(o in name for o in ONLY):
            continue
        rng = np.random.default_rng(seed)
        A, B, Q, R, S = rand_system(rng, n, m, "care", with_S, unstable=1)
        note = "random, one unstable eigenvalue"
        if flav == "stiff":
            T = rng.standard_normal((n, n)) + 2 * np.eye(n)
            A = T @ np.diag([-0.5, -10.0, -200.0, -1000.0]) @ np.linalg.inv(T)
            note = "A eigenvalues down to -1000 (stiff)"
        elif flav == "unstable":
            A = A + 1.0 * np.eye(n)
            note = "A shifted right by 1: several unstable eigenvalues"
        F = np.eye(n) * 2.0
        times = [float(x) for x in np.linspace(0, tf, 5)]
        Ks, digits = dre_c_ref(A, B, Q, R, S, F, tf, times)
        Ri = np.linalg.inv(R)

        def rhs(t, k):
            K = k.reshape(n, n)
            KB = K @ B + S
            dK = -(A.T @ K + K @ A - KB @ Ri @ KB.T + Q)
            return dK.ravel()

        chk = {}
        for meth in ("DOP853", "Radau"):
            sol = solve_ivp(rhs, (tf, 0.0), F.ravel(), method=meth, rtol=1e-12, atol=1e-14,
                            t_eval=times[::-1], dense_output=False)
            Kode = [sol.y[:, i].reshape(n, n) for i in range(len(times))][::-1]
            chk[f"{meth}_max_rel_diff"] = sig(max(rel_err(a, b) for a, b in zip(Kode, Ks)))
        d = {"name": name, "kind": "dre_c", "group": "finite_horizon", "expect": "solution",
             "hard": False, "equation": "-dK/dt = A^T K + K A - (K B + S) R^-1 (B^T K + S^T) + Q, K(tf) = F",
             "n": n, "m": m, "seed": seed, "A": jmat(A), "B": jmat(B), "Q": jmat(Q), "R": jmat(R),
             "S": jmat(S), "F": jmat(F), "tf": tf, "times": times, "K": [jmat(K) for K in Ks],
             "reference_method": f"K(t) = V U^-1 from the Hamiltonian matrix exponential at {digits} "
                                 f"digits (mpmath); cross-checked with scipy solve_ivp backward from tf, "
                                 f"rtol=1e-12, atol=1e-14",
             "tolerance": {"rel_error_K": 1e-8}, "ode_check": chk, "notes": [note], "generator": GEN}
        write_case(d)
    specs = [("dre_d_random_n8_S_N40", 8, 3, 40, True, 99201),
             ("dre_d_singularR_n4_N20", 4, 2, 20, False, 99202),
             ("dre_d_n12_N30", 12, 4, 30, False, 99203)]
    for name, n, m, N, with_S, seed in specs:
        if ONLY and not any(o in name for o in ONLY):
            continue
        rng = np.random.default_rng(seed)
        A, B, Q, R, S = rand_system(rng, n, m, "dare", with_S, unstable=2)
        F = np.eye(n)
        notes = []
        if "singularR" in name:
            R = np.diag([1.0, 0.0])
            notes.append("R singular; B^T K B + R stays positive definite since K >= I")
        Am, Bm, Qm, Rm, Sm, Fm = (to_mp(M) for M in (A, B, Q, R, S, F))
        K = Fm
        Ks = [K]
        Ls = []
        for _ in range(N):
            M = Bm.T @ K @ Bm + Rm
            L = mp_inv(M) @ (Bm.T @ K @ Am + Sm.T)
            Kn = Am.T @ K @ Am + Qm - (Am.T @ K @ Bm + Sm) @ L
            Kn = (Kn + Kn.T) / 2
            Ks.append(Kn)
            Ls.append(L)
            K = Kn
        Ks = Ks[::-1]
        Ls = Ls[::-1]
        Kf = [to_f(K) for K in Ks]
        Lf = [to_f(L) for L in Ls]
        # plain double recursion
        Kd = F.copy()
        errs = []
        for k in range(N):
            M = B.T @ Kd @ B + R
            L = np.linalg.solve(M, B.T @ Kd @ A + S.T)
            Kd = A.T @ Kd @ A + Q - (A.T @ Kd @ B + S) @ L
            Kd = (Kd + Kd.T) / 2
            errs.append(rel_err(Kd, Kf[N - 1 - k]))
        d = {"name": name, "kind": "dre_d", "group": "finite_horizon", "expect": "solution",
             "hard": False,
             "equation": "K_k = A^T K_{k+1} A + Q - (A^T K_{k+1} B + S)(B^T K_{k+1} B + R)^-1 (B^T K_{k+1} A + S^T), K_N = F; L_k = (B^T K_{k+1} B + R)^-1 (B^T K_{k+1} A + S^T)",
             "n": n, "m": m, "N": N, "seed": seed, "A": jmat(A), "B": jmat(B), "Q": jmat(Q),
             "R": jmat(R), "S": jmat(S), "F": jmat(F), "K": [jmat(K) for K in Kf],
             "L": [jmat(L) for L in Lf],
             "reference_method": "recursion in 40-digit arithmetic (mpmath), rounded to double",
             "tolerance": {"rel_error_K": 1e-10, "rel_error_L": 1e-9},
             "double_recursion_max_rel_error": sig(max(errs)), "notes": notes, "generator": GEN}
        write_case(d)


ONLY = [a for a in sys.argv[1:] if not a.startswith("-")]


def main():
    groups = [gen_carex, gen_darex, gen_random, gen_special, gen_edges, gen_lyap, gen_expm, gen_dre]
    for g in groups:
        g()
    # the manifest lists every case file of the directory (so partial runs keep the others)
    cases = []
    for f in sorted(os.listdir(HERE)):
        if not f.endswith(".json") or f == "manifest.json":
            continue
        with open(os.path.join(HERE, f)) as fh:
            d = json.load(fh)
        cases.append({"file": f, "kind": d["kind"], "group": d["group"], "expect": d["expect"],
                      "hard": d["hard"], "n": d.get("n"), "m": d.get("m"),
                      "bytes": os.path.getsize(os.path.join(HERE, f))})
    CASES[:] = cases
    man = {"generator": GEN,
           "software": {"python": sys.version.split()[0], "numpy": np.__version__,
                        "scipy": __import__("scipy").__version__,
                        "slycot": getattr(slycot, "__version__", None),
                        "control": getattr(control, "__version__", None),
                        "mpmath": mp.__version__},
           "peers": {"scipy": "scipy.linalg.solve_continuous_are / solve_discrete_are (s=S)",
                     "slycot_sb02od": "slycot.sb02od(n, m, A, B, Q, R, 'C'|'D', L=S) (SLICOT SB02OD, fact='N')",
                     "control": "control.care / control.dare (slycot SB02MT+SB02MD for CARE without S, SG02AD otherwise)"},
           "count": len(CASES), "total_bytes": sum(c["bytes"] for c in CASES), "cases": CASES}
    with open(os.path.join(HERE, "manifest.json"), "w") as f:
        json.dump(man, f, indent=1)
        f.write("\n")
    print(f"{len(CASES)} cases, {man['total_bytes']} bytes")


if __name__ == "__main__":
    main()
