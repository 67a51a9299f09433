# Independent reference for issue 16: the Panda (fingers locked) under GC-SDRE with a payload on
# the last link that the controller does not know.
# Run: /work/venv/bin/python tests/data/truth_payload/generate.py > tests/data/truth_payload/reference.json
# Pinocchio for M(q), g(q) and the URDF damping of the nominal model and of the model with the
# payload appended to the inertia of panda_joint7's body at the frame panda_hand_tcp;
# python-control `lqr` for the SDRE gain of the nominal SDC at rest,
# A(q) = [[0, I], [0, -M(q)^-1 D]], B(q) = [[0], [M(q)^-1]] (C(q, 0) = 0);
# scipy `fsolve` for the rest point e of -K_q(q) e + g_nominal(q) = g_truth(q), q = q_des + e.
import json, sys
import numpy as np, pinocchio as pin, control, scipy.optimize as so

urdf = sys.argv[1] if len(sys.argv) > 1 else "models/panda.urdf"
full = pin.buildModelFromUrdf(urdf)
lock = [full.getJointId("panda_finger_joint1"), full.getJointId("panda_finger_joint2")]
nom = pin.buildReducedModel(full, lock, pin.neutral(full))
tru = pin.buildReducedModel(full, lock, pin.neutral(full))
MASS, COM, IDIAG = 1.5, np.array([0.01, -0.02, 0.05]), np.array([2e-3, 3e-3, 1e-3])
fid = tru.getFrameId("panda_hand_tcp")
fr = tru.frames[fid]
payload = pin.Inertia(MASS, COM, np.diag(IDIAG))
tru.inertias[fr.parentJoint] = tru.inertias[fr.parentJoint] + fr.placement.act(payload)
dn, dt = nom.createData(), tru.createData()
nv = nom.nv
qd = np.array([0.5, -0.4854, -0.4, -1.8562, 0.3, 1.1708, 1.2854])
Qw = np.diag([100.0] * 7 + [1.0] * 7)
Rw = np.diag([0.1] * 7)
D = np.diag(nom.damping)

def gain(q):
    M = pin.crba(nom, dn, q)
    M = np.triu(M) + np.triu(M, 1).T
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((nv, nv)), np.eye(nv)], [np.zeros((nv, nv)), -Minv @ D]])
    B = np.vstack([np.zeros((nv, nv)), Minv])
    K, _, _ = control.lqr(A, B, Qw, Rw)
    return K[:, :nv]

gn = lambda q: pin.computeGeneralizedGravity(nom, dn, q).copy()
gt = lambda q: pin.computeGeneralizedGravity(tru, dt, q).copy()
res = lambda e: -gain(qd + e) @ e + gn(qd + e) - gt(qd + e)
e = so.fsolve(res, np.zeros(nv), xtol=1e-13)
print(json.dumps({
    "source": "tests/data/truth_payload/generate.py (pinocchio %s, python-control %s)" % (pin.__version__, control.__version__),
    "payload": {"mass": MASS, "frame": "panda_hand_tcp", "com": COM.tolist(), "inertia": IDIAG.tolist()},
    "q_des": qd.tolist(),
    "e_ss": e.tolist(),
    "residual": float(np.max(np.abs(res(e)))),
    "g_nominal_at_target": gn(qd).tolist(),
    "g_truth_at_target": gt(qd).tolist(),
}, indent=1))
