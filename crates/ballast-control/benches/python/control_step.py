"""Python peer of crates/ballast-control/benches/control_step.rs: the same control step
(Pinocchio for M, C, g; scipy for CARE / expm / Lyapunov) along the same recorded trajectories
(CSV written by the Rust bench). Usage: python ctl-bench.py <models dir> <traj dir>."""
import sys, time
import numpy as np
import scipy.linalg as sla
import pinocchio as pin

models, traj = sys.argv[1], sys.argv[2]

def load(path, lock=()):
    model = pin.buildModelFromUrdf(path)
    if lock:
        ids = [model.getJointId(n) for n in lock]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    return model, model.createData()

def sdc(model, data, x, damping):
    nv = model.nv
    q, qd = pin.integrate(model, pin.neutral(model), x[:nv]), x[nv:]
    M = pin.crba(model, data, q); M = np.triu(M) + np.triu(M, 1).T
    Minv = np.linalg.inv(M)
    C = pin.computeCoriolisMatrix(model, data, q, qd)
    A = np.zeros((2 * nv, 2 * nv)); A[:nv, nv:] = np.eye(nv)
    A[nv:, nv:] = -Minv @ (C + np.diag(damping))
    B = np.zeros((2 * nv, nv)); B[nv:, :] = Minv
    return A, B

def sdre_step(model, data, x, x_des, Q, R, damping):
    A, B = sdc(model, data, x, damping)
    P = sla.solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P)
    g = pin.computeGeneralizedGravity(model, data, pin.integrate(model, pin.neutral(model), x[:model.nv]))
    return -K @ (x - x_des) + g, P

def sddre_step(model, data, x, x_des, Q, R, F, tau, damping):
    # Stable closed form: K = P + e^{Acl' tau} D0 (I + G D0)^-1 e^{Acl tau},
    # D0 = F - P, G = int_0^tau e^{Acl s} S e^{Acl' s} ds (Lyapunov), S = B R^-1 B'.
    A, B = sdc(model, data, x, damping)
    P = sla.solve_continuous_are(A, B, Q, R)
    S = B @ np.linalg.solve(R, B.T)
    Acl = A - S @ P
    E = sla.expm(Acl * tau)
    G = sla.solve_continuous_lyapunov(Acl, E @ S @ E.T - S)
    D0 = F - P
    Kt = P + E.T @ D0 @ np.linalg.solve(np.eye(len(x)) + G @ D0, E)
    L = np.linalg.solve(R, B.T @ Kt)
    g = pin.computeGeneralizedGravity(model, data, pin.integrate(model, pin.neutral(model), x[:model.nv]))
    return -L @ (x - x_des) + g

def zoh(A, B, ts):
    n, m = B.shape
    blk = np.zeros((n + m, n + m)); blk[:n, :n] = A; blk[:n, n:] = B
    E = sla.expm(blk * ts)
    return E[:n, :n], E[:n, n:]

def dsdre_step(A, B, Q, R, F, ts, steps, x):
    Ad, Bd = zoh(A, B, ts)
    K = F.copy(); L = None
    for _ in range(steps):
        X = Bd.T @ K @ Bd + R
        L = np.linalg.solve(X, Bd.T @ K @ Ad)
        K = Ad.T @ K @ Ad + Q - (Ad.T @ K @ Bd) @ L
    return -L @ x

def timeit(fn, states, reps=3):
    best = None
    for _ in range(reps):
        t0 = time.perf_counter()
        for row in states:
            fn(row)
        dt = (time.perf_counter() - t0) / len(states)
        best = dt if best is None else min(best, dt)
    return best

# paper arm, SDDRE
arm, arm_d = load(f"{models}/paper_arm.urdf")
X = np.loadtxt(f"{traj}/ctl_traj_paper_arm.csv", delimiter=",")[::10]  # every 10 ms (1000 states)
x_des = np.array([0.6747, -0.9529, 0.4510, 0, 0, 0.0])
Q = np.diag([1, 1, 1, .5, .5, 0.5]); R = 0.1 * np.eye(3); F = 2 * Q
damp = np.array(arm.damping)
t_arm = timeit(lambda r: sddre_step(arm, arm_d, r[1:], x_des, Q, R, F, max(10.0 - r[0], 0.0), damp), X)

# Panda, SDRE
panda, panda_d = load(f"{models}/panda.urdf", lock=("panda_finger_joint1", "panda_finger_joint2"))
assert panda.nv == 7, panda.nv
X = np.loadtxt(f"{traj}/ctl_traj_panda.csv", delimiter=",")[::5]  # 1000 states
q0 = np.array([0, -np.pi / 4, 0, -3 * np.pi / 4, 0, np.pi / 2, np.pi / 4])
xd = np.concatenate([q0 + np.array([0.5, 0.3, -0.4, 0.5, 0.3, -0.4, 0.5]), np.zeros(7)])
Qp = np.diag([100.0] * 7 + [1.0] * 7); Rp = 0.01 * np.eye(7)
dampp = np.array(panda.damping)
t_panda = timeit(lambda r: sdre_step(panda, panda_d, r[1:], xd, Qp, Rp, dampp), X)

# 12-state chain, discrete sweep N_d = 49
X = np.loadtxt(f"{traj}/ctl_traj_chain12.csv", delimiter=",")
A = np.zeros((12, 12)); A[:6, 6:] = np.eye(6)
B = np.zeros((12, 6)); B[6:, :] = np.eye(6)
Qc = np.eye(12); Rc = np.eye(6); Fc = 10 * Qc
t_sweep = timeit(lambda r: dsdre_step(A, B, Qc, Rc, Fc, 10.0 / 48, 48, r[1:]), X)

print(f"python sddre_paper_arm      {t_arm * 1e6:9.1f} us")
print(f"python sdre_panda           {t_panda * 1e6:9.1f} us")
print(f"python dsdre_sweep_12_nd49  {t_sweep * 1e6:9.1f} us")
