#!/usr/bin/env python3
"""Pinocchio 4.1 reference data for URDFs of example-robot-data 6.0 (not run by CI).

Writes, next to this script, one `<robot>.json` per case in the format of
`tests/data/dynamics/README.md` ("rbd-reference-dynamics/1"), plus two optional keys per
sample (see README.md here): `tip_jacobians` (6 x nv, LOCAL_WORLD_ALIGNED, rows
[linear; angular]) and, for chain cases, `model.chain` = {"base", "tip"}. The URDFs are copied
from the example-robot-data installation (or, for the synthetic `traps` case, written by
this script from z1.urdf). Run with the venv that has `pin` and `example-robot-data`:

    /work/venv-dyn/bin/python tests/data/dynamics-extra/generate.py
    /work/venv-dyn/bin/python tests/data/dynamics-extra/generate.py --sweep [--mimic]  # all URDFs
    /work/venv-dyn/bin/python tests/data/dynamics-extra/generate.py --clean   # remove them
"""
import glob
import json
import math
import os
import re
import shutil
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ERD = None
for base in (pin.__file__.split("/lib")[0],):
    for root, dirs, _ in os.walk(base):
        if root.endswith("example-robot-data/robots"):
            ERD = root
            break
        if ERD:
            break
assert ERD, "example-robot-data not found"
N_SAMPLES = 4

# (case name, source path under robots/ or None, output urdf file, options)
CASES = [
    ("z1", "z1_description/urdf/z1.urdf", "z1.urdf", {}),
    ("talos_left_arm", "talos_data/robots/talos_left_arm.urdf", "talos_left_arm.urdf", {}),
    ("kinova", "kinova_description/robots/kinova.urdf", "kinova.urdf", {}),
    ("ur3", "ur_description/urdf/ur3_robot.urdf", "ur3_robot.urdf", {}),
    ("ur10", "ur_description/urdf/ur10_robot.urdf", "ur10_robot.urdf", {}),
    ("so101", "so_arm_description/urdf/so101.urdf", "so101.urdf", {}),
    ("twodofs", "asr_twodof_description/urdf/TwoDofs.urdf", "TwoDofs.urdf", {}),
    ("double_pendulum_continuous",
     "double_pendulum_description/urdf/double_pendulum_continuous.urdf",
     "double_pendulum_continuous.urdf", {}),
    ("double_pendulum_simple", "double_pendulum_description/urdf/double_pendulum_simple.urdf",
     "double_pendulum_simple.urdf", {}),
    ("allegro_right_hand", "allegro_hand_description/urdf/allegro_right_hand.urdf",
     "allegro_right_hand.urdf", {}),
    ("baxter", "baxter_description/urdf/baxter.urdf", "baxter.urdf", {}),
    ("baxter_left_arm_chain", None, "baxter.urdf",
     {"chain": ("base", "left_wrist")}),
    ("tiago_no_hand", "tiago_description/robots/tiago_no_hand.urdf", "tiago_no_hand.urdf", {}),
    ("tiago_no_hand_arm_chain", None, "tiago_no_hand.urdf",
     {"chain": ("base_footprint", "arm_7_link")}),
    ("xarm7", "xarm_description/urdf/xarm7.urdf", "xarm7.urdf", {}),
    ("borinot_flying_arm_2", "borinot_description/urdf/borinot_flying_arm_2.urdf",
     "borinot_flying_arm_2.urdf", {}),
    ("finger_edu", "finger_edu_description/robots/finger_edu.urdf", "finger_edu.urdf", {}),
    ("icub_reduced", "icub_description/robots/icub_reduced.urdf", "icub_reduced.urdf", {}),
    ("romeo_laas_small", "romeo_description/urdf/romeo_laas_small.urdf",
     "romeo_laas_small.urdf",
     {"expected_error": {
         "variant": "InvalidInertia", "link": "LHipPitch_link",
         "why": "indefinite inertia tensors on moving links (e.g. LHipPitch_link, eigenvalues "
                "-0.0027 ..); Pinocchio does not check, ballast-dynamics rejects them (issue 2)"}}),
    ("pr2", "pr2_description/urdf/pr2.urdf", "pr2.urdf", {}),
    ("human", "human_description/robots/human.urdf", "human.urdf", {}),
    ("traps", None, "traps.urdf", {"synthetic": True}),
    ("z1_floating_chain", None, "z1_floating.urdf",
     {"synthetic_floating": True, "chain": ("link00", "gripperMover")}),
    ("panda_mimic", "panda_description/urdf/panda.urdf", "panda.urdf", {"mimic": True}),
    ("baxter_mimic", None, "baxter.urdf", {"mimic": True}),
    ("pr2_mimic", None, "pr2.urdf", {"mimic": True}),
    ("tiago_pro_mimic", "tiago_pro_description/robots/tiago_pro.urdf", "tiago_pro.urdf",
     {"mimic": True}),
]


def fnum(x):
    return float(x)


def make_traps():
    """z1 with traps: non-unit axes, rotated inertia frames, a link without <inertial>,
    <gazebo>/<transmission> tags, package:// meshes, a dummy world link."""
    src = open(os.path.join(HERE, "z1.urdf")).read()
    s = src
    # non-unit axes (Pinocchio normalises; so do we)
    s = s.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 2.5"/>', 1)
    s = re.sub(r'(<joint name="joint2".*?<axis xyz=")[^"]*(")', r'\g<1>0 -0.3 0\g<2>', s,
               count=1, flags=re.S)
    # rotated inertia frames (a different rpy on every inertial origin)
    rpys = iter(["0.3 -0.2 0.7", "-1.1 0.4 2.0", "0.5 0.5 -0.5", "2.9 -1.3 0.1",
                 "0 0.8 0", "-0.4 0 1.2", "1.0 1.0 1.0", "0.2 -0.9 -2.2"] + ["0.1 0.2 0.3"] * 20)
    s = re.sub(r'(<inertial>\s*<origin rpy=")0 0 0(")', lambda m: m.group(1) + next(rpys)
               + m.group(2), s)
    # a skewed axis (unaligned, not unit) on joint 4; joint 6 continuous
    s = re.sub(r'(<joint name="joint4".*?<axis xyz=")[^"]*(")', r'\g<1>0.2 1 -0.1\g<2>', s,
               count=1, flags=re.S)
    s = s.replace('<joint name="joint6" type="revolute">', '<joint name="joint6" type="continuous">')
    # a dummy world link above the existing root "world"
    s = s.replace('<link name="world"/>', '<link name="dummy_world"/>\n  <link name="world"/>', 1)
    extra = """
  <joint name="world_fixed" type="fixed">
    <parent link="dummy_world"/>
    <child link="world"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.2 -0.3"/>
  </joint>
  <link name="no_inertial_tool"/>
  <joint name="tool_fixed" type="fixed">
    <parent link="link06"/>
    <child link="no_inertial_tool"/>
    <origin xyz="0.05 0 0.02" rpy="0 1.5707963267948966 0"/>
  </joint>
  <transmission name="tr1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint1"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="m1"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
  <gazebo reference="link01"><material>Gazebo/Grey</material><selfCollide>true</selfCollide></gazebo>
  <gazebo><plugin name="p" filename="libgazebo_ros_control.so"><robotNamespace>/z1</robotNamespace></plugin></gazebo>
</robot>"""
    s = s[: s.rindex("</robot>")] + extra
    open(os.path.join(HERE, "traps.urdf"), "w").write(s)


def make_floating():
    """z1 with a floating joint between its `world` root and `link00` (a free-flyer base):
    only the chain link00 -> gripperMover is a fixed-base model."""
    s = open(os.path.join(HERE, "z1.urdf")).read()
    old = '<joint name="base_static_joint" type="fixed">'
    assert old in s
    s = s.replace(old, '<joint name="base_static_joint" type="floating">')
    # Pinocchio 4.1's buildReducedModel fails ("Several frames match") on z1's fixed joint
    # named like its child link; rename the joint
    old = '<joint name="gripperStator" type="fixed">'
    assert old in s
    s = s.replace(old, '<joint name="gripperStator_joint" type="fixed">')
    open(os.path.join(HERE, "z1_floating.urdf"), "w").write(s)


def urdf_info(path):
    root = ET.parse(path).getroot()
    links = root.findall("link")
    joints = root.findall("joint")
    children = {j.find("child").get("link") for j in joints}
    parents = {j.find("parent").get("link") for j in joints}
    info = {
        "urdf_robot_name": root.get("name"),
        "root": [l.get("name") for l in links if l.get("name") not in children],
        "leaves": sorted(l.get("name") for l in links if l.get("name") not in parents),
        "no_inertial": [l.get("name") for l in links if l.find("inertial") is None],
        "rpy_joint": [],
        "rpy_inertial": [],
        "axes": [],
        "types": {},
        "joints": {},
    }
    for l in links:
        o = l.find("inertial/origin")
        if o is not None and any(abs(float(x)) > 0 for x in (o.get("rpy") or "0 0 0").split()):
            info["rpy_inertial"].append(l.get("name"))
    for j in joints:
        t = j.get("type")
        info["types"][t] = info["types"].get(t, 0) + 1
        o = j.find("origin")
        if o is not None and any(abs(float(x)) > 0 for x in (o.get("rpy") or "0 0 0").split()):
            info["rpy_joint"].append(j.get("name"))
        a = j.find("axis")
        axis = [1.0, 0.0, 0.0] if a is None else [float(x) for x in a.get("xyz").split()]
        if t != "fixed" and sorted(axis) not in ([0.0, 0.0, 1.0],):
            info["axes"].append({"joint": j.get("name"), "axis": axis})
        lim = j.find("limit")
        dyn = j.find("dynamics")
        mim = j.find("mimic")
        info["joints"][j.get("name")] = {
            "type": t,
            "parent": j.find("parent").get("link"),
            "child": j.find("child").get("link"),
            "axis": axis,
            "lower": fnum(lim.get("lower", 0)) if lim is not None else 0.0,
            "upper": fnum(lim.get("upper", 0)) if lim is not None else 0.0,
            "velocity": fnum(lim.get("velocity", 0)) if lim is not None else 0.0,
            "effort": fnum(lim.get("effort", 0)) if lim is not None else 0.0,
            "damping": fnum(dyn.get("damping", 0)) if dyn is not None else 0.0,
            "friction": fnum(dyn.get("friction", 0)) if dyn is not None else 0.0,
            "mimic": None if mim is None else {
                "joint": j.get("name"), "urdf_type": t, "mimics": mim.get("joint"),
                "multiplier": fnum(mim.get("multiplier", 1)), "offset": fnum(mim.get("offset", 0))},
        }
    return info


def pose(M):
    return {"translation": M.translation.tolist(), "rotation": M.rotation.tolist()}


def to_pin_q(model, q):
    """nv-convention angles -> Pinocchio q (continuous joints: (cos, sin))."""
    qp = pin.neutral(model)
    for j in model.joints[1:]:
        if j.nv == 0:
            continue  # coupled mimic joint
        th = q[j.idx_v]
        if j.nq == 2:
            qp[j.idx_q], qp[j.idx_q + 1] = math.cos(th), math.sin(th)
        else:
            qp[j.idx_q] = th
    return qp


def full_q(full, model, coupled, q):
    """Pinocchio q of the uncoupled model from the coordinates q of the mimic model."""
    qf = pin.neutral(full)
    for i in range(1, full.njoints):
        n = full.names[i]
        if n in coupled:
            src, mult, off = coupled[n]
            th = mult * q[model.joints[model.getJointId(src)].idx_v] + off
        else:
            th = q[model.joints[model.getJointId(n)].idx_v]
        j = full.joints[i]
        if j.nq == 2:
            qf[j.idx_q], qf[j.idx_q + 1] = math.cos(th), math.sin(th)
        else:
            qf[j.idx_q] = th
    return qf


def path_joints(info, base, tip):
    """URDF joints on the path base -> tip."""
    by_child = {v["child"]: k for k, v in info["joints"].items()}
    out, l = [], tip
    while l != base:
        jn = by_child[l]
        out.append(jn)
        l = info["joints"][jn]["parent"]
    return set(out)


def generate(case, src, urdf_file, opts, seed):
    path = os.path.join(HERE, urdf_file)
    if src is not None:
        shutil.copyfile(os.path.join(ERD, src), path)
    info = urdf_info(path)
    full = pin.buildModelFromUrdf(path)
    locked = []
    variant = "as parsed"
    chain = opts.get("chain")
    if chain:
        on = path_joints(info, *chain)
        lock_names = [full.names[i] for i in range(1, full.njoints) if full.names[i] not in on]
        # ballast welds the chain's base link to the world: the reduced model is the same
        # only if the base sits at the world origin when the joints above it are at q0
        fd0 = full.createData()
        pin.framesForwardKinematics(full, fd0, pin.neutral(full))
        base_pose = fd0.oMf[full.getFrameId(chain[0], pin.BODY)]
        assert base_pose.isIdentity(1e-15), "chain base must be at the origin at q0"
        locked = [{"joint": n, "value": 0.0} for n in lock_names]
        q0 = pin.neutral(full)  # continuous at angle 0 too
        model = pin.buildReducedModel(full, [full.getJointId(n) for n in lock_names], q0)
        variant = "chain %s -> %s (joints off the path locked at 0)" % chain
    elif opts.get("mimic"):
        # coupled mimic joints (Pinocchio 4: JointModelMimic, nv reduced)
        model = pin.buildModelFromUrdf(path, mimic=True)
        variant = "mimic joints coupled (buildModelFromUrdf(path, mimic=True))"
    else:
        model = full
    data = model.createData()
    coupled = {}  # full-model joint name -> (source joint name, multiplier, offset)
    if opts.get("mimic"):
        for i in range(1, model.njoints):
            if model.joints[i].nv == 0:
                mi = info["joints"][model.names[i]]["mimic"]
                coupled[model.names[i]] = (mi["mimics"], mi["multiplier"], mi["offset"])
        # G = d q_full / d q (constant), for C = G^T C_full(q_full, G qd) G
        G = np.zeros((full.nv, model.nv))
        for i in range(1, full.njoints):
            n = full.names[i]
            src, mult = (coupled[n][0], coupled[n][1]) if n in coupled else (n, 1.0)
            G[full.joints[i].idx_v, model.joints[model.getJointId(src)].idx_v] = mult
        full_data = full.createData()
    rng = np.random.default_rng(seed)
    nv = model.nv
    joints = []
    pin_by_name = {}
    for i in range(1, model.njoints):
        jm = model.joints[i]
        name = model.names[i]
        if jm.nv == 0:
            continue  # a coupled mimic joint is not a coordinate
        u = info["joints"][name]
        kind = u["type"]
        par = model.names[model.parents[i]] if model.parents[i] > 0 else "universe"
        joints.append({
            "index": jm.idx_v, "name": name, "pinocchio_type": jm.shortname(),
            "kind": kind, "urdf_type": kind, "parent_joint": par, "child_link": u["child"],
            "axis_in_urdf": u["axis"], "idx_q": jm.idx_q, "nq": jm.nq, "idx_v": jm.idx_v,
            "nv": jm.nv, "lower": u["lower"], "upper": u["upper"],
            "velocity_limit": u["velocity"], "effort_limit": u["effort"],
            "damping": u["damping"], "friction": u["friction"], "mimic_in_urdf": u["mimic"],
        })
        pin_by_name[name] = jm
    degenerate = []
    lo = np.zeros(nv)
    hi = np.zeros(nv)
    for j in joints:
        a, b = j["lower"], j["upper"]
        if j["kind"] == "continuous" or not (a < b) or not (b - a < 100):
            a, b = -math.pi, math.pi
            if j["kind"] != "continuous":
                degenerate.append(j["name"])
        lo[j["idx_v"]], hi[j["idx_v"]] = a, b
    # tip frames: leaves (max 6) that are not welded to the world, as BODY frames
    tips = []
    for leaf in info["leaves"]:
        fid = model.getFrameId(leaf, pin.BODY) if model.existBodyName(leaf) else None
        if fid is None or fid >= model.nframes:
            continue
        if model.frames[fid].parentJoint == 0:
            continue
        tips.append(leaf)
    if chain:
        tips = [chain[1]]
    tips = tips[:6]
    samples = []
    worst = {k: 0.0 for k in ("rnea_vs_M_qdd_plus_nle", "nle_vs_C_qd_plus_g", "g_vs_rnea_zero",
                               "aba_of_rnea_vs_qdd", "qdd_fd_vs_solve")}
    worst["M_min_eigenvalue"] = math.inf
    worst["M_condition_number"] = 0.0
    for _ in range(N_SAMPLES):
        q = rng.uniform(lo, hi)
        qd = rng.uniform(-2, 2, nv)
        qdd = rng.uniform(-2, 2, nv)
        tr = rng.uniform(-2, 2, nv)
        qp = to_pin_q(model, q)
        tau = pin.rnea(model, data, qp, qd, qdd).copy()
        M = pin.crba(model, data, qp).copy()
        M = np.triu(M) + np.triu(M, 1).T
        g = pin.computeGeneralizedGravity(model, data, qp).copy()
        nle = pin.nonLinearEffects(model, data, qp, qd).copy()
        if coupled:
            # Pinocchio 4.1's computeCoriolisMatrix on a mimic model violates C qd = nle - g
            # (by ~1e-2 on the Panda) and aba does not support mimic joints: use the
            # reduction of the full model, C = G^T C_full G, and M^-1 (tau - nle)
            qf = full_q(full, model, coupled, q)
            C = G.T @ pin.computeCoriolisMatrix(full, full_data, qf, G @ qd) @ G
            fd = np.linalg.solve(M, tr - nle)
            Mf = pin.crba(full, full_data, qf)
            Mf = np.triu(Mf) + np.triu(Mf, 1).T
            worst["reduction_residual_M"] = max(worst.get("reduction_residual_M", 0.0),
                                            abs(G.T @ Mf @ G - M).max())
            worst["reduction_residual_rnea"] = max(worst.get("reduction_residual_rnea", 0.0), abs(
                G.T @ pin.rnea(full, full_data, qf, G @ qd, G @ qdd) - tau).max())
        else:
            C = pin.computeCoriolisMatrix(model, data, qp, qd).copy()
            fd = pin.aba(model, data, qp, qd, tr).copy()
        pin.forwardKinematics(model, data, qp)
        pin.updateFramePlacements(model, data)
        tp = {t: pose(data.oMf[model.getFrameId(t, pin.BODY)]) for t in tips}
        jp = {model.names[i]: pose(data.oMi[i]) for i in range(1, model.njoints)}
        pin.computeJointJacobians(model, data, qp)
        jac = {t: pin.getFrameJacobian(model, data, model.getFrameId(t, pin.BODY),
                                       pin.LOCAL_WORLD_ALIGNED).tolist() for t in tips}
        w = worst
        w["rnea_vs_M_qdd_plus_nle"] = max(w["rnea_vs_M_qdd_plus_nle"], abs(M @ qdd + nle - tau).max())
        w["nle_vs_C_qd_plus_g"] = max(w["nle_vs_C_qd_plus_g"], abs(C @ qd + g - nle).max())
        w["g_vs_rnea_zero"] = max(w["g_vs_rnea_zero"],
                                  abs(pin.rnea(model, data, qp, np.zeros(nv), np.zeros(nv)) - g).max())
        ev = np.linalg.eigvalsh(M)
        singular = not (ev[0] > 1e-12 * max(1.0, ev[-1]))
        if singular:
            # a moving subtree without mass: M is singular, ABA divides by ~0; the sample
            # records qdd_fd = null and a correct loader reports SingularMassMatrix
            fd = None
            w["M_singular"] = True
        else:
            w["qdd_fd_vs_solve"] = max(w["qdd_fd_vs_solve"],
                                       abs(np.linalg.solve(M, tr - nle) - fd).max())
            qdd_back = (np.linalg.solve(M, tau - nle) if coupled
                        else pin.aba(model, data, qp, qd, tau))
            w["aba_of_rnea_vs_qdd"] = max(w["aba_of_rnea_vs_qdd"], abs(qdd_back - qdd).max())
        w["M_min_eigenvalue"] = min(w["M_min_eigenvalue"], float(ev[0]))
        w["M_condition_number"] = max(w["M_condition_number"],
                                      float(ev[-1] / ev[0]) if ev[0] > 0 else math.inf)
        samples.append({
            "q": q.tolist(), "q_pinocchio": qp.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(),
            "tau": tau.tolist(), "M": M.tolist(), "g": g.tolist(), "nle": nle.tolist(),
            "C": C.tolist(), "tau_random": tr.tolist(), "qdd_fd": None if fd is None else fd.tolist(),
            "tip_poses": tp, "joint_frame_poses": jp, "tip_jacobians": jac,
        })
    if math.isinf(worst["M_condition_number"]):
        worst["M_condition_number"] = None  # singular M (JSON has no infinity)
    # fixed joints merged (Pinocchio FIXED_JOINT frames) and branch points
    fixed = []
    for f in model.frames:
        if f.type == pin.FIXED_JOINT:
            u = info["joints"].get(f.name)
            if u is None:
                continue
            fixed.append({"name": f.name, "urdf_type": u["type"], "parent_link": u["parent"],
                          "child_link": u["child"],
                          "merged_into_joint": model.names[f.parentJoint] if f.parentJoint > 0
                          else "universe",
                          "locked": f.name in {l["joint"] for l in locked}})
    kids = {}
    for i in range(1, model.njoints):
        kids.setdefault(model.names[model.parents[i]] if model.parents[i] > 0 else "universe",
                        []).append(model.names[i])
    branch = {k: v for k, v in kids.items() if len(v) > 1}
    mimics = [dict(u["mimic"], treated_as=(
        "fixed joint (the mimic tag has no effect)" if u["type"] == "fixed" else
        "coupled: q = multiplier q_mimicked + offset (buildModelFromUrdf mimic=True)"
        if opts.get("mimic") else "independent joint (buildModelFromUrdf mimic=False)"))
              for u in info["joints"].values() if u["mimic"] and not any(
                  l["joint"] == u["mimic"]["joint"] for l in locked)]
    mm = [model.inertias[i].mass for i in range(1, model.njoints)]
    out = {
        "format": "rbd-reference-dynamics/1",
        "robot": case,
        "urdf_robot_name": info["urdf_robot_name"],
        "urdf_file": urdf_file,
        "source": ("synthetic, written by generate.py from z1.urdf" if src is None and
                   (opts.get("synthetic") or opts.get("synthetic_floating")) else "example-robot-data 6.0.0: robots/%s" % (
                       src or next(c[1] for c in CASES if c[2] == urdf_file and c[1]))),
        "variant": variant,
        "note": "Generated by tests/data/dynamics-extra/generate.py. Continuous joints: q is the "
                "angle (nv convention); q_pinocchio holds (cos q, sin q).",
        "base": "fixed (URDF root link welded to the world frame, no free-flyer)",
        "gravity": model.gravity.linear.tolist(),
        "units": "SI: m, kg, s, rad; revolute/continuous torques in N m, prismatic forces in N",
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "seed": seed,
        "sampling": {"q": "uniform within [lower, upper] of each joint; continuous joints and "
                          "joints whose URDF limits are degenerate (lower >= upper) or wider "
                          "than 100 uniform in [-pi, pi]",
                     "qd": "uniform [-2, 2]", "qdd": "uniform [-2, 2]",
                     "tau_random": "uniform [-2, 2]",
                     "joints_sampled_in_minus_pi_pi_due_to_degenerate_limits": degenerate},
        "model": {
            "nq": model.nq, "nv": nv, "n_moving_joints": model.njoints - 1,
            "joints": joints,
            "fixed_joints_merged": fixed,
            "locked_joints": locked,
            "mimic_joints": mimics,
            "has_prismatic": any(j["kind"] == "prismatic" for j in joints),
            "has_continuous": any(j["kind"] == "continuous" for j in joints),
            "has_mimic": any(u["mimic"] for u in info["joints"].values()),
            "is_branching": bool(branch),
            "joint_tree_branch_points": branch,
            "urdf_root_link": info["root"][0],
            "urdf_leaf_links": info["leaves"],
            "urdf_links_without_inertial": info["no_inertial"],
            "urdf_joints_with_rpy_origin": info["rpy_joint"],
            "urdf_links_with_rpy_inertial_origin": info["rpy_inertial"],
            "urdf_non_axis_aligned_or_negative_axes": info["axes"],
            "urdf_joint_type_counts": info["types"],
            "moving_mass": float(sum(mm)),
            "tip_frames": tips,
        },
        "self_check_worst": worst,
        "samples": samples,
    }
    if opts.get("mimic"):
        out["model"]["enforce_mimic"] = True
        out["note"] += (" Mimic joints coupled: C = G^T C_full(q_full, G qd) G and qdd_fd = "
                        "M^-1 (tau_random - nle) (Pinocchio 4.1's computeCoriolisMatrix is not "
                        "Christoffel-consistent on mimic models and its aba does not support "
                        "them); the other quantities are Pinocchio's on the mimic model.")
    if opts.get("expected_error"):
        out["expected_error"] = opts["expected_error"]
    if chain:
        out["model"]["chain"] = {"base": chain[0], "tip": chain[1]}
    with open(os.path.join(HERE, case + ".json"), "w") as f:
        json.dump(out, f, indent=None, separators=(",", ":"), allow_nan=False)
        f.write("\n")
    print("%-28s nq=%3d nv=%3d tips=%s worst=%s" % (
        case, model.nq, nv, tips, {k: "%.1e" % v if v is not None else None for k, v in worst.items()}))


def sweep():
    """Every distinct URDF of example-robot-data, 2 samples each, as `sweep_*.json` (and
    `sweep_*.urdf`) in this directory (with `--mimic`: mimic joints coupled); `cargo test -p ballast-dynamics --test reference
    extra_robots` then checks them all; `--clean` removes them. Not committed."""
    global N_SAMPLES
    N_SAMPLES = 2
    done = set()
    for k, f in enumerate(sorted(glob.glob(ERD + "/**/*.urdf", recursive=True))):
        rp = os.path.realpath(f)
        if rp in done:
            continue
        done.add(rp)
        src = os.path.relpath(f, ERD)
        mimic = "--mimic" in sys.argv
        name = ("sweep_mimic_" if mimic else "sweep_") + src.replace("/", "_").replace(".urdf", "")
        try:
            generate(name, src, name + ".urdf", {"mimic": mimic}, 5000 + k)
        except Exception as e:  # empty file, no moving joint, ...
            print("SKIP", src, str(e)[:100])
            for ext in (".urdf", ".json"):
                if os.path.exists(os.path.join(HERE, name + ext)):
                    os.remove(os.path.join(HERE, name + ext))


def main():
    if "--clean" in sys.argv:
        for f in glob.glob(os.path.join(HERE, "sweep_*")):
            os.remove(f)
        return
    if "--sweep" in sys.argv:
        sweep()
        return
    for k, (case, src, urdf, opts) in enumerate(CASES):
        if opts.get("synthetic"):
            make_traps()
        if opts.get("synthetic_floating"):
            make_floating()
        generate(case, src, urdf, opts, 2000 + k)


if __name__ == "__main__":
    main()
