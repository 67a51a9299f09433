"""ballast.Model against the stored Pinocchio 4.1 references (tests/data/dynamics, tolerances
from its README: 1e-9 relative) and against the installed Pinocchio on random samples,
including batches, frame placements and LOCAL_WORLD_ALIGNED Jacobians."""
import numpy as np
import pytest
import pinocchio as pin

import ballast
from conftest import DATA, MODELS, load_json, rel

REFS = ["panda", "panda_arm", "ur5", "double_pendulum", "so100"]


def load_ref(name):
    ref = load_json(DATA / "dynamics" / f"{name}.json")
    lock = {j["joint"]: j["value"] for j in ref["model"].get("locked_joints", [])}
    model = ballast.Model.from_urdf(DATA / "dynamics" / ref["urdf_file"], lock=lock or None)
    return ref, model


@pytest.mark.parametrize("name", REFS)
def test_against_stored_pinocchio_reference(name):
    ref, m = load_ref(name)
    assert m.nv == ref["model"]["nv"] and m.nq == ref["model"]["nq"]
    assert m.joint_names == [j["name"] for j in ref["model"]["joints"]]
    S = ref["samples"]
    q = np.array([s["q"] for s in S])
    v = np.array([s["qd"] for s in S])
    a = np.array([s["qdd"] for s in S])
    # 1e-9 relative: the README's tolerance for double-precision reimplementations
    tol = 1e-9
    tau = m.rnea(q, v, a)
    M = m.crba(q)
    g = m.gravity(q)
    h = m.nonlinear_effects(q, v)
    C = m.coriolis_matrix(q, v)
    qdd = m.aba(q, v, np.array([s["tau_random"] for s in S]))
    for i, s in enumerate(S):
        assert rel(tau[i], s["tau"]) < tol
        assert rel(M[i], s["M"]) < tol
        assert rel(g[i], s["g"]) < tol or np.abs(g[i] - s["g"]).max() < 1e-12
        assert rel(h[i], s["nle"]) < tol
        assert rel(C[i], s["C"]) < tol or np.abs(C[i] - s["C"]).max() < 1e-12
        assert rel(qdd[i], s["qdd_fd"]) < 1e-8
        for frame, pose in s["tip_poses"].items():
            R, p = m.frame_placement(q[i], frame)
            assert np.abs(R - pose["rotation"]).max() < 1e-12
            assert np.abs(p - pose["translation"]).max() < 1e-12


def pin_model(path):
    return pin.buildModelFromUrdf(str(path))


@pytest.mark.parametrize("urdf", [MODELS / "panda.urdf", MODELS / "ur5.urdf", MODELS / "z1.urdf", MODELS / "so101.urdf"])
def test_against_installed_pinocchio(rng, urdf):
    pm = pin_model(urdf)
    pd = pm.createData()
    m = ballast.Model.from_urdf(urdf)
    assert m.nv == pm.nv
    names = [pm.names[i] for i in range(1, pm.njoints)]
    assert m.joint_names == names
    frame = m.frame_names[-1]
    for _ in range(10):
        q = pin.randomConfiguration(pm)
        q = np.clip(q, -3, 3)
        v, a, tau = (rng.uniform(-2, 2, pm.nv) for _ in range(3))
        assert rel(m.rnea(q, v, a), pin.rnea(pm, pd, q, v, a)) < 1e-9
        M = m.crba(q)
        Mp = pin.crba(pm, pd, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert rel(M, Mp) < 1e-9 and np.array_equal(M, M.T)
        assert rel(m.gravity(q), pin.computeGeneralizedGravity(pm, pd, q)) < 1e-9
        assert rel(m.nonlinear_effects(q, v), pin.nonLinearEffects(pm, pd, q, v)) < 1e-9
        assert rel(m.coriolis_matrix(q, v), pin.computeCoriolisMatrix(pm, pd, q, v)) < 1e-9
        assert rel(m.aba(q, v, tau), pin.aba(pm, pd, q, v, tau)) < 1e-8
        fid = pm.getFrameId(frame)
        pin.forwardKinematics(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        R, p = m.frame_placement(q, frame)
        assert np.abs(R - pd.oMf[fid].rotation).max() < 1e-12
        assert np.abs(p - pd.oMf[fid].translation).max() < 1e-12
        pin.computeJointJacobians(pm, pd, q)
        J = pin.getFrameJacobian(pm, pd, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        assert np.abs(m.frame_jacobian(q, frame) - J).max() < 1e-11


def test_batches_equal_single_calls(rng):
    m = ballast.Model.from_urdf(MODELS / "panda.urdf")
    N = 7
    q, v, a = (rng.uniform(-1, 1, (N, m.nv)) for _ in range(3))
    tip = m.frame_names[-1]
    out = {
        "rnea": m.rnea(q, v, a),
        "crba": m.crba(q),
        "gravity": m.gravity(q),
        "nle": m.nonlinear_effects(q, v),
        "C": m.coriolis_matrix(q, v),
        "aba": m.aba(q, v, a),
        "J": m.frame_jacobian(q, tip),
    }
    R, p = m.frame_placement(q, tip)
    assert out["rnea"].shape == (N, m.nv) and out["crba"].shape == (N, m.nv, m.nv)
    assert out["J"].shape == (N, 6, m.nv) and R.shape == (N, 3, 3) and p.shape == (N, 3)
    for i in range(N):
        # the batch runs the vectorised kernel (four samples in lockstep, another operation
        # order): equal to rounding, a few ulp of the largest torque
        tau = m.rnea(q[i], v[i], a[i])
        assert np.abs(out["rnea"][i] - tau).max() <= 1e-12 * max(1.0, np.abs(tau).max())
        assert np.array_equal(out["crba"][i], m.crba(q[i]))
        assert np.array_equal(out["gravity"][i], m.gravity(q[i]))
        assert np.array_equal(out["nle"][i], m.nonlinear_effects(q[i], v[i]))
        assert np.array_equal(out["C"][i], m.coriolis_matrix(q[i], v[i]))
        assert np.array_equal(out["aba"][i], m.aba(q[i], v[i], a[i]))
        assert np.array_equal(out["J"][i], m.frame_jacobian(q[i], tip))
        Ri, pi = m.frame_placement(q[i], tip)
        assert np.array_equal(R[i], Ri) and np.array_equal(p[i], pi)
    # any memory order in, C order out
    qf = np.asfortranarray(q)
    assert np.array_equal(m.rnea(qf, v[:, ::1], np.ascontiguousarray(a)), out["rnea"])
    assert m.crba(qf).flags.c_contiguous
    # an empty batch is a batch
    assert m.rnea(q[:0], v[:0], a[:0]).shape == (0, m.nv)


def test_large_batched_rnea_matches_pinocchio(rng):
    """The parallel batch path (N over the threshold, not a multiple of the task or lane
    size) against pin.rnea sample by sample, on a fixed-base arm and a floating base."""
    for urdf, floating in ((MODELS / "panda.urdf", False), (MODELS / "ur5.urdf", True)):
        m = ballast.Model.from_urdf(urdf, floating_base=floating)
        pm = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer()) if floating else pin.buildModelFromUrdf(str(urdf))
        pd = pm.createData()
        N = 1003
        q = rng.uniform(-3, 3, (N, m.nq))
        if floating:
            quat = rng.normal(size=(N, 4))
            q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
        v, a = rng.uniform(-2, 2, (N, m.nv)), rng.uniform(-5, 5, (N, m.nv))
        tau = m.rnea(q, v, a)
        ref = np.array([pin.rnea(pm, pd, q[i], v[i], a[i]) for i in range(N)])
        assert np.abs(tau - ref).max() <= 1e-11 * max(1.0, np.abs(ref).max())


def test_loading_options_and_properties():
    urdf = MODELS / "panda.urdf"
    pm = pin_model(urdf)
    full = ballast.Model.from_urdf(urdf)
    assert full.nv == pm.nv == 9
    assert full.effort_limits.shape == (9,)
    assert np.allclose(full.effort_limits, pm.effortLimit)
    arm = ballast.Model.from_urdf(urdf, lock={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0})
    assert arm.nv == 7 and "panda_finger_joint1" not in arm.joint_names
    # gravity option: g scales with it
    q = np.full(7, 0.3)
    q9 = np.r_[q, 0.01, 0.01]
    heavy = ballast.Model.from_urdf(urdf, gravity=(0, 0, -2 * 9.81))
    assert np.allclose(heavy.gravity(q9), 2 * full.gravity(q9), rtol=1e-12)
    # tip=None never raises on a tree: an explicit frame is then required for frame queries
    with pytest.raises(ballast.DynamicsError) as e:
        full.frame_placement(q9)
    assert e.value.variant == "AmbiguousTip"
    tipped = ballast.Model.from_urdf(urdf, tip="panda_hand_tcp")
    assert np.array_equal(tipped.frame_placement(q9)[1], full.frame_placement(q9, "panda_hand_tcp")[1])
    chain = ballast.Model.from_urdf(urdf, base="panda_link0", tip="panda_link8")
    assert chain.nv == 7
    assert "Model(" in repr(chain)


def test_inverse_kinematics_reaches_pinocchio_position():
    urdf = MODELS / "ur5.urdf"
    m = ballast.Model.from_urdf(urdf)
    pm = pin_model(urdf)
    pd = pm.createData()
    frame = m.frame_names[-1]
    q_true = np.array([0.3, -1.0, 1.2, -0.5, 0.4, 0.2])[: m.nv]
    _, target = m.frame_placement(q_true, frame)
    q = m.inverse_kinematics(target, frame, q0=np.zeros(m.nv))
    pin.framesForwardKinematics(pm, pd, q)
    assert np.linalg.norm(pd.oMf[pm.getFrameId(frame)].translation - target) < 1e-8
    with pytest.raises(ballast.DynamicsError) as e:
        m.inverse_kinematics(np.array([10.0, 0, 0]), frame)
    assert e.value.variant == "Unreachable"


def test_floating_base_against_pinocchio_free_flyer(rng):
    urdf = MODELS / "ur5.urdf"
    m = ballast.Model.from_urdf(urdf, floating_base=True)
    pm = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    pd = pm.createData()
    assert m.is_floating and (m.nq, m.nv) == (pm.nq, pm.nv) == (13, 12)
    assert np.array_equal(m.neutral(), pin.neutral(pm))
    Q, V, A = [], [], []
    for _ in range(6):
        q = pin.randomConfiguration(pm, -np.ones(pm.nq), np.ones(pm.nq))
        Q.append(q)
        V.append(rng.uniform(-1, 1, pm.nv))
        A.append(rng.uniform(-1, 1, pm.nv))
    Q, V, A = map(np.array, (Q, V, A))
    tau = m.rnea(Q, V, A)
    M = m.crba(Q)
    qn = m.integrate(Q, V, 0.1)
    dv = m.difference(Q, qn)
    for i in range(len(Q)):
        assert rel(tau[i], pin.rnea(pm, pd, Q[i], V[i], A[i])) < 1e-9
        Mp = pin.crba(pm, pd, Q[i])
        assert rel(M[i], np.triu(Mp) + np.triu(Mp, 1).T) < 1e-9
        assert rel(m.aba(Q[i], V[i], tau[i]), A[i]) < 1e-8
        assert np.abs(qn[i] - pin.integrate(pm, Q[i], 0.1 * V[i])).max() < 1e-12
        assert np.abs(dv[i] - 0.1 * V[i]).max() < 1e-10
    with pytest.raises(ballast.InvalidInput):
        m.rnea(Q[0][:12], V[0], A[0])
