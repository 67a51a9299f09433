"""Stiff-accurate reference for the damped-arm acceptance runs (issue 10), independent of
Ballast's integrators and controllers.

For each case of cases.json: Pinocchio (pin) builds the model from the URDF (locked joints
removed with buildReducedModel), the true dynamics are
    M(q) q'' + C(q, q') q' + D q' + g(q) = tau,   q'' = aba(q, q', tau - D q')
(D = the URDF <dynamics damping> Pinocchio reads into model.damping, or 0 for "none": pin.aba
itself ignores damping, so it is added here). The SDRE law is evaluated at every control
instant t_k = k h (h = 1e-3 s) with scipy's solve_continuous_are on the SDC
    A = [[0, I], [0, -M^-1 (C + D)]],  B = [[0], [M^-1]]   (C = computeCoriolisMatrix)
    u_k = -R^-1 B^T K (x_k - x_des) + g(q_k)          (gravity compensation, held over [t_k, t_k+h))
and the plant is integrated over each hold interval separately with scipy's Radau (implicit,
stiffly accurate, order 5) at rtol 1e-11, atol 1e-13. Output: reference.json with the final
joint error q(T) - q_des per case and its max-abs.

Run: /work/venv/bin/python tests/data/stiff-arms/generate.py   (about a minute per case)
"""
import json
import pathlib
import time

import numpy as np
import pinocchio as pin
import scipy
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_are

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent.parent


def load(case):
    model = pin.buildModelFromUrdf(str(ROOT / case["urdf"]))
    if case["lock"]:
        ids = [model.getJointId(j) for j in case["lock"]]
        qref = pin.neutral(model)
        for j, v in case["lock"].items():
            qref[model.joints[model.getJointId(j)].idx_q] = v
        model = pin.buildReducedModel(model, ids, qref)
    d = np.array(model.damping) if case["damping"] == "urdf" else np.zeros(model.nv)
    return model, model.createData(), d


def run(case, cfg):
    model, data, d = load(case)
    nv = model.nv
    q0, q_des = np.array(case["q0"]), np.array(case["q_des"])
    assert len(q0) == nv, (case["name"], nv)
    x_des = np.concatenate([q_des, np.zeros(nv)])
    Q = np.diag([cfg["q_weight"]] * nv + [cfg["qd_weight"]] * nv)
    R = cfg["r_weight"] * np.eye(nv)
    h, T = cfg["step"], cfg["duration"]
    D = np.diag(d)

    def f(_t, x, u):
        q, qd = x[:nv], x[nv:]
        return np.concatenate([qd, pin.aba(model, data, q, qd, u - d * qd)])

    x = np.concatenate([q0, np.zeros(nv)])
    steps = int(round(T / h))
    nfev = 0
    for k in range(steps):
        q, qd = x[:nv], x[nv:]
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        Minv = np.linalg.inv(M)
        C = pin.computeCoriolisMatrix(model, data, q, qd).copy()
        A = np.block([[np.zeros((nv, nv)), np.eye(nv)], [np.zeros((nv, nv)), -Minv @ (C + D)]])
        B = np.vstack([np.zeros((nv, nv)), Minv])
        K = solve_continuous_are(A, B, Q, R)
        u = -np.linalg.solve(R, B.T @ K @ (x - x_des)) + pin.computeGeneralizedGravity(model, data, q)
        # Newton matrix for Radau: the damping block (exact enough for convergence; the
        # solution is set by the tolerances, not by this matrix).
        J = np.block([[np.zeros((nv, nv)), np.eye(nv)], [np.zeros((nv, nv)), -Minv @ D]])
        sol = solve_ivp(f, (k * h, (k + 1) * h), x, method="Radau", rtol=RTOL, atol=ATOL,
                        args=(u,), jac=JAC(J))
        assert sol.success, sol.message
        nfev += sol.nfev
        x = sol.y[:, -1]
        assert np.all(np.isfinite(x)) and np.max(np.abs(x)) < 1e6, (case["name"], k)
    err = x[:nv] - q_des
    return {"name": case["name"], "nv": nv, "damping": d.tolist(),
            "final_joint_error_rad": err.tolist(),
            "max_abs_joint_error_rad": float(np.max(np.abs(err))), "rhs_evaluations": nfev}


def main():
    cfg = json.loads((HERE / "cases.json").read_text())
    out = {"generator": f"pinocchio {pin.__version__}, scipy {scipy.__version__} "
                        "(solve_continuous_are, solve_ivp Radau rtol 1e-11 atol 1e-13 per hold interval)",
           "cases": []}
    for case in cfg["cases"]:
        t0 = time.time()
        r = run(case, cfg)
        print(f"{case['name']}: max |e| = {r['max_abs_joint_error_rad']:.6e} rad ({time.time() - t0:.0f} s)",
              flush=True)
        out["cases"].append(r)
    (HERE / "reference.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
