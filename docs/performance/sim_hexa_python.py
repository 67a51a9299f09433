"""Python peer of the hexacopter run of `ballast repro` (scenarios/paper-hexacopter.toml, rotor
limits "none"): discrete finite-horizon SDRE (N = 48 moves, Ts = 10/48 s) on the hover SDC of
eq. 38/39 (body-force reading u = [F_B; tau_eta]), ZOH by scipy expm, backward sweep from K_N = F
at every sample with the SDC frozen, gravity m g R^T e3 added at the sample, rotor speeds
allocated once per sample (omega^2 = M_X^-1 [F_B; T^T tau_eta], clipped at 0) and held, full
Newton-Euler rigid body integrated by RK4 at 1 ms. numpy + scipy only (no Pinocchio needed).

Usage: python3 sim_hexa_python.py [--no-gc]
"""
import sys, time
import numpy as np
from scipy.linalg import expm

gc = "--no-gc" not in sys.argv
m, I = 1.2, np.array([7e-3, 7.3e-3, 3.3e-3])
L, k, kpsi = 0.2, 2.98e-5, 1.14e-6
alpha = beta = np.pi / 6
Df = np.array([0.25, 0.25, 0.25])
g0 = 9.81
Q = np.diag([0.1] * 3 + [0.01] * 3 + [0.2] * 3 + [0.001] * 3)
R = np.eye(6)
F = 10 * Q
tf, N, h = 10.0, 48, 1e-3
Ts = tf / N
xd = np.array([-0.5, -0.75, 0.8, 0.1, 0.05, -0.05] + [0.0] * 6)


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


MX = np.zeros((6, 6))
for i in range(6):
    lam, al, sg = i * np.pi / 3, alpha if i % 2 == 0 else -alpha, 1.0 if i % 2 == 0 else -1.0
    z = (rz(lam) @ rx(al) @ ry(beta))[:, 2]
    p = L * np.array([np.cos(lam), np.sin(lam), 0])
    MX[:3, i] = k * z
    MX[3:, i] = np.cross(p, k * z) + sg * kpsi * z
MXinv = np.linalg.inv(MX)


def rzyx(ph, th, ps):
    return rz(ps) @ ry(th) @ rx(ph)


def W(ph, th):
    sp, cp, st, ct = np.sin(ph), np.cos(ph), np.sin(th), np.cos(th)
    return np.array([[1, 0, -st], [0, cp, sp * ct], [0, -sp, cp * ct]])


def Tm(ph, th):
    sp, cp, st, ct = np.sin(ph), np.cos(ph), np.sin(th), np.cos(th)
    return np.array([[1, sp * st / ct, cp * st / ct], [0, cp, -sp], [0, sp / ct, cp / ct]])


def J(ph, th):
    w = W(ph, th)
    return w.T @ np.diag(I) @ w


def Cmat(ph, th, ed, e=1e-6):
    dJ = [(J(ph + e, th) - J(ph - e, th)) / (2 * e), (J(ph, th + e) - J(ph, th - e)) / (2 * e),
          np.zeros((3, 3))]
    C = np.zeros((3, 3))
    for r in range(3):
        for c in range(3):
            C[r, c] = sum(0.5 * (dJ[kk][r, c] + dJ[c][r, kk] - dJ[r][c, kk]) * ed[kk] for kk in range(3))
    return C


def sdc(x):
    ph, th, ps = x[3:6]
    Rm = rzyx(ph, th, ps)
    Ji = np.linalg.inv(J(ph, th))
    A = np.zeros((12, 12))
    B = np.zeros((12, 6))
    A[0:3, 6:9] = Rm
    A[3:6, 9:12] = Tm(ph, th)
    A[6:9, 6:9] = -np.diag(Df) / m
    A[9:12, 9:12] = -Ji @ Cmat(ph, th, x[9:12])
    B[6:9, 0:3] = Rm / m
    B[9:12, 3:6] = Ji
    return A, B


def zoh(A, B):
    M = np.zeros((18, 18))
    M[:12, :12], M[:12, 12:] = A * Ts, B * Ts
    E = expm(M)
    return E[:12, :12], E[:12, 12:]


def control(kstep, x):
    A, B = sdc(x)
    Ad, Bd = zoh(A, B)
    K = F.copy()
    steps = max(N - kstep, 1)
    for _ in range(steps):  # backward from K_N = F over the remaining moves
        Lg = np.linalg.solve(Bd.T @ K @ Bd + R, Bd.T @ K @ Ad)
        K = Ad.T @ K @ Ad + Q - Ad.T @ K @ Bd @ Lg
    u = -Lg @ (x - xd)
    if gc:
        Rm = rzyx(*x[3:6])
        u[:3] += Rm.T @ np.array([0, 0, m * g0])
    return u


def allocate(x, u):
    tau_b = Tm(x[3], x[4]).T @ u[3:]
    w2 = MXinv @ np.concatenate([u[:3], tau_b])
    return np.maximum(w2, 0.0)


def f(x, w2):
    wr = MX @ w2
    ph, th, ps = x[3:6]
    Rm = rzyx(ph, th, ps)
    v, om = x[6:9], x[9:12]
    vw = Rm @ v
    vd = wr[:3] / m - np.cross(om, v) - Rm.T @ np.array([0, 0, g0]) - Rm.T @ (Df * vw) / m
    omd = (wr[3:] - np.cross(om, I * om)) / I
    return np.concatenate([vw, Tm(ph, th) @ om, vd, omd])


t0 = time.perf_counter()
x = np.zeros(12)
per = round(Ts / h)
n = round(tf / h)
for kk in range(n):
    if kk % per == 0:
        w2 = allocate(x, control(kk // per, x))
    k1 = f(x, w2); k2 = f(x + 0.5 * h * k1, w2); k3 = f(x + 0.5 * h * k2, w2); k4 = f(x + h * k3, w2)
    x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
wall = time.perf_counter() - t0
err = np.linalg.norm(x[:3] - xd[:3]) * 1e3
print(f"gc={gc} position_error_mm={err:.6g} wall_s={wall:.3f}")
