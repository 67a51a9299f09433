# Run: /path/to/venv/bin/python tests/support/gc_offset_ref.py models/z1.urdf  (pin 4.1, control 0.10.2)
# Output pasted into tests/gc_offset_reference.rs.
# Independent reference for the steady-state offset of LQR without gravity compensation on the
# Unitree Z1 (models/z1.urdf, jointGripper locked at 0): Pinocchio for M, g and the URDF damping,
# python-control for the CARE gain, scipy for the static equilibrium -K_q e = g(q_des + e).
import numpy as np, pinocchio as pin, control, scipy.optimize as so, sys
urdf = sys.argv[1]
full = pin.buildModelFromUrdf(urdf)
lock = [full.getJointId("jointGripper")]
model = pin.buildReducedModel(full, lock, pin.neutral(full))
data = model.createData()
nv = model.nv
qd = np.array([0.3, 1.5, -1.0, 0.2, 0.1, 0.0])
Qw = np.diag([100.0]*6 + [0.1]*6); Rw = np.eye(6)*1.0
M = pin.crba(model, data, qd); M = np.triu(M) + np.triu(M, 1).T
D = np.diag(model.damping)
Minv = np.linalg.inv(M)
A = np.block([[np.zeros((nv, nv)), np.eye(nv)], [np.zeros((nv, nv)), -Minv @ D]])
B = np.vstack([np.zeros((nv, nv)), Minv])
K, S, E = control.lqr(A, B, Qw, Rw)
Kq = K[:, :nv]
g = lambda q: pin.computeGeneralizedGravity(model, data, q)
e = so.fsolve(lambda e: Kq @ e + g(qd + e), np.zeros(nv), xtol=1e-12)
print("damping", model.damping)
print("g(q_des)", repr(g(qd)))
print("e_ss", repr(e))
print("u_ss", repr(g(qd + e)))
print("fastest pole", max(abs(np.real(E))))
# Discrete LQR (dlqr, Ts = 0.01 s): ZOH of the same (A, B) by scipy, gain by python-control
# `dlqr`; at rest the held input is u = -L_q e, so the equilibrium is again -L_q e = g(q_des + e).
import scipy.signal as ss
Ts = 0.01
Ad, Bd, _, _, _ = ss.cont2discrete((A, B, np.eye(2 * nv), np.zeros((2 * nv, nv))), Ts, method="zoh")
L, _, _ = control.dlqr(Ad, Bd, Qw, Rw)
Lq = L[:, :nv]
ed = so.fsolve(lambda e: Lq @ e + g(qd + e), np.zeros(nv), xtol=1e-12)
print("e_ss dlqr", repr(ed))
