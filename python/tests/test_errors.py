"""The exception classes: hierarchy, .variant, the CLI's one-line message, pickling."""
import pickle

import numpy as np
import pytest

import ballast
from ballast import errors
from conftest import DATA


def test_hierarchy():
    for name in errors.__all__:
        cls = getattr(errors, name)
        assert issubclass(cls, ballast.BallastError)
    assert issubclass(ballast.InvalidInput, ValueError)
    assert issubclass(ballast.NoStabilizingSolution, ballast.RiccatiError)
    assert issubclass(ballast.ScenarioError, ballast.SimError)
    for crate in ("Dynamics", "Riccati", "Control", "Multirotor", "Sim"):
        both = getattr(errors, crate + "InvalidInput")
        assert issubclass(both, getattr(errors, crate + "Error")) and issubclass(both, ballast.InvalidInput)
    assert issubclass(errors.ControlNoStabilizingSolution, ballast.NoStabilizingSolution)


def test_dynamics_errors_carry_variant_and_message(tmp_path):
    with pytest.raises(ballast.DynamicsError) as e:
        ballast.Model.from_urdf(tmp_path / "missing.urdf")
    assert e.value.variant == "Io" and str(e.value).startswith("Io: cannot read")
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r"><link name="a"/><joint name="j" type="revolute"><parent link="a"/><child link="b"/></joint></robot>')
    with pytest.raises(ballast.DynamicsError) as e:
        ballast.Model.from_urdf(bad)
    assert e.value.variant == "MissingLink"
    assert str(e.value) == "MissingLink: joint 'j' refers to child link 'b', which is not defined"
    m = ballast.Model.from_urdf(DATA / "dynamics" / "double_pendulum.urdf")
    with pytest.raises(ballast.DynamicsError) as e:
        m.frame_placement(np.zeros(2), "no_such_frame")
    assert e.value.variant == "UnknownFrame" and not isinstance(e.value, ValueError)
    with pytest.raises(ballast.DynamicsError) as e:
        ballast.Model.from_urdf(DATA / "dynamics" / "double_pendulum.urdf", lock={"nope": 0.0})
    assert e.value.variant == "UnknownJoint"


def test_riccati_errors():
    with pytest.raises(ballast.NoStabilizingSolution) as e:
        ballast.care(np.array([[0.0, 1.0], [-1.0, 0.0]]), np.array([[0.0], [1.0]]), np.zeros((2, 2)), np.eye(1))
    assert e.value.variant in ("NoStabilizingSolution", "NoConvergence", "ResidualTooLarge")
    with pytest.raises(ballast.RiccatiError) as e:
        ballast.lyap(np.diag([1.0, -1.0]), np.eye(2))
    assert e.value.variant == "SingularOperator"


def test_pickle_round_trip():
    e = errors.NoStabilizingSolution("NoStabilizingSolution: x", "NoStabilizingSolution")
    f = pickle.loads(pickle.dumps(e))
    assert type(f) is errors.NoStabilizingSolution and f.variant == e.variant and str(f) == str(e)


def test_control_errors_from_a_step():
    """A controller step whose CARE has no stabilizing solution (Q = 0 leaves the undamped
    position modes on the imaginary axis) raises ControlNoStabilizingSolution: a ControlError
    (.variant "Riccati", the Rust variant) and a NoStabilizingSolution."""
    arm = ballast.Model.from_urdf(DATA.parent.parent / "models" / "paper_arm.urdf")
    c = ballast.Sdre(arm, Q=0.0, R=1.0, x_des=np.zeros(6))
    with pytest.raises(ballast.ControlError) as e:
        c.step(0.0, np.r_[0.1, 0.2, 0.3, 0, 0, 0])
    assert isinstance(e.value, ballast.NoStabilizingSolution)
    assert e.value.variant == "Riccati" and str(e.value).startswith("Riccati: NoStabilizingSolution:")
