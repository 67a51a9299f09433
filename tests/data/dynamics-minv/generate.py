#!/usr/bin/env python3
"""Pinocchio 4.1 references for M(q)^-1 (`pin.computeMinverse`), not run by CI.

For every reference file `<set>/<case>.json` of `tests/data/dynamics/`, `dynamics-extra/` and
`dynamics-floating/` (those without `expected_error`), the Pinocchio model of that file is
rebuilt from its own metadata (URDF, free-flyer, locked joints, coupled mimic joints), checked
against the file's stored `M` at every sample (1e-12 relative: the same model), and one
`<set>/<case>.json` is written here with, per sample of the source file, `Minv`: the full
symmetric M^-1 at that sample's `q_pinocchio` (rows as lists). Plus `paper_arm.json` for
`models/paper_arm.urdf` (fixed base), which has no source file: it carries its own `q` per
sample. (The paper arm on a free-flyer is not a case: its root link is massless and joint 1
turns about the base's z axis through the base origin, so M is singular there.)

`Minv` is `pin.computeMinverse` (its upper triangle, mirrored) where Pinocchio supports the
model; on coupled mimic models (Pinocchio 4.1's computeMinverse, like its aba, does not handle
JointModelMimic) it is `numpy.linalg.inv` of Pinocchio's `crba` on the mimic model, and
`minv_source` says so. Every `Minv` is also checked here: `|Minv M - E|_max <= max(1e-9,
1e-17 cond(M)) max(1, |M|_max) max(1, |Minv|_max)`.

    /work/venv/bin/python tests/data/dynamics-minv/generate.py
"""
import glob
import json
import math
import os

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.dirname(HERE)
ROOT = os.path.dirname(os.path.dirname(DATA))
SETS = ["dynamics", "dynamics-extra", "dynamics-floating"]


def build(path, floating, mimic, locked):
    args = [path]
    if floating:
        args.append(pin.JointModelFreeFlyer())
    full = pin.buildModelFromUrdf(*args, mimic=mimic) if mimic else pin.buildModelFromUrdf(*args)
    if not locked:
        return full
    q0 = pin.neutral(full)
    ids = []
    for l in locked:
        j = full.getJointId(l["joint"])
        jm = full.joints[j]
        if jm.nq == 2:
            q0[jm.idx_q], q0[jm.idx_q + 1] = math.cos(l["value"]), math.sin(l["value"])
        else:
            q0[jm.idx_q] = l["value"]
        ids.append(j)
    return pin.buildReducedModel(full, ids, q0)


def minv_of(model, data, qp, mimic):
    M = pin.crba(model, data, qp)
    M = np.triu(M) + np.triu(M, 1).T
    if mimic:
        return M, np.linalg.inv(M)
    X = pin.computeMinverse(model, data, qp)
    return M, np.triu(X) + np.triu(X, 1).T


def check_inverse(M, X, what):
    cond = np.linalg.cond(M)
    assert cond < 1e10, (what, "M (nearly) singular", cond)
    scale = max(1.0, np.abs(X).max())
    err = np.abs(X @ M - np.eye(len(M))).max()
    assert err <= max(1e-9, 1e-17 * cond) * max(1.0, np.abs(M).max()) * scale, (what, err, cond)


def from_set(set_, file):
    src = json.load(open(os.path.join(DATA, set_, file)))
    if "expected_error" in src:
        return None
    mdl = src["model"]
    path = os.path.join(DATA, set_, src["urdf_file"])
    mimic = bool(mdl.get("enforce_mimic"))
    model = build(path, bool(mdl.get("floating_base")), mimic, mdl["locked_joints"])
    model.gravity.linear = np.array(src["gravity"])
    data = model.createData()
    samples = []
    for k, s in enumerate(src["samples"]):
        qp = np.array(s["q_pinocchio"])
        M, X = minv_of(model, data, qp, mimic)
        Mref = np.array(s["M"])
        assert np.abs(M - Mref).max() <= 1e-12 * max(1.0, np.abs(Mref).max()), (file, k)
        check_inverse(M, X, "%s/%s#%d" % (set_, file, k))
        samples.append({"Minv": X.tolist()})
    return {
        "format": "ballast-minv-reference/1",
        "source": "%s/%s" % (set_, file),
        "pinocchio_version": pin.__version__,
        "minv_source": ("numpy.linalg.inv(pin.crba) on the mimic model" if mimic
                        else "pin.computeMinverse (upper triangle mirrored)"),
        "nv": model.nv,
        "samples": samples,
    }


def paper_arm(floating, seed):
    path = os.path.join(ROOT, "models", "paper_arm.urdf")
    model = build(path, floating, False, [])
    data = model.createData()
    rng = np.random.default_rng(seed)
    samples = []
    for _ in range(8):
        ang = rng.uniform(-math.pi, math.pi, 3)
        if floating:
            x = rng.uniform(-1, 1, 4)
            base = list(rng.uniform(-1, 1, 3)) + list(x / np.linalg.norm(x))
            q = base + list(ang)
        else:
            q = list(ang)
        qp = pin.neutral(model)
        o = 7 if floating else 0
        qp[:o] = q[:o]
        for j in model.joints[(2 if floating else 1):]:
            th = q[o + j.idx_v - (6 if floating else 0)]
            qp[j.idx_q], qp[j.idx_q + 1] = math.cos(th), math.sin(th)
        M, X = minv_of(model, data, qp, False)
        check_inverse(M, X, "paper_arm")
        samples.append({"q": q, "Minv": X.tolist()})
    return {
        "format": "ballast-minv-reference/1",
        "source": None,
        "urdf_file": "models/paper_arm.urdf",
        "floating_base": floating,
        "pinocchio_version": pin.__version__,
        "minv_source": "pin.computeMinverse (upper triangle mirrored)",
        "seed": seed,
        "nv": model.nv,
        "samples": samples,
    }


def main():
    n = 0
    for set_ in SETS:
        os.makedirs(os.path.join(HERE, set_), exist_ok=True)
        for f in sorted(glob.glob(os.path.join(DATA, set_, "*.json"))):
            out = from_set(set_, os.path.basename(f))
            if out is None:
                continue
            with open(os.path.join(HERE, set_, os.path.basename(f)), "w") as fh:
                json.dump(out, fh)
            n += 1
    for name, floating, seed in [("paper_arm", False, 1301)]:
        with open(os.path.join(HERE, name + ".json"), "w") as fh:
            json.dump(paper_arm(floating, seed), fh)
        n += 1
    print("wrote %d files" % n)


if __name__ == "__main__":
    main()
