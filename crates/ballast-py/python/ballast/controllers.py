"""Controllers around a :class:`ballast.Model` (an arm) or a :class:`ballast.Vehicle` (a
multirotor's hover model), with ``step(t, x) -> u`` and ``diagnostics()``.

The keyword arguments are the scenario's ``[controller]`` keys: ``Q``, ``R`` (scalar × I, 1-D
diagonal or 2-D), ``F``, ``horizon``, ``sample_time``, ``steps``, ``kp``, ``kd``,
``gravity_compensation`` (default True), ``on_failure`` (``"stop"``/``"hold"``), ``route``,
``after_horizon``; ``x_des`` is the target state ``[q; qd]`` (n = 2 nv) or ``q`` (nv, at rest)
for arms, the 12 states or the pose ``[x, y, z, phi, theta, psi]`` (at rest) for vehicles.
The law is the one ``ballast run`` flies (built by the same code); ``step`` returns it
unclipped (limits are the simulator's).
"""
from ._ballast import Controller

__all__ = ["Controller", "Lqr", "Dlqr", "Sdre", "Sddre", "Dsdre", "PdGravity", "ComputedTorque"]


def _kind(name, kind, doc):
    def __new__(cls, model, **kwargs):
        return Controller.__new__(cls, kind, model, **kwargs)

    return type(name, (Controller,), {"__new__": __new__, "__doc__": doc, "__module__": "ballast", "KIND": kind})


Lqr = _kind("Lqr", "lqr", "Continuous LQR on the model linearized at ``x_des``: u = −L(x − x_des) + g(q). Needs Q, R.")
Dlqr = _kind("Dlqr", "dlqr", "Discrete LQR (ZOH model at ``x_des``, ``sample_time`` Ts). Needs Q, R, sample_time.")
Sdre = _kind("Sdre", "sdre", "Infinite-horizon SDRE: a CARE on A(x), B(x) per step, u = −R⁻¹BᵀK(x)(x − x_des) + g(q). Needs Q, R.")
Sddre = _kind("Sddre", "sddre", "Finite-horizon SDDRE (the paper's eq. 15). Needs Q, R, horizon; F defaults to Q.")
Dsdre = _kind("Dsdre", "dsdre", "Discrete finite-horizon SDRE (eqs. 24–33). Needs Q, R, horizon and steps or sample_time.")
PdGravity = _kind("PdGravity", "pd-gravity", "PD plus gravity: u = −kp e_q − kd e_qd + g(q) (kp 50, kd 10 by default).")
ComputedTorque = _kind("ComputedTorque", "computed-torque", "Computed torque (feedback linearization), kp 100, kd 20 by default.")
