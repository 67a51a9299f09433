"""Controllers from Python against an independent computation: the SDC of the arm built from
Pinocchio's M(q), C(q, qd), g(q) and the URDF damping, solved with scipy.

A(x) = [[0, I], [0, -M^-1 (C + D)]], B(x) = [[0], [M^-1]] (docs/control.md), and
u = -R^-1 B^T X (x - x_des) + g(q) with X the stabilizing CARE solution of (A(x), B(x), Q, R)."""
import numpy as np
import pytest
import scipy.linalg as sl
import pinocchio as pin

import ballast
from conftest import MODELS, rel

URDF = MODELS / "paper_arm.urdf"


@pytest.fixture(scope="module")
def arm():
    return ballast.Model.from_urdf(URDF)


@pytest.fixture(scope="module")
def pinarm():
    pm = pin.buildModelFromUrdf(str(URDF))
    return pm, pm.createData()


def pin_q(pm, q):
    """Pinocchio's configuration of joint angles q (continuous joints are (cos, sin) pairs)."""
    out = np.zeros(pm.nq)
    for j, qi in zip(list(pm.joints)[1:], q):
        if j.nq == 2:
            out[j.idx_q : j.idx_q + 2] = np.cos(qi), np.sin(qi)
        else:
            out[j.idx_q] = qi
    return out


def sdc(pm, pd, damping, x):
    nv = pm.nv
    q, v = pin_q(pm, x[:nv]), x[nv:]
    M = pin.crba(pm, pd, q)
    M = np.triu(M) + np.triu(M, 1).T
    C = pin.computeCoriolisMatrix(pm, pd, q, v)
    Minv = np.linalg.inv(M)
    A = np.zeros((2 * nv, 2 * nv))
    A[:nv, nv:] = np.eye(nv)
    A[nv:, nv:] = -Minv @ (C + np.diag(damping))
    B = np.vstack([np.zeros((nv, nv)), Minv])
    g = pin.computeGeneralizedGravity(pm, pd, q)
    return A, B, g


def test_sdre_step_matches_scipy_on_pinocchio_sdc(arm, pinarm, rng):
    pm, pd = pinarm
    n = 2 * arm.nv
    Q = np.diag([1, 1, 1, 0.5, 0.5, 0.5])
    R = np.diag([0.1, 0.1, 0.1])
    x_des = np.r_[0.6747, -0.9529, 0.4510, 0, 0, 0]
    ctl = ballast.Sdre(arm, Q=Q, R=R, x_des=x_des)
    assert isinstance(ctl, ballast.Controller) and ctl.kind == "sdre" and ctl.n == n and ctl.m == 3
    for k in range(5):
        x = np.r_[rng.uniform(-1.5, 1.5, 3), rng.uniform(-1, 1, 3)]
        u = ctl.step(0.01 * k, x)
        A, B, g = sdc(pm, pd, arm.damping, x)
        X = sl.solve_continuous_are(A, B, Q, R)
        u_ref = -np.linalg.solve(R, B.T @ X) @ (x - x_des) + g
        # CARE on a well-conditioned 6-state SDC: both sides backward stable, 1e-8 relative
        assert rel(u, u_ref) < 1e-8
        d = ctl.diagnostics()
        assert rel(d["K"], X) < 1e-8
        assert abs(d["V"] - (x - x_des) @ X @ (x - x_des)) < 1e-8 * abs(d["V"])
        assert d["K"].shape == (n, n) and d["L"].shape == (3, n) and d["u_unsaturated"].shape == (3,)
    # without gravity compensation the law is the pure feedback
    nogc = ballast.Sdre(arm, Q=Q, R=R, x_des=x_des, gravity_compensation=False)
    x = np.r_[0.1, 0.2, 0.3, 0, 0, 0]
    A, B, g = sdc(pm, pd, arm.damping, x)
    assert rel(ctl.step(0.0, x) - nogc.step(0.0, x), g) < 1e-8


def test_lqr_and_dlqr_match_scipy_at_the_target(arm, pinarm):
    pm, pd = pinarm
    Q, R = 10.0, 0.5  # scalars: times identity, as in a scenario file
    q_des = np.array([0.3, -0.5, 0.8])
    x_des = np.r_[q_des, 0, 0, 0]
    A, B, g_des = sdc(pm, pd, arm.damping, x_des)
    X = sl.solve_continuous_are(A, B, Q * np.eye(6), R * np.eye(3))
    K = B.T @ X / R
    x = np.r_[0.1, -0.2, 0.5, 0.3, 0.0, -0.1]
    g = pin.computeGeneralizedGravity(pm, pd, pin_q(pm, x[:3]))
    lqr = ballast.Lqr(arm, Q=Q, R=R, x_des=q_des)  # q alone: target at rest
    assert rel(lqr.step(0.0, x), -K @ (x - x_des) + g) < 1e-8
    Ts = 0.01
    Ad, Bd = sl.expm(np.block([[A, B], [np.zeros((3, 9))]]) * Ts)[:6, :6], sl.expm(np.block([[A, B], [np.zeros((3, 9))]]) * Ts)[:6, 6:]
    Xd = sl.solve_discrete_are(Ad, Bd, Q * np.eye(6), R * np.eye(3))
    Kd = np.linalg.solve(Bd.T @ Xd @ Bd + R * np.eye(3), Bd.T @ Xd @ Ad)
    dlqr = ballast.Dlqr(arm, Q=Q, R=R, x_des=x_des, sample_time=Ts)
    assert dlqr.sample_time == Ts
    assert rel(dlqr.step(0.0, x), -Kd @ (x - x_des) + g) < 1e-7


def test_pd_gravity_and_computed_torque(arm, pinarm):
    pm, pd = pinarm
    x_des = np.r_[0.3, -0.5, 0.8, 0, 0, 0]
    x = np.r_[0.1, -0.2, 0.5, 0.3, 0.0, -0.1]
    e, ed = x[:3] - x_des[:3], x[3:]
    g = pin.computeGeneralizedGravity(pm, pd, pin_q(pm, x[:3]))
    pd_ctl = ballast.PdGravity(arm, x_des=x_des, kp=[40, 50, 60], kd=5.0)
    assert rel(pd_ctl.step(0.0, x), -np.array([40, 50, 60]) * e - 5.0 * ed + g) < 1e-12
    ct = ballast.ComputedTorque(arm, x_des=x_des)
    M = pin.crba(pm, pd, pin_q(pm, x[:3]))
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(pm, pd, pin_q(pm, x[:3]), x[3:]) + arm.damping * x[3:]
    u = ct.step(0.0, x)
    # computed torque: u = M(q)(-kp e - kd qd) + h(q, qd) (+ D qd), kp = 100, kd = 20 by default
    assert rel(u, M @ (-100 * e - 20 * ed) + h) < 1e-9 or rel(u, M @ (-100 * e - 20 * ed) + h - arm.damping * x[3:]) < 1e-9


def test_finite_horizon_controllers_run_and_report(arm):
    x_des = np.r_[0.3, -0.5, 0.8, 0, 0, 0]
    Q, R = np.diag([1, 1, 1, 0.5, 0.5, 0.5]), np.diag([0.1, 0.1, 0.1])
    sddre = ballast.Sddre(arm, Q=Q, R=R, F=2 * Q, horizon=2.0, x_des=x_des)
    dsdre = ballast.Dsdre(arm, Q=Q, R=R, horizon=2.0, steps=40, x_des=x_des)
    x = np.r_[0.0, 0.0, 0.0, 0, 0, 0]
    for c in (sddre, dsdre):
        u = c.step(0.0, x)
        assert u.shape == (3,) and np.all(np.isfinite(u))
        d = c.diagnostics()
        assert d["V"] > 0 and d["K"].shape == (6, 6)
    assert dsdre.sample_time == pytest.approx(0.05)


def test_controller_errors(arm):
    x_des = np.zeros(6)
    with pytest.raises(ballast.InvalidInput) as e:
        ballast.Sdre(arm, Q=np.eye(5), R=1.0, x_des=x_des)
    assert isinstance(e.value, ballast.ControlError)
    with pytest.raises(ballast.InvalidInput):
        ballast.Sdre(arm, Q=1.0, R=1.0, x_des=np.zeros(5))
    with pytest.raises(ballast.InvalidInput):
        ballast.Sddre(arm, Q=1.0, R=1.0, x_des=x_des)  # no horizon
    with pytest.raises(ballast.InvalidInput):
        ballast.Controller("no-such-kind", arm, x_des=x_des)
    with pytest.raises(ballast.InvalidInput):
        ballast.Sdre(arm, Q=1.0, R=-1.0, x_des=x_des)
    ctl = ballast.Sdre(arm, Q=1.0, R=1.0, x_des=x_des)
    with pytest.raises(ballast.InvalidInput):
        ctl.step(0.0, np.zeros(4))
    with pytest.raises(ballast.InvalidInput):
        ctl.step(0.0, np.full(6, np.nan))
    with pytest.raises(ballast.InvalidInput):
        ctl.step(float("nan"), np.zeros(6))


def test_closed_loop_in_python_reaches_target(arm):
    """SDRE + GC around a Python explicit-Euler loop on ballast's ABA: the arm holds a target
    where gravity is not zero (without GC it would sag)."""
    q_des = np.array([0.5, -0.6, 0.7])
    ctl = ballast.Sdre(arm, Q=np.diag([100, 100, 100, 1, 1, 1]), R=0.1, x_des=q_des)
    x = np.zeros(6)
    h = 1e-3
    for k in range(3000):
        u = ctl.step(k * h, x)
        qdd = arm.aba(x[:3], x[3:], u - arm.damping * x[3:])
        x = x + h * np.r_[x[3:], qdd]
    assert np.abs(x[:3] - q_des).max() < 1e-3


VEHICLE = MODELS / "hexacopter.toml"


def hover_sdc(m, inertia, drag, g, x):
    """Eq. 39 of the paper at zero angular rates (where C(xi2, upsilon2) = 0), written from the
    formula: A = [[0, diag(R, T)], [0, diag(-D_f/m, 0)]], B = [[0], [diag(R/m, T I^-1 T^T)]],
    R = Rz(psi) Ry(theta) Rx(phi), T the ZYX Euler-rate map; gravity g(x) = [m g R^T e3; 0]."""
    phi, th, psi = x[3:6]
    c, s = np.cos, np.sin
    Rx = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    Ry = np.array([[c(th), 0, s(th)], [0, 1, 0], [-s(th), 0, c(th)]])
    Rz = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    R = Rz @ Ry @ Rx
    T = np.array([[1, s(phi) * np.tan(th), c(phi) * np.tan(th)], [0, c(phi), -s(phi)], [0, s(phi) / c(th), c(phi) / c(th)]])
    Jinv = T @ np.diag(1 / np.asarray(inertia)) @ T.T
    A = np.zeros((12, 12))
    A[0:3, 6:9], A[3:6, 9:12], A[6:9, 6:9] = R, T, -np.diag(drag) / m
    B = np.zeros((12, 6))
    B[6:9, 0:3], B[9:12, 3:6] = R / m, Jinv
    gin = np.r_[R.T @ np.array([0, 0, m * g]), 0, 0, 0]
    return A, B, gin


def test_vehicle_sdre_and_lqr_match_scipy_on_the_hover_sdc(rng):
    v = ballast.Vehicle.from_toml(VEHICLE)
    assert v.rotor_count == 6 and v.mass == 1.2 and v.state_names[:6] == ["x", "y", "z", "phi", "theta", "psi"]
    drag = [0.25, 0.25, 0.25]  # models/hexacopter.toml's drag_f
    Q = np.diag([10, 10, 10, 5, 5, 5, 1, 1, 1, 1, 1, 1.0])
    R = 0.1
    pose = np.array([1.0, -0.5, 2.0, 0.0, 0.0, 0.3])
    sdre = ballast.Sdre(v, Q=Q, R=R, x_des=pose)  # the pose alone: target at rest
    assert sdre.n == 12 and sdre.m == 6 and sdre.kind == "sdre"
    for _ in range(4):
        # attitudes away from gimbal lock, body velocities; zero angular rates (see hover_sdc)
        x = np.r_[rng.uniform(-1, 1, 3), rng.uniform(-0.4, 0.4, 3), rng.uniform(-1, 1, 3), 0, 0, 0]
        A, B, gin = hover_sdc(v.mass, v.inertia, drag, v.gravity, x)
        X = sl.solve_continuous_are(A, B, Q, R * np.eye(6))
        u_ref = -(B.T @ X / R) @ (x - np.r_[pose, np.zeros(6)]) + gin
        # a 12-state CARE, well conditioned: both sides backward stable, 1e-8 relative
        assert rel(sdre.step(0.0, x), u_ref) < 1e-8
        assert rel(sdre.diagnostics()["K"], X) < 1e-8
    # LQR on the SDC at the target, gravity at the current state
    lqr = ballast.Lqr(v, Q=Q, R=R, x_des=np.r_[pose, np.zeros(6)])
    A, B, _ = hover_sdc(v.mass, v.inertia, drag, v.gravity, np.r_[pose, np.zeros(6)])
    K = B.T @ sl.solve_continuous_are(A, B, Q, R * np.eye(6)) / R
    x = np.r_[0.8, -0.2, 2.1, 0.05, -0.1, 0.2, 0.1, 0, -0.2, 0, 0, 0]
    gin = hover_sdc(v.mass, v.inertia, drag, v.gravity, x)[2]
    assert rel(lqr.step(0.0, x), -K @ (x - np.r_[pose, np.zeros(6)]) + gin) < 1e-8
    # the discrete finite-horizon SDRE of the paper's hexacopter runs and reports
    dsdre = ballast.Dsdre(v, Q=Q, R=R, x_des=pose, horizon=1.0, sample_time=0.01)
    assert dsdre.step(0.0, x).shape == (6,) and np.isfinite(dsdre.diagnostics()["V"])


def test_vehicle_errors():
    with pytest.raises(ballast.MultirotorError):
        ballast.Vehicle.from_toml(MODELS / "missing.toml")
    with pytest.raises(ballast.MultirotorError):
        ballast.Vehicle.from_toml(MODELS / "panda.urdf")  # not a vehicle file
    v = ballast.Vehicle.from_toml(VEHICLE)
    with pytest.raises(ballast.InvalidInput) as e:
        ballast.Sdre(v, Q=1.0, R=1.0, x_des=np.zeros(7))
    assert e.value.variant == "DimensionMismatch" and "12" in str(e.value)
    with pytest.raises(ballast.InvalidInput):
        ballast.Sdre("not a model", Q=1.0, R=1.0, x_des=np.zeros(6))
    ctl = ballast.Sdre(v, Q=1.0, R=1.0, x_des=np.zeros(6))
    with pytest.raises(ballast.BallastError):
        ctl.step(0.0, np.r_[np.zeros(4), np.pi / 2, np.zeros(7)])  # gimbal lock
