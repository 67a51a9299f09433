"""Arrays of the wrong shape, dtype or with non-finite entries raise ballast.InvalidInput
(a BallastError and a ValueError) -- never a crash, never a silent conversion."""
import numpy as np
import pytest

import ballast
from conftest import DATA

A = np.array([[0.0, 1.0], [0.0, 0.0]])
B = np.array([[0.0], [1.0]])
Q = np.eye(2)
R = np.eye(1)


@pytest.mark.parametrize(
    "args,variant",
    [
        ((A[:1], B, Q, R), "DimensionMismatch"),  # A not square
        ((A, B[:1], Q, R), "DimensionMismatch"),  # B rows
        ((A, B, np.eye(3), R), "DimensionMismatch"),  # Q shape
        ((A, B, Q, np.eye(2)), "DimensionMismatch"),  # R shape
        ((A, B, Q, R, np.zeros((2, 2))), "DimensionMismatch"),  # S shape
        ((A.ravel(), B, Q, R), "DimensionMismatch"),  # 1-D A
        ((A[None], B, Q, R), "DimensionMismatch"),  # 3-D A
        ((A + 0j, B, Q, R), "InvalidDtype"),
        ((A.astype(bool), B, Q, R), "InvalidDtype"),
        ((A.astype(object), B, Q, R), "InvalidDtype"),
        ((np.array([["a", "b"], ["c", "d"]]), B, Q, R), "InvalidDtype"),
        (("not a matrix", B, Q, R), "InvalidDtype"),
        (([[0, 1], [0]], B, Q, R), "InvalidDtype"),  # ragged
        ((np.where(np.eye(2) > 0, np.nan, A), B, Q, R), "NonFinite"),
        ((A, B, Q, np.array([[np.inf]])), "NonFinite"),
    ],
)
def test_care_rejects_bad_arrays(args, variant):
    with pytest.raises(ballast.InvalidInput) as e:
        ballast.care(*args)
    assert e.value.variant == variant
    assert isinstance(e.value, ValueError) and isinstance(e.value, ballast.BallastError)
    assert "\n" not in str(e.value)


def test_riccati_detected_input_errors_are_both_classes():
    # Q not symmetric: found by ballast-riccati
    with pytest.raises(ballast.errors.RiccatiInvalidInput) as e:
        ballast.care(A, B, np.array([[1.0, 0.5], [0.0, 1.0]]), R)
    assert isinstance(e.value, ballast.RiccatiError) and isinstance(e.value, ballast.InvalidInput)
    assert e.value.variant == "InvalidInput"
    with pytest.raises(ballast.InvalidInput) as e:
        ballast.care(A, B, Q, -R)
    assert e.value.variant == "InvalidR"


@pytest.fixture(scope="module")
def pend():
    return ballast.Model.from_urdf(DATA / "dynamics" / "double_pendulum.urdf")


@pytest.mark.parametrize(
    "call,variant",
    [
        (lambda m: m.rnea(np.zeros(3), np.zeros(2), np.zeros(2)), "DimensionMismatch"),
        (lambda m: m.rnea(np.zeros(2), np.zeros((4, 2)), np.zeros(2)), "DimensionMismatch"),
        (lambda m: m.rnea(np.zeros((3, 2)), np.zeros((4, 2)), np.zeros((3, 2))), "DimensionMismatch"),
        (lambda m: m.crba(np.zeros((2, 2, 2))), "DimensionMismatch"),
        (lambda m: m.crba(np.array([0.0, np.nan])), "NonFinite"),
        (lambda m: m.gravity(np.zeros(2, complex)), "InvalidDtype"),
        (lambda m: m.aba(np.zeros(2), np.zeros(2), "x"), "InvalidDtype"),
        (lambda m: m.frame_jacobian(np.zeros(1)), "DimensionMismatch"),
        (lambda m: m.inverse_kinematics(np.zeros(2)), "DimensionMismatch"),
        (lambda m: m.inverse_kinematics(np.zeros(3), tolerance=-1.0), "InvalidOption"),
    ],
)
def test_model_rejects_bad_arrays(pend, call, variant):
    with pytest.raises(ballast.InvalidInput) as e:
        call(pend)
    assert e.value.variant == variant


def test_model_loading_option_errors():
    urdf = DATA / "dynamics" / "double_pendulum.urdf"
    with pytest.raises(ballast.InvalidInput):
        ballast.Model.from_urdf(urdf, gravity=(0, 0))
    with pytest.raises(ballast.InvalidInput):
        ballast.Model.from_urdf(urdf, lock={"j": "x"})
    with pytest.raises(ballast.InvalidInput):
        ballast.Model.from_urdf(urdf, base="base_link")
    with pytest.raises(ballast.InvalidInput):
        ballast.Model.from_urdf(urdf, damping="stiff")
    with pytest.raises(ballast.BallastError):
        ballast.Model.from_urdf(urdf, damping=[0.1, 0.2, 0.3])


def test_model_damping_choice():
    urdf = DATA / "dynamics" / "double_pendulum.urdf"
    none = ballast.Model.from_urdf(urdf, damping="none")
    assert none.damping.shape == (none.nv,) and not none.damping.any()
    vals = ballast.Model.from_urdf(urdf, damping=[0.25, 0.5])
    assert vals.damping.tolist() == [0.25, 0.5]
    # The rigid-body algorithms never see damping: same ABA as the URDF model.
    urdf_model = ballast.Model.from_urdf(urdf)
    q, v, tau = np.array([0.3, -0.2]), np.array([1.0, 0.5]), np.array([0.1, 0.2])
    assert np.array_equal(vals.aba(q, v, tau), urdf_model.aba(q, v, tau))


def test_any_layout_reads_the_same_numbers(pend):
    """Strided, reversed, Fortran-ordered, unaligned and big-endian float64 arrays give the
    results of the C-contiguous array (the fast path reads those in place)."""
    rng = np.random.default_rng(3)
    q, v, a = (rng.uniform(-1, 1, (300, 2)) for _ in range(3))  # >= 256: the parallel path
    ref = pend.rnea(q, v, a)
    wide = np.zeros((300, 5))
    wide[:, 1:3] = q
    raw = np.zeros(q.size * 8 + 1, np.uint8)
    unaligned = np.frombuffer(raw.data, dtype=np.float64, count=q.size, offset=1).reshape(q.shape)
    unaligned[...] = q
    assert not unaligned.flags.aligned
    for layout in (wide[:, 1:3], np.asfortranarray(q), q[::-1][::-1], unaligned, q.astype(">f8")):
        assert np.array_equal(pend.rnea(layout, v, a), ref)
    assert np.array_equal(pend.rnea(q[::-1], v[::-1], a[::-1]), ref[::-1])
    A = np.array([[0.0, 1.0], [-2.0, -0.5]])
    X = ballast.care(A, B, Q, R)[0]
    assert np.array_equal(ballast.care(np.asfortranarray(A), B, Q, R)[0], X)
    assert np.array_equal(ballast.care(A.T.copy().T, B, Q, R)[0], X)


def test_non_finite_entry_of_a_batch_is_named(pend):
    q = np.zeros((300, 2))
    q[123, 1] = np.inf
    with pytest.raises(ballast.InvalidInput) as e:
        pend.gravity(q)
    assert e.value.variant == "NonFinite" and "q[123, 1]" in str(e.value)
    with pytest.raises(ballast.InvalidInput) as e:
        pend.gravity(np.asfortranarray(q))
    assert "q[123, 1]" in str(e.value)
