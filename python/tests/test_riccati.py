"""ballast.care/dare/lqr/dlqr/lyap/dlyap/expm/c2d/dre_c/dre_d against the shared references
(tests/data/riccati, computed in extended precision with scipy/SLICOT/python-control peers)
and against scipy and python-control on seeded random problems."""
import numpy as np
import pytest
import scipy.linalg as sl
import scipy.signal as ss
import control

import ballast
from conftest import DATA, load_json, rel, same_eigs

CASES = sorted((DATA / "riccati").glob("*.json"))
CASES = [p for p in CASES if p.name != "manifest.json"]


def cases(kind, expect="solution"):
    out = []
    for p in CASES:
        c = load_json(p)
        if c["kind"] == kind and c["expect"] == expect:
            out.append(pytest.param(c, id=p.stem))
    return out


def residual_care(A, B, Q, R, S, X):
    G = np.linalg.solve(R, B.T @ X + S.T)
    res = A.T @ X + X @ A - (X @ B + S) @ G + Q
    return np.linalg.norm(res) / (
        np.linalg.norm(A.T @ X) * 2 + np.linalg.norm((X @ B + S) @ G) + np.linalg.norm(Q)
    )


# --- references -------------------------------------------------------------------------

@pytest.mark.parametrize("c", cases("care"))
def test_care_reference(c):
    A, B, Q, R, S = (np.array(c[k]) for k in "ABQRS")
    X, L, G, info = ballast.care(A, B, Q, R, S, return_info=True)
    tol = c["tolerance"]
    assert rel(X, c["X"]) <= tol["rel_error_X"], c["name"]
    assert info["rel_residual"] <= tol["rel_residual"]
    # gain and closed loop as python-control defines them
    np.testing.assert_allclose(G, np.linalg.solve(R, B.T @ X + S.T), rtol=1e-9, atol=1e-12 * np.abs(G).max())
    assert np.all(L.real < 0)
    if "closed_loop_eigenvalues" in c:
        ref = [complex(*e) for e in c["closed_loop_eigenvalues"]]
        assert same_eigs(L, ref, 1e-6)


@pytest.mark.parametrize("c", cases("dare"))
def test_dare_reference(c):
    A, B, Q, R, S = (np.array(c[k]) for k in "ABQRS")
    X, L, G, info = ballast.dare(A, B, Q, R, S, return_info=True)
    tol = c["tolerance"]
    assert rel(X, c["X"]) <= tol["rel_error_X"], c["name"]
    assert info["rel_residual"] <= tol["rel_residual"]
    np.testing.assert_allclose(
        G, np.linalg.solve(B.T @ X @ B + R, B.T @ X @ A + S.T), rtol=1e-8, atol=1e-10 * np.abs(G).max()
    )
    assert np.all(np.abs(L) < 1)


@pytest.mark.parametrize("c", cases("lyap_c") + cases("lyap_d"))
def test_lyap_reference(c):
    A, Q = np.array(c["A"]), np.array(c["Q"])
    f = ballast.lyap if c["kind"] == "lyap_c" else ballast.dlyap
    X = f(A, Q)
    assert rel(X, c["X"]) <= c["tolerance"].get("rel_error_X", 1e-10)


@pytest.mark.parametrize("c", cases("expm"))
def test_expm_reference(c):
    E = ballast.expm(np.array(c["A"]))
    assert rel(E, c["expA"]) <= c["tolerance"]["rel_error_F"]


@pytest.mark.parametrize("c", cases("dre_c"))
def test_dre_c_reference(c):
    A, B, Q, R, S, F = (np.array(c[k]) for k in ("A", "B", "Q", "R", "S", "F"))
    K = ballast.dre_c(A, B, Q, R, F, c["tf"], np.array(c["times"]), S)
    assert K.shape == (len(c["times"]), c["n"], c["n"])
    for k_mine, k_ref in zip(K, c["K"]):
        assert rel(k_mine, k_ref) <= c["tolerance"]["rel_error_K"]


@pytest.mark.parametrize("c", cases("dre_d"))
def test_dre_d_reference(c):
    A, B, Q, R, S, F = (np.array(c[k]) for k in ("A", "B", "Q", "R", "S", "F"))
    K, L = ballast.dre_d(A, B, Q, R, F, c["N"], S)
    assert K.shape == (c["N"] + 1, c["n"], c["n"]) and L.shape == (c["N"], c["m"], c["n"])
    assert all(rel(a, b) <= c["tolerance"]["rel_error_K"] for a, b in zip(K, c["K"]))
    assert all(rel(a, b) <= c["tolerance"]["rel_error_L"] for a, b in zip(L, c["L"]))


CATEGORY = {
    "no_stabilizing_solution": ballast.NoStabilizingSolution,
    "invalid_R": ballast.InvalidInput,
    "invalid_input": ballast.InvalidInput,
    "non_finite": ballast.InvalidInput,
    "dimension_mismatch": ballast.InvalidInput,
    "singular_operator": ballast.RiccatiError,
}


@pytest.mark.parametrize("c", [p for k in ("care", "dare", "lyap_c", "lyap_d") for p in cases(k, "error")])
def test_error_cases_raise_their_class(c):
    A, Q = np.array(c["A"]), np.array(c["Q"])
    cls = CATEGORY[c["error_category"]]
    with pytest.raises(cls) as e:
        if c["kind"] in ("care", "dare"):
            f = ballast.care if c["kind"] == "care" else ballast.dare
            f(A, np.array(c["B"]), Q, np.array(c["R"]), np.array(c["S"]))
        else:
            (ballast.lyap if c["kind"] == "lyap_c" else ballast.dlyap)(A, Q)
    assert isinstance(e.value, ballast.BallastError)
    assert str(e.value).startswith(e.value.variant + ":")


# --- random problems against scipy and python-control -----------------------------------

def random_problem(rng, n, m, cross=False):
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((n, n))
    Q = C @ C.T + np.eye(n)
    D = rng.standard_normal((m, m))
    R = D @ D.T + np.eye(m)
    S = 0.1 * rng.standard_normal((n, m)) if cross else np.zeros((n, m))
    return A, B, Q, R, S


@pytest.mark.parametrize("n,m,cross", [(2, 1, False), (3, 2, True), (6, 2, False), (6, 3, True), (12, 4, False), (20, 5, True)])
def test_care_matches_scipy_and_control(rng, n, m, cross):
    A, B, Q, R, S = random_problem(rng, n, m, cross)
    X, L, G = ballast.care(A, B, Q, R, S)
    Xs = sl.solve_continuous_are(A, B, Q, R, s=S)
    # well-conditioned random problems: both solvers are backward stable, 1e-10 relative
    assert rel(X, Xs) < 1e-10
    Xc, Lc, Gc = control.care(A, B, Q, R, S)
    assert rel(X, Xc) < 1e-10 and rel(G, Gc) < 1e-10
    assert same_eigs(L, Lc, 1e-8)
    K, S2, E = ballast.lqr(A, B, Q, R, S)
    Kc, Sc, Ec = control.lqr(A, B, Q, R, S)
    assert rel(K, Kc) < 1e-10 and rel(S2, Sc) < 1e-10
    assert same_eigs(E, Ec, 1e-8)


@pytest.mark.parametrize("n,m,cross", [(2, 1, False), (4, 2, True), (6, 3, False), (15, 4, True)])
def test_dare_matches_scipy_and_control(rng, n, m, cross):
    A, B, Q, R, S = random_problem(rng, n, m, cross)
    A = A / (np.abs(np.linalg.eigvals(A)).max()) * 1.2  # a few unstable modes
    X, L, G = ballast.dare(A, B, Q, R, S)
    Xs = sl.solve_discrete_are(A, B, Q, R, s=S)
    assert rel(X, Xs) < 1e-9
    K, S2, E = ballast.dlqr(A, B, Q, R, S)
    Kc, Sc, Ec = control.dlqr(A, B, Q, R, S)
    assert rel(K, Kc) < 1e-9 and rel(S2, Sc) < 1e-9
    assert same_eigs(E, Ec, 1e-7)


def test_lyap_expm_c2d_match_scipy(rng):
    n, m = 5, 2
    A = rng.standard_normal((n, n)) - 3 * np.eye(n)
    Q = rng.standard_normal((n, n))
    Q = Q @ Q.T
    X = ballast.lyap(A, Q)
    assert rel(X, sl.solve_continuous_lyapunov(A, -Q)) < 1e-11
    assert rel(X, control.lyap(A, Q)) < 1e-11
    Ad = A / 4 + np.eye(n) * 0.1
    Xd = ballast.dlyap(Ad, Q)
    assert rel(Xd, sl.solve_discrete_lyapunov(Ad, Q)) < 1e-11
    assert rel(ballast.expm(A), sl.expm(A)) < 1e-13
    B = rng.standard_normal((n, m))
    Ad2, Bd2 = ballast.c2d(A, B, 0.05)
    ref = ss.cont2discrete((A, B, np.eye(n), np.zeros((n, m))), 0.05, method="zoh")
    assert rel(Ad2, ref[0]) < 1e-13 and rel(Bd2, ref[1]) < 1e-12


def test_any_memory_order_and_int_inputs_c_order_out(rng):
    A, B, Q, R, S = random_problem(rng, 4, 2)
    X1, _, _ = ballast.care(A, B, Q, R)
    X2, _, G2 = ballast.care(np.asfortranarray(A), B.copy(order="F"), Q[::1, ::1], R, None)
    X3, _, _ = ballast.care(np.repeat(A, 2, axis=1)[:, ::2], B, Q, R)  # strided view
    assert np.array_equal(X1, X2) and np.array_equal(X1, X3)
    assert X2.flags.c_contiguous and G2.flags.c_contiguous and X2.dtype == np.float64
    Xi, _, _ = ballast.care([[0, 1], [0, 0]], [[0], [1]], np.eye(2, dtype=np.int64), [[1]])
    assert np.allclose(Xi, [[3 ** 0.5, 1], [1, 3 ** 0.5]], rtol=1e-14)
    X32, _, _ = ballast.care(np.array([[0, 1], [0, 0]], np.float32), [[0], [1]], np.eye(2), 1.0)
    assert np.allclose(X32, Xi, rtol=1e-14)


def test_return_info_and_default_R():
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    X, L, G, info = ballast.care(A, B, np.eye(2), return_info=True)
    assert set(info) == {"rel_residual", "iterations", "closed_loop_max_real_part"}
    assert info["rel_residual"] < 1e-14 and info["iterations"] >= 1
    assert abs(info["closed_loop_max_real_part"] - L.real.max()) < 1e-12
    X2, info2 = ballast.lyap(A - np.eye(2), np.eye(2), return_info=True)
    assert info2["rel_residual"] < 1e-14
    *_, dinfo = ballast.dlqr(A * 0.5 + np.eye(2) * 0.5, B, np.eye(2), 1.0, return_info=True)
    assert 0 < dinfo["closed_loop_spectral_radius"] < 1
