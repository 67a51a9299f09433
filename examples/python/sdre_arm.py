"""Ballast from Python, end to end.

1. Load a URDF (the paper's 3-DoF arm) and query its dynamics, Pinocchio-style.
2. Solve a CARE with ballast.care and with scipy.linalg.solve_continuous_are; compare.
3. Regulate the arm with SDRE + gravity compensation in a loop written in Python (RK4 on
   ballast's forward dynamics), and with SDRE alone to show the sag gravity compensation removes.
4. Plot the joint trajectories with matplotlib (Agg backend: no display needed).

Run:  python examples/python/sdre_arm.py [OUTPUT_DIR]     (writes sdre_arm.png there)
"""
import pathlib
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

import ballast  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
out_dir = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(".")
out_dir.mkdir(parents=True, exist_ok=True)

# 1. the model -------------------------------------------------------------------------------
arm = ballast.Model.from_urdf(ROOT / "models" / "paper_arm.urdf", tip="tip")
print(arm)
q0 = np.array([-1.5708, 0.2419, 2.1235])
print("g(q0)  =", arm.gravity(q0), "N m")
print("M(q0)  =\n", arm.crba(q0))
R_tip, p_tip = arm.frame_placement(q0)
print("tip at", p_tip, "m")

# 2. a CARE, two ways --------------------------------------------------------------------------
rng = np.random.default_rng(0)
n, m = 6, 3
A = rng.standard_normal((n, n))
B = rng.standard_normal((n, m))
Q = np.eye(n)
R = np.eye(m)
t0 = time.perf_counter()
X, L, G = ballast.care(A, B, Q, R)
t1 = time.perf_counter()
Xs = scipy.linalg.solve_continuous_are(A, B, Q, R)
t2 = time.perf_counter()
err = np.linalg.norm(X - Xs) / np.linalg.norm(Xs)
print(f"CARE n={n}: ballast {1e6 * (t1 - t0):.0f} us, scipy {1e6 * (t2 - t1):.0f} us, relative difference {err:.1e}")
print("closed-loop eigenvalues:", np.sort_complex(L))
assert err < 1e-10

# 3. SDRE + GC in a Python loop ----------------------------------------------------------------
q_des = np.array([0.6747, -0.9529, 0.4510])
Qw = np.diag([1, 1, 1, 0.5, 0.5, 0.5])
Rw = np.diag([0.1, 0.1, 0.1])


def simulate(controller, duration=5.0, h=2e-3):
    x = np.r_[q0, 0, 0, 0]
    ts, xs = [0.0], [x.copy()]
    damping = arm.damping

    def f(t, x, u):
        qdd = arm.aba(x[:3], x[3:], u - damping * x[3:])
        return np.r_[x[3:], qdd]

    for k in range(int(round(duration / h))):
        t = k * h
        u = controller.step(t, x)  # held over the step (zero-order hold)
        k1 = f(t, x, u)
        k2 = f(t + h / 2, x + h / 2 * k1, u)
        k3 = f(t + h / 2, x + h / 2 * k2, u)
        k4 = f(t + h, x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ts.append(t + h)
        xs.append(x.copy())
    return np.array(ts), np.array(xs)


gc = ballast.Sdre(arm, Q=Qw, R=Rw, x_des=q_des)
nogc = ballast.Sdre(arm, Q=Qw, R=Rw, x_des=q_des, gravity_compensation=False)
t, x_gc = simulate(gc)
_, x_nogc = simulate(nogc)
e_gc = np.abs(x_gc[-1, :3] - q_des).max()
e_nogc = np.abs(x_nogc[-1, :3] - q_des).max()
print(f"final joint error: SDRE+GC {e_gc:.2e} rad, SDRE without GC {e_nogc:.2e} rad")
print("last step diagnostics: V =", gc.diagnostics()["V"], "fastest pole", gc.diagnostics()["fastest_closed_loop_pole"], "rad/s")
assert e_gc < 1e-2 < e_nogc

# 4. plot ----------------------------------------------------------------------------------------
fig, ax = plt.subplots(figsize=(7, 4))
for j in range(3):
    ax.plot(t, x_gc[:, j], label=f"q{j} SDRE+GC")
    ax.plot(t, x_nogc[:, j], "--", label=f"q{j} SDRE")
    ax.axhline(q_des[j], color="gray", lw=0.5)
ax.set_xlabel("t (s)")
ax.set_ylabel("joint angle (rad)")
ax.legend(ncol=3, fontsize=7)
ax.set_title("paper arm: SDRE with and without gravity compensation")
fig.tight_layout()
png = out_dir / "sdre_arm.png"
fig.savefig(png, dpi=100)
print("wrote", png)
