#!/usr/bin/env python3
"""Randomized stress run of `ballast riccati` against scipy / SLICOT / python-control (not CI).

    python tests/data/riccati-extra/stress.py BALLAST_BINARY SEED TRIALS [FAILDIR]

Draws random CARE/DARE problems (n in [2, 40), 1 <= m <= n; flavours: plain, cross term, state
scaled by diag(10^u) with u uniform in [-7, 7], Q scaled by 10^[-14, -6], indefinite Q, B scaled
by 10^[-9, -4]). Whenever a peer returns a stabilizing solution with relative residual <= 1e-10,
the binary must return one too, and it must agree with the peer to 1e-7 unless its residual is
smaller. Failing problems are written to FAILDIR (default /tmp/riccati-stress) in the case
format, with the peer's X as `X`. Prints one line per failure and a summary.
"""
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
_argv, sys.argv = sys.argv, [sys.argv[0], "__no_case__"]  # keep generate.py's filter inert
import generate as g  # noqa: E402

sys.argv = _argv


def main():
    binary, seed, trials = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    faildir = sys.argv[4] if len(sys.argv) > 4 else "/tmp/riccati-stress"
    os.makedirs(faildir, exist_ok=True)
    rng0 = np.random.default_rng(seed)
    bad = 0
    for trial in range(trials):
        kind = ["care", "dare"][trial % 2]
        n = int(rng0.integers(2, 40))
        m = int(rng0.integers(1, n + 1))
        pseed = int(rng0.integers(1e9))
        rng = np.random.default_rng(pseed)
        flav = rng0.choice(["plain", "S", "scale", "near", "indef", "fewunst"])
        A, B, Q, R, S = g.rand_system(rng, n, m, kind, flav == "S",
                                      unstable=int(rng.integers(0, n + 1)))
        if flav == "scale":
            d = 10.0 ** rng.uniform(-7, 7, n)
            A = np.diag(d) @ A @ np.diag(1 / d)
            B = np.diag(d) @ B
            Q = np.diag(1 / d) @ Q @ np.diag(1 / d)
            S = np.diag(1 / d) @ S
        if flav == "near":
            Q = Q * 10.0 ** rng.uniform(-14, -6)
        if flav == "indef":
            Q = Q - 0.3 * np.trace(Q) / n * np.eye(n)
        if flav == "fewunst":
            B = B * 10.0 ** rng.uniform(-9, -4)
        best = None
        for k, v in g.run_peers(kind, A, B, Q, R, S).items():
            if not v.get("ok"):
                continue
            X = (v["_X"] + v["_X"].T) / 2
            try:
                mg, _ = g.stable_margin(kind, g.closed_loop(kind, A, B, R, S, X))
            except Exception:  # noqa: BLE001
                continue
            if mg > 1e-10 and v["rel_residual"] < 1e-10 and (best is None or v["rel_residual"] < best[0]):
                best = (v["rel_residual"], k, X)
        if best is None:
            continue
        case = {"kind": kind, "A": g.jmat(A), "B": g.jmat(B), "Q": g.jmat(Q), "R": g.jmat(R),
                "S": g.jmat(S)}
        p = subprocess.run([binary, "riccati", "-"], input=json.dumps(case), capture_output=True,
                           text=True)
        tag = f"{kind}_{n}_{m}_{flav}_{pseed}"
        res_fn = g.care_rel_res if kind == "care" else g.dare_rel_res
        if p.returncode != 0:
            msg = f"FAIL {tag} peer {best[1]} res {best[0]:.1e}: {p.stderr.strip()[:150]}"
        else:
            X = np.array(json.loads(p.stdout)["X"])
            e, res = g.rel_err(X, best[2]), res_fn(A, B, Q, R, S, X)
            if not (e > 1e-7 and res > best[0]):
                continue
            msg = f"DIFF {tag} err {e:.1e} res {res:.1e} peer res {best[0]:.1e}"
        bad += 1
        print(msg, flush=True)
        case["X"] = g.jmat(best[2])
        with open(os.path.join(faildir, tag + ".json"), "w") as f:
            json.dump(case, f)
    print(f"trials {trials}, failures {bad}")


if __name__ == "__main__":
    main()
