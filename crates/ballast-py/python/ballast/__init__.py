"""Ballast from Python: gravity-compensated optimal control and rigid-body dynamics.

NumPy in and out (float64; any memory order accepted, C-order returned). Conventions:

* Riccati and LQR as python-control: ``care``/``dare`` return ``(X, L, G)``, ``lqr``/``dlqr``
  return ``(K, S, E)``; ``lyap(A, Q)`` solves ``A X + X Aᵀ + Q = 0``.
* Dynamics as Pinocchio: ``pin.rnea(model, data, q, v, a)`` is ``model.rnea(q, v, a)``;
  Jacobians are ``(6, nv)``, rows ``[linear; angular]``, LOCAL_WORLD_ALIGNED. Each dynamics
  method also takes ``(N, nq)`` batches and returns a leading ``N`` axis (looping in Rust).

Every number comes from the Rust crates of Ballast. Errors are :class:`BallastError`
subclasses (see :mod:`ballast.errors`). See ``docs/python.md``.
"""

from . import errors
from ._ballast import (
    Model,
    Vehicle,
    __version__,
    c2d,
    care,
    dare,
    dlqr,
    dlyap,
    dre_c,
    dre_d,
    expm,
    lqr,
    lyap,
)
from ._sim import RunResult, compare, run, sweep
from .controllers import ComputedTorque, Controller, Dlqr, Dsdre, Lqr, PdGravity, Sddre, Sdre
from .errors import (
    BallastError,
    ControlError,
    DynamicsError,
    InvalidInput,
    MultirotorError,
    NoStabilizingSolution,
    RiccatiError,
    ScenarioError,
    SimError,
)

__all__ = [
    "Model",
    "Vehicle",
    "Controller",
    "Lqr",
    "Dlqr",
    "Sdre",
    "Sddre",
    "Dsdre",
    "PdGravity",
    "ComputedTorque",
    "run",
    "compare",
    "sweep",
    "RunResult",
    "care",
    "dare",
    "lqr",
    "dlqr",
    "lyap",
    "dlyap",
    "expm",
    "c2d",
    "dre_c",
    "dre_d",
    "errors",
    "BallastError",
    "InvalidInput",
    "DynamicsError",
    "RiccatiError",
    "NoStabilizingSolution",
    "ControlError",
    "MultirotorError",
    "SimError",
    "ScenarioError",
    "__version__",
]
