"""Type stubs of the native module (shapes in the docstrings; n states, m inputs, N a batch)."""
import os
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]
C128 = npt.NDArray[np.complex128]
PathLike = Union[str, os.PathLike]

__version__: str
SWEEP_COLUMNS: List[str]

class Model:
    """A rigid-body model from a URDF (Pinocchio's conventions; every method also takes
    (N, nq)/(N, nv) batches and returns a leading N axis)."""

    @staticmethod
    def from_urdf(
        path: PathLike,
        *,
        lock: Optional[Mapping[str, float]] = None,
        base: Optional[str] = None,
        tip: Optional[str] = None,
        gravity: Optional[ArrayLike] = None,
        damping: Literal["urdf", "none"] | ArrayLike = "urdf",
        enforce_mimic: bool = False,
        strict: bool = False,
        floating_base: bool = False,
    ) -> "Model": ...
    @property
    def is_floating(self) -> bool: ...
    def neutral(self) -> F64:
        """Neutral configuration (nq,)."""
    def integrate(self, q: ArrayLike, v: ArrayLike, dt: float = 1.0) -> F64:
        """q ⊕ v dt: (nq,) or (N, nq)."""
    def difference(self, q0: ArrayLike, q1: ArrayLike) -> F64:
        """v with q1 = q0 ⊕ v: (nv,) or (N, nv)."""
    @property
    def nq(self) -> int: ...
    @property
    def nv(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> Optional[str]: ...
    @property
    def tip(self) -> Optional[str]: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def frame_names(self) -> List[str]: ...
    @property
    def effort_limits(self) -> F64: ...
    @property
    def velocity_limits(self) -> F64: ...
    @property
    def lower_limits(self) -> F64: ...
    @property
    def upper_limits(self) -> F64: ...
    @property
    def damping(self) -> F64: ...
    @property
    def gravity_vector(self) -> F64: ...
    @property
    def warnings(self) -> List[str]: ...
    def rnea(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> F64:
        """τ = M(q)a + C(q, v)v + g(q): (nv,) or (N, nv)."""
    def crba(self, q: ArrayLike) -> F64:
        """M(q), full symmetric: (nv, nv) or (N, nv, nv)."""
    def gravity(self, q: ArrayLike) -> F64:
        """g(q): (nv,) or (N, nv)."""
    def nonlinear_effects(self, q: ArrayLike, v: ArrayLike) -> F64:
        """C(q, v)v + g(q): (nv,) or (N, nv)."""
    def coriolis_matrix(self, q: ArrayLike, v: ArrayLike) -> F64:
        """C(q, v): (nv, nv) or (N, nv, nv)."""
    def aba(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> F64:
        """M⁻¹(τ − C v − g): (nv,) or (N, nv)."""
    def frame_placement(self, q: ArrayLike, frame: Optional[str] = None) -> Tuple[F64, F64]:
        """(R (3, 3), p (3,)) or ((N, 3, 3), (N, 3)): p_world = R p_frame + p."""
    def frame_jacobian(self, q: ArrayLike, frame: Optional[str] = None) -> F64:
        """(6, nv) or (N, 6, nv), rows [linear; angular], LOCAL_WORLD_ALIGNED."""
    def inverse_kinematics(
        self,
        target: ArrayLike,
        frame: Optional[str] = None,
        q0: Optional[ArrayLike] = None,
        *,
        tolerance: float = 1e-9,
        max_iterations: int = 500,
        damping: float = 1e-3,
        max_step: float = 0.2,
    ) -> F64:
        """q (nq,) with the origin of `frame` at `target` (3,)."""

@overload
def care(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: Optional[ArrayLike] = None, S: Optional[ArrayLike] = None, *, return_info: Literal[False] = False) -> Tuple[F64, C128, F64]: ...
@overload
def care(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: Optional[ArrayLike] = None, S: Optional[ArrayLike] = None, *, return_info: Literal[True]) -> Tuple[F64, C128, F64, Dict[str, Any]]: ...
@overload
def dare(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: Optional[ArrayLike] = None, S: Optional[ArrayLike] = None, *, return_info: Literal[False] = False) -> Tuple[F64, C128, F64]: ...
@overload
def dare(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: Optional[ArrayLike] = None, S: Optional[ArrayLike] = None, *, return_info: Literal[True]) -> Tuple[F64, C128, F64, Dict[str, Any]]: ...
@overload
def lqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: Optional[ArrayLike] = None, N: Optional[ArrayLike] = None, *, return_info: Literal[False] = False) -> Tuple[F64, F64, C128]: ...
@overload
def lqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: Optional[ArrayLike] = None, N: Optional[ArrayLike] = None, *, return_info: Literal[True]) -> Tuple[F64, F64, C128, Dict[str, Any]]: ...
@overload
def dlqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: Optional[ArrayLike] = None, N: Optional[ArrayLike] = None, *, return_info: Literal[False] = False) -> Tuple[F64, F64, C128]: ...
@overload
def dlqr(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: Optional[ArrayLike] = None, N: Optional[ArrayLike] = None, *, return_info: Literal[True]) -> Tuple[F64, F64, C128, Dict[str, Any]]: ...
def lyap(A: ArrayLike, Q: ArrayLike, *, return_info: bool = False) -> Any:
    """X (n, n) with A X + X Aᵀ + Q = 0 (with return_info: (X, {"rel_residual"}))."""
def dlyap(A: ArrayLike, Q: ArrayLike, *, return_info: bool = False) -> Any:
    """X (n, n) with A X Aᵀ − X + Q = 0."""
def expm(A: ArrayLike) -> F64: ...
def c2d(A: ArrayLike, B: ArrayLike, Ts: float) -> Tuple[F64, F64]:
    """Zero-order hold: (Ad (n, n), Bd (n, m))."""
def dre_c(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, F: ArrayLike, tf: float, times: ArrayLike, S: Optional[ArrayLike] = None, *, route: Literal["closed_form", "integration"] = "closed_form") -> F64:
    """K(t) at each time: (len(times), n, n)."""
def dre_d(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, F: ArrayLike, N: int, S: Optional[ArrayLike] = None) -> Tuple[F64, F64]:
    """(K (N + 1, n, n), L (N, m, n))."""

class Vehicle:
    """A multirotor from a vehicle TOML file (its hover model is the controllers' plant:
    x = [x, y, z, phi, theta, psi, u, v, w, p, q, r] (12,), u = [F_B; tau_eta] (6,))."""

    @staticmethod
    def from_toml(path: PathLike) -> "Vehicle": ...
    @property
    def name(self) -> str: ...
    @property
    def mass(self) -> float: ...
    @property
    def inertia(self) -> Tuple[float, float, float]: ...
    @property
    def rotor_count(self) -> int: ...
    @property
    def gravity(self) -> float: ...
    @property
    def state_names(self) -> List[str]: ...
    @property
    def path(self) -> Optional[str]: ...

class Controller:
    def __new__(
        cls,
        kind: str,
        model: Union[Model, Vehicle],
        *,
        x_des: ArrayLike,
        Q: Optional[ArrayLike] = None,
        R: Optional[ArrayLike] = None,
        F: Optional[ArrayLike] = None,
        horizon: Optional[float] = None,
        sample_time: Optional[float] = None,
        steps: Optional[int] = None,
        kp: Optional[ArrayLike] = None,
        kd: Optional[ArrayLike] = None,
        gravity_compensation: bool = True,
        on_failure: Literal["stop", "hold"] = "stop",
        route: Literal["closed-form", "integration"] = "closed-form",
        after_horizon: Literal["receding", "hold"] = "receding",
        gravity_at_sample: Optional[bool] = None,
    ) -> "Controller": ...
    def step(self, t: float, x: ArrayLike) -> F64:
        """u (m,) for the state x (n,) at time t (s): arms x = [q; qd], u = tau; vehicles the
        12 hover-model states, u = [F_B; tau_eta]."""
    def diagnostics(self) -> Dict[str, Any]: ...
    def reset(self) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def kind(self) -> str: ...
    @property
    def sample_time(self) -> Optional[float]: ...
    @property
    def n(self) -> int: ...
    @property
    def m(self) -> int: ...

def _run(scenario: str, is_text: bool, overrides: List[str]) -> Tuple[List[str], F64, int, int, str]: ...
def _check(scenario: str, is_text: bool, points: List[List[str]]) -> None: ...
def _sweep(scenario: str, is_text: bool, points: List[List[str]], jobs: int = 0) -> List[Tuple[Optional[str], Optional[str]]]: ...
def _shard_bounds(total: int, index: int, count: int) -> Tuple[int, int]: ...
def _sweep_shard(scenario: str, is_text: bool, points: List[List[str]], index: int, count: int, jobs: int = 0) -> str: ...
def _sweep_merge(parts: List[str]) -> List[Tuple[Optional[str], Optional[str]]]: ...
def _samples(specs: List[str], seed: int, count: int) -> Tuple[List[str], List[Tuple[int, List[float], List[str]]]]: ...
