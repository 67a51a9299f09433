"""Python peer of `ballast run scenarios/paper-arm.toml`: the paper arm (models/paper_arm.urdf)
under the finite-horizon SDDRE with gravity compensation, Pinocchio dynamics, scipy Riccati.

Same simulation as Ballast: x = [q; qd], SDC A = [[0, I], [0, -M^-1 (C + D)]], B = [[0], [M^-1]],
u = -R^-1 B^T K(x, t) (x - x_des) + g(q), K from the closed form for frozen A, B at time-to-go
tau = tf - t (K = K_ss + e^{Acl^T tau} X0 (I + G X0)^-1 e^{Acl tau}, X0 = F - K_ss,
Acl G + G Acl^T = e^{Acl tau} S e^{Acl^T tau} - S), control held over 5 ms, RK4 at 1 ms,
true dynamics qdd = aba(q, qd, tau - D qd). Prints the final tip error and the wall time.

Usage: python3 sim_arm_python.py [models/paper_arm.urdf] [--no-gc]
"""
import sys, time
import numpy as np
import pinocchio as pin
from scipy.linalg import solve_continuous_are, expm, solve_continuous_lyapunov

urdf = next((a for a in sys.argv[1:] if a.endswith(".urdf")), "models/paper_arm.urdf")
gc = "--no-gc" not in sys.argv
model = pin.buildModelFromUrdf(urdf)
data = model.createData()
nv = model.nv
D = np.diag(model.damping)
tip = model.getFrameId("tip")
Q = np.diag([1, 1, 1, 0.5, 0.5, 0.5])
R = 0.1 * np.eye(3)
Rinv = np.linalg.inv(R)
F = 2 * Q
tf, h, Ts = 10.0, 1e-3, 5e-3
x0 = np.array([-1.5708, 0.2419, 2.1235, 0, 0, 0.0])
xd = np.array([0.6747, -0.9529, 0.4510, 0, 0, 0.0])


def cfg(q):
    """Angles to Pinocchio's configuration ([cos, sin] for continuous joints)."""
    out = []
    for j, jm in enumerate(model.joints[1:]):
        out += [np.cos(q[j]), np.sin(q[j])] if jm.nq == 2 else [q[j]]
    return np.array(out)


def control(t, x):
    q, v = cfg(x[:nv]), x[nv:]
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    Minv = np.linalg.inv(M)
    C = pin.computeCoriolisMatrix(model, data, q, v)
    A = np.zeros((2 * nv, 2 * nv))
    A[:nv, nv:] = np.eye(nv)
    A[nv:, nv:] = -Minv @ (C + D)
    B = np.vstack([np.zeros((nv, nv)), Minv])
    Kss = solve_continuous_are(A, B, Q, R)
    S = B @ Rinv @ B.T
    Acl = A - S @ Kss
    tau = max(tf - t, 0.0)
    E = expm(Acl * tau)
    G = solve_continuous_lyapunov(Acl, E @ S @ E.T - S)
    X0 = F - Kss
    K = Kss + E.T @ X0 @ np.linalg.solve(np.eye(2 * nv) + G @ X0, E)
    u = -Rinv @ B.T @ K @ (x - xd)
    if gc:
        u = u + pin.computeGeneralizedGravity(model, data, q)
    return u


def f(x, u):
    q, v = cfg(x[:nv]), x[nv:]
    a = pin.aba(model, data, q, v, u - D @ v)
    return np.concatenate([v, a])


t0 = time.perf_counter()
x = x0.copy()
t = 0.0
per = round(Ts / h)
n = round(tf / h)
for k in range(n):
    if k % per == 0:
        u = control(t, x)
    k1 = f(x, u); k2 = f(x + 0.5 * h * k1, u); k3 = f(x + 0.5 * h * k2, u); k4 = f(x + h * k3, u)
    x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    t += h
wall = time.perf_counter() - t0


def tipp(q):
    pin.framesForwardKinematics(model, data, cfg(q))
    return data.oMf[tip].translation.copy()


err = np.linalg.norm(tipp(x[:nv]) - tipp(xd[:nv])) * 1e3
print(f"gc={gc} ee_error_mm={err:.6g} wall_s={wall:.3f} final_torque={control(tf, x)}")
