"""Exceptions of Ballast.

One class per Rust error enum (``DynamicsError``, ``RiccatiError``, ``ControlError``,
``MultirotorError``, ``SimError``), all under :class:`BallastError`. Every exception has
``.variant``, the Rust variant's name (``"UnknownFrame"``, ``"InvalidR"``, ...), and its message is
the one line the ``ballast`` command prints after ``error:``.

Bad arguments (wrong shape, dtype, a non-finite entry, an invalid option) raise
:class:`InvalidInput`, a subclass of both :class:`BallastError` and :class:`ValueError`. When a
crate detects them, the class is the crate's one as well (e.g. ``RiccatiInvalidInput`` derives
from ``RiccatiError`` and ``InvalidInput``).

A Riccati equation without a (computable) stabilizing solution raises
:class:`NoStabilizingSolution` (``.variant`` ``NoStabilizingSolution``, ``NoConvergence`` or
``ResidualTooLarge``); a controller step that fails for that reason raises
``ControlNoStabilizingSolution`` (a ``ControlError`` and a ``NoStabilizingSolution``). A bad
scenario raises :class:`ScenarioError` (a ``SimError``).
"""

__all__ = [
    "BallastError",
    "InvalidInput",
    "DynamicsError",
    "DynamicsInvalidInput",
    "RiccatiError",
    "RiccatiInvalidInput",
    "NoStabilizingSolution",
    "ControlError",
    "ControlInvalidInput",
    "ControlNoStabilizingSolution",
    "MultirotorError",
    "MultirotorInvalidInput",
    "SimError",
    "SimInvalidInput",
    "ScenarioError",
]


class BallastError(Exception):
    """Base class of every Ballast error. ``.variant`` is the Rust variant name."""

    def __init__(self, message: str, variant: "str | None" = None):
        super().__init__(message)
        self.message = message
        self.variant = variant if variant is not None else message.split(":", 1)[0]

    def __reduce__(self):  # picklable (dask ships exceptions between processes)
        return (type(self), (self.message, self.variant))


class InvalidInput(BallastError, ValueError):
    """An argument of the wrong shape or dtype, with a non-finite entry, or an invalid option."""


class DynamicsError(BallastError):
    """An error of ``ballast-dynamics`` (URDF loading, dynamics algorithms, IK)."""


class DynamicsInvalidInput(DynamicsError, InvalidInput):
    """A ``DynamicsError`` about an argument (``DimensionMismatch``, ``NonFiniteInput``, ``InvalidOption``)."""


class RiccatiError(BallastError):
    """An error of ``ballast-riccati`` (matrix equations)."""


class RiccatiInvalidInput(RiccatiError, InvalidInput):
    """A ``RiccatiError`` about an argument (``DimensionMismatch``, ``NonFinite``, ``InvalidInput``, ``InvalidR``)."""


class NoStabilizingSolution(RiccatiError):
    """No (computable) stabilizing solution: ``NoStabilizingSolution``, ``NoConvergence`` or ``ResidualTooLarge``."""


class ControlError(BallastError):
    """An error of ``ballast-control`` (controller construction or step)."""


class ControlInvalidInput(ControlError, InvalidInput):
    """A ``ControlError`` about an argument (``DimensionMismatch``, ``InvalidConfig``)."""


class ControlNoStabilizingSolution(ControlError, NoStabilizingSolution):
    """A controller step whose Riccati equation has no stabilizing solution (``.variant`` ``Riccati``)."""


class MultirotorError(BallastError):
    """An error of ``ballast-multirotor`` (vehicle parameters, allocation)."""


class MultirotorInvalidInput(MultirotorError, InvalidInput):
    """A ``MultirotorError`` about an argument (``DimensionMismatch``, ``NonFinite``, ``InvalidParam``)."""


class SimError(BallastError):
    """An error of ``ballast-sim`` (simulation, scenarios, I/O)."""


class SimInvalidInput(SimError, InvalidInput):
    """A ``SimError`` about a setting (``InvalidSettings``)."""


class ScenarioError(SimError):
    """A scenario that cannot be parsed or built (``.variant`` ``Scenario``)."""
