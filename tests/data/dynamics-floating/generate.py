#!/usr/bin/env python3
"""Pinocchio 4.1 floating-base reference data (free-flyer root), not run by CI.

For every case, the URDF is loaded with `pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())`
(a free-flyer `root_joint` between the world and the URDF root link; the root link's inertia,
and that of the links welded to it, is the free-flyer body's) and one `<case>.json` is written
next to this script in the format of `tests/data/dynamics-extra/README.md`, with
`model.floating_base = true` and per sample:

* `q` in ballast's convention: `[x, y, z, qx, qy, qz, qw, joint angles...]` (continuous
  joints as one angle); `q_pinocchio` Pinocchio's (continuous joints as (cos, sin));
* `qd`, `qdd`, `tau_random` of length nv = 6 + joints (base linear, base angular, body frame);
* `tau` (rnea), `M` (crba, symmetrised), `g`, `nle`, `C` (computeCoriolisMatrix), `qdd_fd`
  (aba), `tip_poses`, `joint_frame_poses` (oMi of the URDF's moving joints), `tip_jacobians`
  (getFrameJacobian, LOCAL_WORLD_ALIGNED);
* `integrate`: `{v, dt, q}` with `q = pin.integrate(q, v dt)` (joint part as angles
  `q + v dt`, checked here against Pinocchio's modulo 2 pi);
* `difference`: `{q1, v}` with `v = pin.difference(q, q1)` (joint part `q1 - q`, checked
  here against Pinocchio's modulo 2 pi).

URDFs: the shared ones are read from `tests/data/dynamics/`, example-robot-data 6.0's are
copied here. Run with the project venv:

    /work/venv/bin/python tests/data/dynamics-floating/generate.py
"""
import json
import math
import os
import shutil
import sys

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
SHARED = os.path.join(HERE, "..", "dynamics")
sys.path.insert(0, os.path.join(HERE, "..", "dynamics-extra"))
from generate import ERD, urdf_info, pose  # noqa: E402  (same helpers as the fixed-base set)

N_SAMPLES = 4

# (case, source: ("shared", file) or ("erd", path under robots/), urdf file here, options)
CASES = [
    ("panda_floating", ("shared", "panda.urdf"), None, {}),
    ("panda_arm_floating", ("shared", "panda.urdf"), None,
     {"lock": ["panda_finger_joint1", "panda_finger_joint2"]}),
    ("ur5_floating", ("shared", "ur5_robot.urdf"), None, {}),
    ("double_pendulum_floating", ("shared", "double_pendulum.urdf"), None, {}),
    ("so100_floating", ("shared", "so100.urdf"), None, {}),
    ("solo12", ("erd", "solo_description/robots/solo12.urdf"), "solo12.urdf", {}),
    ("anymal_c", ("erd", "anymal_c_simple_description/urdf/anymal.urdf"), "anymal_c.urdf", {}),
    ("talos_reduced", ("erd", "talos_data/robots/talos_reduced.urdf"), "talos_reduced.urdf", {}),
    ("g1_29dof", ("erd", "g1_description/urdf/g1_29dof_rev_1_0.urdf"), "g1_29dof.urdf", {}),
    ("hextilt_flying_arm_5", ("erd", "hextilt_description/urdf/hextilt_flying_arm_5.urdf"),
     "hextilt_flying_arm_5.urdf", {}),
    ("iris", ("erd", "iris_description/robots/iris.urdf"), "iris.urdf", {}),
    ("human_floating", ("extra", "human.urdf"), None, {}),
]


def to_pin_q(model, q):
    """ballast q (base 7 + angles) -> Pinocchio q (continuous joints: (cos, sin))."""
    qp = pin.neutral(model)
    qp[:7] = q[:7]
    for j in model.joints[2:]:
        th = q[j.idx_v + 1]  # ballast's q index of this joint = 7 + (idx_v - 6)
        if j.nq == 2:
            qp[j.idx_q], qp[j.idx_q + 1] = math.cos(th), math.sin(th)
        else:
            qp[j.idx_q] = th
    return qp


def from_pin_q(model, qp):
    q = np.zeros(model.nv + 1)
    q[:7] = qp[:7]
    for j in model.joints[2:]:
        q[j.idx_v + 1] = (math.atan2(qp[j.idx_q + 1], qp[j.idx_q]) if j.nq == 2
                          else qp[j.idx_q])
    return q


def wrap(x):
    return (x + math.pi) % (2 * math.pi) - math.pi


def random_base(rng):
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    return np.concatenate([rng.uniform(-1, 1, 3), quat])


def generate(case, src, urdf_file, opts, seed):
    kind, rel = src
    if kind == "shared":
        path, urdf_file = os.path.join(SHARED, rel), "../dynamics/" + rel
        source = "tests/data/dynamics/%s (the shared reference URDF)" % rel
    elif kind == "extra":
        path, urdf_file = os.path.join(HERE, "..", "dynamics-extra", rel), "../dynamics-extra/" + rel
        source = "tests/data/dynamics-extra/%s (example-robot-data 6.0.0)" % rel
    else:
        path = os.path.join(HERE, urdf_file)
        shutil.copyfile(os.path.join(ERD, rel), path)
        source = "example-robot-data 6.0.0: robots/%s" % rel
    info = urdf_info(path)
    full = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    assert full.names[1] == "root_joint" and full.joints[1].shortname() == "JointModelFreeFlyer"
    locked = opts.get("lock", [])
    if locked:
        model = pin.buildReducedModel(full, [full.getJointId(n) for n in locked], pin.neutral(full))
    else:
        model = full
    data = model.createData()
    rng = np.random.default_rng(seed)
    nv = model.nv
    joints = []
    for i in range(2, model.njoints):
        jm = model.joints[i]
        name = model.names[i]
        u = info["joints"][name]
        joints.append({
            "index": jm.idx_v - 6, "name": name, "pinocchio_type": jm.shortname(),
            "kind": u["type"], "idx_q": jm.idx_q, "nq": jm.nq, "idx_v": jm.idx_v,
            "lower": u["lower"], "upper": u["upper"], "damping": u["damping"],
            "friction": u["friction"], "mimic_in_urdf": u["mimic"],
        })
    lo, hi = np.zeros(nv - 6), np.zeros(nv - 6)
    for j in joints:
        a, b = j["lower"], j["upper"]
        if j["kind"] == "continuous" or not (a < b) or not (b - a < 100):
            a, b = -math.pi, math.pi
        lo[j["index"]], hi[j["index"]] = a, b
    # tips: every leaf link (max 6), also those on the base
    tips = [l for l in info["leaves"] if model.existBodyName(l)][:6]
    samples = []
    worst = {k: 0.0 for k in ("rnea_vs_M_qdd_plus_nle", "nle_vs_C_qd_plus_g",
                               "aba_of_rnea_vs_qdd", "integrate_difference_roundtrip")}
    for _ in range(N_SAMPLES):
        q = np.concatenate([random_base(rng), rng.uniform(lo, hi)])
        qd = rng.uniform(-2, 2, nv)
        qdd = rng.uniform(-2, 2, nv)
        tr = rng.uniform(-2, 2, nv)
        qp = to_pin_q(model, q)
        tau = pin.rnea(model, data, qp, qd, qdd).copy()
        M = pin.crba(model, data, qp).copy()
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(model, data, qp).copy()
        nle = pin.nonLinearEffects(model, data, qp, qd).copy()
        C = pin.computeCoriolisMatrix(model, data, qp, qd).copy()
        fd = pin.aba(model, data, qp, qd, tr).copy()
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        tp = {t: pose(data.oMf[model.getFrameId(t, pin.BODY)]) for t in tips}
        jp = {model.names[i]: pose(data.oMi[i]) for i in range(2, model.njoints)}
        pin.computeJointJacobians(model, data, qp)
        jac = {t: pin.getFrameJacobian(model, data, model.getFrameId(t, pin.BODY),
                                       pin.LOCAL_WORLD_ALIGNED).tolist() for t in tips}
        # configuration-space operations
        v = rng.uniform(-2, 2, nv)
        dt = 0.37
        qi_p = pin.integrate(model, qp, v * dt)
        qi = np.concatenate([qi_p[:7], q[7:] + v[6:] * dt])
        assert np.abs(np.vectorize(wrap)(from_pin_q(model, qi_p)[7:] - qi[7:])).max() < 1e-12
        q1 = np.concatenate([random_base(rng), rng.uniform(lo, hi)])
        dv_p = pin.difference(model, qp, to_pin_q(model, q1))
        dv = np.concatenate([dv_p[:6], q1[7:] - q[7:]])
        assert np.abs(np.vectorize(wrap)(dv_p[6:] - dv[6:])).max() < 1e-12
        back = pin.integrate(model, qp, dv_p)
        w = worst
        w["integrate_difference_roundtrip"] = max(w["integrate_difference_roundtrip"],
                                                  abs(pin.difference(model, back, to_pin_q(model, q1))).max())
        w["rnea_vs_M_qdd_plus_nle"] = max(w["rnea_vs_M_qdd_plus_nle"], abs(M @ qdd + nle - tau).max())
        w["nle_vs_C_qd_plus_g"] = max(w["nle_vs_C_qd_plus_g"], abs(C @ qd + g - nle).max())
        w["aba_of_rnea_vs_qdd"] = max(w["aba_of_rnea_vs_qdd"],
                                      abs(pin.aba(model, data, qp, qd, tau) - qdd).max())
        samples.append({
            "q": q.tolist(), "q_pinocchio": qp.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(),
            "tau": tau.tolist(), "M": M.tolist(), "g": g.tolist(), "nle": nle.tolist(),
            "C": C.tolist(), "tau_random": tr.tolist(), "qdd_fd": fd.tolist(),
            "tip_poses": tp, "joint_frame_poses": jp, "tip_jacobians": jac,
            "integrate": {"v": v.tolist(), "dt": dt, "q": qi.tolist()},
            "difference": {"q1": q1.tolist(), "v": dv.tolist()},
        })
    out = {
        "format": "rbd-reference-dynamics/1",
        "robot": case,
        "urdf_robot_name": info["urdf_robot_name"],
        "urdf_file": urdf_file,
        "source": source,
        "variant": "floating base (free-flyer)" + (", joints %s locked at 0" % locked if locked else ""),
        "note": "Generated by tests/data/dynamics-floating/generate.py with "
                "pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer()). q = [x, y, z, qx, qy, "
                "qz, qw, joint angles]; v = [base linear, base angular (body frame), joint rates]. "
                "Continuous joints: q is the angle; q_pinocchio holds (cos q, sin q).",
        "base": "floating (free-flyer root_joint; root link inertia on it)",
        "gravity": model.gravity.linear.tolist(),
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "seed": seed,
        "sampling": {"base position": "uniform [-1, 1]", "base quaternion": "normalised Gaussian",
                     "q joints": "uniform within limits (continuous/degenerate: [-pi, pi])",
                     "qd, qdd, tau_random, integrate.v": "uniform [-2, 2]"},
        "model": {
            "floating_base": True,
            "nq": model.nq, "nq_ballast": nv + 1, "nv": nv, "joints": joints,
            "locked_joints": [{"joint": n, "value": 0.0} for n in locked],
            "urdf_root_link": info["root"][0],
            "base_mass": model.inertias[1].mass,
            "total_mass": float(sum(model.inertias[i].mass for i in range(1, model.njoints))),
            "tip_frames": tips,
        },
        "self_check_worst": worst,
        "samples": samples,
    }
    with open(os.path.join(HERE, case + ".json"), "w") as f:
        json.dump(out, f, indent=None, separators=(",", ":"), allow_nan=False)
        f.write("\n")
    print("%-26s nq=%3d nv=%3d base %.3f kg tips=%d worst=%s" % (
        case, model.nq, nv, model.inertias[1].mass, len(tips),
        {k: "%.1e" % v for k, v in worst.items()}))


def main():
    for k, (case, src, urdf, opts) in enumerate(CASES):
        generate(case, src, urdf, opts, 7000 + k)


if __name__ == "__main__":
    main()
